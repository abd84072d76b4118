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
    max_tilt_deg = 75.0              # usable surface (default 75)

    [initial]
    stance = "right"
    orientation = [0.996, 0.0, -0.087, 0.0]  # body in the world, w x y z
    contact = [0.0, 0.0]             # on the floor, m (or give `position` of the body origin)
    angular_velocity = [0.0, 0.9, 0.1]  # rad/s, world frame

    [run]
    spin = "free"                    # "free" or "no_spin"
    duration = 1.0                   # s
    sample_dt = 0.01                 # s

Instead of explicit mass properties, ``[body]`` may take ``robot = "talos"``, ``posture`` and
``part = "torso_and_stance_leg"`` (the locked inertia by Eq. 2 of every body except the swing leg,
in the stance sole frame) or ``part = "whole"`` (the whole robot, in the stance sole frame).
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .body import GRAVITY, RigidBody
from .foot import EllipsoidFoot
from .rolling import SPIN_MODES, RollingResult, initial_state, simulate_rolling

__all__ = [
    "CaseError",
    "RollingCase",
    "load_toml",
    "parse_rolling_case",
    "load_rolling_case",
    "FieldReader",
    "VALIDATION_SECTIONS",
]

#: Top-level tables that the validation layer owns; a rolling-only reader keeps them in
#: ``case.extra`` without interpreting them.
VALIDATION_SECTIONS = ("validation", "mujoco", "tolerances")


class CaseError(ValueError):
    """A case file is malformed: the message names the file and the field."""


class FieldReader:
    """Reads typed fields from a TOML table, remembering which keys were used."""

    def __init__(self, table: dict, path: str, source: str):
        if not isinstance(table, dict):
            raise CaseError(f"{source}: [{path}] must be a table, got {type(table).__name__}")
        self.table, self.path, self.source = table, path, source
        self.used: set[str] = set()

    def _name(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path else key

    def error(self, key: str, msg: str) -> CaseError:
        return CaseError(f"{self.source}: field '{self._name(key)}' {msg}")

    def has(self, key: str) -> bool:
        return key in self.table

    def raw(self, key: str, default: Any = ..., *, required: bool = True):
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
                f"known here: {sorted(self.used)}"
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
    try:
        with p.open("rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(f"{p}: not valid TOML: {exc}") from None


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
    max_lean_deg: float = 60.0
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

    def run(self, **overrides) -> RollingResult:
        kw = dict(
            spin=self.spin,
            duration=self.duration,
            sample_dt=self.sample_dt,
            rtol=self.rtol,
            atol=self.atol,
            g=self.gravity,
            max_lean_deg=self.max_lean_deg,
            friction=self.friction,
            stop_on_strike=self.stop_on_strike,
        )
        kw.update(overrides)
        return simulate_rolling(self.body, self.stance, self.initial_state(), **kw)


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
    com = r.array("com", (3,))
    J = r.array("inertia", (3, 3))
    r.finish()
    body = r.wrap("inertia", lambda: RigidBody(mass, com, J, feet, name))
    return body, "explicit"


def _parse_foot(r: FieldReader, name: str) -> EllipsoidFoot:
    semi = r.array("semi_axes", (3,))
    center = r.array("center", (3,), np.zeros(3))
    orient = r.array("orientation", (4,), np.array([1.0, 0.0, 0.0, 0.0]))
    tilt = r.number("max_tilt_deg", 75.0, positive=True)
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
        rtol=run.number("rtol", 1e-10, positive=True),
        atol=run.number("atol", 1e-12, positive=True),
        gravity=run.number("gravity", GRAVITY, nonnegative=True),
        max_lean_deg=run.number("max_lean_deg", 60.0, positive=True),
        friction=run.number("friction", None, positive=True),
        stop_on_strike=run.boolean("stop_on_strike", True),
    )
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
    # as a case error naming the [initial] table.
    init.wrap("orientation", case.initial_state)
    return case


def load_rolling_case(path: str | Path) -> RollingCase:
    return parse_rolling_case(load_toml(path), str(path))
