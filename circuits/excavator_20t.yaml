# The FG-200 20 t excavator: two fixed pumps, open-centre sections for boom
# (two cylinders), arm and bucket, main and port reliefs, make-up checks,
# hoses, and the boom / arm / bucket linkage. Every number is the datasheet's
# (../shared/data/excavator-field/datasheet.yaml); what it does not give is
# marked "assumed". Pressures inside are absolute; the logs are gauge
# (channels.pressures: gauge).
#   pump 1 -> boom section -> bucket section -> other sections -> return
#   pump 2 -> arm section -> other sections -> return
name: FG-200 20 t excavator
fluid:
  density: 860 kg/m^3
  bulk_modulus: 1.5 GPa
  viscosity: 46e-6 m^2/s
simulation:
  t_end: 10 s
  output_step: 10 ms
  rtol: 1e-5
templates:
  port_relief: &port_relief {type: relief_valve, cracking_pressure: 36 MPa, max_flow: 150 L/min,
                             time_constant: 2 ms}
  makeup: &makeup {type: check_valve, area: 150 mm^2, cracking_pressure: 0.02 MPa}   # area assumed
components:
  tank: {type: tank}
  pump1: {type: fixed_pump, displacement: 116.7 cm^3/rev, speed: 1800 rpm}
  pump1_line: {type: volume, volume: 1.0 L}
  relief1: {type: relief_valve, cracking_pressure: 34.3 MPa, max_flow: 500 L/min, time_constant: 5 ms}
  others1: {type: orifice, area: 200 mm^2, discharge_coefficient: 0.7}   # other sections' neutral bypass
  pump2: {type: fixed_pump, displacement: 116.7 cm^3/rev, speed: 1800 rpm}
  pump2_line: {type: volume, volume: 1.0 L}
  relief2: {type: relief_valve, cracking_pressure: 34.3 MPa, max_flow: 500 L/min, time_constant: 5 ms}
  others2: {type: orifice, area: 200 mm^2, discharge_coefficient: 0.7}   # other sections' neutral bypass
  boom_valve:
    type: open_centre_valve
    spool_stroke: 10 mm
    time_constant: 43.4 ms        # 0-90 % in 0.1 s
    load_check: true
    discharge_coefficient: 0.7
    stroke: [0, 1.5 mm, 2.5 mm, 3.5 mm, 5 mm, 6.5 mm, 8 mm, 10 mm]
    area_PA: [0, 0, 4.4 mm^2, 13.2 mm^2, 33 mm^2, 60.5 mm^2, 88 mm^2, 110 mm^2]
    area_PB: [0, 0, 2.8 mm^2, 8.4 mm^2, 21 mm^2, 38.5 mm^2, 56 mm^2, 70 mm^2]
    area_AT: [0, 0, 5.6 mm^2, 16.8 mm^2, 42 mm^2, 77 mm^2, 112 mm^2, 140 mm^2]
    area_BT: [0, 0, 4.4 mm^2, 13.2 mm^2, 33 mm^2, 60.5 mm^2, 88 mm^2, 110 mm^2]
    area_bypass: [140 mm^2, 126 mm^2, 98 mm^2, 63 mm^2, 28 mm^2, 7 mm^2, 0, 0]
  bucket_valve:
    type: open_centre_valve
    spool_stroke: 10 mm
    time_constant: 43.4 ms        # 0-90 % in 0.1 s
    load_check: true
    discharge_coefficient: 0.7
    stroke: [0, 1.5 mm, 2.5 mm, 3.5 mm, 5 mm, 6.5 mm, 8 mm, 10 mm]
    area_PA: [0, 0, 4 mm^2, 12 mm^2, 30 mm^2, 55 mm^2, 80 mm^2, 100 mm^2]
    area_PB: [0, 0, 4 mm^2, 12 mm^2, 30 mm^2, 55 mm^2, 80 mm^2, 100 mm^2]
    area_AT: [0, 0, 4.8 mm^2, 14.4 mm^2, 36 mm^2, 66 mm^2, 96 mm^2, 120 mm^2]
    area_BT: [0, 0, 4 mm^2, 12 mm^2, 30 mm^2, 55 mm^2, 80 mm^2, 100 mm^2]
    area_bypass: [140 mm^2, 126 mm^2, 98 mm^2, 63 mm^2, 28 mm^2, 7 mm^2, 0, 0]
  arm_valve:
    type: open_centre_valve
    spool_stroke: 10 mm
    time_constant: 43.4 ms        # 0-90 % in 0.1 s
    load_check: true
    discharge_coefficient: 0.7
    stroke: [0, 1.5 mm, 2.5 mm, 3.5 mm, 5 mm, 6.5 mm, 8 mm, 10 mm]
    area_PA: [0, 0, 4.8 mm^2, 14.4 mm^2, 36 mm^2, 66 mm^2, 96 mm^2, 120 mm^2]
    area_PB: [0, 0, 4.8 mm^2, 14.4 mm^2, 36 mm^2, 66 mm^2, 96 mm^2, 120 mm^2]
    area_AT: [0, 0, 6 mm^2, 18 mm^2, 45 mm^2, 82.5 mm^2, 120 mm^2, 150 mm^2]
    area_BT: [0, 0, 4.8 mm^2, 14.4 mm^2, 36 mm^2, 66 mm^2, 96 mm^2, 120 mm^2]
    area_bypass: [140 mm^2, 126 mm^2, 98 mm^2, 63 mm^2, 28 mm^2, 7 mm^2, 0, 0]
  centre_gallery: {type: volume, volume: 0.2 L}   # assumed: the bypass gallery between two sections
  return_line: {type: volume, volume: 5.0 L}
  back_pressure: {type: check_valve, cracking_pressure: 0.3 MPa, opening_pressure_range: 0.05 MPa,
                  area: 560 mm^2, discharge_coefficient: 0.67}   # 0.3 MPa + 0.15 MPa at 420 L/min
  boom_cyl: {type: cylinder, bore: 120 mm, rod_diameter: 85 mm, stroke: 1300 mm,
    dead_volume_A: 0.3 L, dead_volume_B: 0.3 L, end_stop_stiffness: 5e8,
    cushion_length: 30 mm}   # datasheet; its throttle assumed (the default 20 mm^2)
  boom_cyl_2: {type: cylinder, bore: 120 mm, rod_diameter: 85 mm, stroke: 1300 mm,
    dead_volume_A: 0.3 L, dead_volume_B: 0.3 L, end_stop_stiffness: 5e8,
    cushion_length: 30 mm}   # datasheet; its throttle assumed (the default 20 mm^2)
  boom_cyl_hose_A: {type: volume, volume: 3 L}
  boom_cyl_hose_B: {type: volume, volume: 3 L}
  boom_cyl_relief_A: *port_relief
  boom_cyl_relief_B: *port_relief
  boom_cyl_makeup_A: *makeup
  boom_cyl_makeup_B: *makeup
  arm_cyl: {type: cylinder, bore: 135 mm, rod_diameter: 95 mm, stroke: 1490 mm,
    dead_volume_A: 0.3 L, dead_volume_B: 0.3 L, end_stop_stiffness: 5e8,
    cushion_length: 30 mm}   # datasheet; its throttle assumed (the default 20 mm^2)
  arm_cyl_hose_A: {type: volume, volume: 1.5 L}
  arm_cyl_hose_B: {type: volume, volume: 1.5 L}
  arm_cyl_relief_A: *port_relief
  arm_cyl_relief_B: *port_relief
  arm_cyl_makeup_A: *makeup
  arm_cyl_makeup_B: *makeup
  bucket_cyl: {type: cylinder, bore: 115 mm, rod_diameter: 80 mm, stroke: 1120 mm,
    dead_volume_A: 0.3 L, dead_volume_B: 0.3 L, end_stop_stiffness: 5e8,
    cushion_length: 30 mm}   # datasheet; its throttle assumed (the default 20 mm^2)
  bucket_cyl_hose_A: {type: volume, volume: 1.5 L}
  bucket_cyl_hose_B: {type: volume, volume: 1.5 L}
  bucket_cyl_relief_A: *port_relief
  bucket_cyl_relief_B: *port_relief
  bucket_cyl_makeup_A: *makeup
  bucket_cyl_makeup_B: *makeup
  att:
    type: excavator_linkage
    file: ../linkage/excavator_20t.yaml
    boom_angle_init: 20 deg
    arm_angle_init: -60 deg
    bucket_angle_init: -40 deg
  boom_cmd: {type: constant, value: 0}
  arm_cmd: {type: constant, value: 0}
  bucket_cmd: {type: constant, value: 0}
