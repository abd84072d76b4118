"""The stability study (``testbed study stability``): both stride maps of :mod:`.walkers` (the
MuJoCo biped's, default design and gait, and the paper's closed-loop reduced walker's, started
from the MuJoCo walk's right strike where the MuJoCo map's fixed point was taken), their fixed
points, Floquet multipliers (:func:`.floquet.floquet_multipliers`) and push basins per direction
(:func:`.floquet.bisect_boundaries`), as one long table stored with its provenance in
``reports/studies/stability.parquet`` (:func:`write_stored`), read back by :func:`read_stored`
without a walk (a table of other settings or code is reported stale, never re-run by a reader).
"""

from __future__ import annotations

import dataclasses
import json
import time
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import pandas as pd

from ..studies.store import STORE_DIR
from .floquet import FloquetResult, bisect_boundaries, decay_ratio, floquet_multipliers
from .walkers import DIRECTIONS, SECTION

__all__ = ["StabilitySettings", "StabilityResult", "run_stability", "stability_table",
           "write_stored", "read_stored", "StoredStability", "STORED_PATH", "MODELS"]  # fmt: skip

#: The models compared, in the table's order.
MODELS = ("mujoco", "reduced")

STORED_PATH = STORE_DIR / "stability.parquet"

_COLUMNS = ["model", "kind", "name", "i", "value", "im", "lo", "hi", "status", "unit"]


@dataclass(frozen=True)
class StabilitySettings:
    """What the study runs. Strides settled before the fixed point is taken (MuJoCo, reduced),
    strides per perturbed run (the fit of :mod:`.floquet` uses strides 1 to ``strides``), the
    perturbation sizes (m/s and rad/s, largest first) and the convergence tolerance on the
    multipliers, the steps a pushed walker must walk, the pushes' range and resolution (m/s of
    CoM velocity change), the reduced walker's RK4 step (s)."""

    settle_strides_mujoco: int = 12
    settle_strides_reduced: int = 25
    strides: int = 4
    eps: tuple[float, ...] = (3e-2, 1e-2, 3e-3, 1e-3)
    tol: float = 0.05
    survive_steps: int = 8
    push_max_m_s: float = 1.5
    push_resolution_m_s: float = 0.02
    dt_reduced_s: float = 4e-3

    def __post_init__(self):
        for f in ("settle_strides_mujoco", "settle_strides_reduced", "strides", "survive_steps"):
            if int(getattr(self, f)) < 1:
                raise ValueError(f"{f} must be >= 1, got {getattr(self, f)}")
        if not (0 < self.push_resolution_m_s < self.push_max_m_s):
            raise ValueError(f"need 0 < push_resolution_m_s < push_max_m_s, got "
                             f"{self.push_resolution_m_s}, {self.push_max_m_s}")  # fmt: skip

    def as_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["eps"] = list(d["eps"])
        return d


@dataclass(frozen=True)
class ModelStability:
    """One model's fixed point, multipliers and basin edges (per direction, m/s)."""

    x_star: np.ndarray
    settle_residual: list[float]
    fixed_point_residual: float
    stride_s: float
    mass_kg: float
    floquet: FloquetResult
    basin: dict  # direction -> BasinEdge
    wall_s: float


@dataclass(frozen=True)
class StabilityResult:
    settings: StabilitySettings
    models: dict = field(default_factory=dict)  # name -> ModelStability


def _one(M, s: StabilitySettings, say) -> ModelStability:
    t0 = time.perf_counter()
    res = M.fixed_point_residual()
    say(f"{M.name}: fixed point residual {res:.3g}; finite differences ...")
    fl = floquet_multipliers(M, len(SECTION), s.eps, tol=s.tol)
    say(f"{M.name}: max |multiplier| {fl.max_modulus:.3f} at eps {fl.eps_chosen:g} "
        f"(converged {fl.converged}); pushes ...")  # fmt: skip
    dirs = np.array(list(DIRECTIONS.values()))
    edges = bisect_boundaries(lambda a: M.survives(dirs * a[:, None]), len(dirs),
                              s.push_max_m_s, s.push_resolution_m_s)  # fmt: skip
    return ModelStability(M.x_star, M.settle_residual, res, M.stride_s, M.mass_kg, fl,
                          dict(zip(DIRECTIONS, edges, strict=True)),
                          time.perf_counter() - t0)  # fmt: skip


def run_stability(settings: StabilitySettings = StabilitySettings(), *, walker="biped",
                  params=None, progress=None) -> StabilityResult:  # fmt: skip
    """Both models' stability (module docstring)."""
    from mujoco_models.walkers.run import walk

    from ..walking.inputs import inputs_from_run
    from .walkers import MujocoStrideMap, ReducedStrideMap

    say = progress or (lambda m: None)
    s = settings
    t0 = time.perf_counter()
    Mj = MujocoStrideMap(walker, params, settle_strides=s.settle_strides_mujoco,
                         strides=s.strides, survive_steps=s.survive_steps)  # fmt: skip
    say(f"mujoco: settled {s.settle_strides_mujoco} strides ({time.perf_counter() - t0:.0f} s)")
    out = {"mujoco": _one(Mj, s, say)}
    # the same walk, recorded, up to the strike of the MuJoCo map's fixed point
    first = 2 * (s.settle_strides_mujoco + 1)
    run = walk(walker, params, steps=first, impact_ledger=None)
    inp = inputs_from_run(run, [first])
    t1 = time.perf_counter()
    Rd = ReducedStrideMap(inp, first, settle_strides=s.settle_strides_reduced, strides=s.strides,
                          survive_steps=s.survive_steps, dt=s.dt_reduced_s)  # fmt: skip
    say(f"reduced: settled {s.settle_strides_reduced} strides ({time.perf_counter() - t1:.0f} s)")
    out["reduced"] = _one(Rd, s, say)
    return StabilityResult(s, out)


