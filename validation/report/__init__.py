"""The report writer: sections (what every case, study and benchmark hands over), the markdown and
HTML writers, provenance, and ``build_report`` which runs everything and writes ``reports/``.

Modules: :mod:`.section` (``Check``, ``Section``), :mod:`.provenance` (git revision, package
versions, machine), :mod:`.markdown` (``summary.md`` and the CSV tables), :mod:`.html`
(``index.html``), :mod:`.sections` (the report's own sections: Section V, impacts, robots,
models) and :mod:`.build` (``build_report``).

Only :mod:`.section` is imported here, so that computation modules can build a
:class:`~validation.report.section.Section` without pulling in the writer.
"""

from .section import Check, Section, failed_checks

__all__ = ["Check", "Section", "failed_checks"]
