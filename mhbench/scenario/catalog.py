"""The built-in scenarios that mirror the paper's experiments (§4.1, §5)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import yaml

from mhbench.errors import UserInputError

__all__ = ["base_path", "builtin_names", "builtin_path", "builtin_summary", "resolve_scenario"]

_PACKAGE = "mhbench.scenario"


def _folder() -> Path:
    return Path(str(resources.files(_PACKAGE) / "builtin"))


def builtin_names() -> list[str]:
    """Names of the built-in scenarios, sorted."""
    return sorted(p.stem for p in _folder().glob("*.yaml"))


def builtin_path(name: str) -> Path:
    """Path of a built-in scenario file; `UserInputError` with the valid names otherwise."""
    path = _folder() / f"{name}.yaml"
    if not path.is_file():
        import difflib

        names = builtin_names()
        close = difflib.get_close_matches(name, names, n=1)
        hint = f" Did you mean {close[0]!r}?" if close else ""
        raise UserInputError(
            f"no built-in scenario named {name!r}.{hint} Built-in scenarios: {', '.join(names)}."
        )
    return path


def base_path(name: str) -> Path:
    """A file a scenario can ``extends:``: a built-in base (``paper-lab``) or scenario."""
    path = _folder() / "bases" / f"{name}.yaml"
    return path if path.is_file() else builtin_path(name)


def builtin_summary(name: str) -> str:
    """First line of a built-in scenario's description."""
    data = yaml.safe_load(builtin_path(name).read_text(encoding="utf-8"))
    return str(data.get("description", "")).strip().splitlines()[0] if data else ""


def resolve_scenario(ref: str | Path) -> Path:
    """A scenario file path, or the name of a built-in scenario, to a file path."""
    path = Path(ref)
    if path.suffix in (".yaml", ".yml") or path.exists() or "/" in str(ref):
        return path
    return builtin_path(str(ref))
