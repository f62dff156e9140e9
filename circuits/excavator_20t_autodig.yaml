# The FG-200 20 t excavator digging on its own: the soil circuit
# (excavator_20t_soil.yaml: hydraulics, linkage, FEE soil; extended here) with an AutoDig
# force-based controller in place of the operator's commands. Pressure
# sensors on the arm cylinder and a position sensor on its rod feed the
# controller; it penetrates to dig_z, drags the arm in while holding the
# depth, lifts the boom where the soil resists more than force_ref (so the
# bucket rides over hard ground instead of stalling at the relief), and at
# arm_end curls the bucket to bucket_end and lifts out.
# The start pose and the held cylinder pressures are those of the field log
# dig_1m.csv at t = 0 (gauge + 0.101 MPa).
extends: excavator_20t_soil.yaml
name: FG-200 20 t excavator with AutoDig
components:
  # the held pressures of dig_1m at t = 0
  boom_cyl: {p_A_init: 10.07 MPa, p_B_init: 1.15 MPa}
  boom_cyl_2: {p_A_init: 10.07 MPa, p_B_init: 1.15 MPa}
  arm_cyl: {p_A_init: 1.09 MPa, p_B_init: 6.5 MPa}
  bucket_cyl: {p_A_init: 1.07 MPa, p_B_init: 3.47 MPa}
  soil:
    # phi, delta, cohesion fitted on the three field digs by hydrasim.soil.estimate
    # (examples/soil_estimation.py) with the unit mass held at a sandy loam's 1700 kg/m^3;
    # phi sits at the fit's lower bound: the FEE's depth law does not match these digs
    # (docs/soil.md). Literature sandy loam: phi 35 deg, delta 22 deg, c 5 kPa.
    # (Refitted 2026-12-13 after the carried soil's weight got its sign right: delta
    # 31.9 -> 24.5 deg.) Not yet the deep-cut law of excavator_20t_soil.yaml (2026-12-14):
    # the planner's and surrogate's figures (docs/control.md, docs/benchmarks.md) were
    # measured with this soil; moving the planner to it is its own step.
    phi: 10 deg
    delta: 24.5 deg
    cohesion: 0 kPa
    critical_depth: 0 m
    surcharge: 1
    rake_offset: 0 deg
  # the controller drives the valves: no operator's commands, no log to replay
  boom_cmd: null
  arm_cmd: null
  bucket_cmd: null
  arm_p_cap: {type: pressure_sensor}
  arm_p_rod: {type: pressure_sensor}
  arm_pos: {type: position_sensor}
  autodig:
    type: autodig
    dig_z: -1.0 m                   # a 1 m dig below the level ground at z = 0
    force_ref: 150 kN               # soil hardness: arm force above which the boom lifts
    force_span: 100 kN              # stiffness: excess force for a full boom lift
    arm_end: 0.9 m                  # arm cylinder position that ends the drag
    bucket_end: -150 deg            # bucket angle at which the exit curl stops
    arm_bore: 135 mm
    arm_rod: 95 mm
connections:
  - {node: arm_cyl_A, ports: [arm_p_cap.port]}    # the sensors on the arm's ports and rod
  - {node: arm_cyl_B, ports: [arm_p_rod.port]}
  - {node: arm_cyl.rod, ports: [arm_pos.port]}
  - [autodig.boom, boom_valve.cmd]
  - [autodig.arm, arm_valve.cmd]
  - [autodig.bucket, bucket_valve.cmd]
  - [att.tip_z, autodig.tip_z]
  - [att.bucket_abs, autodig.bucket_abs]
  - [arm_p_cap.out, autodig.arm_p_cap]
  - [arm_p_rod.out, autodig.arm_p_rod]
  - [arm_pos.out, autodig.arm_x]
  - [soil.depth, autodig.depth]
channels: null
