"""The fast traversal: each pair once, over runs of consecutive particle indices
(docs/method.md §5.5), for every kernel and option, with the terms of
sphcli.solver.pairs.terms.

Particles that are neighbours in space are mostly neighbours in index too (the lattice is laid
down row by row, and the particles stay near their start), so the fluid partners in the half
Verlet list of a group of GROUP consecutive fluid particles, merged, form a few runs [ja, jb) of
consecutive indices (sphcli.solver.pairs.runs_build). The traversal takes each group against its
runs: contiguous loads of the partners' fields, the GROUP particles' pair terms per partner,
contiguous stores of the partners' sums; LLVM vectorises it (Wendland C2), compiled with the
loop's tail folded into masked vector instructions (`tail_folded`; a run is too short for a
scalar remainder).

Each candidate j of a run counts for particle i only if j > i (a fluid pair belongs to its
smaller index, as in the half list) and r_ij < 2h. A j within 2h of i with j > i is in i's
Verlet list (radius 2h + skin), hence in the group's runs: every pair is met exactly once, and
candidates that came from another member's list add exact zeros. Ghost pairs are taken from the
Verlet list. The sums equal the reference traversal's to round-off
(tests/test_pair_equivalence.py).

One compiled traversal per variant: the pass (the full right-hand side, or the continuity
equation alone for the kick-drift-kick midpoint), the kernel (Wendland C2 or the Gaussian form
written out, or any kernel by its id) and whether density diffusion is on; the viscous term and
the diffusion's form are read at run time.
"""
from contextlib import contextmanager

import llvmlite.binding as llvm
import numba as nb
import numpy as np

from ...kernels import GAUSSIAN, RENORMALIZED_GAUSSIAN, WENDLAND_C2
from ..cached_compile import compile_in_child
from ..constants import CORRECTIONS
from ..fields import P, RHO, SUPPORT_Q2, VOL, rows_to_read
from ..neighbours import slice_row
from .runs_build import GROUP, group_span
from .terms import (diffusion, diffusion_power, ghost_velocity, ghost_viscous_power, matrix_of,
                    partner_terms, wall_work, within_support)

# The loop's partial sums may be reassociated (vectorised sums over a run) and contracted
# (FMA): the sums differ from the reference traversal's in the last bits only.
FASTMATH = {"reassoc", "contract", "nsz"}
# bufc rows: u_ij.gradW V, force x V, force y V, diffusion sum V
ROWS = 4


@contextmanager
def tail_folded():
    """LLVM's loop vectoriser folds a loop's remainder into masked vector instructions for the
    functions compiled inside this block (the option is reset after: every other loop keeps
    LLVM's default scalar remainder, which suits them better)."""
    llvm.set_option("", "-prefer-predicate-over-epilogue=predicate-else-scalar-epilogue")
    try:
        yield
    finally:
        llvm.set_option("", "-prefer-predicate-over-epilogue=scalar-epilogue")


@nb.njit(cache=True, inline="always")
def _member(Xa, Ya, Ua, Va, Pa, RHOa, GR0, GR1, VOLa, i, present, diffuse):
    """Group member i's fields (x, y, u, v, p, rho, (grad rho)^L, V), V = 0 if not present;
    the gradients are read only with diffusion (without it GR has no columns)."""
    return (Xa[i], Ya[i], Ua[i], Va[i], Pa[i], RHOa[i], GR0[i] if diffuse else 0.0,
            GR1[i] if diffuse else 0.0, VOLa[i] if present else 0.0)


@nb.njit(cache=True, inline="always")
def _member_against(b0, b1, b2, b3, b4, kid, me, xj, yj, uj, vj, pj, rhoj, grxj, gryj, wj, ok,
                    r2_support, inv_h, sigma_h4, kvisc, eta2, morris, diffuse, correction, bi, bj):
    """One member against candidate j: its sums b0-b4 (u_ij.gradW, force x, force y, u_ij.w,
    diffusion, each times V_j) with the pair added; the pair's terms times the member's V (what
    the partner gets, with the opposite sign for the antisymmetric ones); the pair count. With
    the gradient correction, bi and bj the member's and the candidate's matrices."""
    x, y, u, v, p, rho, grx, gry, w = me
    s, s_partner, fx, fy, pw, _, _, _, _, _, _, f, rx, ry, inside = partner_terms(
        kid, x, y, u, v, p, xj, yj, uj, vj, pj, ok, r2_support, inv_h, sigma_h4, kvisc, eta2,
        morris, False, 0.0, 0.0, correction, bi, bj)
    if diffuse:
        d = diffusion(rho, rhoj, rx, ry, grx + grxj, gry + gryj) * f
        b4 += d * wj
    else:
        d = 0.0
    return (b0 + s * wj, b1 + fx * wj, b2 + fy * wj, b3 + pw * wj, b4,
            s_partner * w, fx * w, fy * w, d * w, 1 if inside else 0)


