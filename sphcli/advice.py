"""Warnings about scheme settings that the literature calls unstable or that this project has not
tested (docs/method.md §5); each is one line, printed before a run starts."""
from __future__ import annotations

TESTED_DX_H_SHIFTING = 0.5      # Sun et al. (2017) set the free-surface thresholds for h = 2 dx
DELTA_RANGE = (0.01, 0.2)       # Antuono et al. (2010) recommend delta = 0.1
SMALLEST_TESTED_ETA2 = 1e-4     # eta^2 / h^2 measured in tests/test_operators.py
# largest CFL stable at every point of the README's stability map (benchmarks/stability.py):
# RK4 blew up from 2.4 (RGK, Re 500; WC2, Re 5000), KDK from 1.4 (RGK, Re 100, H/dx 20)
STABLE_CFL = {"rk4": 2.0, "kdk": 1.2}


def scheme_warnings(case) -> list[str]:
    """One line per setting outside what the references and this project's tests cover."""
    d = case.discretization
    out = []
    diffusion = case.diffusion_delta > 0.0
    if diffusion and case.diffusion_form == "molteni":
        out.append("density_diffusion form molteni diffuses the hydrostatic stratification and "
                   "injects energy (+27 % of E_m(0) over 3 T at Re 500, H/dx 50; docs/method.md "
                   "§5.2); form antuono does not")
    if diffusion and not DELTA_RANGE[0] <= case.diffusion_delta <= DELTA_RANGE[1]:
        out.append(f"density_diffusion delta {case.diffusion_delta:g} is outside the tested "
                   f"{DELTA_RANGE[0]:g}-{DELTA_RANGE[1]:g} (Antuono et al. 2010 use 0.1)")
    if d.shifting.form != "none":
        if abs(d.dx_h - TESTED_DX_H_SHIFTING) > 1e-9:
            out.append(f"particle shifting at dx/h {d.dx_h:g} is untested: its free-surface "
                       f"thresholds (lambda 0.4 / 0.75, docs/method.md §5.4) are set for dx/h 0.5")
        if diffusion and case.diffusion_form == "molteni":
            out.append("particle shifting with the molteni diffusion is untested; delta+-SPH "
                       "uses the antuono form")
        if not d.shifting.correct:
            out.append("particle shifting without the first-order correction moves particles "
                       "through the hydrostatic density field without updating it")
    t = case.time
    if t.cfl > STABLE_CFL[t.integrator]:
        out.append(f"time.cfl {t.cfl:g} with the {t.integrator} integrator is beyond the largest "
                   f"step stable everywhere in the README's stability map "
                   f"({STABLE_CFL[t.integrator]:g}); the run may blow up")
    if d.viscous_eta2 < SMALLEST_TESTED_ETA2:
        out.append(f"viscous_eta2 {d.viscous_eta2:g} is below the smallest tested "
                   f"{SMALLEST_TESTED_ETA2:g}: close pairs may make the viscous term stiff")
    return out
