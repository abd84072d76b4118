"""Validation case files: a rolling case (or a generator of runs) plus how to run MuJoCo and the
regression bounds the comparison must stay within.

A validation case is a TOML file in ``validation/cases/`` (copy one to make your own)::

    name = "..."
    description = "..."

    [validation]
    kind = "roll"            # roll | section5_optimum | drops | locked_biped | rocking | humanoid_drop
    # ... kind-specific parameters (see KINDS below and the bundled files)

    [mujoco]
    profile = "near_rigid"   # a contact profile of mujoco_models.profiles
    # optional overrides of the profile: timestep, time_constant, damping_ratio, integrator

    [tolerances]             # metric = bound (<=), or metric = {min = x} / {max = x}
    trail_max_mm = 0.1

Kinds ``roll`` also carry the rolling sections ``[body]``, ``[feet]``, ``[initial]``, ``[run]`` of
:mod:`reduced_model.case`. Every field is checked: a missing or unknown field, an unknown model or
profile, or a non-physical value is an error naming the field.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from reduced_model.case import CaseError, FieldReader, RollingCase, load_toml, parse_rolling_case

CASES_DIR = Path(__file__).with_name("cases")

#: kind -> (parameter spec, metric names allowed in [tolerances]).
#: A parameter spec maps a key to (type, default, constraint); type is one of "number", "integer",
#: "string", "vector2", "vector3", "table", "boolean"; constraint is None, "positive",
#: "nonnegative", "increasing_positive" (a range), "robot" (a robot name) or a tuple of choices.
#: Metrics of every reduced-vs-MuJoCo roll comparison (harness.compare_roll).
ROLL_METRICS = (
    "trail_max_mm",
    "trail_rms_mm",
    "trail_end_mm",
    "trail_frechet_mm",
    "orientation_max_mrad",
    "com_max_mm",
    "angvel_max_rad_s",
    "energy_drift_mujoco_mJ",
    "slip_max_mm_s",
    "penetration_max_um",
    "reduced_energy_drift_rel",
)

KINDS: dict[str, tuple[dict, tuple[str, ...]]] = {
    "roll": (
        {"body_origin": ("string", "as_given", ("as_given", "com"))},
        ROLL_METRICS,
    ),
    "section5_optimum": (
        {
            "robot": ("string", None, None),
            "posture": ("string", None, None),
            "gamma_deg": ("vector2", None, None),
            "beta_deg": ("number", None, None),
        },
        (*ROLL_METRICS, "d_reduced_m", "d_mujoco_mm"),
    ),
    "drops": (
        {
            "count": ("integer", 24, "positive"),
            "seed": ("integer", 0, "nonnegative"),
            "width_m": ("number", None, "positive"),
            "tilt_deg_max": ("number", 12.0, "nonnegative"),
            "down_speed_range": ("vector2", [0.2, 1.0], "increasing_positive"),
            "lateral_speed_max": ("number", 0.2, "nonnegative"),
            "angular_speed_max": ("number", 1.0, "nonnegative"),
            "gap_mm": ("number", 1.0, "positive"),
        },
        (
            "impacts",
            "loss_rel_err_eq27_max",
            "loss_rel_err_eq27_mean",
            "loss_rel_err_eq17_max",
            "eq26_vs_eq27_max",
            "twist_err_rel_max",
        ),
    ),
    "locked_biped": (
        {
            "posture": ("table", {}, None),
            "tilt_rad": ("number", 0.06, None),
            "duration": ("number", 0.45, "positive"),
            "total_mass": ("number", 40.0, "positive"),
            "leg_mass_fraction": ("number", 0.3, "positive"),
        },
        (
            "weld_vs_single_pos_mm",
            "weld_vs_single_rot_mrad",
            "reduced_trail_max_mm",
            "strike_time_err_ms",
            "post_impact_twist_rel_err",
            "impacts",
        ),
    ),
    "rocking": (
        {
            "posture": ("table", {}, None),
            "tilt_rad": ("number", 0.04, None),
            "roll_rate": ("number", 0.0, None),
            "duration": ("number", 6.0, "positive"),
            "total_mass": ("number", 40.0, "positive"),
            "leg_mass_fraction": ("number", 0.3, "positive"),
            "foot_semi_axes": ("vector3", None, "positive"),
        },
        (
            "impacts",
            "energy_after_rel_err_max",
            "loss_rel_err_eq27_max",
            "impact_time_err_max_ms",
            "reduced_impacts",
        ),
    ),
    "humanoid_drop": (
        {
            "robot": ("string", "talos", "robot"),
            "posture": ("string", "half-sitting", None),
            "count": ("integer", 6, "positive"),
            "seed": ("integer", 0, "nonnegative"),
            "tilt_deg_max": ("number", 8.0, "positive"),
            "down_speed_range": ("vector2", [0.3, 1.0], "increasing_positive"),
            "kp": ("number", 3000.0, "positive"),
            "kv": ("number", 30.0, "nonnegative"),
            "gap_mm": ("number", 1.0, "positive"),
        },
        (
            "impacts",
            "loss_rel_err_eq27_max",
            "loss_rel_err_eq17_max",
            "eq26_vs_eq27_max",
            "measured_between_fraction",
        ),
    ),
}


@dataclass(frozen=True)
class Bound:
    metric: str
    bound: float
    kind: str  # "<=" or ">="


@dataclass(eq=False)
class ValidationCase:
    name: str
    description: str
    kind: str
    path: Path
    params: dict
    profile: str
    profile_overrides: dict
    bounds: tuple[Bound, ...]
    rolling: RollingCase | None = None
    raw: dict = field(default_factory=dict, repr=False)


def bundled_cases() -> dict[str, Path]:
    return {p.stem: p for p in sorted(CASES_DIR.glob("*.toml"))}


def resolve_case_path(name_or_path: str) -> Path:
    """A path to an existing file, or the name of a bundled case; otherwise an error listing them."""
    p = Path(name_or_path)
    if p.exists():
        return p
    cases = bundled_cases()
    if name_or_path in cases:
        return cases[name_or_path]
    raise FileNotFoundError(
        f"no case file {name_or_path!r}; give a path or one of the bundled cases: "
        f"{', '.join(cases) or '(none)'}"
    )


def validation_case_paths() -> dict[str, Path]:
    """Bundled cases that have a ``[validation]`` table."""
    out = {}
    for name, p in bundled_cases().items():
        if "validation" in load_toml(p):
            out[name] = p
    return out


def _read_param(r: FieldReader, key: str, typ: str, default, constraint):
    if typ == "number":
        v = r.number(
            key, default, positive=constraint == "positive", nonnegative=constraint == "nonnegative"
        )
    elif typ == "integer":
        v = r.integer(
            key,
            default,
            minimum=1 if constraint == "positive" else 0 if constraint == "nonnegative" else None,
        )
    elif typ == "string":
        choices = constraint if isinstance(constraint, tuple) else None
        if constraint == "robot":
            from reduced_model.robots import robot_names

            choices = robot_names()
        v = r.string(key, default, choices=choices)
    elif typ == "boolean":
        v = r.boolean(key, default)
    elif typ in ("vector2", "vector3"):
        n = 2 if typ == "vector2" else 3
        a = r.array(key, (n,), default)
        v = None if a is None else [float(x) for x in a]
        if v is not None and constraint in ("positive", "increasing_positive") and min(v) <= 0:
            raise r.error(key, f"must be positive, got {v}")
        if v is not None and constraint == "increasing_positive" and not v[0] <= v[1]:
            raise r.error(key, f"must be a range [low, high] with low <= high, got {v}")
    elif typ == "table":
        v = r.raw(key, default)
        if not isinstance(v, dict):
            raise r.error(key, f"must be a table, got {v!r}")
        for k, x in v.items():
            if isinstance(x, bool) or not isinstance(x, (int, float)):
                raise r.error(key, f"entry {k!r} must be a number (rad), got {x!r}")
        v = {k: float(x) for k, x in v.items()}
    else:
        raise ValueError(f"internal: unknown parameter type {typ!r}")
    return v


def parse_validation_case(data: dict, source: str, path: Path | None = None) -> ValidationCase:
    top = FieldReader(data, "", source)
    name = top.string("name")
    description = top.string("description", "")
    val = top.sub("validation")
    kind = val.string("kind", choices=sorted(KINDS))
    spec, metrics = KINDS[kind]
    params = {k: _read_param(val, k, typ, default, con) for k, (typ, default, con) in spec.items()}
    val.finish()
    mj = top.sub("mujoco", required=False)
    profile, overrides = "near_rigid", {}
    if mj is not None:
        from mujoco_models.profiles import get_profile, profile_names

        profile = mj.string("profile", "near_rigid", choices=profile_names())
        for key in ("timestep", "time_constant", "damping_ratio"):
            v = mj.number(key, None, positive=True)
            if v is not None:
                overrides[key] = v
        integ = mj.string("integrator", None)
        if integ is not None:
            overrides["integrator"] = integ
        mj.finish()
        mj.wrap("profile", lambda: get_profile(profile, **overrides))
    bounds = []
    tol = top.sub("tolerances", required=False)
    if tol is not None:
        for key in list(tol.table):
            if key not in metrics:
                raise CaseError(
                    f"{source}: unknown metric '{key}' in [tolerances] for kind "
                    f"{kind!r}; known metrics: {list(metrics)}"
                )
            v = tol.raw(key)
            if isinstance(v, dict):
                sub = FieldReader(v, f"tolerances.{key}", source)
                lo, hi = sub.number("min", None), sub.number("max", None)
                sub.finish()
                if lo is None and hi is None:
                    raise CaseError(f"{source}: [tolerances] {key} needs min and/or max")
                if lo is not None:
                    bounds.append(Bound(key, lo, ">="))
                if hi is not None:
                    bounds.append(Bound(key, hi, "<="))
            else:
                bounds.append(Bound(key, tol.number(key), "<="))
        tol.finish()
    rolling = None
    if kind == "roll":
        rolling_data = {k: v for k, v in data.items()}
        rolling = parse_rolling_case(rolling_data, source)
        for k in ("body", "feet", "initial", "run"):
            top.raw(k, required=False)
    top.finish()
    return ValidationCase(
        name,
        description,
        kind,
        path or Path(source),
        params,
        profile,
        overrides,
        tuple(bounds),
        rolling,
        data,
    )


def load_validation_case(name_or_path: str) -> ValidationCase:
    p = resolve_case_path(name_or_path)
    data = load_toml(p)
    if "validation" not in data:
        raise CaseError(
            f"{p}: not a validation case (it has no [validation] table); "
            f"validation cases: {', '.join(validation_case_paths())}"
        )
    return parse_validation_case(data, str(p), p)
