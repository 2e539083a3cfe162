"""Templates and the pieces every page shares.

Jinja2 renders every page with autoescaping on and strict undefined names,
so every user string (tracker, scenario, parameter, path) is escaped; no
template marks a user string safe.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mhbench.reports.leaderboard import format_value, params_text
from mhbench.reports.runs import Run
from mhbench.reports.scene import Scene
from mhbench.reports.summary import text_of

if TYPE_CHECKING:
    import jinja2

__all__ = ["Entry", "Plot", "environment", "slug", "sort_key", "write_page"]


@dataclass(frozen=True)
class Plot:
    """A figure on a page: ``file`` relative to the page, ``caption`` says what it shows."""

    anchor: str
    title: str
    file: str
    caption: str


@dataclass(frozen=True, eq=False)
class Entry:
    """A run as the site shows it: its scene (None when the dataset is gone), the scenario
    name, and ``page``, the folder of its page under ``runs/`` (``[a-z0-9-]`` only)."""

    run: Run
    scene: Scene | None
    scenario: str
    page: str

    @property
    def href(self) -> str:
        """Link to the run page from the site root."""
        return f"runs/{self.page}/index.html"


def slug(text: str, limit: int = 48) -> str:
    """Lowercase ``[a-z0-9-]`` form of ``text`` (for file names), at most ``limit`` characters."""
    s = re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")[:limit].strip("-")
    return s or "run"


def sort_key(value: float | None) -> str:
    """A number as the page's sort script reads it (``data-sort``): empty for None or NaN."""
    if value is None or math.isnan(value):
        return ""
    if math.isinf(value):
        return "Infinity" if value > 0 else "-Infinity"
    return repr(float(value))


def environment() -> jinja2.Environment:
    """The template environment (package templates, autoescape, strict undefined)."""
    import jinja2

    env = jinja2.Environment(
        loader=jinja2.PackageLoader("mhbench.reports", "templates"),
        autoescape=True,
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
    )
    env.filters["num"] = format_value
    env.filters["text"] = text_of
    env.filters["params"] = params_text
    env.filters["sortkey"] = sort_key
    return env


def write_page(env: jinja2.Environment, template: str, path: Path, **context: Any) -> None:
    """Render ``template`` with ``context`` into ``path`` (UTF-8)."""
    from mhbench import __version__

    path.parent.mkdir(parents=True, exist_ok=True)
    html = env.get_template(template).render(mhbench_version=__version__, **context)
    path.write_text(html, encoding="utf-8")
