# expect: pressure
components:
  pump: {type: fixed_pump, displacement: 10 cm^3/rev, speed: 1500 rpm}
  ori: {type: orifice, area: 1 mm^2}
connections:
  - [pump.outlet, ori.A]
  - [ori.B, pump.inlet]
