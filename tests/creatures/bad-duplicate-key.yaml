name: Bench
motors:
  - id: jaw
    pin: 0
    min: 1100
    max: 1900
    min: 1200
