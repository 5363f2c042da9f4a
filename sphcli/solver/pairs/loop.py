"""The pair loop of a run, an object chosen once from the case (`pair_loop_for`): it owns its
traversal's buffers and their rebuild after each Verlet-list build, and runs every pair pass
of a step: the right-hand side, the continuity equation alone, the renormalised density
gradients and the shifting sums (docs/method.md §5.5). `solver.pair_loop` in the case file:

  runs       (default) each pair once, over runs of consecutive indices, vectorised
             (sphcli.solver.pairs.runs), every kernel and option;
  reference  each particle over all its neighbours (sphcli.solver.pairs.reference): the one to
             read, and the one the fast loop is tested against.
"""
from __future__ import annotations

import numpy as np

from ..constants import RKGC
from ..density_gradient import density_gradients
from ..neighbours import balanced_bounds, chunk_reach, new_capacity, segments_for
from ..pair_sums import RENORMALISATION, SHIFT, gather_sums, symmetric_sums
from .reference import reference_rhs
from .runs import ROWS, kernel_form, traverse, variant_name
from .runs_sums import runs_sums
from .runs_build import GROUP, count_runs, fill_runs, fill_runs_in_segments

class PairLoop:
    """What `Simulation` asks of a pair loop. `sim` gives the particles (F, n, n_wall: the first
    ghost that is a wall's image, GR, UVG: the no-slip ghosts' viscous velocities, drho, du, dv),
    the Verlet list (nbr_start, nbr), the constants (c, pc)."""

    name = ""
    half_list = False   # whether the Verlet list holds each pair once

    def __init__(self, sim):
        self.sums = np.zeros((RENORMALISATION, sim.n))    # the renormalisation sums

    @staticmethod
    def applies(case) -> bool:
        """Whether this loop is the one the case asks for."""
        raise NotImplementedError

    def rebuilt(self, sim) -> None:
        """After a new Verlet list: the loop's own bookkeeping."""

    def rhs(self, sim) -> tuple[int, float, float, float]:
        """drho, du, dv at the current state; (directed interactions, P_nu, P_wall, P_diff)."""
        raise NotImplementedError

    def continuity(self, sim) -> float:
        """drho alone (the kick-drift-kick midpoint); P_diff."""
        raise NotImplementedError

    def pair_sums(self, sim, columns, S) -> None:
        """The renormalisation sums' first `columns` columns into S (sphcli.solver.pair_sums)."""
        raise NotImplementedError

    def renormalisation(self, sim) -> None:
        """(grad rho)^L of the fluid into sim.GR (docs/method.md §5.2) and the correction
        matrices into sim.KC (§5.6), each where its array has columns."""
        self.pair_sums(sim, RENORMALISATION, self.sums)
        density_gradients(sim.n, self.sums, sim.GR if sim.antuono else sim.no_gradients, sim.KC,
                          sim.c.correction == RKGC)

    def shift_sums(self, sim, S) -> None:
        """The shifting's pair sums into S (docs/method.md §5.4)."""
        self.pair_sums(sim, SHIFT, S)


class ReferenceLoop(PairLoop):
    name = "reference"

    @staticmethod
    def applies(case) -> bool:
        return case.solver.pair_loop == "reference"

    def __init__(self, sim):
        super().__init__(sim)
        self.power = np.zeros((3, sim.n))    # the powers particle by particle

    def rhs(self, sim):
        return reference_rhs(sim.F, sim.n, sim.n_wall, sim.nbr_start, sim.nbr, sim.pc, sim.GR,
                             sim.KC, sim.UVG, sim.drho, sim.du, sim.dv, self.power)

    def continuity(self, sim):
        return self.rhs(sim)[3]

    def pair_sums(self, sim, columns, S):
        c = sim.c
        gather_sums(sim.F, sim.n, sim.nbr_start, sim.nbr, c.kid, c.h, c.sigma_h4, c.shift_w_dx,
                    c.shift_R, c.shift_n, columns, S)


