# The diagnose tests' pump lift (pump_lift.yaml, extended here) with rubber
# hoses (1 L each side, lumped as volumes) on the cylinder's lines, and a hose
# for the pump's line: the circuit for the hose-viscoelasticity case. The
# hoses' relaxation time is declared (their creep, the modulus of the wall's
# slow expansion, is not).
extends: pump_lift.yaml
name: pump lift with hoses
components:
  supply: {viscoelastic_time_constant: 5 ms}   # the pump's hose
  hose_A: {type: volume, volume: 1 L, viscoelastic_time_constant: 5 ms}
  hose_B: {type: volume, volume: 1 L, viscoelastic_time_constant: 5 ms}
connections:
  - {node: valve.A, ports: [hose_A.port]}
  - {node: valve.B, ports: [hose_B.port]}
