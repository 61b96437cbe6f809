"""LatestSerialized: the newest message decoded once, on demand; a malformed one reported once
and the last good one kept."""

from __future__ import annotations

from amslam_common.lazy_topic import LatestSerialized, rclpy_decoder


def test_nothing_is_decoded_until_asked_and_then_only_the_newest_once() -> None:
    decoded: list[bytes] = []
    latest = LatestSerialized(lambda data: decoded.append(data) or data.decode())
    assert latest.latest() is None
    for k in range(5):
        latest.put(f'map {k}'.encode())
    assert decoded == [] and latest.arrivals == 5
    assert latest.latest() == 'map 4' and latest.latest() == 'map 4'
    assert decoded == [b'map 4']


def test_a_malformed_message_is_reported_once_and_the_last_good_one_stays() -> None:
    errors: list[str] = []

    def decode(data: bytes) -> int:
        return int(data)

    latest = LatestSerialized(decode, lambda err: errors.append(type(err).__name__))
    latest.put(b'7')
    assert latest.latest() == 7
    latest.put(b'garbage')
    assert latest.latest() == 7 and latest.latest() == 7
    assert errors == ['ValueError']
    latest.put(b'8')
    assert latest.latest() == 8 and errors == ['ValueError']


def test_garbage_before_any_good_message_is_none() -> None:
    latest = LatestSerialized(lambda data: int(data))
    latest.put(b'not a number')
    assert latest.latest() is None


def test_the_rclpy_decoder_round_trips_a_message() -> None:
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String

    latest = LatestSerialized(rclpy_decoder(String, lambda msg: msg.data))
    latest.put(serialize_message(String(data='hello')))
    assert latest.latest() == 'hello'
    latest.put(b'\x00\x01')  # not a CDR String: rclpy refuses it, the good one stays
    assert latest.latest() == 'hello'
