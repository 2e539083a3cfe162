"""``mhbench report RESULTS... -o SITE [--open] [--serve [--port P]]``: build, then show."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

from mhbench.errors import MhbenchError

__all__ = ["report"]


def report(
    results: Sequence[Path],
    output: Path,
    *,
    open_browser: bool = False,
    serve: bool = False,
    port: int = 8000,
    echo: Callable[[str], None] = print,
) -> Path:
    """Build the site of ``results`` into ``output`` and print its index path; then open it
    (``file://``) or serve it on localhost until Ctrl-C. Returns the index path."""
    from mhbench.reports.serve import open_in_browser, serve_site
    from mhbench.reports.site import build_site

    index = build_site(list(results), output)
    echo(str(index))
    if serve:
        try:
            serve_site(
                index.parent,
                port,
                on_ready=lambda url: echo(f"serving {url} (Ctrl-C stops)"),
                open_browser=open_browser,
            )
        except OSError as exc:
            raise MhbenchError(f"cannot serve on 127.0.0.1:{port}: {exc.strerror or exc}") from None
    elif open_browser and not open_in_browser(index.resolve().as_uri()):
        echo("no web browser could be started; open the path above")
    return index
