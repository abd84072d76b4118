"""The arena's gait logs: MuJoCo walks stored as a versioned dataset, so that models are scored
without re-running MuJoCo (schema: ``docs/arena.md``).

A dataset is a folder: ``manifest.json`` (``schema_version``, one entry per log: its id, robot,
case, leg share, seed, the walker's design and the gait parameters, the push, its file) and one
parquet file per log, one row per heel strike ``k >= 1``: the pre-strike state in the paper's
conventions (``P_world``: total momentum, angular about the world origin then linear; the
stance foot frame's pose), the CoM, the contact point, the joint angles, the controller's
commands at the strike, and MuJoCo's measurements of the impact (3 ms after it: CoM velocity,
the stance shank's angular velocity, the momentum about the new contact, the energy lost).

Seeded repeats: repeat ``seed`` draws the commanded speed ``v_des`` as the case's times
``U(0.95, 1.05)`` (``numpy.random.default_rng(seed)``); seed 0 is the case itself.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import pandas as pd

from mujoco_models import state as S
from mujoco_models.walkers.biped import WalkerDesign
from mujoco_models.walkers.params import GaitParams
from mujoco_models.walkers.robots import ROBOTS
from mujoco_models.walkers.run import make_walker, walk
from reduced_model.control import laws
from reduced_model.control.swing import HumanoidSwingLaw
from reduced_model.walking.inputs import BipedLegs, StrikeState, WalkInputs

from ..walking.gait_cases import CASES
from ..walking.humanoid_inputs import HumanoidLegs, humanoid_model, inputs_from_humanoid_run
from ..walking.inputs import inputs_from_run

#: the robots a log can be walked for
ROBOTS_WALKED = ("biped", "g1", "talos")

__all__ = [
    "ROBOTS_WALKED",
    "SCHEMA_VERSION",
    "COLUMNS",
    "LogSpec",
    "GaitLog",
    "walk_log",
    "write_dataset",
    "read_dataset",
    "BUNDLED_DIR",
    "BUNDLED_REPEATS",
    "BUNDLED_SPECS",
]

SCHEMA_VERSION = 1

#: column -> (unit, meaning): the per-strike table of a log (``docs/arena.md`` repeats it)
COLUMNS = {
    "step": ("", "heel strike index k (step k runs from strike k to strike k + 1)"),
    "stance": ("", "stance foot of step k ('left' or 'right')"),
    "t_strike_s": ("s", "time of strike k"),
    "t_end_s": ("s", "time of strike k + 1 (NaN if the walk stopped first)"),
    "q_json": ("rad", "joint angles at the configuration of impact, JSON name -> angle"),
    "H_w_foot": ("m", "stance foot frame's world pose before the strike, 4x4 row-major (16)"),
    "P_world": (
        "kg m^2/s, kg m/s",
        "total momentum before the strike: angular about the world "
        "origin, then linear; world axes (6)",
    ),
    "com_m": ("m", "CoM before the strike, world (3)"),
    "contact_m": ("m", "the new stance sole's contact point when the strike is seen, world (3)"),
    "mass_kg": ("kg", "total mass"),
    "cmd_v_des_m_s": ("m/s", "the controller's commanded speed at the strike"),
    "cmd_heading_rad": ("rad", "the controller's commanded heading at the strike"),
    "vcom_post_m_s": ("m/s", "CoM velocity 3 ms after the strike, world (3; NaN if none)"),
    "w_post_rad_s": ("rad/s", "stance shank's angular velocity 3 ms after the strike (3)"),
    "L_contact_post": ("kg m^2/s", "angular momentum about contact_m 3 ms after the strike (3)"),
    "energy_lost_J": ("J", "(kinetic + potential) before the strike minus 3 ms after it"),
}


@dataclass(frozen=True)
class LogSpec:
    """One log to walk: the parametric biped at ``leg_share`` in case ``case``
    (:data:`validation.experiments.walking.gait_cases.CASES`), repeat ``seed``, ``steps`` heel
    strikes of which the first ``warmup`` are not scored."""

    case: str
    leg_share: float | None
    seed: int = 0
    steps: int = 16
    warmup: int = 6
    robot: str = "biped"

    def __post_init__(self):
        if self.case not in CASES:
            raise ValueError(f"unknown walking case {self.case!r}; valid: {sorted(CASES)}")
        if self.robot not in ROBOTS_WALKED:
            raise ValueError(f"unknown robot {self.robot!r}; valid: {list(ROBOTS_WALKED)}")
        if self.robot != "biped" and self.case != "steady":
            raise ValueError(f"the humanoids' logs are steady walks, got case {self.case!r}")
        if self.robot == "biped" and not (
            self.leg_share is not None and 0.0 < self.leg_share < 1.0
        ):
            raise ValueError(f"the biped's leg_share must be in (0, 1), got {self.leg_share!r}")
        if self.robot != "biped" and self.leg_share is not None:
            raise ValueError(f"a humanoid's legs are its robot's: leg_share must be None, got "
                             f"{self.leg_share!r}")  # fmt: skip
        if self.steps <= self.warmup + 2:
            raise ValueError(f"steps ({self.steps}) must exceed warmup + 2 ({self.warmup + 2})")

    @property
    def log_id(self) -> str:
        share = f"{100 * self.leg_share:g}pct_" if self.robot == "biped" else ""
        return f"{self.robot}_{share}{self.case}_s{self.seed}"

    def design(self) -> WalkerDesign | None:
        """The parametric biped's design (``None`` for a humanoid: its robot's)."""
        if self.robot != "biped":
            return None
        return CASES[self.case].walker(WalkerDesign(leg_mass_fraction=self.leg_share))

    def params(self) -> GaitParams:
        base = None if self.robot == "biped" else make_walker(self.robot).params
        p = CASES[self.case].params(base)
        if self.seed == 0:
            return p
        f = float(np.random.default_rng(self.seed).uniform(0.95, 1.05))
        return p.replace(v_des=p.v_des * f)


#: Seeded repeats of each bundled (robot, case, leg share): seeds 0 to ``BUNDLED_REPEATS - 1``.
BUNDLED_REPEATS = 10
#: The bundled dataset: the biped with legs 10 % and 30 % steady, 30 % pushed (the push at 6 s,
#: near strike 14: its logs are longer and scored from strike 10), and G1 and TALOS steady (14
#: strikes, scored from 4), :data:`BUNDLED_REPEATS` seeds each.
BUNDLED_SPECS = tuple(
    LogSpec(case, share, seed, **({"steps": 20, "warmup": 10} if case == "push" else {}))
    for case, share in (("steady", 0.1), ("steady", 0.3), ("push", 0.3))
    for seed in range(BUNDLED_REPEATS)
) + tuple(
    LogSpec("steady", None, seed, 14, 4, robot=robot)
    for robot in ("g1", "talos")
    for seed in range(BUNDLED_REPEATS)
)
BUNDLED_DIR = Path(__file__).resolve().parents[3] / "reports" / "arena"


def _vec(a) -> list | None:
    return None if a is None else [float(x) for x in np.ravel(a)]


def walk_log(spec: LogSpec) -> tuple[dict, pd.DataFrame]:
    """Walk ``spec`` in MuJoCo; returns its manifest entry and its per-strike table."""
    design, params = spec.design(), spec.params()
    walker = design if design is not None else spec.robot
    run = walk(walker, params, steps=spec.steps, push=CASES[spec.case].push)
    inp = inputs_from_run(run) if design is not None else inputs_from_humanoid_run(run)
    sim = run.sim
    joints = ROBOTS[spec.robot].joints
    shank = {  # the body the knee joint moves
        side: mujoco.mj_id2name(
            sim.model,
            mujoco.mjtObj.mjOBJ_BODY,
            sim.model.jnt_bodyid[
                mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_JOINT, joints.joint(side, "knee"))
            ],
        )
        for side in ("left", "right")
    }
    sim = run.sim
    data = mujoco.MjData(sim.model)
    b = sim.base_id
    rows = []
    for k, st in sorted(inp.strikes.items()):
        rec = run.steps[k]
        row = {
            "step": k,
            "stance": st.stance,
            "t_strike_s": st.t_strike,
            "t_end_s": math.nan if rec.t_end is None else rec.t_end,
            "q_json": json.dumps({n: float(v) for n, v in st.q.items()}),
            "H_w_foot": _vec(st.H_w_foot),
            "P_world": _vec(st.P_world),
            "com_m": _vec(st.com_m),
            "contact_m": _vec(st.contact_m),
            "mass_kg": st.mass_kg,
            "cmd_v_des_m_s": float(laws.v_des_at(params, st.t_strike)),
            "cmd_heading_rad": float(laws.heading_at(params, st.t_strike)),
            "vcom_post_m_s": [math.nan] * 3,
            "w_post_rad_s": [math.nan] * 3,
            "L_contact_post": [math.nan] * 3,
            "energy_lost_J": math.nan,
        }
        if rec.post is not None:
            data.qpos[:], data.qvel[:] = rec.post.qpos, rec.post.qvel
            mujoco.mj_forward(sim.model, data)
            mujoco.mj_subtreeVel(sim.model, data)
            H = S.body_pose(sim, data, shank[st.stance])
            w = H[:3, :3] @ S.body_twist(sim, data, shank[st.stance])[:3]
            p_lin = sim.total_mass * data.subtree_linvel[b]
            r = data.subtree_com[b] - st.contact_m
            row["vcom_post_m_s"] = _vec(rec.post.vcom)
            row["w_post_rad_s"] = _vec(w)
            row["L_contact_post"] = _vec(data.subtree_angmom[b] + np.cross(r, p_lin))
            row["energy_lost_J"] = float(
                rec.pre.kinetic_J + rec.pre.potential_J - rec.post.kinetic_J
                - rec.post.potential_J
            )  # fmt: skip
        rows.append(row)
    entry = {
        "log_id": spec.log_id,
        "robot": spec.robot,
        "case": spec.case,
        "leg_share": spec.leg_share,
        "seed": spec.seed,
        "steps": spec.steps,
        "warmup": spec.warmup,
        "stop_reason": str(run.stop_reason),
        "design": None if design is None else dataclasses.asdict(design),
        "gait": dataclasses.asdict(params),
        "push": None
        if CASES[spec.case].push is None
        else dataclasses.asdict(CASES[spec.case].push),
        "file": f"{spec.log_id}.parquet",
    }
    return entry, pd.DataFrame(rows)


def write_dataset(specs, folder: Path | str, *, progress=None) -> Path:
    """Walk every spec and write its log to ``folder`` (created); the manifest keeps the logs of
    other ids already there and is rewritten after every log."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    say = progress or (lambda msg: None)
    mf = folder / "manifest.json"
    entries = {}
    if mf.is_file():
        old = json.loads(mf.read_text())
        if old.get("schema_version") == SCHEMA_VERSION:
            entries = {e["log_id"]: e for e in old["logs"]}
    for spec in specs:
        entry, table = walk_log(spec)
        table.to_parquet(folder / entry["file"], index=False)
        entries[entry["log_id"]] = entry
        manifest = {
            "schema_version": SCHEMA_VERSION,
            "columns": COLUMNS,
            "logs": list(entries.values()),
        }
        mf.write_text(json.dumps(manifest, indent=1, default=list))
        say(f"{entry['log_id']}: {len(table)} strikes ({entry['stop_reason']})")
    return folder


