"""Still-tank equilibrium per kernel and dx/h: the t = 0 residual and the wall's stiffness.

    python benchmarks/equilibrium.py [--H-dx 30] [--kernels wendland_c2 renormalized_gaussian]

Prints, in units of g: max |a_y| below the top 2h and in the top 2h, the bottom row's mean a_y
at t = 0, and the net force on the bottom row moved 0.1, 0.2, 0.4 dx towards the wall with
densities frozen (positive: repulsive). docs/method.md §6.3 says what they mean.
"""
import argparse

from sphcli.case import KERNEL_NAMES, load_case
from sphcli.solver.equilibrium import hydrostatic_residual, wall_force


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--H-dx", type=int, default=30)
    ap.add_argument("--dx-h", type=float, nargs="+", default=[0.5, 0.222])
    ap.add_argument("--kernels", nargs="+", default=list(KERNEL_NAMES))
    ap.add_argument("--eos", default="linear")
    a = ap.parse_args()
    print(f"H/dx = {a.H_dx}, EOS {a.eos}; accelerations and forces in units of g")
    print("| kernel | dx/h | max abs a_y below top 2h | max abs a_y in top 2h | bottom row a_y "
          "| wall force 0.1 dx | 0.2 dx | 0.4 dx |")
    print("|---|---|---|---|---|---|---|---|")
    for k in a.kernels:
        for dxh in a.dx_h:
            case = load_case("cases/standing_wave.yaml", [
                f"discretization.kernel={k}", f"discretization.H_dx={a.H_dx}",
                f"discretization.dx_h={dxh}", f"physics.eos={a.eos}"])
            r = hydrostatic_residual(case)
            f = wall_force(case)
            print(f"| {k} | {dxh} | {r['bulk']:.2e} | {r['surface']:.2e} | {r['bottom_row']:+.2e} "
                  f"| {f[0.1]:+.3f} | {f[0.2]:+.3f} | {f[0.4]:+.3f} |", flush=True)


if __name__ == "__main__":
    main()
