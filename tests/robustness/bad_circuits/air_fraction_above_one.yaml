# expect: air_fraction
# at: 3
fluid: {air_fraction: 1.5}
components:
  tank: {type: tank}
  pump: {type: fixed_pump, displacement: 10 cm^3/rev, speed: 1500 rpm}
  relief: {type: relief_valve, cracking_pressure: 20 MPa, max_flow: 100 L/min}
  vol: {type: volume, volume: 1 L}
connections:
  - [tank.port, pump.inlet, relief.T]
  - [pump.outlet, vol.port, relief.P]
