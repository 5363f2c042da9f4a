"""Discrete equilibrium of the still tank: the t = 0 residual and the wall's stiffness
(docs/method.md §6.3). Both are measured on the solver's own right-hand side."""
from __future__ import annotations

import numpy as np

from .simulation import Simulation


def still_case(case):
    """The same tank, kernel and resolution at rest (epsilon = 0)."""
    physics = case.physics.model_copy(update={"epsilon": 0.0})
    return case.model_copy(update={"physics": physics})


def still_tank_drift(case, periods: float = 1.0) -> tuple[float, float]:
    """A still tank run for `periods`: (mean vertical displacement of the bottom row / dx,
    largest particle speed on the way / sqrt(gH)) — both zero in discrete equilibrium
    (docs/method.md §6.3)."""
    sim = Simulation(still_case(case))
    n, c = sim.n, sim.c
    y0 = sim.Y[:n].copy()
    bottom = y0 < y0.min() + 0.5 * c.dx
    umax = 0.0
    while sim.t < periods * case.period:
        sim.advance(sim.stable_dt())
        sim.check_health()
        umax = max(umax, float(np.hypot(sim.U[:n], sim.V[:n]).max()))
    return abs(float((sim.Y[:n] - y0)[bottom].mean())) / c.dx, umax / np.sqrt(c.g * c.H)


def hydrostatic_residual(case) -> dict:
    """Vertical acceleration (pressure + gravity) of a still tank at t = 0, in units of g.

    Returns max |a_y|/g below the top 2h ("bulk", the wall included) and in the top 2h
    ("surface", where the kernel support is truncated), and the mean a_y/g of the bottom row
    and of the row at mid-depth (their difference is what the wall adds).
    """
    sim = Simulation(still_case(case))
    sim.evaluate()
    n, c = sim.n, sim.c
    y = sim.Y[:n]
    ay = sim.dv / c.g
    top = y > -2.0 * c.h
    bottom = y < y.min() + 0.5 * c.dx
    mid = np.abs(y + 0.5 * c.H) < 0.5 * c.dx
    return dict(bulk=float(np.abs(ay[~top]).max()), surface=float(np.abs(ay[top]).max()),
                bottom_row=float(ay[bottom].mean()), mid_depth=float(ay[mid].mean()))


def wall_force(case, shifts=(0.1, 0.2, 0.4)) -> dict[float, float]:
    """Net vertical force on the bottom row of a still tank, per unit weight of the row, when
    the row is moved `shift`*dx towards the bottom wall with every density frozen.
    Positive: the wall pushes the row back (repulsive). The t = 0 imbalance is subtracted."""
    sim = Simulation(still_case(case))
    n, c = sim.n, sim.c
    y0 = sim.Y[:n].copy()
    bottom = y0 < y0.min() + 0.5 * c.dx
    m = sim.m[:n]

    def force():
        sim.evaluate()
        return float((m[bottom] * sim.dv[bottom]).sum() / (m[bottom].sum() * c.g))

    f0 = force()
    out = {}
    for s in shifts:
        sim.Y[:n] = y0 - s * c.dx * bottom     # evaluate() rebuilds the lists if need be
        out[s] = force() - f0
    sim.Y[:n] = y0
    return out


MAX_PROBE_H_DX = 75    # probe tank <= 75 x 150 particles, ~1e7 pairs (checked for dx/h >= 0.08)


def wall_warning(case, shifts=(0.1, 0.2, 0.4)) -> str | None:
    """One line when the bottom wall does not push a displaced bottom row back for the case's
    kernel, dx/h and EOS (measured on a small still tank, at least three supports deep), or
    None. docs/method.md §6.3."""
    from math import ceil

    d = case.discretization
    H_dx = max(16, int(ceil(3 * 2.0 / d.dx_h)))
    if H_dx > MAX_PROBE_H_DX:      # supports of hundreds of dx: a probe tank would not fit
        return None
    small = case.model_copy(update={"discretization": d.model_copy(update={"H_dx": H_dx})})
    f = wall_force(small, shifts)
    s, worst = min(f.items(), key=lambda kv: kv[1])
    if worst > 0.0:
        return None
    return (f"the bottom wall is not repulsive for {d.kernel} at dx/h = {d.dx_h:g}: a bottom row "
            f"moved {s:g} dx towards it feels {worst:+.3g} of its weight (docs/method.md §6.3); "
            "particles may cross the bottom; discretization.wall_repulsion holds them (§6.6)")
