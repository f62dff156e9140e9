# expect: loop
components:
  a: {type: gain, k: 2}
  b: {type: gain, k: 0.5}
connections:
  - [a.out, b.in]
  - [b.out, a.in]
