"""Static HTML reports of evaluation results: a leaderboard, a page per run, comparisons.

``build_site(results_dirs, out_dir)`` turns the folders ``mhbench eval`` /
``mhbench score`` write into a static site (see :mod:`mhbench.reports.site`);
``write_run_report(results_dir)`` does it for one ``eval`` output folder and
``write_suite_report(suite_dir)`` for a ``suite`` folder.
Matplotlib and Jinja2 are imported only when a site is built.
"""

from mhbench.reports.runs import Run, find_run_folders, load_run, load_runs
from mhbench.reports.site import build_site, write_run_report, write_suite_report

__all__ = [
    "Run",
    "build_site",
    "find_run_folders",
    "load_run",
    "load_runs",
    "write_run_report",
    "write_suite_report",
]
