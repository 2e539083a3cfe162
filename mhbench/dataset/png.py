"""PNG encoding and decoding of BGR uint8 images (OpenCV, imported lazily)."""

from __future__ import annotations

import struct

import numpy as np

from mhbench.errors import UserInputError

__all__ = [
    "PNG_COMPRESSION",
    "PNG_SIGNATURE",
    "check_bgr",
    "decode_png",
    "encode_png",
    "png_size",
]

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
#: zlib level used for every PNG mhbench encodes (fixed, so bytes are reproducible).
PNG_COMPRESSION = 3


def check_bgr(image: object, what: str) -> np.ndarray:
    """Return ``image`` if it is an (H, W, 3) uint8 array, else raise :class:`UserInputError`."""
    if (
        not isinstance(image, np.ndarray)
        or image.dtype != np.uint8
        or image.ndim != 3
        or (image.shape[2] != 3)
    ):
        got = (
            f"array of shape {image.shape} and dtype {image.dtype}"
            if isinstance(image, np.ndarray)
            else type(image).__name__
        )
        raise UserInputError(
            f"{what}: expected an (H, W, 3) uint8 BGR image or PNG bytes, got {got}"
        )
    if image.shape[0] == 0 or image.shape[1] == 0:
        raise UserInputError(f"{what}: image of shape {image.shape} is empty")
    return image


def encode_png(image: np.ndarray, what: str = "image") -> bytes:
    """PNG bytes of an (H, W, 3) uint8 BGR image: fixed compression, no metadata chunks."""
    import cv2

    ok, buf = cv2.imencode(
        ".png",
        np.ascontiguousarray(check_bgr(image, what)),
        [cv2.IMWRITE_PNG_COMPRESSION, PNG_COMPRESSION],
    )
    if not ok:
        raise UserInputError(f"{what}: OpenCV could not encode the image as PNG")
    return buf.tobytes()


def decode_png(data: bytes, what: str) -> np.ndarray:
    """Decode PNG bytes to an (H, W, 3) uint8 BGR array (alpha dropped, 16-bit scaled to 8)."""
    import cv2

    if not data.startswith(PNG_SIGNATURE):
        raise UserInputError(f"{what}: not a PNG file")
    image = cv2.imdecode(np.frombuffer(data, dtype=np.uint8), cv2.IMREAD_COLOR)
    if image is None:
        raise UserInputError(f"{what}: PNG data is corrupt and cannot be decoded")
    return image


def png_size(head: bytes) -> tuple[int, int] | None:
    """``(width, height)`` from the first 24 bytes of a PNG, or None if they are not a PNG header."""
    if len(head) < 24 or not head.startswith(PNG_SIGNATURE) or head[12:16] != b"IHDR":
        return None
    width, height = struct.unpack(">II", head[16:24])
    return int(width), int(height)
