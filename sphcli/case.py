"""Case schema (pydantic v2), dotted-key overrides and one-line errors (the YAML reading is
sphcli.yamlio's).

Every default of sphwave lives here, once (docs/method.md §1). A case file may leave out any
section or key; unknown keys, wrong types and out-of-range values end in a `CaseError` whose
message is one line naming the key path, the offending value and what is allowed.
"""

from __future__ import annotations

import difflib
import re
import math
from pathlib import Path
from typing import Any, Iterable, Literal, Optional

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from .yamlio import (DuplicateKeyError, InputError, parse_yaml, read_text_file, safe_load, show,
                     yaml_problem)

KERNEL_NAMES = ("wendland_c2", "renormalized_gaussian", "cubic_spline", "quintic_spline",
                "wendland_c4", "wendland_c6", "gaussian")

KernelName = Literal[KERNEL_NAMES]  # Literal of a tuple = Literal of its members

NAME_PATTERN = r"^[A-Za-z0-9_][A-Za-z0-9_.-]*$"
MAX_L_OVER_H = 1000.0  # longest tank allowed, in depths


class CaseError(InputError):
    """A user error in a case: the message is always a single printable line."""


class _Invalid(ValueError):
    """A cross-field check failure raised inside a model validator, carrying its key path."""

    def __init__(self, path: str, value: Any, reason: str):
        super().__init__(f"{path}: {show(value)} is not allowed; {reason}")
        self.path, self.value, self.reason = path, value, reason


class _Model(BaseModel):
    """Base for all case sections: strict types, no unknown keys, immutable."""

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)


def _finite(default: float, **bounds: Any) -> Any:
    """A finite float field with the given bounds."""
    return Field(default, allow_inf_nan=False, **bounds)


class Physics(_Model):
    """Physical inputs of the standing wave (SI units)."""

    Re: float = Field(500.0, gt=0)  # .inf = inviscid (nu = 0); NaN fails gt
    epsilon: float = _finite(0.1, ge=0, lt=0.5)
    H: float = _finite(1.0, gt=0)
    L: Optional[float] = _finite(None, gt=0)
    g: float = _finite(9.81, gt=0)
    rho0: float = _finite(1000.0, gt=0)
    c0_factor: float = _finite(10.0, gt=0)
    eos: Literal["linear", "tait"] = "linear"
    tait_gamma: float = _finite(7.0, gt=1)


class DensityDiffusion(_Model):
    """delta-SPH density diffusion (docs/method.md §5.2): `antuono`, the consistent form with
    renormalised density gradients (vanishes on the hydrostatic column), or `molteni`."""

    form: Literal["antuono", "molteni"] = "antuono"
    delta: float = _finite(0.1, ge=0, le=1)


class Shifting(_Model):
    """Particle shifting after every step (docs/method.md §5.4): `sun2017`, the delta+-SPH
    shifting of Sun et al. (2017) with its free-surface treatment, or `none`."""

    form: Literal["none", "sun2017"] = "none"
    R: float = _finite(0.2, ge=0, le=10)            # weight 1 + R (W_ij / W(dx))^n
    n: int = Field(4, ge=1, le=16)
    max_shift: float = _finite(0.1, gt=0, le=0.5)   # largest shift per step, in dx
    correct: bool = True                            # u, v, rho corrected to first order


class Discretization(_Model):
    """Kernel, lattice resolution and SPH terms."""

    kernel: KernelName = "wendland_c2"
    H_dx: int = Field(50, ge=8, le=2000)
    dx_h: float = _finite(0.5, gt=0, le=1)
    viscous_term: Literal["monaghan", "morris"] = "monaghan"
    viscous_eta2: float = _finite(0.01, gt=0, le=1)   # eta^2 / h^2 of the viscous term (§5.1)
    # delta = 0: off. A plain number: the Molteni-Colagrossi form with that delta (as it once was)
    density_diffusion: DensityDiffusion = DensityDiffusion(delta=0.0)
    ghost_hydrostatic: bool = True
    lateral: Literal["mirror", "periodic"] = "mirror"     # side walls, or period L (§6.4)
    ghost_velocity: Literal["free_slip", "no_slip"] = "free_slip"   # mirrors' u_G (§6.5)
    gradient_correction: Literal["none", "rkgc", "ccsph"] = "none"   # pressure, continuity (§5.6)
    wall_repulsion: float = _finite(0.0, ge=0, le=0.1)   # walls' push a0 dx/c0^2 (§6.6); 0 off
    shifting: Shifting = Field(default_factory=Shifting)

    @field_validator("density_diffusion", mode="before")
    @classmethod
    def _number_is_molteni(cls, v):
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            try:
                return {"form": "molteni", "delta": float(v)}
            except OverflowError:       # an integer too large for a float
                raise ValueError("is too large") from None
        return v