@nb.njit(cache=True, inline="always")
def add_to_row(acc_i, q, b0, b1, b2, b3, b4, diffuse):
    """Member q's sums over one run added to its row of acc_i (the fifth if `diffuse`)."""
    acc_i[q, 0] += b0
    acc_i[q, 1] += b1
    acc_i[q, 2] += b2
    acc_i[q, 3] += b3
    if diffuse:
        acc_i[q, 4] += b4


@nb.njit(cache=True, inline="always")
def _group_against_run(full, kid, diffuse, correction, Xa, Ya, Ua, Va, Pa, RHOa, GR0, GR1, VOLa,
                       KC, i0, k, ja, jb, B0, B1, B2, B3, acc_i, r2_support, inv_h, sigma_h4,
                       kvisc, eta2, morris):
    """The up to GROUP particles i0 .. i0+k-1 against the candidates [ja, jb): their sums into
    acc_i (GROUP x 5, as `_member_against`), the partners' into B0-B3 (the chunk's rows from ja
    on; B1, B2 only if `full`); returns the pairs within 2h. The four members' sums are scalars,
    which LLVM keeps in vector registers across the vectorised candidate loop. KC: the
    correction matrices, read only if `correction`."""
    m0 = _member(Xa, Ya, Ua, Va, Pa, RHOa, GR0, GR1, VOLa, i0, True, diffuse)
    m1 = _member(Xa, Ya, Ua, Va, Pa, RHOa, GR0, GR1, VOLa, i0 + min(1, k - 1), k > 1,
                 diffuse)
    m2 = _member(Xa, Ya, Ua, Va, Pa, RHOa, GR0, GR1, VOLa, i0 + min(2, k - 1), k > 2,
                 diffuse)
    m3 = _member(Xa, Ya, Ua, Va, Pa, RHOa, GR0, GR1, VOLa, i0 + min(3, k - 1), k > 3,
                 diffuse)
    xs, ys, us, vs, ps = Xa[ja:jb], Ya[ja:jb], Ua[ja:jb], Va[ja:jb], Pa[ja:jb]
    rs, g0s, g1s, ws = RHOa[ja:jb], GR0[ja:jb], GR1[ja:jb], VOLa[ja:jb]
    q0 = matrix_of(KC, i0, correction)
    q1 = matrix_of(KC, i0 + min(1, k - 1), correction)
    q2 = matrix_of(KC, i0 + min(2, k - 1), correction)
    q3 = matrix_of(KC, i0 + min(3, k - 1), correction)
    a00 = a01 = a02 = a03 = a04 = a10 = a11 = a12 = a13 = a14 = 0.0
    a20 = a21 = a22 = a23 = a24 = a30 = a31 = a32 = a33 = a34 = 0.0
    cnt = 0
    for t in range(jb - ja):
        j = ja + t
        xj, yj, uj, vj, pj, wj = xs[t], ys[t], us[t], vs[t], ps[t], ws[t]
        rj = rs[t]
        g0j = g0s[t] if diffuse else 0.0
        g1j = g1s[t] if diffuse else 0.0
        qj = matrix_of(KC, j, correction)
        a00, a01, a02, a03, a04, s0, x0, y0, d0, c0 = _member_against(
            a00, a01, a02, a03, a04, kid, m0, xj, yj, uj, vj, pj, rj, g0j, g1j, wj, j > i0,
            r2_support, inv_h, sigma_h4, kvisc, eta2, morris, diffuse, correction, q0, qj)
        a10, a11, a12, a13, a14, s1, x1, y1, d1, c1 = _member_against(
            a10, a11, a12, a13, a14, kid, m1, xj, yj, uj, vj, pj, rj, g0j, g1j, wj,
            (k > 1) & (j > i0 + 1), r2_support, inv_h, sigma_h4, kvisc, eta2, morris, diffuse,
            correction, q1, qj)
        a20, a21, a22, a23, a24, s2, x2, y2, d2, c2 = _member_against(
            a20, a21, a22, a23, a24, kid, m2, xj, yj, uj, vj, pj, rj, g0j, g1j, wj,
            (k > 2) & (j > i0 + 2), r2_support, inv_h, sigma_h4, kvisc, eta2, morris, diffuse,
            correction, q2, qj)
        a30, a31, a32, a33, a34, s3, x3, y3, d3, c3 = _member_against(
            a30, a31, a32, a33, a34, kid, m3, xj, yj, uj, vj, pj, rj, g0j, g1j, wj,
            (k > 3) & (j > i0 + 3), r2_support, inv_h, sigma_h4, kvisc, eta2, morris, diffuse,
            correction, q3, qj)
        cnt += c0 + c1 + c2 + c3
        B0[t] += s0 + s1 + s2 + s3
        if full:
            B1[t] -= x0 + x1 + x2 + x3
            B2[t] -= y0 + y1 + y2 + y3
        if diffuse:
            B3[t] -= d0 + d1 + d2 + d3
    add_to_row(acc_i, 0, a00, a01, a02, a03, a04, diffuse)
    add_to_row(acc_i, 1, a10, a11, a12, a13, a14, diffuse)
    add_to_row(acc_i, 2, a20, a21, a22, a23, a24, diffuse)
    add_to_row(acc_i, 3, a30, a31, a32, a33, a34, diffuse)
    return cnt


