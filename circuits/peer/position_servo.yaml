# Peer check: Hopsan "Position Servo" rebuilt from
# ../shared/data/hopsan-reference/position_servo/circuit.yaml.
# PI-controlled 4/3 servo valve (0.1 mm overlap), fixed pump 7.96e-3 m^3/s,
# 20 MPa relief, symmetric cylinder 10 cm^2 / 1 m, 100 kg mass, 100 N/m spring.
# Pressures are absolute (tanks 1e5 Pa); cavitation is a void tracked by the
# chamber pressure state (floor 0 Pa), as in Hopsan.
name: hopsan position servo
fluid:
  density: 890 kg/m^3
  bulk_modulus: 1 GPa
  cavitation_pressure: 0 Pa
  cavitation_width: 1000 Pa
simulation:
  t_end: 3 s
  output_step: 0.5 ms
  rtol: 1e-6
components:
  tank_pump: {type: tank, pressure: 1e5}
  pump: {type: fixed_pump, displacement: 250 cm^3/rev, speed: 200 rad/s, leakage: 1e-12}
  supply: {type: volume, volume: 1e-3, p_init: 1e5}
  relief:
    type: relief_valve
    cracking_pressure: 19.9 MPa       # Hopsan p_max = 20 MPa absolute, tank 0.1 MPa
    flow_gradient: 1e-8
    flow_force_gradient: 1e-8
    reference_pressure: 7 MPa
    max_flow: 0.01
    time_constant: 1 ms
    transition_pressure: 100 Pa
  tank_relief: {type: tank, pressure: 1e5}
  valve:
    type: servo_valve
    command: position                 # Hopsan's command is the demanded spool position [m]
    spool_stroke: 0.01
    natural_frequency: 31.830989 Hz   # omega_h = 200 rad/s
    damping: 1.0
    area_gradient: 0.031415927        # f pi d = pi * 0.01 m
    overlap_PA: 1e-4
    overlap_PB: 1e-4
    overlap_AT: 1e-4
    overlap_BT: 1e-4
    discharge_coefficient: 0.67
    transition_pressure: 100 Pa
  tank_return: {type: tank, pressure: 1e5}
  cyl:
    type: cylinder
    area_A: 1e-3
    area_B: 1e-3
    stroke: 1 m
    dead_volume_A: 3e-4
    dead_volume_B: 3e-4
    ambient_pressure: 0
    x_init: 0
    p_A_init: 1e5
    p_B_init: 1e5
  load: {type: mass, mass: 100 kg, x_min: 0, x_max: 1}
  spring: {type: spring, stiffness: 100}
  sensor: {type: position_sensor}
  reference: {type: step, initial: 0.2, final: 0.7, time: 1 s}
  pi: {type: pid, kp: 0.0264249, ki: 0.000672426}
connections:
  - [tank_pump.port, pump.inlet]
  - {node: supply, ports: [pump.outlet, supply.port, relief.P, valve.P]}
  - [relief.T, tank_relief.port]
  - [valve.T, tank_return.port]
  - [valve.A, cyl.A]
  - [valve.B, cyl.B]
  - [cyl.rod, load.port, spring.a, sensor.port]
  - [reference.out, pi.setpoint]
  - [sensor.out, pi.measurement]
  - [pi.out, valve.cmd]
channels:
  compare:
    x_ref: reference.out
    x_piston: sensor.out
    v_piston: load.v
    e_position: pi.error
    u_valve: pi.out
    x_spool: valve.spool
    p_pump_out: supply.p
    p_supply_valve: supply.p
    p_relief_in: supply.p
    p_A: cyl.p_cap
    p_B: cyl.p_rod
    q_pump: pump.q
    q_relief: relief.q
    q_valve_P: valve.q_P
    q_A: valve.q_A
    q_B: valve.q_B
    q_valve_T: valve.q_T
    k_relief: relief.opening
    F_rod: cyl.force_hydraulic
    F_spring: spring.force
