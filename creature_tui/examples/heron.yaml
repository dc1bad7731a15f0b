# A heron with two version-3 boards (PWM servos only): the head on module A,
# the body on module B. The same creature as the reference host's
# two-board-heron.json, in our format. See docs/creature-files.md.
name: Heron
description: A creature with two version-3 boards, head on module A, body on module B

ports:
  A: /dev/ttyACM0
  B: /dev/ttyACM1

board_version: {A: 3, B: 3}

motors:
  # Head, module A
  - {id: beak, name: Beak, module: A, pin: 0, min: 1500, max: 2300, smoothing: 0.3, inverted: true, default: min}
  - {id: head_tilt, name: Head Tilt, module: A, pin: 1, min: 1200, max: 2000, smoothing: 0.9}
  - {id: neck_rotate, name: Neck Rotate, module: A, pin: 3, min: 1350, max: 1850, smoothing: 0.95}
  # Body, module B: pins start again at 0 on every board
  - {id: wing_left, name: Wing Left, module: B, pin: 0, min: 1000, max: 2000, smoothing: 0.85, default: min}
  - {id: wing_right, name: Wing Right, module: B, pin: 1, min: 1000, max: 2000, smoothing: 0.85, inverted: true, default: min}
  - {id: body_lean, name: Body Lean, module: B, pin: 4, min: 1450, max: 1950, smoothing: 0.96, inverted: true}
