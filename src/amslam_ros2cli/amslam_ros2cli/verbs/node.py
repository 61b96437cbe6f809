"""ros2 node list | info."""

from __future__ import annotations

import sys
from typing import Any

from amslam_ros2cli.graph import cli_node, full_node_name, settle, visible_nodes, wait_for


def list_nodes(count_only: bool) -> int:
    with cli_node('node_list') as node:
        nodes = settle(node, lambda: visible_nodes(node))
    names = sorted(full_node_name(name, ns) for name, ns in nodes)
    if count_only:
        print(len(names))
    else:
        for name in names:
            print(name)
    return 0


def _section(title: str, entries: list[tuple[str, list[str]]]) -> list[str]:
    lines = [f'  {title}:']
    lines += [f"    {name}: {', '.join(types)}" for name, types in sorted(entries)]
    return lines


def info(node_name: str, timeout_s: float = 3.0) -> int:
    with cli_node('node_info') as node:

        def matches() -> list[tuple[str, str]]:
            return [(n, ns) for n, ns in visible_nodes(node) if full_node_name(n, ns) == node_name]

        wait_for(node, lambda: bool(matches()), timeout_s)
        match = matches()
        if not match:
            print(f'Unable to find node {node_name!r}', file=sys.stderr)
            return 1
        name, ns = match[0]
        query: Any = node
        out = [node_name]
        out += _section('Subscribers', query.get_subscriber_names_and_types_by_node(name, ns))
        out += _section('Publishers', query.get_publisher_names_and_types_by_node(name, ns))
        out += _section('Service Servers', query.get_service_names_and_types_by_node(name, ns))
        out += _section('Service Clients', query.get_client_names_and_types_by_node(name, ns))
        out += ['  Action Servers:', '', '  Action Clients:', '']
    print('\n'.join(out))
    return 0
