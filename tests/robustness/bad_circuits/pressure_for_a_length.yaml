# expect: is a pressure, but a value in m
# at: 5
components:
  tank: {type: tank}
  cyl: {type: cylinder, bore: 34.3 MPa, rod_diameter: 30 mm, stroke: 1 m,
        dead_volume_A: 1 L, dead_volume_B: 1 L}
