"""SPH kernels in 2D with support radius 2h (docs/method.md §4).

Every kernel is written as W(r, h) = sigma / h**2 * w(q), q = r / h, 0 <= q < 2.
The solver needs the gradient factor G(q) = (dw/dq) / q, so that
grad_i W_ij = sigma / h**4 * G(q) * r_ij  (r_ij = r_i - r_j).

The scalar functions take an integer kernel id so that one numba loop serves every
kernel; `KERNELS` maps names to ids and normalisations.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np

# Renormalised Gaussian (Molteni & Colagrossi 2009 reformulated on radius 2h), method.md §4.2
RGK_ALPHA2 = 2.25  # alpha = 3/2
RGK_TAIL = math.exp(-4.0 * RGK_ALPHA2)  # exp(-9)

WENDLAND_C2, RENORMALIZED_GAUSSIAN, CUBIC_SPLINE, QUINTIC_SPLINE = 0, 1, 2, 3
WENDLAND_C4, WENDLAND_C6, GAUSSIAN = 4, 5, 6


@dataclass(frozen=True)
class KernelInfo:
    name: str
    kid: int
    sigma: float  # 2D normalisation: W = sigma / h^2 * w(q)
    label: str
    reference: str


KERNELS: dict[str, KernelInfo] = {
    k.name: k
    for k in (
        KernelInfo("wendland_c2", WENDLAND_C2, 7.0 / (4.0 * math.pi), "WC2",
                   "Wendland 1995 C2; docs/method.md §4.1 (PySPH WendlandQuintic)"),
        KernelInfo("renormalized_gaussian", RENORMALIZED_GAUSSIAN,
                   RGK_ALPHA2 / (math.pi * (1.0 - (1.0 + 4.0 * RGK_ALPHA2) * RGK_TAIL)), "RGK",
                   "Molteni & Colagrossi 2009; docs/method.md §4.2"),
        KernelInfo("cubic_spline", CUBIC_SPLINE, 10.0 / (7.0 * math.pi), "M4",
                   "Monaghan & Lattanzio 1985 cubic B-spline"),
        # Morris 1996 quintic spline, support 3h', evaluated at h' = 2h/3 so that the support is 2h
        KernelInfo("quintic_spline", QUINTIC_SPLINE, 7.0 / (478.0 * math.pi) * 2.25, "M6",
                   "Morris 1996 quintic spline, rescaled to support 2h"),
        KernelInfo("wendland_c4", WENDLAND_C4, 9.0 / (4.0 * math.pi), "WC4",
                   "Wendland 1995 C4 (Dehnen & Aly 2012)"),
        KernelInfo("wendland_c6", WENDLAND_C6, 78.0 / (28.0 * math.pi), "WC6",
                   "Wendland 1995 C6 (Dehnen & Aly 2012)"),
        KernelInfo("gaussian", GAUSSIAN, RGK_ALPHA2 / (math.pi * (1.0 - RGK_TAIL)), "G",
                   "Gaussian exp(-2.25 q^2) truncated at q = 2, renormalised"),
    )
}


def kernel_info(name: str) -> KernelInfo:
    """Look a kernel up by name (ValueError naming the valid ones otherwise)."""
    try:
        return KERNELS[name]
    except KeyError:
        raise ValueError(f"unknown kernel {name!r}; choose one of {', '.join(KERNELS)}") from None


@nb.njit(cache=True, inline="always")
def _quintic(s):
    """Morris quintic spline and its first two derivatives in s = r/h' (support s < 3)."""
    w = d1 = d2 = 0.0
    if s < 3.0:
        a = 3.0 - s
        w += a ** 5
        d1 -= 5.0 * a ** 4
        d2 += 20.0 * a ** 3
    if s < 2.0:
        a = 2.0 - s
        w -= 6.0 * a ** 5
        d1 += 30.0 * a ** 4
        d2 -= 120.0 * a ** 3
    if s < 1.0:
        a = 1.0 - s
        w += 15.0 * a ** 5
        d1 -= 75.0 * a ** 4
        d2 += 300.0 * a ** 3
    return w, d1, d2


@nb.njit(cache=True)
def w_q(kid, q):
    """Dimensionless kernel shape w(q); W = sigma/h^2 w(q)."""
    if q >= 2.0:
        return 0.0
    a = 1.0 - 0.5 * q
    if kid == WENDLAND_C2:
        return a ** 4 * (1.0 + 2.0 * q)
    if kid == RENORMALIZED_GAUSSIAN:
        return math.exp(-RGK_ALPHA2 * q * q) - RGK_TAIL
    if kid == GAUSSIAN:
        return math.exp(-RGK_ALPHA2 * q * q)
    if kid == CUBIC_SPLINE:
        if q < 1.0:
            return 1.0 - 1.5 * q * q + 0.75 * q ** 3
        return 0.25 * (2.0 - q) ** 3
    if kid == QUINTIC_SPLINE:
        return _quintic(1.5 * q)[0]
    if kid == WENDLAND_C4:
        return a ** 6 * (35.0 / 12.0 * q * q + 3.0 * q + 1.0)
    # WENDLAND_C6
    return a ** 8 * (4.0 * q ** 3 + 6.25 * q * q + 4.0 * q + 1.0)


@nb.njit(cache=True)
def dw_q(kid, q):
    """First derivative dw/dq."""
    if q >= 2.0:
        return 0.0
    a = 1.0 - 0.5 * q
    if kid == WENDLAND_C2:
        return -5.0 * q * a ** 3
    if kid == RENORMALIZED_GAUSSIAN or kid == GAUSSIAN:
        return -2.0 * RGK_ALPHA2 * q * math.exp(-RGK_ALPHA2 * q * q)
    if kid == CUBIC_SPLINE:
        if q < 1.0:
            return -3.0 * q + 2.25 * q * q
        return -0.75 * (2.0 - q) ** 2
    if kid == QUINTIC_SPLINE:
        return 1.5 * _quintic(1.5 * q)[1]
    if kid == WENDLAND_C4:
        return -(14.0 / 3.0) * q * (1.0 + 2.5 * q) * a ** 5
    return -5.5 * q * (1.0 + 3.5 * q + 4.0 * q * q) * a ** 7