def _tuples(d: dict) -> dict:
    return {k: tuple(v) if isinstance(v, list) else v for k, v in d.items()}


@dataclass(frozen=True)
class GaitLog:
    """One stored log: its manifest ``entry`` and per-strike ``table`` (:data:`COLUMNS`)."""

    entry: dict
    table: pd.DataFrame

    @property
    def log_id(self) -> str:
        return self.entry["log_id"]

    @property
    def scored_steps(self) -> list[int]:
        """Steps from the warm-up on that ended at a recorded strike."""
        t = self.table
        ok = t["t_end_s"].notna() & t["step"].add(1).isin(t["step"])
        return [int(k) for k in t.loc[ok, "step"] if k >= self.entry["warmup"]]

    @functools.cached_property
    def _inputs(self) -> WalkInputs:
        return self.inputs()

    def cached_inputs(self) -> WalkInputs:
        """:meth:`inputs`, built once per log (every model reads the same, frozen records)."""
        return self._inputs

    def inputs(self) -> WalkInputs:
        """The walk's :class:`~reduced_model.walking.inputs.WalkInputs`, rebuilt from the log."""
        params = GaitParams(**_tuples(self.entry["gait"]))
        strikes = self._strikes()
        if self.entry["design"] is None:  # a humanoid: its robot's model, legs and laws
            model = humanoid_model(self.entry["robot"])
            return WalkInputs(
                model, HumanoidLegs(model), params, "no_spin", strikes, HumanoidSwingLaw
            )
        design = WalkerDesign(**_tuples(self.entry["design"]))
        desc = design.description()
        return WalkInputs(
            desc, BipedLegs(desc.thigh_length, desc.shank_length), params, design.spin, strikes
        )

    def _strikes(self) -> dict:
        strikes = {}
        for r in self.table.itertuples(index=False):
            strikes[int(r.step)] = StrikeState(
                int(r.step),
                r.stance,
                float(r.t_strike_s),
                json.loads(r.q_json),
                np.asarray(r.H_w_foot, float).reshape(4, 4),
                np.asarray(r.P_world, float),
                com_m=np.asarray(r.com_m, float),
                contact_m=np.asarray(r.contact_m, float),
                mass_kg=float(r.mass_kg),
                vcom_post_m_s=_finite_or_none(r.vcom_post_m_s),
                L_contact_post=_finite_or_none(r.L_contact_post),
            )
        return strikes


def _finite_or_none(v) -> np.ndarray | None:
    """A stored vector, ``None`` where the log has none (written as NaN)."""
    a = np.asarray(v, float)
    return a if a.shape == (3,) and np.all(np.isfinite(a)) else None


def read_dataset(folder: Path | str) -> list[GaitLog]:
    """The logs of the dataset in ``folder``.

    Raises:
        ValueError: no ``manifest.json`` there, another schema version, or a missing column.
    """
    folder = Path(folder)
    mf = folder / "manifest.json"
    if not mf.is_file():
        raise ValueError(f"{folder} holds no gait-log dataset (no manifest.json)")
    manifest = json.loads(mf.read_text())
    v = manifest.get("schema_version")
    if v != SCHEMA_VERSION:
        raise ValueError(f"{mf}: schema_version {v!r}, this testbed reads version {SCHEMA_VERSION}")
    logs = []
    for entry in manifest["logs"]:
        table = pd.read_parquet(folder / entry["file"])
        missing = sorted(set(COLUMNS) - set(table.columns))
        if missing:
            raise ValueError(f"{entry['file']}: missing columns {missing}")
        logs.append(GaitLog(entry, table))
    return logs
