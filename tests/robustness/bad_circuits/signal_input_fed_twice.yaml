# expect: fed by 2 outputs
# expect: sum
components:
  s1: {type: step, initial: 0, final: 1, time: 0.1 s}
  s2: {type: step, initial: 0, final: 1, time: 0.2 s}
  g: {type: gain, k: 1}
connections:
  - [s1.out, g.in]
  - [s2.out, g.in]
