"""Errors that reach the user as one readable message (the CLI prints them, exit 2)."""

from __future__ import annotations

__all__ = ["MhbenchError", "UserInputError"]


class MhbenchError(Exception):
    """Base class of every error mhbench raises on purpose."""


class UserInputError(MhbenchError):
    """Bad input from the user: a file, a field or a command-line value.

    The message is complete and self-contained: it names the file (and line
    where known), the field, and what was expected.
    """
