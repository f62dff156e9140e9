# The FG-200 20 t excavator with the soil: excavator_20t.yaml (the datasheet's
# hydraulics and linkage, extended here) and the Fundamental Earthmoving
# Equation at the tooth tip with sandy-loam values fitted on the field digs and
# the level terrain of the dig logs (a log whose meta records its terrain
# replays in that terrain instead).
extends: excavator_20t.yaml
name: FG-200 20 t excavator with soil
components:
  soil:
    # Fitted on the three field digs by hydrasim.soil.estimate.fit_fee_rake
    # (examples/soil_estimation.py) with the unit mass held at a sandy loam's 1700 kg/m^3:
    # the deep-cut law (docs/soil.md): the wedge stops deepening below the critical depth,
    # the soil inside the bucket does not load the wedge (surcharge 0), and the rake the
    # soil sees is the tooth's inclination plus 20 deg (limited to 90 deg). Force RMS
    # against the logs' statics 10.4 kN (without the rake offset 11.8 kN, phi then on its
    # 10 deg bound; the plain FEE's best: 23.7 kN).
    # Literature sandy loam: phi 35 deg, delta 22 deg, c 5 kPa.
    # (2026-12-14 morning: phi 10, delta 20.7 deg, c 21.6 kPa, d_c 0.987 m, no offset;
    # 2026-12-13: phi 10, delta 24.5 deg, c 0, no critical depth, full surcharge.)
    type: fee_soil
    phi: 24.1 deg
    delta: 20.7 deg
    cohesion: 8.58 kPa
    critical_depth: 0.980 m
    surcharge: 0
    rake_offset: 20 deg
    density: 1700 kg/m^3
    width: 1.1 m
    capacity: 1.0 m^3
    terrain_x: [-2, 14]
    terrain_z: [0, 0]
connections:
  - [att.tip_x, soil.tip_x]
  - [att.tip_z, soil.tip_z]
  - [att.tip_vx, soil.tip_vx]
  - [att.tip_vz, soil.tip_vz]
  - [att.bucket_abs, soil.bucket_abs]
  - [soil.fx, att.tip_fx]
  - [soil.fz, att.tip_fz]
  - [soil.payload, att.payload]
  - [att.bucket_rate, soil.bucket_rate]   # the soil's turning resistance (rotation_damping, 0: none)
  - [soil.m, att.tip_m]
