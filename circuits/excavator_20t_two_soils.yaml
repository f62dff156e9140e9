# The FG-200 20 t excavator in the two soils of the field digs: the soil circuit
# (excavator_20t_soil.yaml, extended here) with its one soil, pooled over the
# three digs, replaced by a soil model per soil type, each fitted on the digs of
# its type by `hydrasim soil` (hydrasim.soil.soil_types.fit_fee_soils, the unit
# mass held at 1700 kg/m^3; docs/soil.md "Soil types and the fill relief"):
# dig_surface and dig_1m are in sandy loam, dig_2m in loamy sand (their metas).
# A log replays in the soil its meta names (the other model absent); a log that
# names no soil meets both as declared. Force RMS against the digs' tip forces
# (the linkage's inverse dynamics less the cylinders' friction, 2026-12-18)
# 3.94 kN (sandy loam, 975 samples; 4.64 kN with the offset held at the old
# profile grid's 40 + 2.5 deg edge) and 5.08 kN (loamy sand, 710); by the
# inverse statics, before: 6.10 and 7.13 kN, against the pooled soil's 10.4 kN.
extends: excavator_20t_soil.yaml
name: FG-200 20 t excavator in sandy loam and loamy sand
components:
  soil: null                    # the pooled soil, with its ten connections
  sandy_loam:
    type: fee_soil
    soil_name: sandy loam
    phi: 24.27 deg              # +- 0.38
    delta: 22.65 deg            # +- 0.14
    cohesion: 6.12 kPa          # +- 0.19
    density: 1700 kg/m^3        # held
    surcharge: 0
    rake_offset: 90 deg         # the rake at 90 deg throughout: a vertical blade (docs/soil.md)
    fill_relief: 0.580          # +- 0.004
    fill_exponent: 8
    rotation_damping: 3.11 kN*m*s/rad  # +- 0.43 (turning resistance, from the digs' moment; 2026-12-18)
    width: 1.1 m
    capacity: 1.0 m^3
    terrain_x: [-2, 14]
    terrain_z: [0, 0]
  loamy_sand:
    type: fee_soil
    soil_name: loamy sand
    phi: 14.73 deg              # +- 0.50
    delta: 18.21 deg            # +- 0.16
    cohesion: 2.74 kPa          # +- 0.23 (the dry loose sand nearly cohesionless)
    density: 1700 kg/m^3        # held
    surcharge: 0
    rake_offset: 12.5 deg
    fill_relief: 0.436          # +- 0.004
    fill_exponent: 16
    rotation_damping: 0.96 kN*m*s/rad  # +- 0.34 (turning resistance, from the digs' moment; 2026-12-18)
    width: 1.1 m
    capacity: 1.0 m^3
    terrain_x: [-2, 14]
    terrain_z: [0, 0]
  tip_fx: {type: sum}           # the soils' forces and payloads, summed into the linkage
  tip_fz: {type: sum}
  payload: {type: sum}
  tip_m: {type: sum}
connections:
  - [att.tip_x, sandy_loam.tip_x, loamy_sand.tip_x]
  - [att.tip_z, sandy_loam.tip_z, loamy_sand.tip_z]
  - [att.tip_vx, sandy_loam.tip_vx, loamy_sand.tip_vx]
  - [att.tip_vz, sandy_loam.tip_vz, loamy_sand.tip_vz]
  - [att.bucket_abs, sandy_loam.bucket_abs, loamy_sand.bucket_abs]
  - [sandy_loam.fx, tip_fx.in1]
  - [loamy_sand.fx, tip_fx.in2]
  - [tip_fx.out, att.tip_fx]
  - [sandy_loam.fz, tip_fz.in1]
  - [loamy_sand.fz, tip_fz.in2]
  - [tip_fz.out, att.tip_fz]
  - [sandy_loam.payload, payload.in1]
  - [loamy_sand.payload, payload.in2]
  - [payload.out, att.payload]
  - [att.bucket_rate, sandy_loam.bucket_rate, loamy_sand.bucket_rate]
  - [sandy_loam.m, tip_m.in1]
  - [loamy_sand.m, tip_m.in2]
  - [tip_m.out, att.tip_m]
