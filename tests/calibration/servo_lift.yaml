# A servo-valve lift: the calibration tests' circuit. Its friction and
# leakage values are the nominal (wrong) ones; the tests' "measurements" are
# made with other values.
name: servo lift
simulation:
  t_end: 4 s
  output_step: 5 ms
  rtol: 1e-6
components:
  tank: {type: tank}
  supply: {type: pressure_source, pressure: 16 MPa}
  valve:
    type: servo_valve
    spool_stroke: 1 mm
    natural_frequency: 80 Hz
    damping: 0.7
    rated_flow: 30 L/min
    rated_pressure_drop: 7 MPa
    leakage_area: 1e-9 m^2
  cyl:
    type: cylinder
    bore: 63 mm
    rod_diameter: 36 mm
    stroke: 500 mm
    dead_volume_A: 0.2 L
    dead_volume_B: 0.2 L
    viscous_friction: 2000 N*s/m     # nominal
    coulomb_friction: 300 N          # nominal
    leakage: 1e-13
    x_init: 100 mm
  load: {type: mass, mass: 400 kg, gravity: -9.81}
  cmd: {type: constant, value: 0}    # replaced by the log's cmd column
connections:
  - [supply.port, valve.P]
  - [tank.port, valve.T]
  - [valve.A, cyl.A]
  - [valve.B, cyl.B]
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
calibration:
  parameters:
    cyl.coulomb_friction: 0..3000 N
    cyl.viscous_friction: {min: 100 N*s/m, max: 50000 N*s/m}
