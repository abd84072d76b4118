"""What every case, study and benchmark hands to the report: a :class:`Section`.

A section has a title, some markdown text, tables (pandas, units in column names), figures (PNG
files written into the report's figure folder), a JSON-able summary and regression checks
(:class:`Check`: a measured value against its bound), and optionally videos. The report
generator renders sections to markdown and HTML; tests assert that every check passes.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

__all__ = ["Check", "Section", "error_section", "failed_checks"]


@dataclass(frozen=True)
class Check:
    """``value`` compared with ``bound``: ``kind`` is ``"<="`` or ``">="``."""

    name: str
    value: float
    bound: float
    kind: str = "<="
    unit: str = ""

    def __post_init__(self):
        if self.kind not in ("<=", ">="):
            raise ValueError(f"check {self.name!r}: kind must be '<=' or '>=', got {self.kind!r}")

    @property
    def passed(self) -> bool:
        v = float(self.value)
        if v != v:  # nan never passes
            return False
        return v <= self.bound if self.kind == "<=" else v >= self.bound

    def as_row(self) -> dict:
        return {
            "check": self.name,
            "value": float(self.value),
            "bound": f"{self.kind} {self.bound:g}",
            "unit": self.unit,
            "passed": self.passed,
        }


@dataclass
class Section:
    key: str
    title: str
    text: str = ""
    tables: list[tuple[str, pd.DataFrame]] = field(default_factory=list)
    figures: list[tuple[str, Path]] = field(default_factory=list)
    summary: dict = field(default_factory=dict)
    checks: list[Check] = field(default_factory=list)
    wall_s: float = 0.0
    #: videos (caption, MP4 or GIF file in the report folder), shown after the figures
    videos: list[tuple[str, Path]] = field(default_factory=list)

    def checks_table(self) -> pd.DataFrame:
        return pd.DataFrame([c.as_row() for c in self.checks])

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)


def failed_checks(sections) -> list[tuple[str, Check]]:
    return [(s.key, c) for s in sections for c in s.checks if not c.passed]


def error_section(key: str, title: str, exc: BaseException, *, kind: str = "") -> Section:
    """A section recording a case or study that could not be run: its error in the text and the
    summary, and one failing check ``<key>: ran`` (value 0, bound >= 1), so that a report or
    ``validate --all`` shows it and fails at the end without losing the sections that passed."""
    err = f"{type(exc).__name__}: {exc}"
    sec = Section(
        key,
        title,
        text=f"**This section did not run.** `{err}`",
        summary={"kind": kind, "error": err, "metrics": {}},
    )
    sec.checks = [Check(f"{key}: ran", 0.0, 1.0, ">=")]
    return sec
