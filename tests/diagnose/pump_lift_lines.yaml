# The diagnose tests' pump lift (pump_lift.yaml, extended here) with its
# working lines as hoses (2 m of 6 mm bore each side: small for 20 L/min,
# 11.8 m/s at full flow) and a gauge on the supply: the circuit for the
# line-loss and relief-override cases.
extends: pump_lift.yaml
name: pump lift with lines
components:
  line_A: {type: hose, length: 2 m, diameter: 6 mm}
  line_B: {type: hose, length: 2 m, diameter: 6 mm}
connections:
  - {remove: [valve.A, cyl.A, valve.B, cyl.B]}   # the lines go in between
  - [valve.A, line_A.A]
  - [line_A.B, cyl.A]
  - [valve.B, line_B.A]
  - [line_B.B, cyl.B]
channels:
  compare:
    supply.p: supply.p
