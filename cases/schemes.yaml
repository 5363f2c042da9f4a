# The schemes study (docs/results/schemes.md): WC2 and RGK x {plain, Antuono density diffusion,
# delta+-SPH particle shifting, both} at Re = 500 (H/dx 50, 100; 3 periods) and Re = 5000
# (H/dx 50, 100; 20 periods), dx/h = 0.5. 32 runs.
#   sphwave sweep cases/schemes.yaml --jobs 2; sphwave report runs/schemes --out docs/results/schemes
name: schemes
base: standing_wave.yaml        # relative to this file
out: runs/schemes               # relative to the working directory
overrides:
  discretization.density_diffusion.form: antuono
  output.snapshot_every: 1.0
axes:
  discretization.kernel: [wendland_c2, renormalized_gaussian]
  discretization.density_diffusion.delta: [0, 0.1]
  discretization.shifting.form: [none, sun2017]
zip:
  - physics.Re: [5000, 5000, 500, 500]
    discretization.H_dx: [100, 50, 100, 50]
    time.periods: [20, 20, 3, 3]
