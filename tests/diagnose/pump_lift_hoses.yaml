# The diagnose tests' pump lift with rubber hoses (1 L each side, lumped as
# volumes) on the cylinder's lines, and a hose for the pump's line: the circuit
# for the hose-viscoelasticity case. The hoses' relaxation time is declared (their creep, the modulus of
# the wall's slow expansion, is not).
name: pump lift with hoses
simulation:
  t_end: 3 s
  output_step: 5 ms
  rtol: 1e-6
components:
  tank: {type: tank}
  pump: {type: fixed_pump, displacement: 13.3 cm^3/rev, speed: 1500 rpm}
  supply: {type: volume, volume: 0.5 L, viscoelastic_time_constant: 5 ms}   # the pump's hose
  relief: {type: relief_valve, cracking_pressure: 16 MPa, max_flow: 60 L/min}
  valve:
    type: servo_valve
    spool_stroke: 1 mm
    natural_frequency: 80 Hz
    damping: 0.7
    rated_flow: 30 L/min
    rated_pressure_drop: 7 MPa
    leakage_area: 1e-9 m^2
  hose_A: {type: volume, volume: 1 L, viscoelastic_time_constant: 5 ms}
  hose_B: {type: volume, volume: 1 L, viscoelastic_time_constant: 5 ms}
  cyl:
    type: cylinder
    bore: 63 mm
    rod_diameter: 36 mm
    stroke: 500 mm
    dead_volume_A: 0.2 L
    dead_volume_B: 0.2 L
    x_init: 150 mm
  load: {type: mass, mass: 400 kg, gravity: -9.81}
  cmd: {type: constant, value: 0}    # replaced by the log's cmd column
connections:
  - [tank.port, pump.inlet, relief.T, valve.T]
  - [pump.outlet, supply.port, relief.P, valve.P]
  - [valve.A, hose_A.port, cyl.A]
  - [valve.B, hose_B.port, cyl.B]
  - [cyl.rod, load.port]
  - [cmd.out, valve.cmd]
channels:
  pressures: absolute
  drive:
    cmd: cmd
  compare:
    cyl.x: cyl.x
    cyl.p_cap: cyl.p_cap
    cyl.p_rod: cyl.p_rod
