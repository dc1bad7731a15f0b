name: Long
motors:
  - {id: m0, dxl_id: 100, min: 1000, max: 3000}
  - {id: m1, dxl_id: 101, min: 1000, max: 3000}
  - {id: m2, dxl_id: 102, min: 1000, max: 3000}
  - {id: m3, dxl_id: 103, min: 1000, max: 3000}
  - {id: m4, dxl_id: 104, min: 1000, max: 3000}
  - {id: m5, dxl_id: 105, min: 1000, max: 3000}
  - {id: m6, dxl_id: 106, min: 1000, max: 3000}
  - {id: m7, dxl_id: 107, min: 1000, max: 3000}
  - {id: m8, dxl_id: 108, min: 1000, max: 3000}
  - {id: m9, dxl_id: 109, min: 1000, max: 3000}
  - {id: m10, dxl_id: 110, min: 1000, max: 3000}
