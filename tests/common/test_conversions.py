"""numpy <-> sensor_msgs/Image."""

from __future__ import annotations

import numpy as np
import pytest

from amslam_common.conversions import (
    ImageFormatError,
    from_image_msg,
    mask_from_msg,
    to_image_msg,
)


@pytest.mark.parametrize('array, encoding', [
    (np.arange(2 * 3 * 3, dtype=np.uint8).reshape(2, 3, 3), 'rgb8'),
    (np.arange(6, dtype=np.uint8).reshape(2, 3), 'mono8'),
    (np.linspace(0.5, 9.5, 6, dtype=np.float32).reshape(2, 3), '32FC1'),
    (np.array([[1, -2, 70000], [3, 4, 5]], dtype=np.int32), '32SC1'),
])
def test_round_trip_is_exact(array: np.ndarray, encoding: str) -> None:
    msg = to_image_msg(array)
    assert msg.encoding == encoding
    assert msg.step == array.shape[1] * array.itemsize * (array.shape[2] if array.ndim == 3 else 1)
    back = from_image_msg(msg, encoding)
    assert back.dtype == array.dtype and np.array_equal(back, array)
    assert not back.flags.writeable


def test_bool_masks_become_mono8_and_back() -> None:
    mask = np.zeros((4, 5), bool)
    mask[1:3, 2:4] = True
    msg = to_image_msg(mask)
    assert msg.encoding == 'mono8'
    assert np.array_equal(mask_from_msg(msg, 4, 5), mask)


def test_empty_image_is_no_mask() -> None:
    from sensor_msgs.msg import Image

    assert mask_from_msg(Image(), 300, 300) is None


@pytest.mark.parametrize('mutate, message', [
    (lambda m: setattr(m, 'encoding', 'yuv422'), 'unsupported encoding'),
    (lambda m: setattr(m, 'step', 7), 'needs step'),
    (lambda m: setattr(m, 'data', bytes(5)), 'bytes'),
])
def test_malformed_images_are_refused(mutate, message: str) -> None:
    msg = to_image_msg(np.zeros((3, 4), np.uint8))
    mutate(msg)
    with pytest.raises(ImageFormatError, match=message):
        from_image_msg(msg)


def test_mask_of_wrong_size_or_type_is_refused() -> None:
    with pytest.raises(ImageFormatError, match='the image is 300x300'):
        mask_from_msg(to_image_msg(np.zeros((10, 10), np.uint8)), 300, 300)
    with pytest.raises(ImageFormatError, match='mono8'):
        mask_from_msg(to_image_msg(np.zeros((300, 300, 3), np.uint8)), 300, 300)
    with pytest.raises(ImageFormatError, match='no encoding'):
        to_image_msg(np.zeros((2, 2), np.float64))
