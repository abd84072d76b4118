"""Where a report comes from: git revision, package versions, machine and environment."""

from __future__ import annotations

import datetime
import importlib.metadata
import os
import platform
import subprocess
import sys
from pathlib import Path

__all__ = ["PACKAGES", "provenance"]

#: Packages whose installed versions head the report.
PACKAGES = (
    "mujoco",
    "pin",
    "example-robot-data",
    "numpy",
    "scipy",
    "pandas",
    "matplotlib",
    "bipedal-testbed",
)


def _git(*args) -> str:
    try:
        return subprocess.run(
            ["git", *args], capture_output=True, text=True, check=True, cwd=Path(__file__).parent
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def provenance() -> dict:
    """Git revision (and whether tracked files differ from it), UTC date, Python, platform, CPU
    count, the versions of :data:`PACKAGES` and ``MUJOCO_GL``."""
    versions = {}
    for p in PACKAGES:
        try:
            versions[p] = importlib.metadata.version(p)
        except importlib.metadata.PackageNotFoundError:
            versions[p] = "not installed"
    dirty = _git("status", "--porcelain", "--untracked-files=no")
    return {
        "git_revision": _git("rev-parse", "HEAD"),
        "git_dirty": bool(dirty) if dirty != "unknown" else "unknown",
        "date_utc": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M:%S"),
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "cpu_count": os.cpu_count(),
        "packages": versions,
        "MUJOCO_GL": os.environ.get("MUJOCO_GL", ""),
    }