class RunsLoop(PairLoop):
    """The groups' runs in thread chunks with equal numbers of stored pairs, each chunk with its
    columns of bufc (the right-hand side and the continuity pass) and of sums_buf (the
    renormalisation sums); the half list in chunks of its own, each with its slice of
    shift_buf (the shifting sums)."""

    name = "runs"
    half_list = True

    @staticmethod
    def applies(case) -> bool:
        return case.solver.pair_loop == "runs"

    def __init__(self, sim, chunks: int):
        super().__init__(sim)
        n = sim.n
        kid, diffuse, correction = sim.c.kid, sim.c.delta > 0.0, sim.c.correction
        self.rhs_variant = variant_name(True, kid, diffuse, correction)
        self.kernel_form = kernel_form(kid)
        self.sums_buf = np.zeros((RENORMALISATION, 0))   # runs_sums' chunk columns
        self.continuity_variant = variant_name(False, kid, diffuse, correction)
        self.power_chunk = np.zeros((chunks, 2))
        self.bounds = np.zeros(chunks + 1, np.int64)
        self.offsets = np.zeros(chunks + 1, np.int64)
        self.buf = np.zeros(0)                          # bufc's memory
        self.shift_buf = np.zeros((0, SHIFT))
        ng = (n + GROUP - 1) // GROUP
        self.run_start = np.zeros(ng + 1, np.int32)    # total runs: ~1.2 per particle
        self.run_ranges = np.zeros((0, 2), np.int32)
        self.has_ghosts = np.zeros(ng, np.int8)
        self.gbounds = np.zeros(chunks + 1, np.int64)
        self.goffsets = np.zeros(chunks + 1, np.int64)
        self.bufc = np.zeros((ROWS, 0))
        self.run_bits = np.zeros((0, 0), np.uint64)   # per chunk: one bit per fluid particle
        self.run_words = np.zeros((chunks, 0), np.int64)

    @property
    def chunks(self) -> int:
        return self.power_chunk.shape[0]

    def set_chunks(self, sim, chunks: int):
        """Split the work into `chunks` thread chunks whatever the thread count (prange runs
        them on the threads there are): the tests' way to check that the split changes nothing."""
        self.__init__(sim, chunks)
        self.rebuilt(sim)

    def rebuilt(self, sim):
        self._partition(sim)
        self._build_runs(sim)

    def _partition(self, sim):
        """Thread chunks with equal numbers of stored pairs, and each chunk's buffer slice."""
        chunks = self.chunks
        self.bounds = balanced_bounds(sim.nbr_start, chunks)
        reach = np.zeros(chunks, np.int64)
        chunk_reach(sim.n, sim.nbr_start, sim.nbr, self.bounds, reach)
        self.offsets[1:] = np.cumsum(reach - self.bounds[:-1])
        longest = int(np.diff(sim.nbr_start).max()) if sim.n else 0
        if self.run_words.shape[1] < 6 * longest + 96:    # a group's words: at most its pairs
            self.run_words = np.zeros((chunks, 6 * longest + 96), np.int64)

    def _build_runs(self, sim):
        """Each group's runs, chunks of groups with equal numbers of stored pairs, and each
        chunk's columns of bufc (a view of buf's memory) and of sums_buf."""
        n, ng, chunks = sim.n, self.run_start.size - 1, self.chunks
        self.gbounds = balanced_bounds(sim.nbr_start[np.minimum(np.arange(ng + 1) * GROUP, n)],
                                       chunks)
        if self.run_bits.shape[0] != chunks:
            self.run_bits = np.zeros((chunks, (n >> 6) + 1), np.uint64)
        words = self.run_words
        reach = np.zeros(chunks, np.int64)
        done = False
        if self.run_start[ng] > 0:   # one pass, each chunk in a segment sized from the last runs
            seg = segments_for(self.run_start, self.gbounds, self.run_ranges.shape[0])
            done = fill_runs_in_segments(n, sim.nbr_start, sim.nbr, self.gbounds,
                                         self.run_bits, words, seg, self.run_start,
                                         self.run_ranges, self.has_ghosts, reach)
        if not done:                 # count, then fill (first build, or a segment overflowed)
            count_runs(n, sim.nbr_start, sim.nbr, self.gbounds, self.run_bits, words,
                       self.run_start, self.has_ghosts)
            self.run_start[0] = 0
            np.cumsum(self.run_start, out=self.run_start)
            size = new_capacity(int(self.run_start[ng]), self.run_ranges.shape[0])
            if size:
                self.run_ranges = None
                self.run_ranges = np.zeros((size, 2), np.int32)
            fill_runs(n, sim.nbr_start, sim.nbr, self.gbounds, self.run_bits, words,
                      self.run_start, self.run_ranges, reach)
        self.goffsets[0] = 0
        self.goffsets[1:] = np.cumsum(reach - self.gbounds[:-1] * GROUP)
        if self.goffsets[-1] > self.sums_buf.shape[1]:
            self.sums_buf = None
            self.sums_buf = np.zeros((RENORMALISATION, int(1.05 * self.goffsets[-1]) + 64))
        need = ROWS * int(self.goffsets[-1])
        if need > self.buf.size:
            self.buf = None
            self.buf = np.zeros(int(1.05 * need) + 256)
        self.bufc = self.buf[:need].reshape(ROWS, need // ROWS)

    def _traverse(self, sim, variant):
        return traverse(variant, sim.F, sim.GR, sim.KC, sim.UVG, sim.n, sim.n_wall, sim.nbr_start,
                        sim.nbr, sim.pc, sim.drho, sim.du, sim.dv, self.gbounds, self.goffsets,
                        self.run_start, self.run_ranges, self.has_ghosts, self.bufc,
                        self.power_chunk)

    def rhs(self, sim):
        return self._traverse(sim, self.rhs_variant)

    def continuity(self, sim):
        return self._traverse(sim, self.continuity_variant)[3]

    def pair_sums(self, sim, columns, S):
        """The renormalisation sums over the runs (sphcli.solver.pairs.runs_sums); the
        shifting's from the half list (sphcli.solver.pair_sums)."""
        c = sim.c
        if columns == RENORMALISATION:
            runs_sums(self.kernel_form, sim.F, sim.n, sim.nbr_start, sim.nbr, c.kid, c.h,
                      c.sigma_h4, self.gbounds, self.goffsets, self.run_start, self.run_ranges,
                      self.has_ghosts, self.sums_buf, S)
            return
        rows = int(self.offsets[-1])
        if rows > self.shift_buf.shape[0]:
            self.shift_buf = None
            self.shift_buf = np.zeros((int(1.05 * rows) + 64, SHIFT))
        symmetric_sums(sim.F, sim.n, sim.nbr_start, sim.nbr, c.kid, c.h, c.sigma_h4,
                       c.shift_w_dx, c.shift_R, c.shift_n, columns, self.bounds, self.offsets,
                       self.shift_buf, S)


def pair_loop_for(sim, chunks: int) -> PairLoop:
    """The case's pair loop, chosen once."""
    return ReferenceLoop(sim) if ReferenceLoop.applies(sim.case) else RunsLoop(sim, chunks)
