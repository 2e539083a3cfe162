"""The rules for names that become folder and file names: cameras and lighting states
(1-64 characters from ``A-Z a-z 0-9 _ . -``, starting with a letter or digit) and
scenarios (the same, up to 200). Kept apart so the scenario DSL and the dataset format
share them without importing each other."""

from __future__ import annotations

import re

__all__ = ["FOLDER_NAME_PATTERN", "FOLDER_NAME_RULE", "NAME_PATTERN", "NAME_RULE"]

NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}")
NAME_RULE = "1-64 characters from A-Z a-z 0-9 _ . - starting with a letter or digit"
FOLDER_NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,199}")
"""A scenario's name, which names its dataset folder: the same characters, up to 200 (the
variants of a sweep append their values; file systems stop at 255 bytes)."""
FOLDER_NAME_RULE = "1-200 characters from A-Z a-z 0-9 _ . - starting with a letter or digit"