def stability_table(r: StabilityResult) -> pd.DataFrame:
    """The result as one long table (a row per number; ``kind`` says which):
    ``section`` (x*, per coordinate), ``settle`` (||x_{k+1} - x_k|| per settling stride),
    ``fixed_point`` (``residual`` ||P(x*) - x*||, ``settle_ratio`` the settling's decay per
    stride (:func:`.floquet.decay_ratio`), ``stride_s``, ``mass_kg``, ``wall_s``),
    ``eps`` (per size: ``value`` the size, ``lo`` the change from the previous size, ``hi`` the
    max modulus, ``status`` ``chosen`` / ``tried``; name ``fit`` the fit's residual with status
    ``converged`` / ``not_converged``), ``multiplier`` and ``multiplier_one_stride`` (``value``
    + i ``im``, largest modulus first), ``basin`` (per direction: ``lo`` survived, ``hi`` fell
    (m/s), ``value`` the impulse ``M lo`` (N s), ``status``, ``i`` the evaluations)."""
    rows = []

    def row(model, kind, name, i=0, value=np.nan, im=0.0, lo=np.nan, hi=np.nan, status="",
            unit=""):  # fmt: skip
        rows.append(dict(model=model, kind=kind, name=name, i=int(i), value=float(value),
                         im=float(im), lo=float(lo), hi=float(hi), status=status, unit=unit))  # fmt: skip

    for m, ms in r.models.items():
        for (n, u), v in zip(SECTION.items(), ms.x_star, strict=True):
            row(m, "section", n, value=v, unit=u)
        for k, v in enumerate(ms.settle_residual):
            row(m, "settle", "stride", k + 1, v)
        row(m, "fixed_point", "residual", value=ms.fixed_point_residual)
        row(m, "fixed_point", "settle_ratio", value=decay_ratio(ms.settle_residual))
        row(m, "fixed_point", "stride_s", value=ms.stride_s, unit="s")
        row(m, "fixed_point", "mass_kg", value=ms.mass_kg, unit="kg")
        row(m, "fixed_point", "wall_s", value=ms.wall_s, unit="s")
        fl = ms.floquet
        for j, e in enumerate(fl.eps):
            mm = fl.multipliers[j]
            row(m, "eps", "eps", j, e, lo=fl.change[j],
                hi=float(np.max(np.abs(mm))) if np.all(np.isfinite(mm)) else np.nan,
                status="chosen" if j == fl.chosen else "tried")  # fmt: skip
        row(m, "eps", "fit", value=fl.fit_residual, lo=fl.tol,
            status="converged" if fl.converged else "not_converged")  # fmt: skip
        for i, z in enumerate(fl.chosen_multipliers):
            row(m, "multiplier", "lambda", i, z.real, z.imag)
        ev = np.linalg.eigvals(fl.D1)
        for i, z in enumerate(ev[np.argsort(-np.abs(ev), kind="stable")]):
            row(m, "multiplier_one_stride", "lambda", i, z.real, z.imag)
        for d, e in ms.basin.items():
            row(m, "basin", d, e.evaluations, ms.mass_kg * e.survived, lo=e.survived, hi=e.fell,
                status=e.status, unit="m/s")  # fmt: skip
    return pd.DataFrame(rows, columns=_COLUMNS)


def _meta(settings: StabilitySettings, started: str) -> dict:
    from ..studies.table import code_files, code_hash, git_revision

    files = code_files()
    return {"name": "stability", "label": "stability", "settings": settings.as_dict(),
            "git_commit": git_revision(), "code_hash": code_hash(files=files),
            "code_files": files, "started_utc": started,
            "written_utc": datetime.now(UTC).isoformat(timespec="seconds")}  # fmt: skip


def write_stored(r: StabilityResult, path: Path = STORED_PATH, *, started: str = "") -> Path:
    """The study's table at ``path`` (atomically) with its study record in the parquet metadata
    (settings, commit, code hash, each code file's hash, times)."""
    from ..studies.table import write_table

    t = stability_table(r)
    # write_table puts "status" last (its tail of study columns)
    cols = [c for c in _COLUMNS if c != "status"]
    write_table(t.to_dict("records"), Path(path), cols, _meta(r.settings, started))
    return Path(path)


@dataclass(frozen=True)
class StoredStability:
    """The stored table (``None`` when missing or stale: ``missing`` says why) and its study
    record."""

    table: pd.DataFrame | None
    meta: dict
    path: Path
    missing: str = ""

    def rows(self, model: str, kind: str) -> pd.DataFrame:
        t = self.table
        return t[(t["model"] == model) & (t["kind"] == kind)]


def read_stored(path: Path | str = STORED_PATH,
                settings: StabilitySettings = StabilitySettings()) -> StoredStability:  # fmt: skip
    """The stored study (never run here): missing, or stale if it was run with other settings."""
    from ..studies.table import study_metadata

    path = Path(path)
    if not path.exists():
        return StoredStability(None, {}, path, f"{path.name}: not stored")
    meta = study_metadata(path) or {}
    if meta.get("settings") != json.loads(json.dumps(settings.as_dict())):
        return StoredStability(None, meta, path, f"{path.name}: run with other settings "
                               f"({meta.get('settings')})")  # fmt: skip
    return StoredStability(pd.read_parquet(path), meta, path)
