name: Bench
motors:
  - {id: jaw, module: E, pin: 8, min: 0, max: 20001}
  - {id: neck, dxl_id: 254, min: -1, max: 4096}
  - {id: tail, pin: 3, min: 1000, max: 2000, smoothing: 1.5}
