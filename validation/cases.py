"""Bundled case files (``validation/cases/*.toml``) and how a name on the command line finds one."""

from __future__ import annotations

from pathlib import Path

CASES_DIR = Path(__file__).with_name("cases")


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