class TimeSettings(_Model):
    """Run length and time-step safety factor."""

    periods: float = _finite(3.0, gt=0, le=1000)
    # 1.5: the largest stable RK4 CFL is 2.0-2.4 over the stability map of docs/validation.md §3 (margin >= 1.33)
    cfl: float = _finite(1.5, gt=0, le=4)
    # rk4: classical Runge-Kutta, 4 evaluations a step; kdk: kick-drift-kick, 1 and a pass of
    # the continuity equation alone (docs/method.md §5.3)
    integrator: Literal["rk4", "kdk"] = "rk4"


class Output(_Model):
    """What is written, and how often."""

    energy_every: int = Field(10, ge=1, le=10**9)
    snapshot_every: float = _finite(0.5, gt=0)
    vtu: bool = False
    checkpoint_every_steps: int = Field(2000, ge=1, le=10**12)
    checkpoint_every_minutes: float = _finite(10.0, gt=0)
    # run.h5's energy series is rewritten at least this often between checkpoints, so that a
    # running run can be analysed (`sphwave analyze energy`) up to a minute behind
    energy_flush_seconds: float = _finite(60.0, gt=0)
    # with stdout not a terminal (a log file, nohup, a batch job), `sphwave run` prints one
    # progress line this often
    progress_every_seconds: float = _finite(60.0, gt=0)


class SolverSettings(_Model):
    """Neighbour search and threading."""

    # Verlet skin / h: 0.2 measured fastest with the memory target kept (benchmarks/throughput.py
    # --skin: 0.1 -> 2.99e6, 0.2 -> 3.09e6, 0.3 -> 3.15e6, 0.5 -> 2.98e6 evaluations/s, H/dx 100,
    # 1 thread; the list grows as (2 + skin)^2, ~12 bytes per particle from 0.1 to 0.2)
    neighbour_skin: float = _finite(0.2, ge=0, le=1)
    threads: int = Field(0, ge=0, le=4096)
    # the pair loop (sphcli.solver.pairs.loop; docs/method.md §5.5): "runs" (default), each pair
    # once over runs of consecutive indices, every kernel and option; "reference", each particle
    # over all its neighbours, the plainest form, for reading and for tests
    pair_loop: Literal["runs", "reference"] = "runs"

    @model_validator(mode="before")
    @classmethod
    def _earlier_key(cls, data):
        """Run files made before the pair loop had one form for every case store
        `pair_scheme` (auto | symmetric | runs | gather): read it as pair_loop, so that such runs
        resume and re-run (gather -> reference, the others -> runs)."""
        if isinstance(data, dict) and "pair_scheme" in data and "pair_loop" not in data:
            data = dict(data)
            data["pair_loop"] = "reference" if data.pop("pair_scheme") == "gather" else "runs"
        return data


