"""ros2 param list | get | set | describe | dump, over the standard rcl_interfaces services."""

from __future__ import annotations

import sys
from typing import Any

from amslam_ros2cli import params
from amslam_ros2cli.graph import (
    ServiceTimeoutError,
    call_service,
    cli_node,
    full_node_name,
    settle,
    visible_nodes,
    wait_for,
)


class ParamError(RuntimeError):
    """What ros2 param reports on stderr before exiting 1."""


def _node_visible(node: Any, name: str) -> bool:
    return any(full_node_name(n, ns) == name for n, ns in visible_nodes(node))


def _require_node(node: Any, name: str, timeout_s: float) -> None:
    if not wait_for(node, lambda: _node_visible(node, name), timeout_s):
        raise ParamError('Node not found')


def _call(node: Any, node_name: str, service: str, request: Any, timeout_s: float) -> Any:
    srv_types = {
        'list_parameters': 'ListParameters', 'get_parameters': 'GetParameters',
        'set_parameters': 'SetParameters', 'describe_parameters': 'DescribeParameters',
    }
    from rcl_interfaces import srv

    srv_type = getattr(srv, srv_types[service])
    try:
        return call_service(node, srv_type, f'{node_name}/{service}', request,
                            timeout_s=None, ready_timeout_s=timeout_s)
    except ServiceTimeoutError as error:
        raise ParamError(f'{error} (does {node_name} start its parameter services?)') from error


def _names(node: Any, node_name: str, timeout_s: float) -> list[str]:
    from rcl_interfaces.srv import ListParameters

    return list(_call(node, node_name, 'list_parameters', ListParameters.Request(),
                      timeout_s).result.names)


def _descriptors(node: Any, node_name: str, names: list[str], timeout_s: float) -> list[Any]:
    from rcl_interfaces.srv import DescribeParameters

    request = DescribeParameters.Request(names=names)
    return list(_call(node, node_name, 'describe_parameters', request, timeout_s).descriptors)


def _values(node: Any, node_name: str, names: list[str], timeout_s: float) -> list[Any]:
    from rcl_interfaces.srv import GetParameters

    request = GetParameters.Request(names=names)
    return list(_call(node, node_name, 'get_parameters', request, timeout_s).values)


def _run(body: Any) -> int:
    try:
        return body()
    except (ParamError, params.ParameterTypeError) as error:
        print(error, file=sys.stderr)
        return 1


def list_params(node_name: str | None, param_type: bool, pattern: str | None,
                timeout_s: float) -> int:
    def body() -> int:
        with cli_node('param_list') as node:
            if node_name is not None:
                targets = [params.absolute_node_name(node_name)]
                _require_node(node, targets[0], timeout_s)
            else:
                services = dict(settle(node, lambda: sorted(node.get_service_names_and_types())))
                targets = sorted(full_node_name(n, ns) for n, ns in visible_nodes(node)
                                 if f'{full_node_name(n, ns)}/list_parameters' in services)
            lines: list[str] = []
            for target in targets:
                names = _names(node, target, timeout_s)
                types = None
                if param_type:
                    types = {d.name: d.type for d in _descriptors(node, target, names, timeout_s)}
                if node_name is None:
                    lines.append(f'{target}:')
                lines += params.list_lines(names, types, pattern)
        print('\n'.join(lines))
        return 0

    return _run(body)


def get(node_name: str, name: str, hide_type: bool, timeout_s: float) -> int:
    def body() -> int:
        target = params.absolute_node_name(node_name)
        with cli_node('param_get') as node:
            _require_node(node, target, timeout_s)
            values = _values(node, target, [name], timeout_s)
        if not values:
            raise ParamError('Parameter not set')
        print(params.get_line(values[0], hide_type))
        return 0

    return _run(body)


def set_param(node_name: str, name: str, value: str, timeout_s: float) -> int:
    """Set one parameter; a refusal prints the node's reason on stderr and exits 1."""
    from rcl_interfaces.msg import Parameter
    from rcl_interfaces.srv import SetParameters

    def body() -> int:
        target = params.absolute_node_name(node_name)
        request = SetParameters.Request(
            parameters=[Parameter(name=name, value=params.value_from_string(value))])
        with cli_node('param_set') as node:
            _require_node(node, target, timeout_s)
            results = _call(node, target, 'set_parameters', request, timeout_s).results
        if len(results) != 1:
            raise ParamError(f'{target} answered {len(results)} results for one parameter')
        result = results[0]
        if not result.successful:
            reason = f': {result.reason}' if result.reason else ''
            raise ParamError(f'Setting parameter failed{reason}')
        print('Set parameter successful' + (f': {result.reason}' if result.reason else ''))
        return 0

    return _run(body)


def describe(node_name: str, names: list[str], timeout_s: float) -> int:
    def body() -> int:
        target = params.absolute_node_name(node_name)
        with cli_node('param_describe') as node:
            _require_node(node, target, timeout_s)
            known = set(_names(node, target, timeout_s))
            missing = [n for n in names if n not in known]
            if missing:
                raise ParamError(f"Parameter(s) not declared on {target}: {', '.join(missing)}")
            descriptors = _descriptors(node, target, names, timeout_s)
        for descriptor in descriptors:
            print('\n'.join(params.describe_lines(descriptor)))
        return 0

    return _run(body)


def dump(node_name: str, timeout_s: float) -> int:
    def body() -> int:
        target = params.absolute_node_name(node_name)
        with cli_node('param_dump') as node:
            _require_node(node, target, timeout_s)
            names = sorted(_names(node, target, timeout_s))
            values = _values(node, target, names, timeout_s) if names else []
        if len(values) != len(names):
            raise ParamError(f'{target} answered {len(values)} values for {len(names)} names')
        plain = {n: params.python_value(v) for n, v in zip(names, values, strict=True)}
        print(params.dump_yaml(target, plain), end='')
        return 0

    return _run(body)
