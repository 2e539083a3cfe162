"""Scratch arrays reused frame after frame, per thread.

A tracker's step allocates many full-frame temporaries; in its process (a
gigabyte of decoded frames, arrays of every size coming and going) a fresh
one often lands on memory the allocator has just given back to the system,
and touching it costs page faults: a 640x480 integral table took 1.05 ms
fresh against 0.12 ms reused (the tracker on the 640x480 render of
``paper-five-targets``, 2026-12-18). `scratch` hands out one array per
purpose, size and thread; it is valid until the next call for that purpose
and must not leave the function that asked for it.
"""

from __future__ import annotations

import threading

import numpy as np
from numpy.typing import DTypeLike

__all__ = ["scratch"]

_local = threading.local()


def scratch(purpose: str, shape: tuple[int, ...], dtype: DTypeLike) -> np.ndarray:
    """An uninitialised array of ``shape`` and ``dtype``, the same one on every call of this
    thread with the same ``purpose``, shape and dtype."""
    arrays = _local.__dict__.setdefault("arrays", {})
    key = (purpose, tuple(shape), np.dtype(dtype).str)
    if key not in arrays:
        arrays[key] = np.empty(shape, dtype=dtype)
    return arrays[key]
