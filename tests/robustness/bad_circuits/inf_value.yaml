# expect: expected a finite number
# at: 7
components:
  tank: {type: tank}
  pump: {type: fixed_pump, displacement: 10 cm^3/rev, speed: 1500 rpm}
  relief: {type: relief_valve, cracking_pressure: 20 MPa, max_flow: 100 L/min}
  vol: {type: volume, volume: .inf}
connections:
  - [tank.port, pump.inlet, relief.T]
  - [pump.outlet, vol.port, relief.P]
