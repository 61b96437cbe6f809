"""Typed node parameters: checked values, descriptors, unknown overrides, runtime changes."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import pytest

from amslam_common.params import (
    ParameterError,
    check_overrides,
    check_value,
    declare_parameters,
    describe,
    param,
    specs,
)


@dataclass(frozen=True)
class Example:
    mode: str = param('a', 'the mode', choices=('a', 'b'))
    tau: float = param(0.8, 'a threshold', low=0.0, high=1.0)
    every: int = param(0, 'how often', low=0, read_only=False)
    flag: bool = param(True, 'a switch')


def test_values_are_checked_against_type_choices_and_range() -> None:
    table = specs(Example)
    assert check_value('tau', 1, *table['tau']) == 1.0  # an integer is a fine double
    with pytest.raises(ParameterError, match="'mode' is 'c', not one of: a, b"):
        check_value('mode', 'c', *table['mode'])
    with pytest.raises(ParameterError, match=r"'tau' is 1.5, outside \[0, 1\]"):
        check_value('tau', 1.5, *table['tau'])
    with pytest.raises(ParameterError, match="'flag' must be a bool"):
        check_value('flag', 1, *table['flag'])
    with pytest.raises(ParameterError, match="'every' must be an integer"):
        check_value('every', True, *table['every'])


def test_unknown_overrides_name_themselves_and_the_declared_ones() -> None:
    check_overrides('n', ['mode'], ['mode', 'use_sim_time', 'qos_overrides./x.depth'])
    with pytest.raises(ParameterError, match=r"n has no parameter 'mdoe' \(its parameters: "
                                             r"mode\)"):
        check_overrides('n', ['mode'], ['mdoe'])


def test_fields_need_param_and_describe_lists_them() -> None:
    @dataclass(frozen=True)
    class Bad:
        x: int = 1

    with pytest.raises(TypeError, match='param'):
        specs(Bad)
    assert 'mode [a string, default ' in describe(Example) and '(one of: a, b)' in describe(Example)


@pytest.fixture
def make_node() -> Iterator[Any]:
    import rclpy
    from rclpy.context import Context

    made: list[tuple[Any, Any]] = []

    def make(*overrides: str) -> Any:
        context = Context()
        args = ['--ros-args', *[a for o in overrides for a in ('-p', o)]]
        rclpy.init(args=args, context=context)
        node = rclpy.create_node('params_test', context=context)
        made.append((node, context))
        return node

    yield make
    for node, context in made:
        node.destroy_node()
        rclpy.shutdown(context=context)


def test_declared_with_descriptors_and_read_once(make_node: Any) -> None:
    node = make_node('mode:=b', 'tau:=1.0')
    params = declare_parameters(node, Example)
    assert params == Example(mode='b', tau=1.0)
    descriptor = node.describe_parameter('mode')
    assert descriptor.read_only and descriptor.description == 'the mode'
    assert descriptor.additional_constraints == 'one of: a, b'
    assert node.describe_parameter('tau').floating_point_range[0].to_value == 1.0


@pytest.mark.parametrize(('override', 'message'), [
    ('mdoe:=b', "params_test has no parameter 'mdoe'"),
    ('mode:=z', "'mode' is 'z', not one of: a, b"),
    ('tau:=yes', "'tau' must be a double"),
    ('tau:=1', r"'tau' must be a double, got 1 \(write 1.0: ROS does not take an integer"),
])
def test_a_bad_start_raises_parameter_error(make_node: Any, override: str, message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        declare_parameters(make_node(override), Example)


def test_runtime_changes_are_checked_and_read_only_refused(make_node: Any) -> None:
    from rclpy.parameter import Parameter

    node = make_node()
    seen: list[Example] = []
    declare_parameters(node, Example, on_change=seen.append)
    ok = node.set_parameters([Parameter('every', value=5)])[0]
    assert ok.successful and seen[-1].every == 5
    bad = node.set_parameters([Parameter('every', value=-1)])[0]
    assert not bad.successful and 'outside' in bad.reason and seen[-1].every == 5
    refused = node.set_parameters([Parameter('mode', value='a')])[0]
    assert not refused.successful and 'read-only' in refused.reason
