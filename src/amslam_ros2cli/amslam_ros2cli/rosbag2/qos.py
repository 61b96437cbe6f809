"""QoS profiles as rosbag2 stores them (``offered_qos_profiles``: a YAML list, metadata v9).

Policies are rmw's lower-case names (``keep_last``, ``reliable``, ``transient_local``,
``automatic``...); durations are ``{sec, nsec}``, infinite = ``{sec: 9223372036, nsec:
854775807}``. Bags of metadata version 8 or older stored the policies as rmw's enum integers:
:func:`from_yaml` reads both.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import yaml

NS_PER_S = 1_000_000_000
INFINITE_NS = 2**63 - 1
HISTORY = ('system_default', 'keep_last', 'keep_all', 'unknown')
RELIABILITY = ('system_default', 'reliable', 'best_effort', 'unknown', 'best_available')
DURABILITY = ('system_default', 'transient_local', 'volatile', 'unknown', 'best_available')
LIVELINESS = ('system_default', 'automatic', 'manual_by_node', 'manual_by_topic', 'unknown',
              'best_available')
PLAYBACK_DEPTH = 10


class QosFormatError(ValueError):
    """An offered_qos_profiles text that is not a list of QoS profiles."""


@dataclass(frozen=True)
class QosProfile:
    """One offered QoS profile; durations in nanoseconds (0 = unspecified)."""

    history: str = 'keep_last'
    depth: int = 10
    reliability: str = 'reliable'
    durability: str = 'volatile'
    deadline_ns: int = 0
    lifespan_ns: int = 0
    liveliness: str = 'system_default'
    liveliness_lease_duration_ns: int = 0
    avoid_ros_namespace_conventions: bool = False


def _duration(ns: int) -> dict[str, int]:
    ns = min(int(ns), INFINITE_NS)
    return {'sec': ns // NS_PER_S, 'nsec': ns % NS_PER_S}


def _duration_ns(value: Any, name: str) -> int:
    if not isinstance(value, dict) or 'sec' not in value or 'nsec' not in value:
        raise QosFormatError(f'{name} should be {{sec, nsec}}, got {value!r}')
    return min(int(value['sec']) * NS_PER_S + int(value['nsec']), INFINITE_NS)


def _policy(value: Any, names: Sequence[str], what: str) -> str:
    if isinstance(value, bool):
        raise QosFormatError(f'{what}: {value!r} is not a policy')
    if isinstance(value, int):
        if 0 <= value < len(names):
            return names[value]
        raise QosFormatError(f'{what}: no policy number {value}')
    if isinstance(value, str) and value in names:
        return value
    raise QosFormatError(f"{what}: unknown policy {value!r} (known: {', '.join(names)})")


def to_dict(profile: QosProfile) -> dict[str, Any]:
    """The profile as rosbag2 writes it (key order as rosbag2's)."""
    return {
        'history': profile.history, 'depth': int(profile.depth),
        'reliability': profile.reliability, 'durability': profile.durability,
        'deadline': _duration(profile.deadline_ns), 'lifespan': _duration(profile.lifespan_ns),
        'liveliness': profile.liveliness,
        'liveliness_lease_duration': _duration(profile.liveliness_lease_duration_ns),
        'avoid_ros_namespace_conventions': bool(profile.avoid_ros_namespace_conventions),
    }


def from_dict(data: Any) -> QosProfile:
    """A profile from rosbag2's mapping (strings of v9, or the integers of older bags)."""
    if not isinstance(data, dict):
        raise QosFormatError(f'a QoS profile should be a mapping, got {data!r}')
    try:
        return QosProfile(
            history=_policy(data.get('history', 'keep_last'), HISTORY, 'history'),
            depth=int(data.get('depth', 10)),
            reliability=_policy(data.get('reliability', 'reliable'), RELIABILITY,
                                'reliability'),
            durability=_policy(data.get('durability', 'volatile'), DURABILITY, 'durability'),
            deadline_ns=_duration_ns(data.get('deadline', _duration(0)), 'deadline'),
            lifespan_ns=_duration_ns(data.get('lifespan', _duration(0)), 'lifespan'),
            liveliness=_policy(data.get('liveliness', 'system_default'), LIVELINESS,
                               'liveliness'),
            liveliness_lease_duration_ns=_duration_ns(
                data.get('liveliness_lease_duration', _duration(0)), 'liveliness_lease_duration'),
            avoid_ros_namespace_conventions=bool(data.get('avoid_ros_namespace_conventions',
                                                          False)))
    except (TypeError, ValueError) as error:
        if isinstance(error, QosFormatError):
            raise
        raise QosFormatError(f'bad QoS profile {data!r}: {error}') from error


def to_yaml(profiles: Sequence[QosProfile]) -> str:
    """The ``offered_qos_profiles`` text of an MCAP channel (a YAML list)."""
    return yaml.safe_dump([to_dict(p) for p in profiles], default_flow_style=False,
                          sort_keys=False)


def from_yaml(text: str) -> list[QosProfile]:
    """Profiles from an ``offered_qos_profiles`` text ('' = none)."""
    if not text.strip():
        return []
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise QosFormatError(f'offered_qos_profiles is not YAML: {error}') from error
    if not isinstance(data, list):
        raise QosFormatError(f'offered_qos_profiles should be a list, got {type(data).__name__}')
    return [from_dict(item) for item in data]


def playback_profile(offers: Sequence[QosProfile]) -> QosProfile:
    """What ``ros2 bag play`` offers: the recorded profile when every publisher offered the
    same one (history aside: keep last 10, or the recorded depth when deeper), else rosbag2's
    default (reliable, volatile, keep last 10)."""
    if not offers:
        return QosProfile()
    first = offers[0]

    def key(p: QosProfile) -> tuple[Any, ...]:
        return (p.reliability, p.durability, p.deadline_ns, p.liveliness,
                p.liveliness_lease_duration_ns)

    if all(key(p) == key(first) for p in offers):
        depth = max([PLAYBACK_DEPTH, *(p.depth for p in offers)])
        return replace(first, history='keep_last', depth=depth)
    return QosProfile()


def from_rclpy(profile: Any) -> QosProfile:
    """A QosProfile of an rclpy QoSProfile (e.g. a TopicEndpointInfo's ``qos_profile``)."""
    return QosProfile(
        history=_policy(int(profile.history), HISTORY, 'history'),
        depth=int(profile.depth),
        reliability=_policy(int(profile.reliability), RELIABILITY, 'reliability'),
        durability=_policy(int(profile.durability), DURABILITY, 'durability'),
        deadline_ns=int(profile.deadline.nanoseconds),
        lifespan_ns=int(profile.lifespan.nanoseconds),
        liveliness=_policy(int(profile.liveliness), LIVELINESS, 'liveliness'),
        liveliness_lease_duration_ns=int(profile.liveliness_lease_duration.nanoseconds),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions))


def to_rclpy(profile: QosProfile) -> Any:
    """The rclpy QoSProfile of a QosProfile."""
    from rclpy.duration import Duration
    from rclpy.qos import (
        DurabilityPolicy,
        HistoryPolicy,
        LivelinessPolicy,
        QoSProfile,
        ReliabilityPolicy,
    )

    def duration(ns: int) -> Duration:
        return Duration(nanoseconds=0 if ns >= INFINITE_NS else ns)

    return QoSProfile(
        history=HistoryPolicy[profile.history.upper()], depth=max(int(profile.depth), 1),
        reliability=ReliabilityPolicy[profile.reliability.upper()],
        durability=DurabilityPolicy[profile.durability.upper()],
        deadline=duration(profile.deadline_ns), lifespan=duration(profile.lifespan_ns),
        liveliness=LivelinessPolicy[profile.liveliness.upper()],
        liveliness_lease_duration=duration(profile.liveliness_lease_duration_ns),
        avoid_ros_namespace_conventions=profile.avoid_ros_namespace_conventions)
