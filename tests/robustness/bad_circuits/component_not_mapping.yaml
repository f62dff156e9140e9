# expect: pump
# at: 5
components:
  tank: {type: tank}
  pump: fixed_pump
  relief: {type: relief_valve, cracking_pressure: 20 MPa, max_flow: 100 L/min}
  vol: {type: volume, volume: 1 L}
connections:
  - [tank.port, pump.inlet, relief.T]
  - [pump.outlet, vol.port, relief.P]
