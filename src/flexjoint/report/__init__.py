"""HTML reports of scenario runs: self-contained pages (inline PNG figures, no external
resources) with the claims table (claim, published, ours, verdict) and the figures."""

from flexjoint.report.html import render_report
from flexjoint.report.rundir import write_report_dir, write_scenario_dir

__all__ = ["render_report", "write_scenario_dir", "write_report_dir"]
