# A short nod for the tests: the same shape as the demo's Nod, in 0.6 s.
name: Quick nod
loop: false
ease: smooth
keyframes:
  - {t: 0.0, neck_tilt: 50%, jaw: min}
  - {t: 0.3, neck_tilt: 85%, jaw: 60%}
  - {t: 0.6, neck_tilt: 50%, jaw: min}
