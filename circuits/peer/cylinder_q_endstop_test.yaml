# Peer check: Hopsan "HydraulicCylinderQTest2" (end-stop test) rebuilt from
# ../shared/data/hopsan-reference/cylinder_q_endstop_test/circuit.yaml.
# A 4/3 valve (1 um underlap) driven by a 0.5 mm, 1 Hz sine moves a 0.05 kg
# incompressible (Q-type) piston across its 1 m stroke and parks it at the
# stops; the line volumes (0.1 L each) give the chambers their compliance.
name: hopsan cylinder Q end-stop test
fluid:
  density: 890 kg/m^3
  bulk_modulus: 1 GPa
  cavitation_pressure: 0 Pa
simulation:
  t_end: 10 s
  output_step: 1 ms
  rtol: 1e-6
components:
  supply: {type: pressure_source, pressure: 10 MPa}
  tank: {type: tank, pressure: 1e5}
  valve:
    type: servo_valve
    command: position
    spool_stroke: 0.01
    natural_frequency: 47.746483 Hz     # omega_h = 300 rad/s
    damping: 1.0
    area_gradient: 0.031415927          # pi * d, d = 10 mm
    overlap_PA: -1e-6
    overlap_PB: -1e-6
    overlap_AT: -1e-6
    overlap_BT: -1e-6
    discharge_coefficient: 0.67
    transition_pressure: 100 Pa
  volume_A: {type: volume, volume: 1e-4, p_init: 1e5}
  volume_B: {type: volume, volume: 1e-4, p_init: 1e5}
  piston:
    type: cylinder
    area_A: 1.5e-4
    area_B: 1e-4
    stroke: 1 m
    dead_volume_A: 1e-9
    dead_volume_B: 1e-9
    chamber_volumes: false
    piston_mass: 0.05 kg
    ambient_pressure: 0
    x_init: 0
  command: {type: sine, amplitude: 0.0005, frequency: 1 Hz}
  position: {type: position_sensor}
  speed: {type: velocity_sensor}
connections:
  - [supply.port, valve.P]
  - [tank.port, valve.T]
  - [valve.A, volume_A.port, piston.A]
  - [valve.B, volume_B.port, piston.B]
  - [piston.rod, position.port, speed.port]
  - [command.out, valve.cmd]
channels:
  compare:
    u_valve: command.out
    x_spool: valve.spool
    x_piston: position.out
    v_piston: speed.out
    p_chamber1: piston.p_cap
    p_chamber2: piston.p_rod
    p_A: valve.A.p
    p_B: valve.B.p
    q_A: valve.q_A
    q_B: valve.q_B
    q_piston1: piston.q_cap
    q_supply: valve.q_P
    q_tank: valve.q_T