class Case(_Model):
    """A validated standing-wave case with derived quantities as read-only properties."""

    name: str = Field("standing_wave", pattern=NAME_PATTERN, max_length=100)
    physics: Physics = Field(default_factory=Physics)
    discretization: Discretization = Field(default_factory=Discretization)
    time: TimeSettings = Field(default_factory=TimeSettings)
    output: Output = Field(default_factory=Output)
    solver: SolverSettings = Field(default_factory=SolverSettings)

    @model_validator(mode="after")
    def _check_geometry(self) -> "Case":
        """Check that the tank holds a whole number of lattice cells and derived values are finite."""
        p, L = self.physics, self.L
        if not math.isfinite(L) or L > MAX_L_OVER_H * p.H:
            raise _Invalid("physics.L", L, f"must be at most {MAX_L_OVER_H:g}*H")
        cells = L / self.dx
        if round(cells) < 1 or abs(cells - round(cells)) > 1e-9 * max(1.0, cells):
            raise _Invalid(
                "physics.L", L,
                f"L/dx = {cells:.12g} must be a whole number >= 1 (dx = H/H_dx = {self.dx:.12g})",
            )
        for what in ("c0", "omega", "period", "t_end", "nu"):
            value = getattr(self, what)
            if not math.isfinite(value) or value < 0 or (value == 0 and what != "nu"):
                raise _Invalid("physics", value, f"derived {what} must be finite and positive; check H, L, g, Re")
        return self

    @property
    def L(self) -> float:
        """Tank length; defaults to one wavelength, 2*H."""
        return self.physics.L if self.physics.L is not None else 2.0 * self.physics.H

    @property
    def dx(self) -> float:
        """Lattice spacing dx = H / H_dx."""
        return self.physics.H / self.discretization.H_dx

    @property
    def diffusion_delta(self) -> float:
        return float(self.discretization.density_diffusion.delta)

    @property
    def diffusion_form(self) -> str:
        return self.discretization.density_diffusion.form

    @property
    def h(self) -> float:
        """Smoothing length h = dx / (dx/h)."""
        return self.dx / self.discretization.dx_h

    @property
    def nx(self) -> int:
        """Fluid particles along the tank, round(L/dx)."""
        return round(self.L / self.dx)

    @property
    def ny(self) -> int:
        """Fluid particles over the depth, H_dx."""
        return self.discretization.H_dx

    @property
    def n_fluid(self) -> int:
        """Number of fluid particles nx*ny."""
        return self.nx * self.ny

    @property
    def nu(self) -> float:
        """Kinematic viscosity nu = H sqrt(gH) / Re (docs/method.md §1); 0 when Re is infinite."""
        p = self.physics
        return 0.0 if math.isinf(p.Re) else p.H * math.sqrt(p.g * p.H) / p.Re

    @property
    def c0(self) -> float:
        """Sound speed c0 = c0_factor sqrt(gH) (docs/method.md §1)."""
        p = self.physics
        return p.c0_factor * math.sqrt(p.g * p.H)

    @property
    def k(self) -> float:
        """Wave number k = 2 pi / L."""
        return 2.0 * math.pi / self.L

    @property
    def omega(self) -> float:
        """Angular frequency from the dispersion relation omega^2 = g k tanh(kH) (docs/method.md §1)."""
        p = self.physics
        return math.sqrt(p.g * self.k * math.tanh(self.k * p.H))

    @property
    def period(self) -> float:
        """Wave period T = 2 pi / omega."""
        return 2.0 * math.pi / self.omega

    @property
    def t_end(self) -> float:
        """End time, periods * T."""
        return self.time.periods * self.period


SECTIONS: dict[str, type[_Model]] = {"physics": Physics, "discretization": Discretization,
                                     "time": TimeSettings, "output": Output,
                                     "solver": SolverSettings}
TOP_KEYS = ("name", *SECTIONS)


# ---------------------------------------------------------------- formatting


def _show_key(key: Any) -> str:
    """A key as it appears in a dotted path: bare when simple, repr otherwise."""
    if isinstance(key, str) and key and all(ch.isalnum() or ch in "_-" for ch in key) and key.isascii():
        return key
    return show(key, limit=40)


def _path(keys: Iterable[Any]) -> str:
    """Join keys into a dotted path."""
    return ".".join(_show_key(k) for k in keys) or "case"


def _num(x: Any) -> str:
    """A bound in compact form (0.0 -> 0)."""
    return f"{x:g}" if isinstance(x, float) else str(x)


def format_allowed(choices: Iterable[str]) -> str:
    """'choose one of a, b, c' for a list of names."""
    return "choose one of " + ", ".join(choices)


def _unknown_key(section: Optional[str], key: Any) -> CaseError:
    """An 'unknown key' error with a close-match suggestion where there is one."""
    valid = list(TOP_KEYS if section is None else SECTIONS[section].model_fields)
    path = _path([key] if section is None else [section, key])
    if not isinstance(key, str):
        return CaseError(f"{path}: key {show(key)} is not allowed; keys must be strings ({', '.join(valid)})")
    lower = {v.lower(): v for v in valid}
    match = [lower[key.lower()]] if key.lower() in lower else difflib.get_close_matches(key, valid, n=1)
    if not match and section is None:  # a section key written at top level
        inner = [f"{s}.{k}" for s, m in SECTIONS.items() for k in m.model_fields if k.lower() == key.lower()]
        match = inner[:1]
    if match:
        return CaseError(f"{path}: unknown key; did you mean '{match[0]}'?")
    return CaseError(f"{path}: unknown key; allowed keys: {', '.join(valid)}")


