"""Look at a built site: open it in a web browser, or serve it on localhost (stdlib only)."""

from __future__ import annotations

import contextlib
import functools
import http.server
import webbrowser
from collections.abc import Callable
from pathlib import Path

__all__ = ["make_server", "open_in_browser", "serve_site"]


def open_in_browser(url: str) -> bool:
    """Ask the desktop's web browser to open ``url``; False when none could be started."""
    return webbrowser.open(url)


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format: str, *args: object) -> None:  # one line per request is noise
        pass


def make_server(site: Path, port: int = 8000) -> http.server.ThreadingHTTPServer:
    """An HTTP server of the folder ``site`` on 127.0.0.1:``port`` (0: a free port), not yet
    serving. Raises OSError when the port is taken."""
    handler = functools.partial(_QuietHandler, directory=str(site))
    return http.server.ThreadingHTTPServer(("127.0.0.1", port), handler)


def serve_site(
    site: Path,
    port: int = 8000,
    on_ready: Callable[[str], None] | None = None,
    open_browser: bool = False,
) -> None:
    """Serve the folder ``site`` on http://127.0.0.1:``port``/ until interrupted (Ctrl-C).

    ``port`` 0 picks a free port; ``on_ready`` gets the index URL once the
    server listens. Raises OSError when the port is taken.
    """
    with make_server(site, port) as server:
        url = f"http://127.0.0.1:{server.server_address[1]}/index.html"
        if on_ready is not None:
            on_ready(url)
        if open_browser:
            open_in_browser(url)
        with contextlib.suppress(KeyboardInterrupt):
            server.serve_forever()
