# The diagnose tests' open-centre lift: circuits/open_centre_lift.yaml (a
# 60 L/min pump, one open-centre section with the 20 t excavator's boom
# metering curves, hoses, a 100/56 mm cylinder lifting 2 t) driven by a log's
# cmd column, with a supply gauge: the circuit for the valve metering and
# bypass cases.
extends: ../../circuits/open_centre_lift.yaml
name: open-centre lift (diagnose tests)
simulation:
  t_end: 3 s
components:
  cmd: {type: constant, value: 0}    # replaced by the log's cmd column
channels:
  pressures: absolute
  drive:
    cmd: cmd
  compare:
    cyl.x: cyl.x
    cyl.p_cap: cyl.p_cap
    cyl.p_rod: cyl.p_rod
    supply.p: relief.P.p
