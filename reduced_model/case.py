"""Rolling-case files: a TOML description that fully specifies one rolling run.

A case names the body (explicit mass properties, or the locked inertia of a robot from
example-robot-data), its feet, the initial state and the run settings. Every field is checked; a
missing or unknown field, or a non-physical value, is an error naming the field. Example::

    name = "heel_to_toe"
    description = "A 22 kg body rolling heel to toe with free spin"

    [body]
    mass = 22.0                      # kg
    com = [0.0, 0.0, 0.45]           # m, body frame
    inertia = [[1.2, 0.0, 0.05],     # kg m^2, about the CoM, body axes
               [0.0, 1.1, 0.0],
               [0.05, 0.0, 0.3]]

    [feet.right]
    semi_axes = [0.15, 0.137, 0.025] # m
    center = [0.0, 0.0, 0.025]       # m, body frame (default: origin)
    orientation = [1.0, 0.0, 0.0, 0.0]   # quaternion w x y z (default: identity)
    max_tilt_deg = 75.0              # usable surface (default 75; 180: the whole surface)

    [initial]
    stance = "right"
    orientation = [0.996, 0.0, -0.087, 0.0]  # body in the world, w x y z
    contact = [0.0, 0.0]             # on the floor, m (or give `position` of the body origin)
    angular_velocity = [0.0, 0.9, 0.1]  # rad/s, world frame

    [run]
    spin = "free"                    # "free" or "no_spin"
    slope_deg = 0.0                  # floor inclination (default 0: level), deg
    slope_direction_deg = 0.0        # downhill direction from the floor's x axis, deg
    duration = 1.0                   # s
    sample_dt = 0.01                 # s

Instead of explicit mass properties, ``[body]`` may take ``robot = "talos"``, ``posture`` and
``part = "torso_and_stance_leg"`` (the locked inertia by Eq. 2 of every body except the swing leg,
in the stance sole frame) or ``part = "whole"`` (the whole robot, in the stance sole frame).
"""

from __future__ import annotations

import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .body import GRAVITY, RigidBody
from .foot import WHOLE_SURFACE_DEG, EllipsoidFoot
from .rolling import (
    DEFAULT_MAX_LEAN_DEG,
    SPIN_MODES,
    RollingResult,
    initial_state,
    simulate_rolling,
)
from .slope import gravity_vector

__all__ = [
    "CaseError",
    "RollingCase",
    "load_toml",
    "parse_rolling_case",
    "load_rolling_case",
    "FieldReader",
    "VALIDATION_SECTIONS",
    "RunBudgetExceeded",
    "check_sample_budget",
    "check_step_budget",
    "budgeted_rolling",
    "MEMORY_BUDGET_BYTES",
    "BYTES_PER_SAMPLE",
    "RHS_BUDGET",
    "STEP_BUDGET",
]

#: Top-level tables that the validation layer owns; a rolling-only reader keeps them in
#: ``case.extra`` without interpreting them.
VALIDATION_SECTIONS = ("validation", "mujoco", "tolerances")


#: Masses a case may give (kg): from a gram to ten tonnes. Outside it the terms of Theorem 1 span
#: more than double precision resolves next to the foot's geometry (1e300 kg: a singular
#: ``X^T I X``).
MASS_RANGE_KG = (1e-3, 1e4)


class CaseError(ValueError):
    """A case file is malformed: the message names the file and the field."""


class RunBudgetExceeded(RuntimeError):
    """A run needed more right-hand-side evaluations than its budget (:data:`RHS_BUDGET`)."""


def _env_number(name: str, default: float) -> float:
    v = os.environ.get(name)
    if v is None:
        return default
    try:
        x = float(v)
    except ValueError:
        raise ValueError(f"environment variable {name} must be a number, got {v!r}") from None
    if not x > 0:
        raise ValueError(f"environment variable {name} must be > 0, got {v!r}")
    return x


