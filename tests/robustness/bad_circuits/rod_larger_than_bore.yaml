# expect: must be smaller than the bore
# at: 5
components:
  tank: {type: tank}
  cyl: {type: cylinder, bore: 50 mm, rod_diameter: 60 mm, stroke: 1 m,
        dead_volume_A: 1 L, dead_volume_B: 1 L}
