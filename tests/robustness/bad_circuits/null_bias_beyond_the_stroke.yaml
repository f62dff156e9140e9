# expect: null_bias
# expect: share of the spool stroke
# expect: valve
# at: 9
components:
  ps: {type: pressure_source, pressure: 10 MPa}
  tank: {type: tank}
  valve: {type: servo_valve, spool_stroke: 1 mm, natural_frequency: 80 Hz, area_gradient: 5 mm,
          null_bias: 1.5}
  va: {type: volume, volume: 0.1 L}
  vb: {type: volume, volume: 0.1 L}
  cmd: {type: constant, value: 0}
connections:
  - [ps.port, valve.P]
  - [tank.port, valve.T]
  - [valve.A, va.port]
  - [valve.B, vb.port]
  - [cmd.out, valve.cmd]
