# The diagnose tests' pump lift with its working lines as hoses (2 m of 6 mm
# bore each side: small for 20 L/min, 11.8 m/s at full flow) and a gauge on
# the supply: the circuit for the line-loss and relief-override cases.
name: pump lift with lines
simulation:
  t_end: 3 s
  output_step: 5 ms
  rtol: 1e-6
components:
  tank: {type: tank}
  pump: {type: fixed_pump, displacement: 13.3 cm^3/rev, speed: 1500 rpm}
  supply: {type: volume, volume: 0.5 L}
  relief: {type: relief_valve, cracking_pressure: 16 MPa, max_flow: 60 L/min}
  valve:
    type: servo_valve
    spool_stroke: 1 mm
    natural_frequency: 80 Hz
    damping: 0.7
    rated_flow: 30 L/min
    rated_pressure_drop: 7 MPa
    leakage_area: 1e-9 m^2
  line_A: {type: hose, length: 2 m, diameter: 6 mm}
  line_B: {type: hose, length: 2 m, diameter: 6 mm}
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
  - [valve.A, line_A.A]
  - [line_A.B, cyl.A]
  - [valve.B, line_B.A]
  - [line_B.B, cyl.B]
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
    supply.p: supply.p
