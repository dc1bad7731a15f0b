name: Bench
ports: {A: /dev/ttyACM0, C: /dev/ttyACM2, E: /dev/ttyACM4}
board_version: {D: 4}
motors:
  - {id: jaw, pin: 0, min: 1100, max: 1900}
