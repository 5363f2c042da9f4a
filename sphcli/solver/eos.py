"""Equations of state and the compressible internal energy (docs/method.md §2.2, §9.1)."""
import math

import numba as nb
import numpy as np

from .constants import EOS_TAIT


@nb.njit(cache=True, inline="always")
def pressure(rho, rho0, c0, eos, gamma):
    """Linear p = c0^2 (rho - rho0); Tait p = rho0 c0^2/gamma [(rho/rho0)^gamma - 1]."""
    if eos == EOS_TAIT:
        return rho0 * c0 * c0 / gamma * ((rho / rho0) ** gamma - 1.0)
    return c0 * c0 * (rho - rho0)


@nb.njit(cache=True, inline="always")
def density(p, rho0, c0, eos, gamma):
    """Inverse of `pressure`."""
    if eos == EOS_TAIT:
        return rho0 * (1.0 + gamma * p / (rho0 * c0 * c0)) ** (1.0 / gamma)
    return rho0 + p / (c0 * c0)


@nb.njit(cache=True, inline="always")
def sound_speed_squared(rho, rho0, c0, eos, gamma):
    """dp/drho: linear c0^2; Tait c0^2 (rho/rho0)^(gamma-1)."""
    if eos == EOS_TAIT:
        return c0 * c0 * (rho / rho0) ** (gamma - 1.0)
    return c0 * c0


@nb.njit(cache=True, inline="always")
def enthalpy(rho, rho0, c0, eos, gamma):
    """Barotropic enthalpy w(rho) = int_rho0^rho dp/s (docs/method.md §2.2): hydrostatic
    balance dp/dy = -rho g is w(rho(y)) = -g y. Linear: c0^2 ln(rho/rho0);
    Tait: c0^2/(gamma - 1) [(rho/rho0)^(gamma-1) - 1]."""
    if eos == EOS_TAIT:
        return c0 * c0 / (gamma - 1.0) * ((rho / rho0) ** (gamma - 1.0) - 1.0)
    return c0 * c0 * math.log(rho / rho0)


@nb.njit(cache=True, inline="always")
def density_of_enthalpy(w, rho0, c0, eos, gamma):
    """Inverse of `enthalpy`: linear rho0 exp(w/c0^2); Tait rho0 [1 + (gamma-1) w/c0^2]^(1/(gamma-1))."""
    if eos == EOS_TAIT:
        return rho0 * (1.0 + (gamma - 1.0) * w / (c0 * c0)) ** (1.0 / (gamma - 1.0))
    return rho0 * math.exp(w / (c0 * c0))


@nb.njit(cache=True)
def hydrostatic_density(y, rho0, c0, g, eos, gamma):
    """Density of the compressible hydrostatic column, surface y = 0 (docs/method.md §2.2):
    w(rho) = -g y, i.e. rho0 exp(-g y/c0^2) for the linear EOS."""
    out = np.empty(y.size)
    for i in range(y.size):
        out[i] = density_of_enthalpy(-g * y[i], rho0, c0, eos, gamma)
    return out


@nb.njit(cache=True, inline="always")
def internal_energy(rho, rho0, c0, eos, gamma):
    """Specific energy e(rho) = int_rho0^rho p/s^2 ds (method.md §9.1); linear: c0^2 [ln(rho/rho0) + rho0/rho - 1]."""
    if eos == EOS_TAIT:
        b = rho0 * c0 * c0 / gamma
        return b * ((rho ** (gamma - 1.0) - rho0 ** (gamma - 1.0)) / ((gamma - 1.0) * rho0 ** gamma)
                    + 1.0 / rho - 1.0 / rho0)
    return c0 * c0 * (math.log(rho / rho0) + rho0 / rho - 1.0)


@nb.njit(cache=True, parallel=True)
def update_pressure_and_volume(n, RHO, P, VOL, m, rho0, c0, eos, gamma):
    """p_i = p(rho_i) and V_i = m_i/rho_i for the n fluid particles (no temporaries)."""
    for i in nb.prange(n):
        P[i] = pressure(RHO[i], rho0, c0, eos, gamma)
        VOL[i] = m[i] / RHO[i]


@nb.njit(cache=True)
def pressure_of_density(rho, rho0, c0, eos, gamma):
    """`pressure` over an array of densities."""
    out = np.empty(rho.size)
    for i in range(rho.size):
        out[i] = pressure(rho[i], rho0, c0, eos, gamma)
    return out
