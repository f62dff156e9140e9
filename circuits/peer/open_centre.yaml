# Peer check: Hopsan "Open Centre System" rebuilt from
# ../shared/data/hopsan-reference/open_centre/circuit.yaml.
# Three 6/3 open-centre valves: centre passages in series, P ports in parallel,
# fixed pump 7.96e-4 m^3/s, 40 MPa relief, three motors (50 cm^3/rev, 1 L port
# volumes) with 0 / 100 / 200 N m load torque, valves pulsed one after another.
# Hopsan's valve: areas f*pi*d*x (d = 10 mm) per edge with 1 um underlap, centre
# passage pi*d*(x_vmax - clamp(|x| + 1 um, 0, x_vmax)); written here as signed
# metering tables over the spool position (exactly piecewise linear).
# Everything but the tanks starts at 0 Pa absolute, as in the Hopsan model.
# Left out: the relief valve's 0.5 MPa hysteresis band (relief_valve has the
# option, `hysteresis`; declared, it moves the pulse pressures away from
# Hopsan's: see docs/peer-check.md).
name: hopsan open centre
fluid:
  density: 890 kg/m^3
  bulk_modulus: 1 GPa
  cavitation_pressure: 0 Pa
simulation:
  t_end: 10 s
  output_step: 1 ms
  rtol: 1e-6
templates:
  hopsan_valve: &hopsan_63
    spool_stroke: 1 mm
    command: position
    natural_frequency: 15.915494 Hz     # omega_h = 100 rad/s
    damping: 1.0
    discharge_coefficient: 0.67
    transition_pressure: 100 Pa
    stroke:      [-0.001, -0.000999, -1e-06, 0, 1e-06, 0.000999, 0.001]
    area_PA:     [0, 0, 0, 3.14159265e-08, 6.28318531e-08, 3.14159265e-05, 3.14473425e-05]
    area_BT:     [0, 0, 0, 3.14159265e-08, 6.28318531e-08, 3.14159265e-05, 3.14473425e-05]
    area_PB:     [3.14473425e-05, 3.14159265e-05, 6.28318531e-08, 3.14159265e-08, 0, 0, 0]
    area_AT:     [3.14473425e-05, 3.14159265e-05, 6.28318531e-08, 3.14159265e-08, 0, 0, 0]
    area_bypass: [0, 0, 3.13530947e-05, 3.13845106e-05, 3.13530947e-05, 0, 0]
components:
  tank_pump: {type: tank, pressure: 1e5}
  pump: {type: fixed_pump, displacement: 20 cm^3/rev, speed: 250 rad/s}
  pump_volume: {type: volume, volume: 1e-3, p_init: 0}
  relief:
    type: relief_valve
    cracking_pressure: 39.9 MPa       # Hopsan p_max = 40 MPa absolute, tank 0.1 MPa
    flow_gradient: 1e-8
    flow_force_gradient: 1e-8
    reference_pressure: 7 MPa
    max_flow: 1e-3
    time_constant: 10 ms
    transition_pressure: 100 Pa
  tank_relief: {type: tank, pressure: 1e5}
  valve1: {type: open_centre_valve, <<: *hopsan_63}
  valve2: {type: open_centre_valve, <<: *hopsan_63}
  valve3: {type: open_centre_valve, <<: *hopsan_63}
  centre_12: {type: volume, volume: 1e-3, p_init: 0}
  centre_23: {type: volume, volume: 1e-3, p_init: 0}
  tank_valve1: {type: tank, pressure: 1e5}
  tank_valve2: {type: tank, pressure: 1e5}
  tank_valve3: {type: tank, pressure: 1e5}
  tank_centre: {type: tank, pressure: 1e5}
  motor1: {type: fixed_motor, displacement: 50 cm^3/rev}
  motor1_V1: {type: volume, volume: 1e-3, p_init: 0}
  motor1_V2: {type: volume, volume: 1e-3, p_init: 0}
  inertia1: {type: inertia, inertia: 0.1, viscous_friction: 10}
  load1: {type: torque_source, torque: 0}      # Hopsan T_set = 0 N m opposes forward speed
  speed1: {type: speed_sensor}
  motor2: {type: fixed_motor, displacement: 50 cm^3/rev}
  motor2_V1: {type: volume, volume: 1e-3, p_init: 0}
  motor2_V2: {type: volume, volume: 1e-3, p_init: 0}
  inertia2: {type: inertia, inertia: 0.1, viscous_friction: 10}
  load2: {type: torque_source, torque: -100}      # Hopsan T_set = 100 N m opposes forward speed
  speed2: {type: speed_sensor}
  motor3: {type: fixed_motor, displacement: 50 cm^3/rev}
  motor3_V1: {type: volume, volume: 1e-3, p_init: 0}
  motor3_V2: {type: volume, volume: 1e-3, p_init: 0}
  inertia3: {type: inertia, inertia: 0.1, viscous_friction: 10}
  load3: {type: torque_source, torque: -200}      # Hopsan T_set = 200 N m opposes forward speed
  speed3: {type: speed_sensor}
  cmd1: {type: pulse, amplitude: 1 mm, t_start: 1 s, t_end: 2 s}
  cmd2: {type: pulse, amplitude: 1 mm, t_start: 3 s, t_end: 4 s}
  cmd3: {type: pulse, amplitude: 2 mm, t_start: 5 s, t_end: 6 s}
