name: Bench
motors:
  - {id: jaw, type: dynamixl, pin: 0, min: 1100, max: 1900}
  - {id: eye, min: 1100, max: 1900}
  - {id: ear, pin: 2, dxl_id: 2, min: 1100, max: 1900}
  - {id: neck, type: dynamixel, pin: 3, min: 1024, max: 3072}