connections:
  - [tank.port, pump1.inlet, pump2.inlet, back_pressure.B]
  - {node: pump1, ports: [pump1.outlet, pump1_line.port, relief1.P, boom_valve.P, bucket_valve.P, boom_valve.CI]}
  - {node: pump2, ports: [pump2.outlet, pump2_line.port, relief2.P, arm_valve.P, arm_valve.CI]}
  - {node: centre1, ports: [boom_valve.CO, bucket_valve.CI, centre_gallery.port]}
  - [bucket_valve.CO, others1.A]
  - [arm_valve.CO, others2.A]
  - {node: return, ports: [return_line.port, back_pressure.A, relief1.T, relief2.T, others1.B, others2.B, boom_valve.T, bucket_valve.T, arm_valve.T, boom_cyl_relief_A.T, boom_cyl_relief_B.T, boom_cyl_makeup_A.A, boom_cyl_makeup_B.A, arm_cyl_relief_A.T, arm_cyl_relief_B.T, arm_cyl_makeup_A.A, arm_cyl_makeup_B.A, bucket_cyl_relief_A.T, bucket_cyl_relief_B.T, bucket_cyl_makeup_A.A, bucket_cyl_makeup_B.A]}
  - {node: boom_cyl_A, ports: [boom_valve.A, boom_cyl_hose_A.port, boom_cyl_relief_A.P, boom_cyl_makeup_A.B, boom_cyl.A, boom_cyl_2.A]}
  - {node: boom_cyl_B, ports: [boom_valve.B, boom_cyl_hose_B.port, boom_cyl_relief_B.P, boom_cyl_makeup_B.B, boom_cyl.B, boom_cyl_2.B]}
  - [boom_cyl.rod, boom_cyl_2.rod, att.boom_cyl]
  - {node: arm_cyl_A, ports: [arm_valve.A, arm_cyl_hose_A.port, arm_cyl_relief_A.P, arm_cyl_makeup_A.B, arm_cyl.A]}
  - {node: arm_cyl_B, ports: [arm_valve.B, arm_cyl_hose_B.port, arm_cyl_relief_B.P, arm_cyl_makeup_B.B, arm_cyl.B]}
  - [arm_cyl.rod, att.arm_cyl]
  - {node: bucket_cyl_A, ports: [bucket_valve.A, bucket_cyl_hose_A.port, bucket_cyl_relief_A.P, bucket_cyl_makeup_A.B, bucket_cyl.A]}
  - {node: bucket_cyl_B, ports: [bucket_valve.B, bucket_cyl_hose_B.port, bucket_cyl_relief_B.P, bucket_cyl_makeup_B.B, bucket_cyl.B]}
  - [bucket_cyl.rod, att.bucket_cyl]
  - [boom_cmd.out, boom_valve.cmd]
  - [arm_cmd.out, arm_valve.cmd]
  - [bucket_cmd.out, bucket_valve.cmd]
