"""mhbench: benchmark and dataset generation for multi-camera 3D multi-human tracking.

The public surface is small and explicit; heavy dependencies (bpy, cv2,
sklearn, matplotlib) are imported inside the functions that need them.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("mhbench")
except PackageNotFoundError:  # running from a source tree without install
    __version__ = "0+unknown"

__all__ = ["__version__"]