def _accumulate_source(full, kernel, diffuse, correction):
    """The accumulation pass of one variant, as a Python function for numba (its closure's
    constants fold the variant's branches away; without `full`, the continuity sums alone,
    the others' arithmetic left out by the compiler as unused)."""
    def accumulate(F, GR, KC, UVG, n, n_wall, nbr_start, nbr, pc, gbounds, goffsets, run_start,
                   runs, has_ghosts, bufc, power_chunk):
        # Chunk c (groups gbounds[c] .. gbounds[c + 1]) owns the columns goffsets[c] ..
        # goffsets[c + 1] of bufc (ROWS rows), one per particle from its first one on;
        # power_chunk[c] = (P_nu, P_wall). Returns the directed interactions within 2h.
        # Ghosts from n_wall on are walls' images, [n, n_wall) periodic images; UVG their
        # velocities in the viscous term with no-slip ghosts (read only with pc.no_slip).
        kid = kernel if kernel >= 0 else pc.kid
        h, sigma_h4, kvisc, eta2, morris = pc.h, pc.sigma_h4, pc.kvisc, pc.eta2, pc.morris
        Xa, Ya, Ua, Va, Pa, RHOa, VOLa = rows_to_read(F)
        GR0 = GR[0]
        GR1 = GR[1]
        r2_support = SUPPORT_Q2 * h * h
        inv_h = 1.0 / h
        pairs = 0
        for c in nb.prange(gbounds.size - 1):
            lo, o, o_end = gbounds[c] * GROUP, goffsets[c], goffsets[c + 1]
            A0 = bufc[0, o:o_end]
            A1 = bufc[1, o:o_end]
            A2 = bufc[2, o:o_end]
            A3 = bufc[3, o:o_end]
            A0[:] = 0.0
            if full:
                A1[:] = 0.0
                A2[:] = 0.0
            if diffuse:
                A3[:] = 0.0
            acc_i = np.zeros((GROUP, 5))
            tally = np.zeros(2)              # the ghost pairs' P_nu and P_wall
            npair = 0
            power = 0.0
            for g in range(gbounds[c], gbounds[c + 1]):
                i0, k = group_span(g, n)
                acc_i[:] = 0.0
                for r in range(run_start[g], run_start[g + 1]):
                    ja, jb = runs[r, 0] - lo, runs[r, 1] - lo
                    npair += 2 * _group_against_run(
                        full, kid, diffuse, correction, Xa, Ya, Ua, Va, Pa, RHOa, GR0, GR1,
                        VOLa, KC, i0, k, runs[r, 0], runs[r, 1], A0[ja:jb], A1[ja:jb],
                        A2[ja:jb], A3[ja:jb], acc_i, r2_support, inv_h, sigma_h4, kvisc, eta2, morris)
                for q in range(k):
                    i = i0 + q
                    voli = VOLa[i]
                    A0[i - lo] += acc_i[q, 0]
                    if full:
                        A1[i - lo] += acc_i[q, 1]
                        A2[i - lo] += acc_i[q, 2]
                        power += voli * acc_i[q, 3]
                    if diffuse:
                        A3[i - lo] += acc_i[q, 4]
                    if has_ghosts[g] == 0:
                        continue
                    npair += _ghost_pairs(full, kid, diffuse, correction, i, n, n_wall, nbr_start,
                                          nbr, Xa, Ya, Ua, Va, Pa, RHOa, GR0, GR1, VOLa, KC, UVG,
                                          A0, A1, A2, A3, i - lo, tally, r2_support, inv_h,
                                          sigma_h4, pc)
            power_chunk[c, 0] = kvisc * (power + tally[0])
            power_chunk[c, 1] = tally[1]
            pairs += npair
        return pairs
    return accumulate


