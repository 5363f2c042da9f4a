"""A still tank is in discrete equilibrium and stays still; the bottom wall repels
(docs/method.md §2.2, §6.3). WC2 and RGK at dx/h = 0.5 and 0.222."""
import numpy as np
import pytest

from sphcli.case import load_case
from sphcli.kernels import grad_factor, kernel_info
from sphcli.solver.equilibrium import hydrostatic_residual, still_tank_drift, wall_force
from sphcli.solver.fields import SUPPORT_Q2

KERNELS = ["wendland_c2", "renormalized_gaussian"]
DX_H = [0.5, 0.222]


def make_case(kernel, dx_h, H_dx=30, **over):
    sets = [f"discretization.kernel={kernel}", f"discretization.H_dx={H_dx}",
            f"discretization.dx_h={dx_h}"] + [f"{k.replace('__', '.')}={v}" for k, v in over.items()]
    return load_case("cases/standing_wave.yaml", sets)


def lattice_moment(kernel, dx_h):
    """M_yy = -sum_j dy_j^2 sigma G(q_j) dx^2 / h^4 over the lattice offsets in the support:
    a linear pressure field's discrete gradient is M_yy times the exact one."""
    info = kernel_info(kernel)
    n = int(2.0 / dx_h) + 2
    i, j = np.meshgrid(np.arange(-n, n + 1), np.arange(-n, n + 1))
    q2 = (i * i + j * j) * dx_h ** 2
    sel = (q2 < SUPPORT_Q2) & (q2 > 0)
    G = np.array([grad_factor(info.kid, float(np.sqrt(v))) for v in q2[sel]])
    return float(-(((j[sel] * dx_h) ** 2) * info.sigma * G).sum() * dx_h ** 2)


@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("dx_h", DX_H)
def test_still_tank_starts_in_equilibrium_and_the_wall_adds_no_imbalance(kernel, dx_h):
    """Measured (H/dx 30, units of g): below the top 2h, max |a_y| = 8.0e-4 (WC2) and 1.06e-3
    (RGK) at dx/h 0.5, 5e-6 and 1.0e-4 at 0.222 (before the corrected ghosts and initial
    density: 2.4e-2 to 2.9e-2, all at the bottom row). What is left is the kernel's lattice
    moment, a_y/g = M_yy - 1, the same at every depth, the bottom row included. The top 2h
    (truncated support) is 0.12-0.34 g and is not tested here."""
    case = make_case(kernel, dx_h)
    r = hydrostatic_residual(case)
    limit = 1.1e-3 if dx_h == 0.5 else 2e-3      # RGK at 0.5: its lattice moment is 1.06e-3
    assert r["bulk"] < limit
    assert abs(r["bottom_row"] - r["mid_depth"]) < 1e-4      # the wall adds nothing
    assert r["mid_depth"] == pytest.approx(lattice_moment(kernel, dx_h) - 1.0, abs=2e-5)


@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("dx_h", DX_H)
def test_still_tank_stays_still_for_one_period(kernel, dx_h):
    """Measured (H/dx 20, Re 5000, 1 T): bottom-row mean displacement |dy| <= 8.4e-3 dx (RGK,
    0.222; the others <= 6e-4 dx); max |u| over all particles 0.7e-3..5.9e-3 sqrt(gH), set by
    the surface layer settling (the wave's own speed is 0.089 sqrt(gH))."""
    dy_bottom, umax = still_tank_drift(make_case(kernel, dx_h, H_dx=20, physics__Re=5000))
    assert dy_bottom < 0.02 and umax < 0.02


@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("dx_h", DX_H)
def test_the_bottom_wall_pushes_a_displaced_row_back(kernel, dx_h):
    """Bottom row moved 0.1, 0.2, 0.4 dx towards the wall, densities frozen: the net force on
    it points back into the fluid. Measured (H/dx 30, units of the row's weight): 1.4-3.4 at
    dx/h 0.5, 0.016-0.058 at 0.222 (docs/validation.md §1)."""
    f = wall_force(make_case(kernel, dx_h))
    floor = 0.5 if dx_h == 0.5 else 0.008
    assert all(v > floor for v in f.values()), f


def test_run_warns_in_one_line_when_the_wall_is_not_repulsive(tmp_path):
    """Cubic spline at dx/h 0.18: the bottom row moved 0.4 dx towards the wall is pulled on
    (measured -6.3e-4 of its weight); WC2 at the same dx/h is repulsive and gets no warning."""
    from typer.testing import CliRunner

    from sphcli.cli import app

    runner = CliRunner()
    common = ["--set", "discretization.H_dx=16", "--set", "time.periods=0.01", "--quiet"]
    res = runner.invoke(app, ["run", "cases/smoke.yaml", "--out", str(tmp_path / "a"),
                              "--set", "discretization.kernel=cubic_spline",
                              "--set", "discretization.dx_h=0.18", *common])
    assert res.exit_code == 0, res.output
    lines = [l for l in res.output.splitlines() if "not repulsive" in l]
    assert len(lines) == 1 and lines[0].startswith("warning:"), res.output
    assert "cubic_spline" in lines[0] and "0.4 dx" in lines[0] and "-0.000" in lines[0]
    res = runner.invoke(app, ["run", "cases/smoke.yaml", "--out", str(tmp_path / "b"),
                              "--set", "discretization.dx_h=0.18", *common])
    assert res.exit_code == 0 and "not repulsive" not in res.output, res.output
    # the walls' push (docs/method.md §6.6) makes the same case's wall repulsive
    res = runner.invoke(app, ["run", "cases/smoke.yaml", "--out", str(tmp_path / "c"),
                              "--set", "discretization.kernel=cubic_spline",
                              "--set", "discretization.dx_h=0.18",
                              "--set", "discretization.wall_repulsion=0.02", *common])
    assert res.exit_code == 0 and "not repulsive" not in res.output, res.output


@pytest.mark.parametrize("dx_h", DX_H)
@pytest.mark.parametrize("correction", ["rkgc", "ccsph"])
def test_gradient_correction_removes_the_lattice_moment_at_depth(dx_h, correction):
    """Both gradient corrections are first-order consistent where the correction matrices do
    not vary (docs/method.md §5.6, §5.7): at mid-depth and at the bottom row a_y/g falls from
    M_yy - 1 (8.0e-4 at dx/h 0.5) to 6e-8 (0.5) and 3e-7 (0.222, bottom row; mid-depth 9e-5
    RKGC, 7e-5 CCSPH), measured at H/dx 30. The top rows, whose support the surface cuts, are
    not corrected: there the residual is the plain scheme's (RKGC 0.156 g and 0.336 g, CCSPH
    0.150 and 0.332; plain 0.160 and 0.337); in the band below, where the blend varies, the
    residue leaves up to 0.030 g (RKGC, 0.5), 0.029 g (0.222); CCSPH 0.023 and 0.022."""
    r = hydrostatic_residual(make_case("wendland_c2", dx_h,
                                       discretization__gradient_correction=correction))
    assert abs(r["bottom_row"]) < 1e-6
    assert abs(r["mid_depth"]) < (1e-6 if dx_h == 0.5 else 2e-4)
    assert r["surface"] < (0.17 if dx_h == 0.5 else 0.35)
    assert 1e-3 < r["bulk"] < 0.04                 # the blend band is not consistent
