# Servo-hydraulic test actuator (position loop) for the MTS chirp logs of
# ../shared/data/mts-actuator/ (1 kHz, +-2 mm sweep to 20 Hz, MR damper load).
# The rig's valve rating, supply, piston area and gains are not published: the
# values below are a plausible uncalibrated guess (a 15 L/min, 100 Hz servo
# valve at 21 MPa, a 10 cm^2 double-rod actuator, a proportional loop whose
# velocity gain gives the ~17 ms lag the log README reports). The measured
# load-cell force drives the load on the rod (sign assumed: the damper resists
# the motion). Compare with:  hydrasim compare circuits/mts_actuator.yaml LOG.csv
name: MTS servo actuator
fluid:
  density: 860 kg/m^3
  bulk_modulus: 1.4 GPa
simulation:
  t_end: 10 s
  output_step: 1 ms
  rtol: 1e-5
components:
  supply: {type: pressure_source, pressure: 21 MPa}
  tank: {type: tank}
  valve:
    type: servo_valve
    spool_stroke: 0.5 mm
    natural_frequency: 100 Hz
    damping: 0.7
    rated_flow: 15 L/min
    rated_pressure_drop: 7 MPa
    leakage_area: 2e-9 m^2
  cyl:
    type: cylinder
    area_A: 10 cm^2
    area_B: 10 cm^2
    stroke: 100 mm
    dead_volume_A: 0.1 L
    dead_volume_B: 0.1 L
    piston_mass: 15 kg
    viscous_friction: 3000 N*s/m
    coulomb_friction: 100 N
    x_init: 50 mm
    ambient_pressure: 0
  sensor: {type: position_sensor, offset: -50 mm}     # displacement from mid-stroke
  setpoint: {type: constant, value: 0}                # replaced by the log's x_cmd
  load_cell: {type: constant, value: 0}               # replaced by the log's force
  load_sign: {type: gain, k: -1}
  load: {type: force_source}
  pid: {type: pid, kp: 140, u_min: -1, u_max: 1}
connections:
  - [supply.port, valve.P]
  - [tank.port, valve.T]
  - [valve.A, cyl.A]
  - [valve.B, cyl.B]
  - [cyl.rod, sensor.port, load.port]
  - [setpoint.out, pid.setpoint]
  - [sensor.out, pid.measurement]
  - [pid.out, valve.cmd]
  - [load_cell.out, load_sign.in]
  - [load_sign.out, load.f_set]
channels:
  drive:
    x_cmd: setpoint
    force: load_cell
  compare:
    x_meas: sensor.out
