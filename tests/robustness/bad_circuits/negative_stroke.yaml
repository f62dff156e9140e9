# expect: stroke
# expect: must be greater than zero
# at: 6
components:
  tank: {type: tank}
  cyl: {type: cylinder, bore: 80 mm, rod_diameter: 30 mm, stroke: -1 m,
        dead_volume_A: 1 L, dead_volume_B: 1 L}
