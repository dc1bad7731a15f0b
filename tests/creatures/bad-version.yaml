name: Bench
board_version: {A: 3, B: 5}
motors:
  - {id: jaw, pin: 0, min: 1100, max: 1900}
  - {id: neck, dxl_id: 1, min: 1024, max: 3072}
