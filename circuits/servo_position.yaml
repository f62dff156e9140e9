# (a) Position servo: pump + relief + servo 4/3 valve + cylinder + mass + PID loop.
# A 75 L/min pump feeds a 21 MPa supply; a 40 L/min (at 7 MPa) servo valve with a
# 100 Hz spool drives a 50/28 x 300 mm cylinder that moves a 200 kg mass.
# The PID closes the position loop; the set point steps 100 -> 200 mm at t = 0.2 s.
name: servo position loop
fluid:
  density: 860 kg/m^3
  bulk_modulus: 1.4 GPa
simulation:
  t_end: 1.0 s
  output_step: 1 ms
  rtol: 1e-5
components:
  tank: {type: tank}
  pump: {type: fixed_pump, displacement: 50 cm^3/rev, speed: 1500 rpm, leakage: 2e-12}
  supply: {type: volume, volume: 1 L}
  relief: {type: relief_valve, cracking_pressure: 21 MPa, max_flow: 100 L/min, time_constant: 2 ms}
  valve:
    type: servo_valve
    spool_stroke: 1 mm
    natural_frequency: 100 Hz
    damping: 0.7
    rated_flow: 40 L/min
    rated_pressure_drop: 7 MPa
    leakage_area: 1e-9 m^2
  hose_A: {type: hose, length: 1 m, diameter: 12 mm}
  hose_B: {type: hose, length: 1 m, diameter: 12 mm}
  cyl:
    type: cylinder
    bore: 50 mm
    rod_diameter: 28 mm
    stroke: 300 mm
    dead_volume_A: 50 cm^3
    dead_volume_B: 50 cm^3
    viscous_friction: 2000 N*s/m
    coulomb_friction: 200 N
    x_init: 100 mm
  load: {type: mass, mass: 200 kg}
  sensor: {type: position_sensor}
  setpoint: {type: step, initial: 0.1 m, final: 0.2 m, time: 0.2 s}
  # proportional position loop: the valve-controlled cylinder integrates already;
  # kp = 40 /m gives a velocity gain of about 25 1/s, well below the oil column's 2 zeta w_h
  pid: {type: pid, kp: 40, u_min: -1, u_max: 1}
connections:
  - [tank.port, pump.inlet, relief.T, valve.T]
  - {node: supply, ports: [pump.outlet, supply.port, relief.P, valve.P]}
  - [valve.A, hose_A.A]
  - [hose_A.B, cyl.A]
  - [valve.B, hose_B.A]
  - [hose_B.B, cyl.B]
  - [cyl.rod, load.port, sensor.port]
  - [setpoint.out, pid.setpoint]
  - [sensor.out, pid.measurement]
  - [pid.out, valve.cmd]
