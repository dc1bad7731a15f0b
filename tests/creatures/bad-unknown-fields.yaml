name: Bench
colour: green
motors:
  - {id: jaw, pin: 0, min: 1100, max: 1900, smoth: 0.5}