_REASONS = {
    "float_type": "must be a number",
    "int_type": "must be an integer",
    "bool_type": "must be true or false",
    "string_type": "must be a string",
    "finite_number": "must be a finite number",
    "string_pattern_mismatch": "must use only letters, digits, '_', '.', '-' and not start with '.' or '-'",
    "string_too_long": "must be at most 100 characters",
    "model_type": "must be a mapping",
    "dict_type": "must be a mapping",
}
_BOUNDS = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<", "less_than_equal": "<="}
_NOUNS = {"kernel": "a kernel", "eos": "an equation of state", "viscous_term": "a viscous term"}


def _from_validation_error(exc: ValidationError) -> CaseError:
    """The first pydantic error as a one-line CaseError naming its full key path."""
    err = exc.errors()[0]
    loc, kind, value, ctx = err["loc"], err["type"], err.get("input"), err.get("ctx") or {}
    if isinstance(ctx.get("error"), _Invalid):
        return CaseError(str(ctx["error"]))
    if kind == "extra_forbidden" and len(loc) in (1, 2) and (len(loc) == 1 or loc[0] in SECTIONS):
        return _unknown_key(loc[0] if len(loc) == 2 else None, loc[-1])
    path = _path(loc)
    field = loc[-1] if loc else None
    if kind in _BOUNDS:
        bound = next(iter(ctx.values()))
        reason = f"must be {_BOUNDS[kind]} {_num(bound)}"
    elif kind == "literal_error":
        model = SECTIONS.get(loc[0]) if len(loc) == 2 else None
        names = model.model_fields[field].annotation.__args__ if model and field in model.model_fields else ()
        if field in _NOUNS and isinstance(value, str):
            return CaseError(f"{path}: {show(value)} is not {_NOUNS[field]}; {format_allowed(names)}")
        reason = format_allowed(names) if names else err["msg"]
    elif kind == "float_type" and isinstance(value, int) and not isinstance(value, bool):
        reason = "must be a number of ordinary size (below 1.8e308)"
    elif kind in ("float_type", "int_type") and isinstance(value, bool):
        reason = _REASONS[kind] + ", not a boolean"
    elif kind == "float_type" and isinstance(value, str) and value.strip().lower() in INFINITY_WORDS:
        reason = "must be a number; YAML writes infinity as .inf"
    else:
        reason = _REASONS.get(kind, err["msg"])
    return CaseError(f"{path}: {show(value)} is not allowed; {reason}")


# ---------------------------------------------------------------- building


def set_key(d: dict, dotted_key: str, value: Any) -> None:
    """Set d[section][key] = value in place for a dotted key such as 'physics.Re', or
    d[section][key][sub] for a key of a sub-section ('discretization.shifting.form'); unknown
    keys raise CaseError."""
    parts = dotted_key.split(".") if isinstance(dotted_key, str) else [dotted_key]
    top = parts[0]
    if top not in TOP_KEYS:
        raise _unknown_key(None, top)
    if len(parts) == 1:
        d[top] = value
        return
    if top not in SECTIONS or len(parts) > 3:
        raise CaseError(f"{_path(parts)}: unknown key; keys are 'name', 'section.key' (e.g. "
                        "physics.Re) or 'section.key.sub' (e.g. discretization.shifting.form)")
    if parts[1] not in SECTIONS[top].model_fields:
        raise _unknown_key(top, parts[1])
    section = d.get(top)
    if section is None:
        section = d[top] = {}
    elif not isinstance(section, dict):
        raise CaseError(f"{top}: {show(section)} is not allowed; must be a mapping")
    if len(parts) == 2:
        section[parts[1]] = value
        return
    sub_model = SECTIONS[top].model_fields[parts[1]].annotation
    if not (isinstance(sub_model, type) and issubclass(sub_model, BaseModel)):
        raise CaseError(f"{_path(parts)}: unknown key; {top}.{parts[1]} has no sub-keys")
    if parts[2] not in sub_model.model_fields:
        valid = list(sub_model.model_fields)
        match = difflib.get_close_matches(str(parts[2]), valid, n=1)
        hint = f"did you mean '{match[0]}'?" if match else "allowed keys: " + ", ".join(valid)
        raise CaseError(f"{_path(parts)}: unknown key; {hint}")
    sub = section.get(parts[1])
    if sub is None:
        sub = section[parts[1]] = {}
    elif not isinstance(sub, dict):
        raise CaseError(f"{top}.{parts[1]}: {show(sub)} is set as a value; write it as a "
                        f"mapping to set {parts[2]} on its own")
    sub[parts[2]] = value


