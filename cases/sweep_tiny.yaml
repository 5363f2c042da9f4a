# Tiny sweep for tests and a quick look at `sphwave sweep` / `sphwave report`: 4 runs of
# 200-288 particles (H/dx = 10, 12), 1.25 periods, a few seconds in all.
#   sphwave sweep cases/sweep_tiny.yaml --jobs 2 && sphwave report runs/sweep_tiny
name: sweep_tiny
base: smoke.yaml                # relative to this file
overrides:
  time.periods: 1.25
  output.snapshot_every: 0.25
axes:
  discretization.kernel: [wendland_c2, renormalized_gaussian]
  discretization.H_dx: [10, 12]
