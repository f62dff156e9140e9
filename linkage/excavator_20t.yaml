# Planar boom / arm / bucket linkage of the FG-200 20 t excavator, from
# ../shared/data/excavator-field/datasheet.yaml (hinge points in link frames).
# Frames: machine frame x forward, z up, origin on the swing axis at ground;
# boom frame at B0 with x to B1; arm frame at B1 with x to B2; bucket frame at
# B2 with x to the tooth tip. Joint angles as in the datasheet: boom absolute
# above horizontal, arm relative to the boom, bucket relative to the arm.
name: FG-200 attachment
base:                          # machine frame [m]
  boom_foot: [0.15, 2.15]      # B0
  boom_cyl_base: [0.40, 1.352]
boom:                          # boom frame [m]
  arm_pin: [6.39, 0.0]         # B1
  boom_cyl_rod: [2.561, -0.451]
  arm_cyl_base: [3.852, 0.68]
  mass: 1700 kg
  com: [2.88, 0.35]
  inertia: 6000 kg*m^2
arm:                           # arm frame [m]
  bucket_pin: [3.11, 0.0]      # B2
  arm_cyl_rod: [-0.974, 0.227]
  bucket_cyl_base: [0.738, 0.597]
  rocker_pivot: [2.909, 0.0]
  mass: 800 kg
  com: [1.2, 0.1]
  inertia: 1100 kg*m^2
bucket:                        # bucket frame [m]
  tooth_tip: [1.45, 0.0]
  link_pin: [0.062, 0.33]
  mass: 850 kg
  com: [0.75, 0.28]
  inertia: 220 kg*m^2
four_bar:
  rocker: 0.65 m               # rocker pivot -> rocker/link joint (bucket cylinder rod pin)
  link: 0.725 m                # rocker/link joint -> bucket link pin
  # branch of the rocker/link joint: the side of the line rocker pivot -> link pin
  # it lies on at the reference pose (datasheet: (7.7819, 2.9173) in the machine frame)
  reference_pose_deg: [30, -90, -90]
  reference_joint: [7.7819, 2.9173]
cylinders:                     # pin-to-pin lengths [m]
  boom: {retracted: 1.85, stroke: 1.30}
  arm: {retracted: 2.00, stroke: 1.49}
  bucket: {retracted: 1.62, stroke: 1.12}
joint_limits_deg: [[-40.85, 61.85], [-146.33, -43.91], [-157.92, 20.32]]
published_envelope:            # datasheet working_envelope_m
  max digging reach at ground: 10.253
  max digging height: 9.64
  max dumping height: 6.704
  max digging depth: 6.589
