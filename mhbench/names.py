"""The one rule for names that become folder and file names (scenarios, cameras,
lighting states): 1-64 characters from ``A-Z a-z 0-9 _ . -``, starting with a letter or
digit. Kept apart so the scenario DSL and the dataset format share it without importing
each other."""

from __future__ import annotations

import re

__all__ = ["NAME_PATTERN", "NAME_RULE"]

NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}")
NAME_RULE = "1-64 characters from A-Z a-z 0-9 _ . - starting with a letter or digit"
