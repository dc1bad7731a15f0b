name: Bench
motors:
  - {id: jaw, pin: true, min: 1100, max: 1900}
  - {id: eye, pin: 1, min: 1100.5, max: "1900", inverted: "yes", smoothing: false}
  - {id: 7, pin: 2, min: 1100, max: 1900}