connections:
  - [tank_pump.port, pump.inlet]
  - {node: pump, ports: [pump.outlet, pump_volume.port, relief.P, valve1.CI, valve1.P, valve2.P, valve3.P]}
  - [relief.T, tank_relief.port]
  - {node: centre12, ports: [valve1.CO, centre_12.port, valve2.CI]}
  - {node: centre23, ports: [valve2.CO, centre_23.port, valve3.CI]}
  - [valve3.CO, tank_centre.port]
  - [valve1.T, tank_valve1.port]
  - [valve2.T, tank_valve2.port]
  - [valve3.T, tank_valve3.port]
  - [valve1.A, motor1.A, motor1_V1.port]
  - [valve1.B, motor1.B, motor1_V2.port]
  - [motor1.shaft, inertia1.port, load1.port, speed1.port]
  - [cmd1.out, valve1.cmd]
  - [valve2.A, motor2.A, motor2_V1.port]
  - [valve2.B, motor2.B, motor2_V2.port]
  - [motor2.shaft, inertia2.port, load2.port, speed2.port]
  - [cmd2.out, valve2.cmd]
  - [valve3.A, motor3.A, motor3_V1.port]
  - [valve3.B, motor3.B, motor3_V2.port]
  - [motor3.shaft, inertia3.port, load3.port, speed3.port]
  - [cmd3.out, valve3.cmd]
channels:
  compare:
    u_valve1: cmd1.out
    u_valve2: cmd2.out
    u_valve3: cmd3.out
    x_spool1: valve1.spool
    x_spool2: valve2.spool
    x_spool3: valve3.spool
    p_pump: pump_volume.p
    p_relief_in: pump_volume.p
    p_centre12: centre_12.p
    p_centre23: centre_23.p
    q_pump: pump.q
    q_relief: relief.q
    k_relief: relief.opening
    q_centre1: valve1.q_bypass
    q_centre2: valve2.q_bypass
    q_centre3: valve3.q_bypass
    q_valve1_P: valve1.q_P
    q_valve2_P: valve2.q_P
    q_valve3_P: valve3.q_P
    p_motor1_A: motor1_V1.p
    p_motor1_B: motor1_V2.p
    p_motor2_A: motor2_V1.p
    p_motor2_B: motor2_V2.p
    p_motor3_A: motor3_V1.p
    p_motor3_B: motor3_V2.p
    q_motor1_A: valve1.q_A
    q_motor2_A: valve2.q_A
    q_motor3_A: valve3.q_A
    w_motor1: speed1.out
    w_motor2: speed2.out
    w_motor3: speed3.out
