name: Bench
motors:
  - {id: jaw, pin: 0, min: 1900, max: 1100}
  - {id: neck, dxl_id: 1, min: 3000, max: 3000}
