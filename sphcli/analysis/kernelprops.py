"""Kernel property table and Fourier spectra (docs/method.md §4, paper figures 1 and 2)."""
from __future__ import annotations

import math

import numpy as np

from ..kernels import KERNELS, Kernel

# The two neighbour ratios of the paper: h = 2 dx and h = 4.5 dx (dx/h = 0.5 and 2/9 = 0.222)
PAPER_DX_H = (0.5, 2.0 / 9.0)


def lattice_neighbours(dx_h: float) -> int:
    """Lattice points j != i with q_ij < 2 on a Cartesian lattice of spacing dx (method.md §1)."""
    R = 2.0 / dx_h            # support radius in lattice spacings
    m = int(math.ceil(R)) + 1
    i = np.arange(-m, m + 1)
    I, J = np.meshgrid(i, i)
    d = np.sqrt((I * I + J * J).astype(float))
    return int(np.count_nonzero((d > 0) & (d < R * (1.0 - 1e-12))))


def spectrum(name: str, k_n) -> np.ndarray:
    """W^(k_n) = 2 pi int_0^2 w(q) J0(2 pi k_n q) q dq, normalised W^(0) = 1 (method.md §4.4)."""
    return Kernel(name).fourier(np.atleast_1d(np.asarray(k_n, dtype=float)))


def first_sign_change(name: str, k_max: float = 3.0, dk: float = 0.01) -> float:
    """Smallest k_n where the kernel's Fourier transform changes sign (nan if none up to k_max)."""
    from scipy.optimize import brentq

    ks = np.arange(dk, k_max + 0.5 * dk, dk)
    f = spectrum(name, ks)
    idx = np.nonzero(np.sign(f[1:]) != np.sign(f[:-1]))[0]
    if idx.size == 0:
        return float("nan")
    i = idx[0]
    return float(brentq(lambda k: float(spectrum(name, k)[0]), ks[i], ks[i + 1], xtol=1e-10))


def spectra_crossover(a: str = "wendland_c2", b: str = "renormalized_gaussian",
                      bracket=(0.9, 1.4)) -> float:
    """k_n where |W^_b| falls below W^_a (method.md §4.4; 1.083 for WC2 vs RGK)."""
    from scipy.optimize import brentq

    def gap(k):
        return float(abs(spectrum(b, k)[0]) - abs(spectrum(a, k)[0]))

    lo, hi = bracket
    if gap(lo) * gap(hi) > 0:
        return float("nan")
    return float(brentq(gap, lo, hi, xtol=1e-10))


def kernel_properties(name: str) -> dict:
    """One row of `sphwave kernels`: normalisation, W(0) h^2, W'' zero, second moment,
    lattice neighbours at dx/h = 0.5 and 0.222, first sign change of the spectrum (method.md §4)."""
    k = Kernel(name)
    info = KERNELS[name]
    return dict(
        name=name, label=info.label, reference=info.reference,
        sigma=k.sigma,                                     # W = sigma/h^2 w(q)
        normalisation=k.normalisation(),                   # int W dA (should be 1)
        W0=float(k.sigma * k.w(0.0)),                      # W(0) h^2
        d2w_zero=k.second_derivative_zero(),               # W'' < 0 below this q
        second_moment=k.second_moment(),                   # int q^2 W dA, h^2 units
        neighbours_0_5=lattice_neighbours(PAPER_DX_H[0]),
        neighbours_0_222=lattice_neighbours(PAPER_DX_H[1]),
        spectrum_k1=float(spectrum(name, 1.0)[0]),         # W^(k_n = 1)
        spectrum_sign_change=first_sign_change(name),
    )


def kernel_table(names=None) -> dict:
    """Rows for the given kernels (default all) and the WC2/RGK spectra crossover."""
    names = list(KERNELS) if names is None else list(names)
    rows = [kernel_properties(n) for n in names]
    return dict(kernels=rows, crossover_wc2_rgk=spectra_crossover())
