name: Bench
motors:
  - {id: jaw, pin: 0, min: 1100, max: 1900
  - {id: eye, pin: 1, min: 1100, max: 1900}
