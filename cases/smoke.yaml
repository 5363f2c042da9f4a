# Tiny case for CI: H/dx = 10 (200 fluid particles), 0.3 periods.
name: smoke
physics:
  Re: 500
discretization:
  kernel: wendland_c2
  H_dx: 10
  dx_h: 0.5
time:
  periods: 0.3
output:
  energy_every: 5
  snapshot_every: 0.1
