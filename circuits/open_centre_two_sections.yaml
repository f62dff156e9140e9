# (c) Two open-centre sections on one pump: the centre bypass runs through
# section 1 into section 2 (tandem), both P ports are fed in parallel. Section 1
# lifts a 1.5 t load on a vertical cylinder, section 2 pushes a 500 kg sled on
# a horizontal one; the operator moves them one after the other, then together.
name: two open-centre sections
fluid:
  density: 860 kg/m^3
  bulk_modulus: 1.5 GPa
simulation:
  t_end: 10 s
  output_step: 5 ms
  rtol: 1e-5
components:
  tank: {type: tank}
  pump: {type: fixed_pump, displacement: 40 cm^3/rev, speed: 1500 rpm, leakage: 1e-12}
  pump_line: {type: hose, length: 2 m, diameter: 25 mm}
  relief: {type: relief_valve, cracking_pressure: 25 MPa, max_flow: 150 L/min, time_constant: 5 ms}
  sec1:
    type: open_centre_valve
    spool_stroke: 10 mm
    time_constant: 43 ms
    load_check: true
    stroke:      [0, 1.5 mm, 2.5 mm, 3.5 mm, 5 mm, 6.5 mm, 8 mm, 10 mm]
    area_PA:     [0, 0, 4.4 mm^2, 13.2 mm^2, 33 mm^2, 60.5 mm^2, 88 mm^2, 110 mm^2]
    area_PB:     [0, 0, 2.8 mm^2, 8.4 mm^2, 21 mm^2, 38.5 mm^2, 56 mm^2, 70 mm^2]
    area_AT:     [0, 0, 5.6 mm^2, 16.8 mm^2, 42 mm^2, 77 mm^2, 112 mm^2, 140 mm^2]
    area_BT:     [0, 0, 4.4 mm^2, 13.2 mm^2, 33 mm^2, 60.5 mm^2, 88 mm^2, 110 mm^2]
    area_bypass: [140 mm^2, 126 mm^2, 98 mm^2, 63 mm^2, 28 mm^2, 7 mm^2, 0, 0]
  sec2:
    type: open_centre_valve
    spool_stroke: 10 mm
    time_constant: 43 ms
    load_check: true
    stroke:      [0, 1.5 mm, 2.5 mm, 3.5 mm, 5 mm, 6.5 mm, 8 mm, 10 mm]
    area_PA:     [0, 0, 4.8 mm^2, 14.4 mm^2, 36 mm^2, 66 mm^2, 96 mm^2, 120 mm^2]
    area_PB:     [0, 0, 4.8 mm^2, 14.4 mm^2, 36 mm^2, 66 mm^2, 96 mm^2, 120 mm^2]
    area_AT:     [0, 0, 6 mm^2, 18 mm^2, 45 mm^2, 82.5 mm^2, 120 mm^2, 150 mm^2]
    area_BT:     [0, 0, 4.8 mm^2, 14.4 mm^2, 36 mm^2, 66 mm^2, 96 mm^2, 120 mm^2]
    area_bypass: [140 mm^2, 126 mm^2, 98 mm^2, 63 mm^2, 28 mm^2, 7 mm^2, 0, 0]
  hose1_A: {type: hose, length: 3 m, diameter: 19 mm}
  hose1_B: {type: hose, length: 3 m, diameter: 16 mm}
  hose2_A: {type: hose, length: 3 m, diameter: 19 mm}
  hose2_B: {type: hose, length: 3 m, diameter: 16 mm}
  makeup1_B: {type: check_valve, area: 50 mm^2}
  makeup2_A: {type: check_valve, area: 50 mm^2}
  makeup2_B: {type: check_valve, area: 50 mm^2}
  lift:
    type: cylinder
    bore: 90 mm
    rod_diameter: 50 mm
    stroke: 700 mm
    dead_volume_A: 0.2 L
    dead_volume_B: 0.2 L
    viscous_friction: 4000 N*s/m
    coulomb_friction: 400 N
    x_init: 100 mm
    p_A_init: 2.5 MPa
  lift_load: {type: mass, mass: 1500 kg, gravity: -9.81}
  push:
    type: cylinder
    bore: 80 mm
    rod_diameter: 45 mm
    stroke: 600 mm
    dead_volume_A: 0.2 L
    dead_volume_B: 0.2 L
    viscous_friction: 3000 N*s/m
    coulomb_friction: 800 N
    static_friction: 1200 N
    x_init: 300 mm
  sled: {type: mass, mass: 500 kg}
  cmd1:
    type: table
    time:  [0, 0.5 s, 0.8 s, 2.5 s, 2.8 s, 6 s, 6.3 s, 8 s, 8.3 s]
    value: [0, 0, 1, 1, 0, 0, -0.7, -0.7, 0]
  cmd2:
    type: table
    time:  [0, 3 s, 3.3 s, 4.5 s, 4.8 s, 6 s, 6.3 s, 8 s, 8.3 s]
    value: [0, 0, 0.8, 0.8, 0, 0, -0.8, -0.8, 0]
connections:
  - {node: pump, ports: [pump.outlet, pump_line.A]}
  - {node: supply, ports: [pump_line.B, relief.P, sec1.P, sec1.CI, sec2.P]}
  - {node: centre, ports: [sec1.CO, sec2.CI]}
  - {node: return, ports: [sec2.CO, sec1.T, sec2.T, relief.T, makeup1_B.A, makeup2_A.A, makeup2_B.A, tank.port, pump.inlet]}
  - [sec1.A, hose1_A.A]
  - [hose1_A.B, lift.A]
  - [sec1.B, hose1_B.A]
  - [hose1_B.B, lift.B, makeup1_B.B]
  - [sec2.A, hose2_A.A]
  - [hose2_A.B, push.A, makeup2_A.B]
  - [sec2.B, hose2_B.A]
  - [hose2_B.B, push.B, makeup2_B.B]
  - [lift.rod, lift_load.port]
  - [push.rod, sled.port]
  - [cmd1.out, sec1.cmd]
  - [cmd2.out, sec2.cmd]
