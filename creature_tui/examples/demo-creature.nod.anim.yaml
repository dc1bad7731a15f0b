# A nod: the head dips twice and the jaw opens with it. Times in seconds;
# values as in a pose (min, max, center, default, a number, or a percentage
# of the motor's slider). A motor left out of a keyframe is not a key for it.
name: Nod
loop: false
ease: smooth          # cosine ease between keys; leave out for linear
keyframes:
  - {t: 0.0, neck_tilt: 50%, jaw: min}
  - {t: 0.6, neck_tilt: 85%, jaw: 60%}
  - {t: 1.2, neck_tilt: 45%, jaw: min}
  - {t: 1.8, neck_tilt: 85%, jaw: 60%}
  - {t: 2.4, neck_tilt: 50%, jaw: min}
