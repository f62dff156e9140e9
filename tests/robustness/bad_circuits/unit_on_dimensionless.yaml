# expect: damping
# at: 5
components:
  tank: {type: tank}
  valve: {type: servo_valve, spool_stroke: 1 mm, natural_frequency: 100 Hz, damping: 0.7 m,
          rated_flow: 40 L/min, rated_pressure_drop: 7 MPa}