def parse_override(text: Any) -> tuple[str, Any]:
    """Split 'section.key=value' and parse the value as YAML."""
    if not isinstance(text, str) or "=" not in text:
        raise CaseError(f"override {show(text)} is not allowed; write key=value, e.g. physics.Re=1000")
    key, raw = text.split("=", 1)
    key = key.strip()
    try:
        value = safe_load(raw)
    except DuplicateKeyError as exc:
        raise CaseError(f"override {show(text)}: {exc}") from None
    except Exception as exc:
        raise CaseError(f"override {show(text)}: value is not valid YAML ({yaml_problem(exc)})") from None
    if isinstance(value, str) and re.fullmatch(r"[+-]?(\d+\.?\d*|\.\d+)[eE][+-]?\d+", value.strip()):
        value = float(value)  # YAML 1.1 reads 1e-4 as a string; on the command line it is a number
    if isinstance(value, str) and value.strip().lower() in INFINITY_WORDS:
        value = float(value.strip().lower().replace("infinity", "inf"))   # Re=inf, as YAML's .inf
    return key, value


# how infinity is written on the command line (YAML files write .inf)
INFINITY_WORDS = ("inf", "+inf", "-inf", "infinity", "+infinity", "-infinity")


def _check_structure(d: Any) -> dict:
    """Check top level and sections are mappings with known keys; return a shallow copy (null sections dropped)."""
    if d is None:
        return {}
    if not isinstance(d, dict):
        raise CaseError(f"case: {show(d)} is not allowed; the top level must be a mapping of sections")
    out = {}
    for key, section in d.items():
        if key not in TOP_KEYS:
            raise _unknown_key(None, key)
        if key in SECTIONS:
            if section is None:
                continue
            if not isinstance(section, dict):
                raise CaseError(f"{key}: {show(section)} is not allowed; must be a mapping")
            for inner in section:
                if inner not in SECTIONS[key].model_fields:
                    raise _unknown_key(key, inner)
            section = dict(section)
        out[key] = section
    return out


def case_from_dict(d: Any, overrides: Iterable[str] = ()) -> Case:
    """Validate a plain dict (as read from YAML) into a Case, after applying 'key=value' overrides."""
    if isinstance(overrides, str):
        overrides = [overrides]
    try:
        data = _check_structure(d)
        for text in overrides:
            key, value = parse_override(text)
            set_key(data, key, value)
        data = _check_structure(data)
        return Case.model_validate(data)
    except CaseError:
        raise
    except ValidationError as exc:
        raise _from_validation_error(exc) from None
    except RecursionError:
        raise CaseError("case: nested too deeply") from None


def case_from_yaml_text(text: str, where: str = "<case>", overrides: Iterable[str] = ()) -> Case:
    """Parse YAML text into a validated Case."""
    return case_from_dict(parse_yaml(text, where, error=CaseError), overrides)


def load_case(path: str | Path, overrides: Iterable[str] = ()) -> Case:
    """Read a YAML case file, apply 'key=value' overrides and validate; an empty file (or one
    of only comments) is an error, like a key written twice in a mapping. Every error names the
    file, and the override when one is to blame: 'case.yaml: physics.Rey: unknown key; ...',
    'case.yaml, override physics.Re=-5: physics.Re: -5 is not allowed; must be > 0'."""
    where = str(path)
    overrides = [overrides] if isinstance(overrides, str) else list(overrides)
    data = parse_yaml(read_text_file(path, error=CaseError), where, "case file", error=CaseError)
    try:
        return case_from_dict(data, overrides)
    except CaseError as exc:
        raise CaseError(f"{where}{_blame(data, overrides)}: {exc}") from None


def _blame(data: Any, overrides: list) -> str:
    """', override KEY=VALUE' for the first override that makes a valid file's case invalid."""
    for n in range(len(overrides) + 1):
        try:
            case_from_dict(data, overrides[:n])
        except CaseError:
            return f", override {overrides[n - 1]}" if n else ""
    return ""


def case_to_yaml(case: Case) -> str:
    """The case as YAML text (Re = inf is written as .inf); case_from_yaml_text reads it back equal."""
    return yaml.safe_dump(case.model_dump(), sort_keys=False, allow_unicode=True)