#: Memory a run's samples may take (bytes): 1 GiB, or ``TESTBED_MEMORY_BUDGET_MB``.
MEMORY_BUDGET_BYTES = int(_env_number("TESTBED_MEMORY_BUDGET_MB", 1024) * 2**20)
#: Memory one sample takes, an upper estimate (bytes): the reduced state (12 floats), Theorem 1's
#: terms at the samples (~150 floats), the 33-column table, and MuJoCo's row of ~40 Python floats
#: in a dict (~2 KB); measured peaks are below it.
BYTES_PER_SAMPLE = 4096
#: Right-hand-side evaluations (with event evaluations) of one reduced-model run: ~40 s at ~200 us
#: each. A bundled roll takes ~500 per second simulated; a near-flat foot (a semi-axis of 1e-7 m)
#: makes the problem so stiff that DOP853's step shrinks without bound.
RHS_BUDGET = int(_env_number("TESTBED_RHS_BUDGET", 200_000))
#: MuJoCo steps of one run (~3 min of RK4 with sampling): ``TESTBED_STEP_BUDGET`` overrides.
STEP_BUDGET = int(_env_number("TESTBED_STEP_BUDGET", 10_000_000))


def check_sample_budget(n_samples: float, what: str) -> None:
    """Refuse up front a run whose ``n_samples`` would take more than :data:`MEMORY_BUDGET_BYTES`.

    Raises:
        ValueError: naming ``what``, the number of samples, the memory and the budget.
    """
    need = float(n_samples) * BYTES_PER_SAMPLE
    if not need <= MEMORY_BUDGET_BYTES:
        raise ValueError(
            f"{what}: {float(n_samples):.4g} samples would take ~{need / 2**30:.3g} GiB "
            f"({BYTES_PER_SAMPLE} B each), over the memory budget of "
            f"{MEMORY_BUDGET_BYTES / 2**30:.3g} GiB (at most "
            f"{MEMORY_BUDGET_BYTES // BYTES_PER_SAMPLE} samples; TESTBED_MEMORY_BUDGET_MB raises it)"
        )


def check_step_budget(n_steps: float, what: str) -> None:
    """Refuse up front a MuJoCo run of more than :data:`STEP_BUDGET` steps."""
    if not float(n_steps) <= STEP_BUDGET:
        raise ValueError(
            f"{what}: {float(n_steps):.4g} steps, over the step budget of {STEP_BUDGET} "
            f"(TESTBED_STEP_BUDGET raises it)"
        )


def budgeted_rolling(body, stance, y0, *, rhs_budget: int | None = None, **kw) -> RollingResult:
    """:func:`reduced_model.rolling.simulate_rolling` within ``rhs_budget`` evaluations of
    Theorem 1 (default :data:`RHS_BUDGET`).

    The budget is counted through ``applied_wrench`` (a zero wrench unless ``kw`` gives one):
    ``W + 0`` is exact, so the run is the same run.

    Raises:
        RunBudgetExceeded: with the simulated time reached and the budget (stop reason
            ``rhs_budget``).
    """
    budget = RHS_BUDGET if rhs_budget is None else int(rhs_budget)
    user = kw.pop("applied_wrench", None)
    # The samples are evaluated through the same hook after the integration: not counted.
    dt = kw.get("sample_dt", 0.01)
    # (without sample_dt the samples are the solver steps: at most one per 12 evaluations)
    n_samples = budget // 12 + 2 if dt is None else int(kw.get("duration", 1.0) / dt) + 2
    limit = budget + n_samples
    seen = {"n": 0, "t": 0.0}
    zero = np.zeros(6)

    def counted(t, y):
        seen["n"] += 1
        seen["t"] = max(seen["t"], float(t))
        if seen["n"] > limit:
            raise RunBudgetExceeded(
                f"reduced-model roll stopped (rhs_budget): {budget} evaluations of Theorem 1 "
                f"reached at t = {seen['t']:.6g} s of {kw.get('duration', 1.0):g} s; the problem "
                f"is too stiff (a near-flat or very small foot?) - TESTBED_RHS_BUDGET raises it"
            )
        return zero if user is None else user(t, y)

    return simulate_rolling(body, stance, y0, applied_wrench=counted, **kw)


