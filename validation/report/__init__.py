"""The report writer: sections (what every case, study and benchmark hands over), the markdown and
HTML writers, provenance, and ``build_report`` which runs everything and writes ``reports/``.

Only :mod:`.section` is imported here, so that computation modules can build a
:class:`~validation.report.section.Section` without pulling in the writer.
"""

from .section import Check, Section, failed_checks

__all__ = ["Check", "Section", "failed_checks"]
