# Peer check: Hopsan "HydraulicCylinderQTest" rebuilt from
# ../shared/data/hopsan-reference/cylinder_q_test/circuit.yaml.
# Independent sub-circuits, all with a 100 N force opposing extension:
#   A, B  incompressible (Q-type) cylinder with a 1000 kg built-in load, locked
#         between two closed 0.2 L volumes at 10 MPa: 15.92 Hz oscillation
#         around p1 - p2 = 1e5 Pa (Hopsan's two Q-type pistons, A and B, are the
#         same physics in hydrasim)
#   D     compressible (C-type) cylinder with 10 L dead volumes and a 1000 kg
#         mass, driven by 10 MPa / 9 MPa sources: 0.9 m/s^2 until the mass stops
#         at 0.4 m
#   E, F  incompressible cylinder fed through 0.2 L volumes from the same sources
# Hopsan's sub-circuit C starts 0.2 m outside its stroke (a saved-model artefact
# without figures of merit); hydrasim rejects such a start, so C is not rebuilt.
name: hopsan cylinder Q test
fluid:
  density: 890 kg/m^3
  bulk_modulus: 1 GPa
  cavitation_pressure: 0 Pa
simulation:
  t_end: 1 s
  output_step: 1 ms
  rtol: 1e-7
templates:
  q_cylinder: &q_cylinder
    type: cylinder
    area_A: 1e-3
    area_B: 1e-3
    stroke: 0.4 m
    dead_volume_A: 1e-9
    dead_volume_B: 1e-9
    chamber_volumes: false
    piston_mass: 1000 kg
    ambient_pressure: 0
    x_init: 0.2 m
components:
  p10: {type: constant, value: 10 MPa}
  A_cyl: {<<: *q_cylinder}
  A_vol1: {type: volume, volume: 2e-4, p_init: 10 MPa}
  A_vol2: {type: volume, volume: 2e-4, p_init: 10 MPa}
  A_plug1: {type: plug}
  A_plug2: {type: plug}
  A_force: {type: force_source, force: -100 N}
  A_x: {type: position_sensor}
  A_v: {type: velocity_sensor}
  B_cyl: {<<: *q_cylinder}
  B_vol1: {type: volume, volume: 2e-4, p_init: 10 MPa}
  B_vol2: {type: volume, volume: 2e-4, p_init: 10 MPa}
  B_plug1: {type: plug}
  B_plug2: {type: plug}
  B_force: {type: force_source, force: -100 N}
  B_x: {type: position_sensor}
  B_v: {type: velocity_sensor}
  D_cyl: {type: cylinder, area_A: 1e-3, area_B: 1e-3, stroke: 1 m, dead_volume_A: 0.01,
          dead_volume_B: 0.01, ambient_pressure: 0, x_init: 0.2 m}
  D_mass: {type: mass, mass: 1000 kg, x_min: 0, x_max: 0.4 m}
  D_src1: {type: pressure_source}
  D_src2: {type: pressure_source, pressure: 9 MPa}
  D_force: {type: force_source, force: -100 N}
  D_x: {type: position_sensor}
  D_v: {type: velocity_sensor}
  E_cyl: {<<: *q_cylinder}
  E_vol1: {type: volume, volume: 2e-4, p_init: 10 MPa}
  E_vol2: {type: volume, volume: 2e-4, p_init: 10 MPa}
  E_src1: {type: pressure_source}
  E_src2: {type: pressure_source, pressure: 9 MPa}
  E_force: {type: force_source, force: -100 N}
  E_x: {type: position_sensor}
  E_v: {type: velocity_sensor}
  F_cyl: {<<: *q_cylinder}
  F_vol1: {type: volume, volume: 2e-4, p_init: 10 MPa}
  F_vol2: {type: volume, volume: 2e-4, p_init: 10 MPa}
  F_src1: {type: pressure_source}
  F_src2: {type: pressure_source, pressure: 9 MPa}
  F_force: {type: force_source, force: -100 N}
  F_x: {type: position_sensor}
  F_v: {type: velocity_sensor}
connections:
  - [A_cyl.A, A_vol1.port, A_plug1.port]
  - [A_cyl.B, A_vol2.port, A_plug2.port]
  - [A_cyl.rod, A_force.port, A_x.port, A_v.port]
  - [B_cyl.A, B_vol1.port, B_plug1.port]
  - [B_cyl.B, B_vol2.port, B_plug2.port]
  - [B_cyl.rod, B_force.port, B_x.port, B_v.port]
  - [D_cyl.A, D_src1.port]
  - [D_cyl.B, D_src2.port]
  - [D_cyl.rod, D_mass.port, D_force.port, D_x.port, D_v.port]
  - [E_cyl.A, E_vol1.port, E_src1.port]
  - [E_cyl.B, E_vol2.port, E_src2.port]
  - [E_cyl.rod, E_force.port, E_x.port, E_v.port]
  - [F_cyl.A, F_vol1.port, F_src1.port]
  - [F_cyl.B, F_vol2.port, F_src2.port]
  - [F_cyl.rod, F_force.port, F_x.port, F_v.port]
  - [p10.out, D_src1.p_set, E_src1.p_set, F_src1.p_set]
channels:
  compare:
    A_x: A_x.out
    A_v: A_v.out
    A_p1: A_cyl.p_cap
    A_p2: A_cyl.p_rod
    B_x: B_x.out
    B_v: B_v.out
    B_p1: B_cyl.p_cap
    B_p2: B_cyl.p_rod
    A_p1_far: A_vol1.p
    A_p2_far: A_vol2.p
    D_x: D_x.out
    D_v: D_v.out
    D_q1: -D_src1.q_in
    D_q2: -D_src2.q_in
    D_F_rod: D_cyl.force_hydraulic
    E_x: E_x.out
    E_v: E_v.out
    E_p1: E_cyl.p_cap
    E_p2: E_cyl.p_rod
    E_q1: E_cyl.q_cap
    F_x: F_x.out
    F_v: F_v.out
    F_p1: F_cyl.p_cap
    F_p2: F_cyl.p_rod
    F_q1: F_cyl.q_cap
