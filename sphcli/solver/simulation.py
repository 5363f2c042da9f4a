"""One standing-wave simulation: particle arrays, neighbour bookkeeping and the RK4 step.

Fluid particles occupy indices [0, n) of the particle arrays, ghosts [n, n + n_ghost).
The Verlet list (radius 2h + skin) and the ghost parent set (band 2h + skin) are rebuilt
only when some particle has moved more than skin/2 since the last build; ghost states are
rewritten from their parents at every stage, which is exactly SPEC §5.3's "ghosts rebuilt
every stage" because ghosts farther than 2h from the wall contribute nothing.
"""
from __future__ import annotations

import math

import numpy as np

from . import diagnostics as diag
from .constants import SolverConstants, constants_from_case, time_step
from .eos import update_pressure_and_volume
from .ghosts import find_ghost_parents, ghost_capacity, update_ghosts
from .integrator import rk4_final, rk4_stage, save_base
from .lattice import initial_state
from .neighbours import bin_particles, build_verlet_list
from .rhs import evaluate_rhs, evaluate_rhs_symmetric

DENSITY_BAND = 0.2  # |rho/rho0 - 1| beyond this stops the run (hydrostatic range is gH/c0^2 = 1 %)


class UnstableRun(RuntimeError):
    """The state became unphysical; `.message` is one line naming step, time, particle and cause."""


