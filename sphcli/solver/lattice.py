"""Initial particle lattice and state (docs/method.md §1, §2)."""
from __future__ import annotations

import numpy as np

from .. import theory
from .constants import SolverConstants
from .eos import hydrostatic_density


def lattice_positions(nx: int, ny: int, dx: float) -> tuple[np.ndarray, np.ndarray]:
    """Cartesian lattice x = (i + 1/2) dx, y = -(j + 1/2) dx, row by row from the surface down."""
    i = np.arange(nx)
    j = np.arange(ny)
    x = np.tile((i + 0.5) * dx, ny)
    y = np.repeat(-(j + 0.5) * dx, nx)
    return x, y


def initial_state(case, c: SolverConstants) -> dict[str, np.ndarray]:
    """Positions, potential-flow velocity (docs/method.md §2.1), the compressible hydrostatic
    density rho = w^-1(-g y) (§2.3; rho0 exp(-g y/c0^2) for the linear EOS) and m = rho dx^2."""
    x, y = lattice_positions(case.nx, case.ny, c.dx)
    p = case.physics
    u, v = theory.initial_velocity(x, y, p.epsilon, p.H, p.g, c.L)
    rho = hydrostatic_density(y, c.rho0, c.c0, c.g, c.eos, c.gamma)
    m = rho * c.dx * c.dx
    return dict(x=x, y=y, u=np.asarray(u, float), v=np.asarray(v, float), rho=rho, m=m)