@nb.njit(cache=True, inline="always")
def _ghost_pairs(full, kid, diffuse, correction, i, n, n_wall, nbr_start, nbr, Xa, Ya, Ua, Va, Pa,
                 RHOa, GR0, GR1, VOLa, KC, UVG, A0, A1, A2, A3, ii, tally, r2_support, inv_h,
                 sigma_h4, pc):
    """Fluid particle i's ghost pairs, from its Verlet list: its sums into row ii of A0-A3, its
    viscous power alone and the wall's power added to tally (method.md §9.2; the periodic
    images [n, n_wall) are no wall, method.md §6.4; with pc.no_slip the viscous term takes the
    ghosts' velocities UVG, §6.5); returns the directed interactions. (The powers go to an
    array: numba's parallel reductions cannot see through an inlined loop that returns several
    sums. The viscous constants come in pc: a call of more than 30 arguments is compiled as
    one with *args, which numba cannot inline.)"""
    kvisc, eta2, morris, no_slip = pc.kvisc, pc.eta2, pc.morris, pc.no_slip
    xi, yi, ui, vi, pi_, rhoi, voli = Xa[i], Ya[i], Ua[i], Va[i], Pa[i], RHOa[i], VOLa[i]
    count = 0
    for kk in range(nbr_start[i], nbr_start[i + 1]):
        j = nbr[kk]
        # (no `continue`: numba's parallel reductions cannot follow it here)
        if j >= n and within_support(xi, yi, Xa[j], Ya[j], r2_support):
            uvj, vvj = ghost_velocity(UVG, j, no_slip)
            s, _, fx, fy, _, wx, wy, gix, giy, gjx, gjy, f, rx, ry, _ = partner_terms(
                kid, xi, yi, ui, vi, pi_, Xa[j], Ya[j], Ua[j], Va[j], Pa[j], True, r2_support,
                inv_h, sigma_h4, kvisc, eta2, morris, no_slip, uvj, vvj, correction,
                matrix_of(KC, i, correction), matrix_of(KC, j, correction))
            count += 1
            vj = VOLa[j]
            A0[ii] += s * vj
            if full:
                A1[ii] += fx * vj
                A2[ii] += fy * vj
                tally[0] += ghost_viscous_power(voli, vj, ui, vi, wx, wy)
                if j >= n_wall:
                    tally[1] += voli * vj * wall_work(pi_, Pa[j], ui, vi, Ua[j], Va[j], gix, giy,
                                                      gjx, gjy)
            if diffuse:
                A3[ii] += (diffusion(rhoi, RHOa[j], rx, ry, GR0[i] + GR0[j], GR1[i] + GR1[j])
                           * f * vj)
    return count


def _finish_source(full, diffuse):
    """The finishing pass of one variant: the chunks' columns summed per particle, the
    derivatives formed; returns P_diff (docs/method.md §9.2)."""
    def finish(F, n, pc, gbounds, goffsets, bufc, drho, du, dv):
        g, delta_h_c0 = pc.g, pc.delta * pc.h * pc.c0
        RHOa = F[RHO]
        Pa = F[P]
        VOLa = F[VOL]
        nchunk = gbounds.size - 1
        p_diff = 0.0
        for i in nb.prange(n):
            s0 = s1 = s2 = s3 = 0.0
            for c in range(nchunk):
                k = slice_row(gbounds[c] * GROUP, goffsets[c], goffsets[c + 1], i)
                if k >= 0:
                    s0 += bufc[0, k]
                    if full:
                        s1 += bufc[1, k]
                        s2 += bufc[2, k]
                    if diffuse:
                        s3 += bufc[3, k]
            rhoi = RHOa[i]
            if diffuse:
                drho[i] = rhoi * s0 - delta_h_c0 * s3
                p_diff += diffusion_power(VOLa[i], Pa[i], rhoi, delta_h_c0, s3)
            else:
                drho[i] = rhoi * s0
            if full:
                inv_rho = 1.0 / rhoi
                du[i] = s1 * inv_rho
                dv[i] = s2 * inv_rho - g
        return p_diff
    return finish


