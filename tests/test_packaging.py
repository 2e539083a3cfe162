"""pyproject.toml lists every folder of the distribution, so a normal (non-editable)
install has all of it: an editable install imports unlisted folders anyway, which hides
the omission until a user runs ``pip install .``."""

from __future__ import annotations

import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_every_package_folder_is_listed() -> None:
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    setuptools = config["tool"]["setuptools"]
    listed = set(setuptools["packages"])
    found = set()
    for name, folder in setuptools["package-dir"].items():
        base = ROOT / folder
        for path in [base, *(p for p in base.rglob("*") if p.is_dir())]:
            if path.name == "__pycache__" or not any(path.iterdir()):
                continue
            parts = path.relative_to(base).parts
            found.add(".".join([name, *parts]))
    missing = sorted(found - listed)
    assert not missing, f"folders missing from [tool.setuptools] packages: {missing}"