channels:
  pressures: gauge
  drive:
    boom.cmd: boom_cmd
    arm.cmd: arm_cmd
    bucket.cmd: bucket_cmd
  initial:              # parameter: log column (its first sample)
    att.boom_angle_init: boom.angle
    att.arm_angle_init: arm.angle
    att.bucket_angle_init: bucket.angle
    boom_cyl.p_A_init: boom_cyl.p_cap
    boom_cyl.p_B_init: boom_cyl.p_rod
    boom_cyl_2.p_A_init: boom_cyl.p_cap
    boom_cyl_2.p_B_init: boom_cyl.p_rod
    arm_cyl.p_A_init: arm_cyl.p_cap
    arm_cyl.p_B_init: arm_cyl.p_rod
    bucket_cyl.p_A_init: bucket_cyl.p_cap
    bucket_cyl.p_B_init: bucket_cyl.p_rod
    pump1_line.p_init: pump1.p
    pump2_line.p_init: pump2.p
  compare:
    boom.angle: att.boom_angle
    arm.angle: att.arm_angle
    bucket.angle: att.bucket_angle
    boom_cyl.length: att.boom_cyl_length
    arm_cyl.length: att.arm_cyl_length
    bucket_cyl.length: att.bucket_cyl_length
    boom_cyl.p_cap: boom_cyl.p_cap
    boom_cyl.p_rod: boom_cyl.p_rod
    arm_cyl.p_cap: arm_cyl.p_cap
    arm_cyl.p_rod: arm_cyl.p_rod
    bucket_cyl.p_cap: bucket_cyl.p_cap
    bucket_cyl.p_rod: bucket_cyl.p_rod
    pump1.p: pump1.p
    pump2.p: pump2.p
  groups:
    angles: [boom.angle, arm.angle, bucket.angle]
    boom_cyl: [boom_cyl.p_cap, boom_cyl.p_rod]
    arm_cyl: [arm_cyl.p_cap, arm_cyl.p_rod]
    bucket_cyl: [bucket_cyl.p_cap, bucket_cyl.p_rod]
    pumps: [pump1.p, pump2.p]
