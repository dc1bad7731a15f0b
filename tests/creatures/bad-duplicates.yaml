name: Bench
motors:
  - {id: eye_left, pin: 1, min: 1300, max: 1700}
  - {id: eye_right, pin: 1, min: 1300, max: 1700}
  - {id: eye_left, module: B, pin: 1, min: 1300, max: 1700}
  - {id: neck, dxl_id: 1, min: 1024, max: 3072}
  - {id: neck2, dxl_id: 1, min: 1024, max: 3072}