class FieldReader:
    """Reads typed fields from a TOML table, remembering which keys were used."""

    def __init__(self, table: dict, path: str, source: str):
        if not isinstance(table, dict):
            raise CaseError(f"{source}: [{path}] must be a table, got {type(table).__name__}")
        self.table, self.path, self.source = table, path, source
        self.used: set[str] = set()
        #: every key asked for, present or not: the table's schema, listed in errors
        self.known: set[str] = set()

    def _name(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path else key

    def error(self, key: str, msg: str) -> CaseError:
        return CaseError(f"{self.source}: field '{self._name(key)}' {msg}")

    def has(self, key: str) -> bool:
        return key in self.table

    def raw(self, key: str, default: Any = ..., *, required: bool = True):
        self.known.add(key)
        if key in self.table:
            self.used.add(key)
            return self.table[key]
        if default is ... and required:
            raise CaseError(f"{self.source}: missing field '{self._name(key)}'")
        return None if default is ... else default

    def number(
        self, key: str, default: Any = ..., *, positive: bool = False, nonnegative: bool = False
    ) -> float | None:
        v = self.raw(key, default)
        if v is None:
            return None
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise self.error(key, f"must be a number, got {v!r}")
        v = float(v)
        if not np.isfinite(v):
            raise self.error(key, f"must be finite, got {v}")
        if positive and v <= 0:
            raise self.error(key, f"must be > 0, got {v}")
        if nonnegative and v < 0:
            raise self.error(key, f"must be >= 0, got {v}")
        return v

    def integer(self, key: str, default: Any = ..., *, minimum: int | None = None) -> int | None:
        v = self.raw(key, default)
        if v is None:
            return None
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.error(key, f"must be an integer, got {v!r}")
        if minimum is not None and v < minimum:
            raise self.error(key, f"must be >= {minimum}, got {v}")
        return v

    def string(self, key: str, default: Any = ..., *, choices=None) -> str | None:
        v = self.raw(key, default)
        if v is None:
            return None
        if not isinstance(v, str):
            raise self.error(key, f"must be a string, got {v!r}")
        if choices is not None and v not in choices:
            raise self.error(key, f"is {v!r}; expected one of {list(choices)}")
        return v

    def boolean(self, key: str, default: Any = ...) -> bool | None:
        v = self.raw(key, default)
        if v is None:
            return None
        if not isinstance(v, bool):
            raise self.error(key, f"must be true or false, got {v!r}")
        return v

    def array(self, key: str, shape: tuple[int, ...], default: Any = ...) -> np.ndarray | None:
        v = self.raw(key, default)
        if v is None:
            return None
        try:
            a = np.asarray(v, dtype=float)
        except (TypeError, ValueError):
            raise self.error(
                key, f"must be an array of numbers with shape {shape}, got {v!r}"
            ) from None
        if a.shape != shape:
            raise self.error(key, f"must have shape {shape}, got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise self.error(key, f"has non-finite entries: {a.tolist()}")
        return a

    def quaternion(self, key: str, default: Any = ..., *, tol: float = 1e-3) -> np.ndarray | None:
        """A unit quaternion ``(w, x, y, z)``: ``| |q| - 1 | <= tol`` (1e-3 allows a quaternion
        written to 4 digits; a scaled one is a mistake, not a rotation)."""
        q = self.array(key, (4,), default)
        if q is None:
            return None
        n = float(np.linalg.norm(q))
        if not abs(n - 1.0) <= tol:
            raise self.error(
                key,
                f"must be a unit quaternion (w, x, y, z) with |q| = 1 within {tol:g}, "
                f"got {q.tolist()} with |q| = {n:.6g}",
            )
        return q

    def bounded(self, key: str, default: Any, lo: float, hi: float, *, lo_open=True, what=""):
        """A number in ``(lo, hi]`` (``[lo, hi]`` when ``lo_open`` is False)."""
        v = self.number(key, default)
        if v is None:
            return None
        ok = (v > lo if lo_open else v >= lo) and v <= hi
        if not ok:
            rng = f"{'(' if lo_open else '['}{lo:g}, {hi:g}]"
            raise self.error(key, f"must be in {rng}{what}, got {v:g}")
        return v

    def sub(self, key: str, *, required: bool = True) -> FieldReader | None:
        v = self.raw(key, required=required)
        if v is None:
            return None
        return FieldReader(v, self._name(key), self.source)

    def finish(self) -> None:
        unknown = sorted(set(self.table) - self.used)
        if unknown:
            where = f"[{self.path}]" if self.path else "the top level"
            raise CaseError(
                f"{self.source}: unknown field(s) {unknown} in {where}; "
                f"known here: {sorted(self.known | self.used)}"
            )

    def wrap(self, key: str, fn):
        """Run ``fn`` and re-raise its ValueError as a CaseError naming ``key``."""
        try:
            return fn()
        except CaseError:
            raise
        except ValueError as exc:
            raise self.error(key, f"is invalid: {exc}") from None


def load_toml(path: str | Path) -> dict:
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"case file {p} does not exist")
    if p.is_dir():
        raise CaseError(f"{p} is a directory; expected a TOML case file")
    try:
        with p.open("rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(f"{p}: not valid TOML: {exc}") from None
    except UnicodeDecodeError as exc:
        raise CaseError(
            f"{p}: not UTF-8 text (byte {exc.object[exc.start : exc.start + 1]!r} at offset "
            f"{exc.start}); a case file is TOML, which is UTF-8"
        ) from None
    except OSError as exc:
        raise CaseError(f"{p}: cannot be read: {exc.strerror or exc}") from None


@dataclass(frozen=True, eq=False)
class RollingCase:
    """A fully specified rolling run (see the module docstring for the file format)."""

    name: str
    description: str
    body: RigidBody
    stance: str
    orientation: np.ndarray
    angular_velocity: np.ndarray
    contact: np.ndarray | None
    position: np.ndarray | None
    spin: str = "free"
    duration: float = 1.0
    sample_dt: float = 0.01
    rtol: float = 1e-10
    atol: float = 1e-12
    gravity: float = GRAVITY
    slope_deg: float = 0.0
    slope_direction_deg: float = 0.0
    max_lean_deg: float = DEFAULT_MAX_LEAN_DEG
    friction: float | None = None
    stop_on_strike: bool = True
    body_source: str = "explicit"
    extra: dict = field(default_factory=dict)

    def initial_state(self) -> np.ndarray:
        return initial_state(
            self.body,
            self.stance,
            self.orientation,
            self.angular_velocity,
            spin=self.spin,
            contact=self.contact,
            position=self.position,
        )

    @property
    def g(self):
        """What the rolling model takes as ``g``: the magnitude on a level floor, the gravity
        vector in the floor frame on an inclined one (:mod:`reduced_model.slope`)."""
        if self.slope_deg == 0.0:
            return self.gravity
        return gravity_vector(self.gravity, self.slope_deg, self.slope_direction_deg)

    def run(self, **overrides) -> RollingResult:
        kw = dict(
            spin=self.spin,
            duration=self.duration,
            sample_dt=self.sample_dt,
            rtol=self.rtol,
            atol=self.atol,
            g=self.g,
            max_lean_deg=self.max_lean_deg,
            friction=self.friction,
            stop_on_strike=self.stop_on_strike,
        )
        kw.update(overrides)
        return budgeted_rolling(self.body, self.stance, self.initial_state(), **kw)


def _parse_body(r: FieldReader, feet: dict, stance: str) -> tuple[RigidBody, str]:
    name = r.string("name", "body")
    if r.has("robot"):
        from .inertia import decompose_inertia
        from .robots import (
            load_robot,
            locked_inertia_eq2,
            robot_names,
            torso_and_stance_leg_inertia,
        )

        robot = r.string("robot", choices=robot_names())
        posture = r.string("posture", "neutral")
        part = r.string("part", "torso_and_stance_leg", choices=("torso_and_stance_leg", "whole"))
        side = r.string("side", "right", choices=("left", "right"))
        rob = load_robot(robot)
        q = r.wrap("posture", lambda: rob.posture(posture))
        frame = rob.spec.right_foot if side == "right" else rob.spec.left_foot
        if part == "whole":
            I = locked_inertia_eq2(rob, q, frame)
        else:
            I = torso_and_stance_leg_inertia(rob, q, stance=side)
        d = decompose_inertia(I)
        src = f"{robot} ({posture}), {part.replace('_', ' ')}, locked inertia by Eq. 2 in {frame!r}"
        r.finish()
        return RigidBody(d.mass, d.com, d.J_com, feet, name), src
    mass = r.number("mass", positive=True)
    if not MASS_RANGE_KG[0] <= mass <= MASS_RANGE_KG[1]:
        raise r.error(
            "mass",
            f"must be in [{MASS_RANGE_KG[0]:g}, {MASS_RANGE_KG[1]:g}] kg (a body a "
            f"foot can carry, within double precision of Theorem 1), got {mass:g}",
        )
    com = r.array("com", (3,))
    J = r.array("inertia", (3, 3))
    r.finish()
    body = r.wrap("inertia", lambda: RigidBody(mass, com, J, feet, name))
    return body, "explicit"


def _parse_foot(r: FieldReader, name: str) -> EllipsoidFoot:
    semi = r.array("semi_axes", (3,))
    center = r.array("center", (3,), np.zeros(3))
    orient = r.quaternion("orientation", np.array([1.0, 0.0, 0.0, 0.0]))
    tilt = r.bounded(
        "max_tilt_deg",
        75.0,
        0.0,
        WHOLE_SURFACE_DEG,
        what=f" deg (tilt of the usable surface; {WHOLE_SURFACE_DEG:g}: the whole surface)",
    )
    r.finish()
    return r.wrap("semi_axes", lambda: EllipsoidFoot(semi, center, orient, tilt, name))


def parse_rolling_case(
    data: dict, source: str = "<case>", *, extra_sections: tuple[str, ...] = VALIDATION_SECTIONS
) -> RollingCase:
    """Build a :class:`RollingCase` from a parsed TOML table. ``extra_sections`` are top-level
    tables other layers own (by default :data:`VALIDATION_SECTIONS`); they are returned untouched
    in ``case.extra``."""
    top = FieldReader(data, "", source)
    name = top.string("name")
    description = top.string("description", "")
    feet_r = top.sub("feet")
    feet = {}
    for fname in list(feet_r.table):
        feet[fname] = _parse_foot(feet_r.sub(fname), fname)
    if not feet:
        raise CaseError(f"{source}: [feet] must define at least one foot, e.g. [feet.right]")
    init = top.sub("initial")
    stance = init.string("stance", choices=sorted(feet))
    body, body_source = _parse_body(top.sub("body"), feet, stance)
    orientation = init.array("orientation", (4,))
    if np.linalg.norm(orientation) < 1e-9:
        raise init.error("orientation", "must be a non-zero quaternion (w, x, y, z)")
    orientation = init.quaternion("orientation")
    w = init.array("angular_velocity", (3,))
    contact = position = None
    if init.has("position"):
        position = init.array("position", (3,))
    if init.has("contact") or position is None:
        c = init.raw("contact")
        contact = init.array(
            "contact", (len(c),) if isinstance(c, list) and len(c) in (2, 3) else (2,)
        )
    init.finish()
    run = top.sub("run")
    spin = run.string("spin", "free", choices=SPIN_MODES)
    kw = dict(
        duration=run.number("duration", 1.0, positive=True),
        sample_dt=run.number("sample_dt", 0.01, positive=True),
        rtol=run.bounded(
            "rtol",
            1e-10,
            1e-13,
            1e-3,
            lo_open=False,
            what=" (DOP853's relative tolerance; below 1e-13 is under round-off)",
        ),
        atol=run.bounded("atol", 1e-12, 0.0, 1e-3, what=" (absolute tolerance, state units)"),
        gravity=run.bounded("gravity", GRAVITY, 0.0, 100.0, lo_open=False, what=" m/s^2"),
        slope_deg=run.bounded(
            "slope_deg",
            0.0,
            0.0,
            89.0,
            lo_open=False,
            what=" deg, inclination of the floor (a level floor with gravity turned downhill)",
        ),
        slope_direction_deg=run.number("slope_direction_deg", 0.0),
        max_lean_deg=run.bounded(
            "max_lean_deg",
            DEFAULT_MAX_LEAN_DEG,
            0.0,
            90.0,
            what=" deg, lean limit of the contact-to-CoM line from the vertical",
        ),
        friction=run.number("friction", None, positive=True),
        stop_on_strike=run.boolean("stop_on_strike", True),
    )
    n_samples = kw["duration"] / kw["sample_dt"] + 1
    try:
        check_sample_budget(
            n_samples,
            f"run.duration = {kw['duration']:g} s every run.sample_dt = {kw['sample_dt']:g} s",
        )
    except ValueError as exc:
        raise CaseError(f"{source}: {exc}") from None
    run.finish()
    extra = {}
    for sec in extra_sections:
        if top.has(sec):
            extra[sec] = top.raw(sec)
    top.finish()
    case = RollingCase(
        name,
        description,
        body,
        stance,
        orientation,
        w,
        contact,
        position,
        spin,
        body_source=body_source,
        extra=extra,
        **kw,
    )
    # Build the initial state now so that a penetrating / floating / spinning start is reported
    # as a case error naming the field of [initial] (or [run]) it comes from.
    try:
        case.initial_state()
    except ValueError as exc:
        key = _initial_field(str(exc), position is not None and contact is None)
        raise init.error(key, f"is invalid: {exc}") from None
    _check_initial_conditions(case, source)
    return case


#: A stop condition the initial state already violates -> the field that sets it.
_CONDITION_FIELD = {
    "friction_cone_exceeded": "run.friction",
    "lean_limit": "run.max_lean_deg",
    "lift_off": "initial.angular_velocity",
    "left_usable_surface": "initial.orientation",
    "foot_strike": "initial.orientation",
}


def _check_initial_conditions(case: RollingCase, source: str) -> None:
    """A start that already violates a stop condition of the run (friction cone, lean, lift-off,
    usable surface, another foot on the floor) is a case error naming the field that sets it,
    found by one step of the integrator (no trajectory)."""
    try:
        case.run(duration=1e-9, sample_dt=None)
    except ValueError as exc:
        msg = str(exc)
        for cond, fld in _CONDITION_FIELD.items():
            if f"condition '{cond}" in msg:
                raise CaseError(f"{source}: field '{fld}' is invalid: {msg}") from None
        raise CaseError(f"{source}: the run cannot start: {msg}") from None


def _initial_field(msg: str, by_position: bool) -> str:
    """The field of ``[initial]`` that an :func:`~reduced_model.rolling.initial_state` error is
    about (``w_z`` with ``run.spin = 'no_spin'``: the angular velocity)."""
    if "w_z" in msg or "angular_velocity" in msg:
        return "angular_velocity"
    if "initial contact" in msg:
        return "contact"
    if "initial position" in msg or "exactly one of" in msg:
        return "position" if by_position else "contact"
    if "below the floor" in msg:
        return "position" if by_position else "orientation"
    return "orientation"


def load_rolling_case(path: str | Path) -> RollingCase:
    return parse_rolling_case(load_toml(path), str(path))
