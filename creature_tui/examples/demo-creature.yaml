# The demo creature: what `creature-tui --demo` drives, against a simulated
# version-4 board on module A. Every field is commented, so this file doubles
# as the worked example of the creature file format (docs/creature-files.md).

# Shown in the console's title bar. Optional: defaults to the file name.
name: Demo Dragon
# One line about the creature. Optional.
description: Six PWM servos and three Dynamixels on one version-4 board

# Which serial port (a device path or any pyserial URL: socket://, rfc2217://,
# sim://) each module's board is on. Optional: `--demo` supplies a simulated
# port, and ports given on the command line win over these.
# ports:
#   A: /dev/ttyACM0

# The board version each module must report in INIT (3: PWM servos only,
# 4: PWM servos and Dynamixels). Optional; a Dynamixel needs version 4.
board_version:
  A: 4

# The safety watchdog: a reading over `limit` for `hold_s` seconds sends ESTOP
# to every module; over `warning` it warns once. Optional, and each entry and
# each of its values may be left out: these are the defaults.
safety:
  motor_power_w: {warning: 25, limit: 30, hold_s: 5}      # MP_IN watts
  board_temp_f: {warning: 180, limit: 200, hold_s: 10}    # board temperature, °F
  dynamixel_temp_f: {warning: 140, limit: 150, hold_s: 10}  # hottest online Dynamixel, °F
  dynamixel_load_pct: {warning: 80, limit: 95, hold_s: 5}   # largest online load, %
  dynamixel_full_scale_load: 1000  # the DSENSE load that counts as 100 %

# The motors, in the order their module's CONFIG line lists them.
motors:
  # id: required, unique; how recordings and the console refer to the motor.
  # name: shown in the console; defaults to the id.
  # type: servo or dynamixel; optional, since `pin` means a servo and `dxl_id`
  #   means a Dynamixel.
  # module: the board, A-D; defaults to A.
  # pin: the PWM header, 0-7 (servos only). A motor is named by (module, pin).
  # min, max: the range the board enforces. Servos: pulse width in µs.
  # smoothing: 0-1, higher is smoother (slower to follow); defaults to 0.
  # inverted: true makes "0 %" the max end of the range; defaults to false.
  # default: where the motor rests: center, min or max (raw min/max, not
  #   flipped by `inverted`); defaults to center.
  - id: jaw
    name: Jaw
    type: servo
    module: A
    pin: 0
    min: 1100
    max: 1900
    smoothing: 0.5
    inverted: false
    default: min
  - {id: eye_left, name: Eye Left, pin: 1, min: 1300, max: 1700, smoothing: 0.8}
  - {id: eye_right, name: Eye Right, pin: 2, min: 1300, max: 1700, smoothing: 0.8, inverted: true}
  - {id: eyelids, name: Eyelids, pin: 3, min: 1000, max: 2000, smoothing: 0.2, default: max}
  - {id: tail, name: Tail, pin: 5, min: 900, max: 2100, smoothing: 0.9}
  - {id: wings, name: Wings, pin: 6, min: 1200, max: 1800, smoothing: 0.7, default: min}

  # Dynamixels use dxl_id (1-253, the servo's id on its bus) instead of pin,
  # and min/max are positions in ticks, 0-4095. The board also gets a profile
  # velocity of round((1 - smoothing) * 267).
  - id: neck_pan
    name: Neck Pan
    type: dynamixel
    module: A
    dxl_id: 1
    min: 1024
    max: 3072
    smoothing: 0.4
    inverted: false
    default: center
  - {id: neck_tilt, name: Neck Tilt, dxl_id: 2, min: 1500, max: 2600, smoothing: 0.4, inverted: true}
  - {id: body_twist, name: Body Twist, dxl_id: 3, min: 1800, max: 2300, smoothing: 0.6}

# ---------------------------------------------------------------- workshop
# Everything below is for demos (docs/workshop.md): named poses, animations
# and keys that move motors. All of it is optional.

# Seconds to ramp into a pose, so nothing snaps. Optional: 0.5 by default.
pose_time: 0.5

# Poses: motor values by id; motors a pose leaves out hold where they are. A
# value is a raw number (µs, or ticks for a Dynamixel), min, max, center,
# default, or a percentage of the motor's travel as its slider shows it
# (`inverted` applied). A pose may also be one value for every motor. Keys
# 1-9 in the console go to the first nine, in this order.
poses:
  rest: default
  mouth_open: {jaw: max}
  look_left: {neck_pan: 25%, eye_left: min, eye_right: min}
  look_right: {neck_pan: 75%, eye_left: max, eye_right: max}
  wings_up: {wings: max, tail: 80%, neck_tilt: 70%}
  sleepy: {eyelids: min, jaw: min, neck_tilt: 20%, wings: min}

# Animation files: without a list, those beside this file named after it
# (demo-creature.*.anim.yaml), as here. Or list them, relative to this file,
# globs allowed:
# animations:
#   - animations/nod.anim.yaml

# Keys: hold one to move a motor at a rate (a percentage of its travel per
# second, in its slider's direction), or press one for a pose, an animation
# (by name), stop or estop. The console's own keys cannot be taken.
controls:
  keys:
    j: {motor: neck_pan, rate: -60%}
    l: {motor: neck_pan, rate: 60%}
    i: {motor: neck_tilt, rate: 60%}
    k: {motor: neck_tilt, rate: -60%}
    o: {pose: mouth_open}
    n: {play: Nod}
    h: {play: Look around}
    full_stop: stop
  # A game controller (pip install 'creature-tui[gamepad]'): axes by their
  # evdev names drive motors across their travel, buttons do actions.
  gamepad:
    axes:
      ABS_X: neck_pan
      ABS_Y: {motor: neck_tilt, invert: true}
      ABS_RZ: jaw
    buttons:
      BTN_SOUTH: {pose: mouth_open}
      BTN_EAST: {play: Nod}
      BTN_WEST: {pose: rest}
      BTN_NORTH: stop
      BTN_MODE: estop
