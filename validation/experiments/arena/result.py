"""The arena as one typed result (:class:`ArenaResult`, :func:`run_arena`): the leaderboard of
every model on a stored gait-log dataset, the verdicts of its claims and the regression checks
of the dataset it read (:class:`ArenaChecks`), read by attribute by the command line and the
report."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from reduced_model.models.registry import get_model
from reduced_model.models.registry import models as registered_models

from ...results import Check, CheckSet
from .leaderboard import CLAIMS, REFERENCE, decide, leaderboard
from .logs import BUNDLED_DIR, GaitLog, read_dataset

__all__ = [
    "ArenaChecks",
    "ArenaResult",
    "run_arena",
    "run_report_arena",
    "leaderboard_key",
    "STORED_NAME",
    "REPORT_HORIZON",
    "arena_checks",
    "MIN_REPEATS",
]

#: Fewest seeded repeats of a (robot, case, leg share) for its interval over the repeats to mean
#: anything: a percentile bootstrap over two values is the two values.
MIN_REPEATS = 3


@dataclass(frozen=True)
class ArenaChecks(CheckSet):
    """The checks of the dataset the leaderboard read: ``logs_fell``, logs whose walk stopped
    before its last strike (a log that fell is scored on fewer steps than its repeats);
    ``repeats_min``, the fewest seeded repeats of any (robot, case, leg share)."""

    logs_fell: Check
    repeats_min: Check


def arena_checks(logs: list[GaitLog]) -> ArenaChecks:
    """The :class:`ArenaChecks` of ``logs``."""
    fell = sum(1 for lg in logs if lg.entry["stop_reason"] != "steps")
    repeats: dict[tuple, int] = {}
    for lg in logs:
        e = lg.entry
        key = (e["robot"], e["case"], e["leg_share"])
        repeats[key] = repeats.get(key, 0) + 1
    return ArenaChecks(
        logs_fell=Check("arena: logs that stopped before their last strike", float(fell), 0.0,
                        "<=", "logs"),
        repeats_min=Check("arena: fewest seeded repeats of a (robot, case, leg share)",
                          float(min(repeats.values(), default=0)), float(MIN_REPEATS), ">=",
                          "repeats"),
    )  # fmt: skip


@dataclass(frozen=True)
class ArenaResult:
    """``leaderboard``: :func:`validation.experiments.arena.leaderboard.leaderboard`'s table;
    ``claims``: one :func:`~validation.experiments.arena.leaderboard.decide` record per claim of
    :data:`~validation.experiments.arena.leaderboard.CLAIMS`; ``logs``: how many logs were read,
    from ``folder``; ``checks``: the dataset's :class:`ArenaChecks`; ``reference``: the model every
    skill is against."""

    leaderboard: pd.DataFrame
    claims: tuple[dict, ...]
    logs: int
    folder: Path
    checks: ArenaChecks
    reference: str = REFERENCE


def run_arena(folder: Path | str, models, *, horizon: int = 0, progress=None) -> ArenaResult:
    """Score ``models`` on the dataset in ``folder`` (no MuJoCo) and decide the claims.

    Raises:
        ValueError: a folder without a dataset of this schema, a negative ``horizon``, or no
            model to score.
    """
    if horizon < 0:
        raise ValueError(f"horizon must be >= 0 steps, got {horizon}")
    models = list(models)
    if not models:
        raise ValueError("run_arena needs at least one model to score, got none")
    logs = read_dataset(folder)
    board = leaderboard(
        logs, models, reference=get_model(REFERENCE), horizon=horizon, progress=progress
    )
    claims = tuple(decide(board, c) for c in CLAIMS)
    return ArenaResult(board, claims, len(logs), Path(folder), checks=arena_checks(logs))


#: The stored leaderboard of the report's arena, beside the logs it scores.
STORED_NAME = "leaderboard.parquet"
#: The steps the report's closed loops walk on their own from the first scored strike.
REPORT_HORIZON = 4
_META_KEY = b"testbed.arena"


def leaderboard_key(folder: Path | str, model_names) -> dict:
    """What a stored leaderboard was computed from: the hash of the dataset's manifest (the logs),
    a content hash of the code that scores them (the models and the comparison:
    :func:`validation.experiments.studies.table.code_hash`) and the models' names. A stored
    leaderboard is fresh only under the same key."""
    import hashlib

    from ..studies.table import code_hash

    manifest = Path(folder) / "manifest.json"
    data = manifest.read_bytes() if manifest.exists() else b""
    return {
        "manifest_sha256": hashlib.sha256(data).hexdigest()[:16],
        "code_hash": code_hash(),
        "models": sorted(model_names),
    }


def _read_stored(path: Path, key: dict) -> pd.DataFrame | None:
    import json

    import pyarrow.parquet as pq

    if not path.exists():
        return None
    try:
        table = pq.read_table(path)
    except (OSError, ValueError):
        return None
    raw = (table.schema.metadata or {}).get(_META_KEY)
    if raw is None or json.loads(raw) != key:
        return None
    return table.to_pandas()


def _write_stored(path: Path, board: pd.DataFrame, key: dict) -> None:
    import json
    import os

    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(board, preserve_index=False)
    table = table.replace_schema_metadata({**(table.schema.metadata or {}),
                                           _META_KEY: json.dumps(key).encode()})  # fmt: skip
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        pq.write_table(table, tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def run_report_arena(folder: Path | str = BUNDLED_DIR, *, progress=None) -> ArenaResult:
    """The report's arena: every registered model (:func:`reduced_model.models.registry.models`)
    scored one step ahead, and the closed-loop models walking on their own for
    :data:`REPORT_HORIZON` steps, on the dataset in ``folder`` (default: the bundled logs,
    ``reports/arena``), no MuJoCo re-run. The leaderboard is stored beside the logs
    (:data:`STORED_NAME`, with its :func:`leaderboard_key`) and read back while its key holds:
    scored again only when the logs, the scoring code or the models changed."""
    say = progress or (lambda m: None)
    models = registered_models()
    folder = Path(folder)
    key = {**leaderboard_key(folder, models), "horizon": REPORT_HORIZON}
    path = folder / STORED_NAME
    board = _read_stored(path, key)
    logs = read_dataset(folder)
    if board is None:
        say(f"arena: scoring {len(models)} models on {len(logs)} logs (no fresh {STORED_NAME})")
        res = run_arena(folder, list(models.values()), horizon=REPORT_HORIZON, progress=progress)
        try:
            _write_stored(path, res.leaderboard, key)
        except OSError as exc:  # a read-only checkout: the result stands, unstored
            say(f"arena: could not store {path}: {exc}")
        return res
    say(f"arena: read the stored leaderboard {path.name} (same logs, code and models)")
    claims = tuple(decide(board, c) for c in CLAIMS)
    return ArenaResult(board, claims, len(logs), folder, checks=arena_checks(logs))
