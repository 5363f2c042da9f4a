"""Scalar constants of one run, resolved from a Case, in the form the numba kernels take."""
from __future__ import annotations

import math
from typing import NamedTuple

from ..kernels import kernel_info, w_q

EOS_LINEAR, EOS_TAIT = 0, 1
VISC_MONAGHAN, VISC_MORRIS = 0, 1
DIFF_MOLTENI, DIFF_ANTUONO = 0, 1
# discretization.gradient_correction (docs/method.md §5.6, §5.7): 0 none
RKGC, CCSPH = 1, 2
CORRECTIONS = {"none": 0, "rkgc": RKGC, "ccsph": CCSPH}


class SolverConstants(NamedTuple):
    kid: int            # kernel id (sphcli.kernels)
    h: float            # smoothing length
    sigma_h4: float     # sigma / h^4: grad_i W_ij = sigma_h4 * G(q) * r_ij
    dx: float
    L: float            # tank length
    H: float            # still-water depth
    g: float
    rho0: float
    c0: float
    nu: float           # kinematic viscosity
    eos: int            # EOS_LINEAR | EOS_TAIT
    gamma: float        # Tait exponent
    viscous_term: int   # VISC_MONAGHAN | VISC_MORRIS
    eta2: float         # viscous-term regularisation eta^2 (absolute; docs/method.md §5.1)
    delta: float        # delta-SPH coefficient (0: none)
    diffusion: int      # DIFF_MOLTENI | DIFF_ANTUONO (docs/method.md §5.2)
    ghost_hydrostatic: bool
    periodic: bool      # lateral: periodic sides of period L instead of walls (method.md §6.4)
    no_slip: bool       # ghost_velocity: no_slip, u_G = -u at the mirrors (method.md §6.5)
    correction: int     # gradient_correction: CORRECTIONS[name] (method.md §5.6, §5.7)
    wall_push: float    # wall_repulsion's a0 = kappa c0^2/dx (0: off; method.md §6.6)
    wall_reach: float   # its range r0 = dx/2
    skin: float         # Verlet skin (absolute length)
    shifting: bool      # delta+-SPH particle shifting after each step (docs/method.md §5.4)
    shift_R: float      # R and n of the shifting weight 1 + R (W_ij / W(dx))^n
    shift_n: int
    shift_w_dx: float   # the kernel's shape w(q) at q = dx/h
    shift_max: float    # largest shift per step, in dx
    shift_correct: bool # first-order correction of u, v, rho after the move


def constants_from_case(case) -> SolverConstants:
    """Resolve every scalar the solver needs from a validated Case."""
    d, p = case.discretization, case.physics
    info = kernel_info(d.kernel)
    h = case.h
    return SolverConstants(
        kid=info.kid, h=h, sigma_h4=info.sigma / h ** 4, dx=case.dx, L=case.L, H=p.H, g=p.g,
        rho0=p.rho0, c0=case.c0, nu=case.nu,
        eos=EOS_TAIT if p.eos == "tait" else EOS_LINEAR, gamma=float(p.tait_gamma),
        viscous_term=VISC_MORRIS if d.viscous_term == "morris" else VISC_MONAGHAN,
        delta=case.diffusion_delta,
        diffusion=DIFF_ANTUONO if case.diffusion_form == "antuono" else DIFF_MOLTENI,
        ghost_hydrostatic=bool(d.ghost_hydrostatic),
        periodic=d.lateral == "periodic", no_slip=d.ghost_velocity == "no_slip",
        correction=CORRECTIONS[d.gradient_correction],
        wall_push=float(d.wall_repulsion) * case.c0 ** 2 / case.dx, wall_reach=0.5 * case.dx,
        skin=float(case.solver.neighbour_skin) * h,
        eta2=float(d.viscous_eta2) * h * h,
        shifting=d.shifting.form != "none", shift_R=float(d.shifting.R), shift_n=int(d.shifting.n),
        shift_w_dx=float(w_q(info.kid, d.dx_h)), shift_max=float(d.shifting.max_shift),
        shift_correct=bool(d.shifting.correct),
    )


def time_step(c: SolverConstants, cfl: float, umax: float) -> float:
    """Time step (docs/method.md §5.3), with the acoustic length min(h, 2dx) instead of h.

    The acoustic limit follows dx, not h (measured in benchmarks/stability.py; method.md §11),
    so dt_ac = CFL*min(h, 2dx)/(c0 + max|u|); at dx/h = 0.5 this is the usual CFL*h/(c0 + max|u|).
    """
    dt = cfl * min(c.h, 2.0 * c.dx) / (c.c0 + umax)
    if c.nu > 0.0:
        dt = min(dt, 0.125 * c.h * c.h / c.nu)
    return min(dt, 0.25 * math.sqrt(c.h / c.g))
