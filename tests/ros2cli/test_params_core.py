"""ros2 param's pure core: typing of command-line values, output shapes, the dump file."""

from __future__ import annotations

import pytest
import yaml
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    ParameterValue,
)

from amslam_ros2cli import params


@pytest.mark.parametrize('text, kind, expected', [
    ('true', ParameterType.PARAMETER_BOOL, True),
    ('3', ParameterType.PARAMETER_INTEGER, 3),
    ('0.5', ParameterType.PARAMETER_DOUBLE, 0.5),
    ('oracle', ParameterType.PARAMETER_STRING, 'oracle'),
    ('[1, 2]', ParameterType.PARAMETER_INTEGER_ARRAY, [1, 2]),
    ('[0.5, 1.5]', ParameterType.PARAMETER_DOUBLE_ARRAY, [0.5, 1.5]),
    ('[true, false]', ParameterType.PARAMETER_BOOL_ARRAY, [True, False]),
    ("['a', 'b']", ParameterType.PARAMETER_STRING_ARRAY, ['a', 'b']),
    ('[1, a]', ParameterType.PARAMETER_STRING, '[1, a]'),        # mixed list: the text
    ('{a: 1', ParameterType.PARAMETER_STRING, '{a: 1'),          # not YAML: the text
    ('', ParameterType.PARAMETER_STRING, ''),
])
def test_values_are_typed_as_ros2cli_guesses(text: str, kind: int, expected: object) -> None:
    value = params.value_from_string(text)
    assert value.type == kind
    assert params.python_value(value) == expected


def test_get_line_has_ros2cli_labels() -> None:
    assert params.get_line(params.value_from_string('oracle')) == 'String value is: oracle'
    assert params.get_line(params.value_from_string('[1, 2]')) == 'Integer values are: [1, 2]'
    assert params.get_line(params.value_from_string('0.25'), hide_type=True) == '0.25'
    assert params.get_line(ParameterValue()) == 'Parameter not set.'
    with pytest.raises(params.ParameterTypeError, match='Unknown parameter type'):
        params.get_line(ParameterValue(type=99))


def test_byte_arrays_are_lists_of_ints() -> None:
    value = ParameterValue(type=ParameterType.PARAMETER_BYTE_ARRAY,
                           byte_array_value=[b'\x01', b'\x02'])
    assert params.python_value(value) == [1, 2]


def test_list_lines_sorted_with_types_and_filter() -> None:
    names = ['rate', 'count', 'use_sim_time']
    assert params.list_lines(names) == ['  count', '  rate', '  use_sim_time']
    types = {'rate': ParameterType.PARAMETER_DOUBLE, 'count': ParameterType.PARAMETER_INTEGER}
    assert params.list_lines(['rate', 'count'], types) == [
        '  count (type: integer)', '  rate (type: double)']
    assert params.list_lines(names, pattern='^r') == ['  rate']


def test_describe_lines_show_constraints() -> None:
    descriptor = ParameterDescriptor(
        name='rate', type=ParameterType.PARAMETER_DOUBLE, description='per step', read_only=True,
        floating_point_range=[FloatingPointRange(from_value=0.0, to_value=1.0, step=0.5)])
    assert params.describe_lines(descriptor) == [
        'Parameter name: rate', '  Type: double', '  Description: per step', '  Constraints:',
        '    Read only: true', '    Min value: 0.0', '    Max value: 1.0', '    Step: 0.5']
    ints = ParameterDescriptor(name='n', type=ParameterType.PARAMETER_INTEGER,
                               integer_range=[IntegerRange(from_value=1, to_value=9, step=0)])
    assert params.describe_lines(ints)[-2:] == ['    Min value: 1', '    Max value: 9']


def test_dump_nests_dotted_names_under_the_node() -> None:
    text = params.dump_yaml('mapping_node', {
        'local_predictor': 'oracle', 'planner.map_wait_s': 2.0, 'planner.use_backup': True,
        'names': ['a', 'b'], 'unset': None})
    assert text.startswith('/mapping_node:\n  ros__parameters:\n')
    assert yaml.safe_load(text) == {'/mapping_node': {'ros__parameters': {
        'local_predictor': 'oracle', 'names': ['a', 'b'], 'unset': None,
        'planner': {'map_wait_s': 2.0, 'use_backup': True}}}}


def test_absolute_node_name() -> None:
    assert params.absolute_node_name('mapping_node') == '/mapping_node'
    assert params.absolute_node_name('/ns/mapping_node') == '/ns/mapping_node'
