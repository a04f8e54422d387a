"""Reports: PNG figures, Table 2 (CSV / Markdown), animations and a PDF from run folders."""

from reports.build import build_report

__all__ = ["build_report"]
