# Peer check: Hopsan "Pressure Relief Valve Characteristics" rebuilt from
# ../shared/data/hopsan-reference/relief_valve/circuit.yaml.
# A constant 5e-4 m^3/s fills a 1 L volume (beta 1 GPa) that drains through a
# turbulent orifice (1e-6 m^2, 3e-7 m^2 from 0.5 s) and a 20 MPa relief valve.
# Hopsan's pressures are absolute with 1e5 Pa tanks and its relief characteristic
# is written on the absolute inlet pressure: cracking at p_in = 20 MPa absolute
# is a cracking pressure drop of 19.9 MPa to the 0.1 MPa tank.
name: hopsan relief valve
fluid:
  density: 890 kg/m^3        # Hopsan's orifice density
  bulk_modulus: 1 GPa
  cavitation_pressure: 0 Pa  # Hopsan floors pressures at 0 Pa absolute
simulation:
  t_end: 1 s
  output_step: 1 ms
  rtol: 1e-7
components:
  source: {type: flow_source, flow: 5e-4}
  volume: {type: volume, volume: 1e-3, p_init: 1e5}
  relief:
    type: relief_valve
    cracking_pressure: 19.9 MPa     # p_max = 20 MPa absolute - 0.1 MPa tank
    flow_gradient: 1e-8             # k_cs
    flow_force_gradient: 1e-8       # k_cf
    reference_pressure: 7 MPa       # Hopsan's internal p_nom
    max_flow: 1e-3                  # q_nom: k_max = q_nom / sqrt(p_nom)
    time_constant: 10 ms
    transition_pressure: 100 Pa
  tank_relief: {type: tank, pressure: 1e5}
  orifice: {type: orifice, discharge_coefficient: 0.67, transition_pressure: 100 Pa}
  area: {type: step, initial: 1e-6, final: 3e-7, time: 0.5 s}
  tank_orifice: {type: tank, pressure: 1e5}
connections:
  - [source.port, volume.port, relief.P, orifice.A]
  - [relief.T, tank_relief.port]
  - [orifice.B, tank_orifice.port]
  - [area.out, orifice.area]
channels:
  compare:          # Hopsan reference column: hydrasim trace
    A_orifice: area.out
    p_volume: volume.p
    p_volume_at_source: volume.p
    p_volume_at_orifice: volume.p
    q_source: source.q
    q_relief: relief.q
    q_orifice: orifice.q
    k_relief: relief.opening
