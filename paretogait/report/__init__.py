"""Reports of stored studies: matplotlib figures (PNG), a stick-figure GIF and one HTML page.

:func:`build_report` writes, for one evaluation (the best by default) and the
whole study, the files listed in ``docs/report.md`` into a folder;
:func:`compare_report` draws the best predictions of several studies on one
set of axes.  The command line is ``paretogait study report`` and
``paretogait study compare``.
"""

from paretogait.report.build import ReportResult, build_report, compare_report

__all__ = ["ReportResult", "build_report", "compare_report"]
