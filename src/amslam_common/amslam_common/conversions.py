"""numpy arrays <-> sensor_msgs/Image, shared by every node (no cv_bridge on PyPI).

Supported encodings: rgb8 ``uint8 [H, W, 3]``, mono8 ``uint8 [H, W]`` (masks: non-zero =
selected), 32FC1 ``float32 [H, W]`` (depth, metres), 32SC1 ``int32 [H, W]`` (instance ids).
Conversions from messages return read-only views on the message buffer (no copy).
"""

from __future__ import annotations

import sys
from typing import Any

import numpy as np

ENCODINGS: dict[str, tuple[np.dtype[Any], int]] = {
    'rgb8': (np.dtype(np.uint8), 3),
    'bgr8': (np.dtype(np.uint8), 3),
    'mono8': (np.dtype(np.uint8), 1),
    '32FC1': (np.dtype(np.float32), 1),
    '32SC1': (np.dtype(np.int32), 1),
}
_DEFAULT_ENCODING = {
    (np.dtype(np.uint8), 3): 'rgb8',
    (np.dtype(np.uint8), 1): 'mono8',
    (np.dtype(np.bool_), 1): 'mono8',
    (np.dtype(np.float32), 1): '32FC1',
    (np.dtype(np.int32), 1): '32SC1',
}


class ImageFormatError(ValueError):
    """An Image message or array that does not have the expected shape or encoding."""


def to_image_msg(image: np.ndarray, encoding: str | None = None, msg: Any = None) -> Any:
    """Fill (or create) a sensor_msgs/Image from an array; header left to the caller."""
    from sensor_msgs.msg import Image

    channels = 1 if image.ndim == 2 else image.shape[2]
    if image.ndim not in (2, 3):
        raise ImageFormatError(f'expected an [H, W] or [H, W, C] array, got shape {image.shape}')
    if image.dtype == np.bool_:
        image = image.astype(np.uint8)
    encoding = encoding or _DEFAULT_ENCODING.get((image.dtype, channels))
    if encoding not in ENCODINGS:
        raise ImageFormatError(f'no encoding for dtype {image.dtype} with {channels} channels')
    dtype, expected_channels = ENCODINGS[encoding]
    if image.dtype != dtype or channels != expected_channels:
        raise ImageFormatError(f'{encoding} needs {dtype} with {expected_channels} channels, '
                               f'got {image.dtype} with {channels}')
    msg = Image() if msg is None else msg
    msg.height, msg.width = int(image.shape[0]), int(image.shape[1])
    msg.encoding = encoding
    msg.is_bigendian = int(sys.byteorder == 'big')
    msg.step = int(image.shape[1] * channels * dtype.itemsize)
    msg.data = np.ascontiguousarray(image).tobytes()  # rclpy stores it as array('B')
    return msg


def from_image_msg(msg: Any, encoding: str | None = None) -> np.ndarray:
    """A read-only array view of an Image; ImageFormatError if it is malformed."""
    if encoding is not None and msg.encoding != encoding:
        raise ImageFormatError(f"expected encoding '{encoding}', got '{msg.encoding}'")
    if msg.encoding not in ENCODINGS:
        known = ', '.join(ENCODINGS)
        raise ImageFormatError(f"unsupported encoding '{msg.encoding}' (supported: {known})")
    dtype, channels = ENCODINGS[msg.encoding]
    row_bytes = msg.width * channels * dtype.itemsize
    if msg.step != row_bytes or len(msg.data) != msg.height * row_bytes:
        raise ImageFormatError(
            f'{msg.width}x{msg.height} {msg.encoding} needs step {row_bytes} and '
            f'{msg.height * row_bytes} bytes, got step {msg.step} and {len(msg.data)} bytes')
    flat = np.frombuffer(msg.data, dtype=np.uint8).view(dtype)
    flat.flags.writeable = False
    shape = (msg.height, msg.width) if channels == 1 else (msg.height, msg.width, channels)
    return flat.reshape(shape)


def mask_from_msg(msg: Any, height: int, width: int) -> np.ndarray | None:
    """A boolean [H, W] mask from a mono8 Image, None for an empty Image (moves).

    Raises ImageFormatError when the mask is not mono8 or not height x width.
    """
    if msg.height == 0 and msg.width == 0 and len(msg.data) == 0:
        return None
    pixels = from_image_msg(msg)
    if pixels.ndim != 2:
        raise ImageFormatError(f"a mask must be mono8, got '{msg.encoding}'")
    if pixels.shape != (height, width):
        raise ImageFormatError(f'mask is {msg.width}x{msg.height}, the image is {width}x{height}')
    return pixels != 0