@nb.njit(cache=True)
def d2w_q(kid, q):
    """Second derivative d2w/dq2."""
    if q >= 2.0:
        return 0.0
    a = 1.0 - 0.5 * q
    if kid == WENDLAND_C2:
        return -5.0 * a * a * (1.0 - 2.0 * q)
    if kid == RENORMALIZED_GAUSSIAN or kid == GAUSSIAN:
        return 2.0 * RGK_ALPHA2 * (2.0 * RGK_ALPHA2 * q * q - 1.0) * math.exp(-RGK_ALPHA2 * q * q)
    if kid == CUBIC_SPLINE:
        if q < 1.0:
            return -3.0 + 4.5 * q
        return 1.5 * (2.0 - q)
    if kid == QUINTIC_SPLINE:
        return 2.25 * _quintic(1.5 * q)[2]
    if kid == WENDLAND_C4:
        return -(14.0 / 3.0) * a ** 4 * (1.0 + 2.0 * q - 8.75 * q * q)
    return -5.5 * a ** 6 * (1.0 + 3.0 * q - 3.75 * q * q - 20.0 * q ** 3)


@nb.njit(cache=True, inline="always")
def grad_factor(kid, q):
    """G(q) = (dw/dq)/q, finite at q = 0, so that grad_i W_ij = sigma/h^4 G(q) r_ij."""
    if q >= 2.0:
        return 0.0
    if kid == WENDLAND_C2:
        a = 1.0 - 0.5 * q
        return -5.0 * a * a * a
    if kid == RENORMALIZED_GAUSSIAN or kid == GAUSSIAN:
        return -2.0 * RGK_ALPHA2 * math.exp(-RGK_ALPHA2 * q * q)
    if kid == CUBIC_SPLINE and q < 1.0:
        return -3.0 + 2.25 * q
    if q < 1e-12:
        return 0.0
    return dw_q(kid, q) / q


@nb.njit(cache=True)
def _map(fn_id, kid, q):
    out = np.empty(q.size)
    flat = q.ravel()
    for i in range(flat.size):
        if fn_id == 0:
            out[i] = w_q(kid, flat[i])
        elif fn_id == 1:
            out[i] = dw_q(kid, flat[i])
        elif fn_id == 2:
            out[i] = d2w_q(kid, flat[i])
        else:
            out[i] = grad_factor(kid, flat[i])
    return out


class Kernel:
    """Vectorised (numpy) access to one kernel, for analysis and tests."""

    def __init__(self, name: str):
        self.info = kernel_info(name)
        self.name, self.kid, self.sigma = name, self.info.kid, self.info.sigma

    def _apply(self, fn_id, q):
        q = np.asarray(q, dtype=np.float64)
        return _map(fn_id, self.kid, np.ascontiguousarray(q)).reshape(q.shape)

    def w(self, q):
        """w(q), dimensionless."""
        return self._apply(0, q)

    def dw(self, q):
        return self._apply(1, q)

    def d2w(self, q):
        return self._apply(2, q)

    def grad_factor(self, q):
        return self._apply(3, q)

    def W(self, r, h):
        """W(r, h) = sigma/h^2 w(r/h)."""
        return self.sigma / h ** 2 * self.w(np.asarray(r) / h)

    def dWdr(self, r, h):
        return self.sigma / h ** 3 * self.dw(np.asarray(r) / h)

    def d2Wdr2(self, r, h):
        return self.sigma / h ** 4 * self.d2w(np.asarray(r) / h)

    def normalisation(self) -> float:
        """2 pi int_0^2 W q dq (should be 1)."""
        from scipy.integrate import quad

        return 2.0 * math.pi * self.sigma * quad(lambda q: float(self.w(q)) * q, 0.0, 2.0,
                                                 limit=200)[0]

    def second_moment(self) -> float:
        """int q^2 W dA in h^2 units (method.md §4: 5/9 for WC2, 0.4422 for RGK)."""
        from scipy.integrate import quad

        return 2.0 * math.pi * self.sigma * quad(lambda q: float(self.w(q)) * q ** 3, 0.0, 2.0,
                                                 limit=200)[0]

    def second_derivative_zero(self) -> float:
        """Smallest q > 0 where w''(q) changes sign (tensile-instability boundary, method.md §4.1,
        §4.2)."""
        from scipy.optimize import brentq

        qs = np.linspace(1e-6, 1.999, 4000)
        d2 = self.d2w(qs)
        idx = np.nonzero(np.sign(d2[1:]) != np.sign(d2[:-1]))[0]
        if idx.size == 0:
            return float("nan")
        i = idx[0]
        return brentq(lambda q: float(self.d2w(q)), qs[i], qs[i + 1], xtol=1e-13)

    def fourier(self, k_n) -> np.ndarray:
        """Hankel transform W^(kappa) = 2 pi int_0^2 w(q) J0(kappa h q) q dq, k_n = kappa h/(2 pi)
        (method.md §4.4)."""
        from scipy.integrate import quad
        from scipy.special import j0

        out = []
        for kn in np.atleast_1d(k_n):
            kappa = 2.0 * math.pi * float(kn)
            val = quad(lambda q: float(self.w(q)) * j0(kappa * q) * q, 0.0, 2.0, limit=400)[0]
            out.append(2.0 * math.pi * self.sigma * val)
        return np.array(out)
