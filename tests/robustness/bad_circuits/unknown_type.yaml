# expect: unknown component type 'fixed_pmup'
# expect: 'fixed_pump'
# at: 6
components:
  tank: {type: tank}
  pump: {type: fixed_pmup, displacement: 10 cm^3/rev, speed: 1500 rpm}
  relief: {type: relief_valve, cracking_pressure: 20 MPa, max_flow: 100 L/min}
  vol: {type: volume, volume: 1 L}
connections:
  - [tank.port, pump.inlet, relief.T]
  - [pump.outlet, vol.port, relief.P]