class Simulation:
    def __init__(self, case, state: dict | None = None):
        self.case = case
        self.c: SolverConstants = constants_from_case(case)
        self.cfl = float(case.time.cfl)
        # "symmetric": each pair once, applied to both particles (fast path, default);
        # "gather": each particle sums over all its neighbours (the straightforward reference)
        self.symmetric = case.solver.pair_scheme == "symmetric"
        init = initial_state(case, self.c)
        self.n = n = init["x"].size
        self.band = 2.0 * self.c.h + self.c.skin
        cap = n + ghost_capacity(case.nx, case.ny, self.band / self.c.dx)
        self.X, self.Y, self.U, self.V, self.RHO, self.P, self.VOL = (np.zeros(cap) for _ in range(7))
        self.m = np.zeros(cap)
        self.parent = np.zeros(cap - n, np.int64)
        self.kind = np.zeros(cap - n, np.int64)
        self.n_ghost = 0
        self.drho, self.du, self.dv, self.visc_power = (np.zeros(n) for _ in range(4))
        self.base = np.zeros((5, n))
        self.acc = np.zeros((5, n))
        self.xb = np.zeros(n)
        self.yb = np.zeros(n)
        self.nbr = np.zeros((n, min(self._initial_stride(), cap)), np.int32)
        if self.symmetric:
            import numba

            chunks = max(1, numba.get_num_threads())
            self.bounds = np.linspace(0, n, chunks + 1).astype(np.int64)
            self.acc_pairs = np.zeros((chunks, 6, n))
        self.nbr_count = np.zeros(n, np.int64)
        self.pairs = 0           # pair interactions (r < 2h) of the last evaluation
        self.rebuilds = 0
        self.rhs_evaluations = 0
        self._k1_valid = False
        self.power = 0.0         # viscous power at the current state
        if state is None:
            for key, arr in (("x", self.X), ("y", self.Y), ("u", self.U), ("v", self.V),
                             ("rho", self.RHO), ("m", self.m)):
                arr[:n] = init[key]
            self.y_init = init["y"].copy()
            self.t, self.step, self.w_visc = 0.0, 0, 0.0
            self._rebuild()
        else:
            self._restore(state)

    # -- set-up -----------------------------------------------------------------------------
    def _initial_stride(self) -> int:
        r = (2.0 * self.c.h + self.c.skin) / self.c.dx
        return int(math.pi * r * r * (0.7 if self.symmetric else 1.3)) + 16

    def _rebuild(self):
        """New ghost parent set and Verlet list from the current positions."""
        c, n = self.c, self.n
        while True:
            g = find_ghost_parents(self.X, self.Y, n, c.L, c.H, self.band, self.parent, self.kind)
            if g >= 0:
                break
            self._grow_ghosts()
        self.n_ghost = g
        self._update_ghosts()
        n_all = n + g
        radius = self.band
        x_lo, y_lo = -radius * 1.001, -c.H - radius * 1.001
        y_hi = max(float(self.Y[:n].max()), 0.0) + radius
        ncx = int((c.L + 2.002 * radius) / radius) + 1
        ncy = int((y_hi - y_lo) / radius) + 1
        cell_start = np.zeros(ncx * ncy + 1, np.int64)
        cell_items = np.zeros(n_all, np.int64)
        bin_particles(self.X, self.Y, n_all, x_lo, y_lo, radius, ncx, ncy, cell_start, cell_items)
        while True:
            kmax = build_verlet_list(self.X, self.Y, n, x_lo, y_lo, radius, ncx, ncy, cell_start,
                                     cell_items, radius, self.nbr, self.nbr_count,
                                     self.symmetric)
            if kmax <= self.nbr.shape[1]:
                break
            self.nbr = np.zeros((n, int(kmax * 1.2) + 8), np.int32)
        self.xb[:] = self.X[:n]
        self.yb[:] = self.Y[:n]
        self.rebuilds += 1

    def _grow_ghosts(self):
        n, extra = self.n, self.parent.size
        for name in ("X", "Y", "U", "V", "RHO", "P", "VOL", "m"):
            old = getattr(self, name)
            new = np.zeros(old.size + extra)
            new[:n] = old[:n]
            setattr(self, name, new)
        self.parent = np.zeros(2 * extra, np.int64)
        self.kind = np.zeros(2 * extra, np.int64)

    def _update_ghosts(self):
        c = self.c
        update_pressure_and_volume(self.n, self.RHO, self.P, self.VOL, self.m, c.rho0, c.c0, c.eos,
                                   c.gamma)
        update_ghosts(self.X, self.Y, self.U, self.V, self.P, self.RHO, self.VOL, self.m, self.n,
                      self.n_ghost, self.parent, self.kind, c.L, c.H, c.rho0, c.g, c.c0, c.eos,
                      c.gamma, c.ghost_hydrostatic)

    # -- right-hand side --------------------------------------------------------------------
    def evaluate(self):
        """Derivatives at the current state (fills du, dv, drho, visc_power; sets self.power)."""
        c = self.c
        if c.skin <= 0.0 or 2.0 * diag.max_displacement(self.n, self.X, self.Y, self.xb, self.yb) > c.skin:
            self._rebuild()
        else:
            self._update_ghosts()
        args = (self.X, self.Y, self.U, self.V, self.P, self.RHO, self.VOL, self.m, self.n,
                self.nbr, self.nbr_count, c.kid, c.h, c.sigma_h4, c.rho0, c.c0, c.g, c.nu,
                c.viscous_term, c.delta, self.drho, self.du, self.dv, self.visc_power)
        if self.symmetric:
            self.pairs = evaluate_rhs_symmetric(*args, self.bounds, self.acc_pairs)
        else:
            self.pairs = evaluate_rhs(*args)
        self.power = float(self.visc_power.sum())
        self.rhs_evaluations += 1

    def ensure_derivatives(self):
        """Evaluate the right-hand side at the current state unless already done."""
        if not self._k1_valid:
            self.evaluate()
            self._k1_valid = True

    # -- time stepping ----------------------------------------------------------------------
    def stable_dt(self) -> float:
        return time_step(self.c, self.cfl, diag.max_speed(self.n, self.U, self.V))

    def advance(self, dt: float):
        """One classical RK4 step of size dt; the viscous work W_nu is integrated with it."""
        n, X, Y, U, V, RHO = self.n, self.X, self.Y, self.U, self.V, self.RHO
        self.ensure_derivatives()
        save_base(n, X, Y, U, V, RHO, self.base)
        powers = [self.power]
        for w_acc, dt_stage, first in ((1.0, 0.5 * dt, True), (2.0, 0.5 * dt, False),
                                       (2.0, dt, False)):
            rk4_stage(n, X, Y, U, V, RHO, self.du, self.dv, self.drho, self.base, self.acc,
                      w_acc, dt_stage, first)
            self.evaluate()
            powers.append(self.power)
        rk4_final(n, X, Y, U, V, RHO, self.du, self.dv, self.drho, self.base, self.acc, dt)
        self.w_visc += dt / 6.0 * (powers[0] + 2.0 * powers[1] + 2.0 * powers[2] + powers[3])
        self.t_prev = self.t
        self.t += dt
        self.step += 1
        self._k1_valid = False

    def check_health(self):
        c = self.c
        code, i = diag.check_health(self.n, self.X, self.Y, self.U, self.V, self.RHO, c.L, c.H,
                                    c.rho0, DENSITY_BAND)
        if code != diag.HEALTHY:
            what = diag.HEALTH_MESSAGES[code].format(band=DENSITY_BAND)
            raise UnstableRun(
                f"unstable at step {self.step}, t = {self.t:.6g} s "
                f"({self.t / self.case.period:.4g} periods): {what} (particle {i} at "
                f"x = {self.X[i]:.4g}, y = {self.Y[i]:.4g}, u = {self.U[i]:.3g}, "
                f"v = {self.V[i]:.3g}, rho = {self.RHO[i]:.6g})")

    # -- observables ------------------------------------------------------------------------
    def clustering_index(self) -> float:
        """Share of fluid pairs (r < 2h) closer than dx/2 in the current Verlet list."""
        return float(diag.close_pair_fraction(self.n, self.X, self.Y, self.nbr, self.nbr_count,
                                              2.0 * self.c.h, 0.5 * self.c.dx))

    def energies(self) -> dict[str, float]:
        """E_k, E_p, E_c (= E_c - E_c(0) with E_c measured from rho0), E_m, P_nu, W_nu (SPEC §9)."""
        c, n = self.c, self.n
        self.ensure_derivatives()
        ek, ep, ec = diag.energies(n, self.X, self.Y, self.U, self.V, self.RHO, self.m,
                                   self.y_init, c.g, c.rho0, c.c0, c.eos, c.gamma)
        return dict(t=self.t, Ek=ek, Ep=ep, Ec=ec, Pnu=self.power, Wnu=self.w_visc)

    def fluid(self) -> dict[str, np.ndarray]:
        """Copies of the fluid particle fields."""
        n = self.n
        update_pressure_and_volume(n, self.RHO, self.P, self.VOL, self.m, self.c.rho0, self.c.c0,
                                   self.c.eos, self.c.gamma)
        return dict(x=self.X[:n].copy(), y=self.Y[:n].copy(), u=self.U[:n].copy(),
                    v=self.V[:n].copy(), rho=self.RHO[:n].copy(), p=self.P[:n].copy(),
                    m=self.m[:n].copy())

    # -- checkpoint -------------------------------------------------------------------------
    def state_dict(self) -> dict:
        """Everything needed to continue bit for bit (including the Verlet build positions)."""
        n = self.n
        arrays = {k: getattr(self, a)[:n].copy() for k, a in
                  (("x", "X"), ("y", "Y"), ("u", "U"), ("v", "V"), ("rho", "RHO"), ("m", "m"))}
        arrays.update(y_init=self.y_init.copy(), xb=self.xb.copy(), yb=self.yb.copy())
        return dict(arrays=arrays, t=self.t, step=self.step, w_visc=self.w_visc)

    def _restore(self, state: dict):
        a, n = state["arrays"], self.n
        if a["x"].size != n:
            raise ValueError(f"checkpoint holds {a['x'].size} particles, the case has {n}")
        self.m[:n] = a["m"]
        self.y_init = np.array(a["y_init"], dtype=float)
        # rebuild the Verlet list from the positions it was built at, then restore the state
        self.X[:n], self.Y[:n] = a["xb"], a["yb"]
        self.U[:n], self.V[:n], self.RHO[:n] = a["u"], a["v"], a["rho"]
        self._rebuild()
        self.X[:n], self.Y[:n] = a["x"], a["y"]
        self._update_ghosts()
        self.t, self.step, self.w_visc = float(state["t"]), int(state["step"]), float(state["w_visc"])