_COMPILED = {}


# the kernels written out in their own compiled traversal (sphcli.solver.kernel_gradient):
# Wendland C2 (vectorised) and the Gaussian form (the renormalised Gaussian and the Gaussian
# share their gradient's form, and differ only in sigma); the others take the traversal that
# reads the kernel's id at run time
WRITTEN_OUT = {"wc2": WENDLAND_C2, "gaussian": RENORMALIZED_GAUSSIAN}
# the gradient correction's part of a variant's name, by its id (sphcli.solver.constants)
_CORRECTION_NAMES = [name if i else "standard" for name, i in CORRECTIONS.items()]


def kernel_form(kid: int) -> str:
    """The kernel's part of a variant's name: wc2, gaussian (both Gaussian kernels) or
    anykernel."""
    return "gaussian" if kid == GAUSSIAN else next(
        (k for k, v in WRITTEN_OUT.items() if v == kid), "anykernel")


def variant_name(full: bool, kid: int, diffuse: bool, correction: int = 0) -> str:
    return "_".join(("rhs" if full else "continuity", kernel_form(kid),
                     "diffusion" if diffuse else "plain", _CORRECTION_NAMES[correction]))


def _compiled(stage: str, name: str):
    """The compiled pass `stage` ("accumulate" | "finish") of the variant `name`, compiled once
    per process. The accumulation is compiled inside `tail_folded` (every signature: the option
    is per process), and by a child process into numba's cache, so that every process runs the
    same (cached) copy: the copy a process compiles itself sums in another order
    (sphcli.solver.cached_compile)."""
    key = f"{stage}_{name}"
    if key not in _COMPILED:
        pass_, kernel, diffusion_on, gradient = name.split("_")
        full, diffuse = pass_ == "rhs", diffusion_on == "diffusion"
        if stage == "accumulate":
            py = _accumulate_source(full, WRITTEN_OUT.get(kernel, -1), diffuse,
                                    _CORRECTION_NAMES.index(gradient))
        else:
            py = _finish_source(full, diffuse)
        py.__name__ = py.__qualname__ = key
        compiled = nb.njit(cache=True, parallel=True,
                           fastmath=FASTMATH if stage == "accumulate" else False)(py)
        if stage == "accumulate":
            compiled = compile_in_child(compiled, tail_folded)
        _COMPILED[key] = compiled
    return _COMPILED[key]


def __getattr__(key: str):
    """A variant's compiled pass by its name (how the compiling child finds it)."""
    stage, _, name = key.partition("_")
    if stage in ("accumulate", "finish") and name:
        return _compiled(stage, name)
    raise AttributeError(key)


def traverse(name, F, GR, KC, UVG, n, n_wall, nbr_start, nbr, pc, drho, du, dv, gbounds,
             goffsets, run_start, runs, has_ghosts, bufc, power_chunk):
    """One pass of the variant `name` (`variant_name`): fill drho (and du, dv for the full
    right-hand side); return (directed interactions within 2h, P_nu, P_wall, P_diff). Ghosts
    from n_wall on are walls' images, [n, n_wall) periodic images (no wall work); UVG the
    ghosts' velocities in the viscous term with no-slip ghosts."""
    pairs = _compiled("accumulate", name)(F, GR, KC, UVG, n, n_wall, nbr_start, nbr, pc,
                                          gbounds, goffsets, run_start, runs, has_ghosts, bufc,
                                          power_chunk)
    p_diff = _compiled("finish", name)(F, n, pc, gbounds, goffsets, bufc, drho, du, dv)
    return pairs, float(power_chunk[:, 0].sum()), float(power_chunk[:, 1].sum()), float(p_diff)
