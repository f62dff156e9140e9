# expect: held by 2 boundaries (tank, src)
# expect: join them through a resistance
components:
  tank: {type: tank}
  src: {type: pressure_source, pressure: 10 MPa}
  ori: {type: orifice, area: 1 mm^2}
  vol: {type: volume, volume: 1 L}
connections:
  - [tank.port, src.port, ori.A]
  - [ori.B, vol.port]
