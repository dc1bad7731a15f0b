# The dragon looks left and right, eyes leading, wings and tail stirring.
# It loops by itself (loop: true); `--play FILE --loop` or the console's loop
# switch does the same for any animation.
name: Look around
loop: true
keyframes:
  - {t: 0.0, neck_pan: 50%, eye_left: center, eye_right: center, tail: 50%, wings: min}
  - {t: 1.0, neck_pan: 20%, eye_left: min, eye_right: min, tail: 30%}
  - {t: 2.0, neck_pan: 20%, wings: 40%}
  - {t: 3.0, neck_pan: 80%, eye_left: max, eye_right: max, tail: 70%}
  - {t: 4.0, neck_pan: 80%, wings: min}
  - {t: 5.0, neck_pan: 50%, eye_left: center, eye_right: center, tail: 50%}
