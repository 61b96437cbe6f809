"""ros2 service list | call | type."""

from __future__ import annotations

import sys
import time

import yaml

from amslam_ros2cli import yaml_format
from amslam_ros2cli.graph import cli_node, settle, wait_for
from amslam_ros2cli.interfaces import InterfaceError, import_type


def list_services(show_types: bool) -> int:
    with cli_node('service_list') as node:
        services = settle(node, lambda: sorted(node.get_service_names_and_types()))
    for name, types in services:
        print(f"{name} [{', '.join(types)}]" if show_types else name)
    return 0


def service_type(service: str) -> int:
    with cli_node('service_type') as node:
        services = dict(settle(node, lambda: sorted(node.get_service_names_and_types())))
    if service not in services:
        print(f'Unknown service {service}', file=sys.stderr)
        return 1
    print('\n'.join(services[service]))
    return 0


def call(service: str, type_name: str, request_yaml: str, rate: float | None,
         timeout_s: float | None) -> int:
    """Call a service as ros2cli does: wait for it, then for its response, however long.

    ``timeout_s`` (``--timeout``), when given, bounds each wait: for the service to appear,
    then for the response to each request.
    """
    import rclpy

    try:
        srv_type = import_type(type_name, default_kind='srv')
    except InterfaceError as error:
        print(error, file=sys.stderr)
        return 1
    if not hasattr(srv_type, 'Request'):
        print(f"The passed service type '{type_name}' is invalid", file=sys.stderr)
        return 1
    try:
        values = yaml.safe_load(request_yaml) if request_yaml.strip() else {}
        request = yaml_format.set_fields(srv_type.Request(), values or {})
    except (yaml.YAMLError, ValueError) as error:
        print(f'Failed to populate the request: {error}', file=sys.stderr)
        return 1
    forever = float('inf') if timeout_s is None else timeout_s
    with cli_node('service_call') as node:
        client = node.create_client(srv_type, service)
        if not client.service_is_ready():
            print('waiting for service to become available...', flush=True)
            if not wait_for(node, client.service_is_ready, forever):
                print(f'service {service} not available after {timeout_s:g} s', file=sys.stderr)
                return 1
        while True:
            print(f'requester: making request: {request!r}\n', flush=True)
            future = client.call_async(request)
            rclpy.spin_until_future_complete(node, future, timeout_sec=timeout_s)
            if not future.done():
                print(f'no response from {service} within {timeout_s:g} s', file=sys.stderr)
                return 1
            print(f'response:\n{future.result()!r}\n', flush=True)
            if rate is None:
                return 0
            time.sleep(1.0 / rate)
