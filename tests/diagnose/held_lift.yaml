# The oil-column tests' lift: a 60 L/min pump, one open-centre section (the
# 20 t excavator's boom metering curves, 1.5 mm overlap: the ports shut in
# neutral), 1 L of hose on each port (lumped as volumes), a 100/56 mm
# cylinder lifting 10 t. Each stop leaves the load ringing on the shut oil
# column (about 9 Hz), as an excavator's held boom does.
name: held lift (oil column tests)
fluid:
  density: 860 kg/m^3
  bulk_modulus: 1.5 GPa
simulation:
  t_end: 6 s
  output_step: 2 ms
  rtol: 1e-7
components:
  tank: {type: tank}
  pump: {type: fixed_pump, displacement: 40 cm^3/rev, speed: 1500 rpm}
  supply: {type: volume, volume: 0.5 L}
  relief: {type: relief_valve, cracking_pressure: 25 MPa, max_flow: 150 L/min, time_constant: 5 ms}
  section:
    type: open_centre_valve
    spool_stroke: 10 mm
    time_constant: 30 ms
    load_check: true
    stroke:      [0, 1.5 mm, 2.5 mm, 3.5 mm, 5 mm, 6.5 mm, 8 mm, 10 mm]
    area_PA:     [0, 0, 4.4 mm^2, 13.2 mm^2, 33 mm^2, 60.5 mm^2, 88 mm^2, 110 mm^2]
    area_PB:     [0, 0, 2.8 mm^2, 8.4 mm^2, 21 mm^2, 38.5 mm^2, 56 mm^2, 70 mm^2]
    area_AT:     [0, 0, 5.6 mm^2, 16.8 mm^2, 42 mm^2, 77 mm^2, 112 mm^2, 140 mm^2]
    area_BT:     [0, 0, 4.4 mm^2, 13.2 mm^2, 33 mm^2, 60.5 mm^2, 88 mm^2, 110 mm^2]
    area_bypass: [140 mm^2, 126 mm^2, 98 mm^2, 63 mm^2, 28 mm^2, 7 mm^2, 0, 0]
  hose_A: {type: volume, volume: 1 L}
  hose_B: {type: volume, volume: 1 L}
  makeup_B: {type: check_valve, area: 50 mm^2, cracking_pressure: 0.05 MPa}
  cyl:
    type: cylinder
    bore: 100 mm
    rod_diameter: 56 mm
    stroke: 800 mm
    dead_volume_A: 0.3 L
    dead_volume_B: 0.3 L
    viscous_friction: 5000 N*s/m
    x_init: 100 mm
    p_A_init: 12.6 MPa
    p_B_init: 0.5 MPa
  load: {type: mass, mass: 10000 kg, gravity: -9.81}
  cmd: {type: constant, value: 0}    # replaced by the log's cmd column
connections:
  - [pump.outlet, supply.port, relief.P, section.P, section.CI]
  - [section.CO, section.T, relief.T, makeup_B.A, tank.port, pump.inlet]
  - [section.A, hose_A.port, cyl.A]
  - [section.B, hose_B.port, cyl.B, makeup_B.B]
  - [cyl.rod, load.port]
  - [cmd.out, section.cmd]
channels:
  pressures: absolute
  drive:
    cmd: cmd
  compare:
    cyl.x: cyl.x
    cyl.p_cap: cyl.p_cap
    cyl.p_rod: cyl.p_rod
