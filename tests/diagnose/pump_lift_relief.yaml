# The diagnose tests' pump lift (pump_lift.yaml, extended here) with a relief
# whose poppet lags (5 ms) and a gauge on the supply: the circuit for the
# relief-hysteresis case (the pump's flow goes over the relief whenever the
# valve is near shut, and the relief reseats as it opens).
extends: pump_lift.yaml
name: pump lift with a lagging relief
components:
  relief: {type: relief_valve, cracking_pressure: 16 MPa, max_flow: 60 L/min,
           time_constant: 5 ms}
  cyl: {viscous_friction: 1e5 N*s/m}    # damps the oil column (zeta about 0.3)
channels:
  compare:
    supply.p: supply.p
