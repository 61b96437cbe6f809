"""ros2 interface show | list | package."""

from __future__ import annotations

import sys

from amslam_ros2cli.interfaces import InterfaceError, prefixes, show


def show_type(type_name: str, all_comments: bool) -> int:
    try:
        print(show(type_name, all_comments))
    except InterfaceError as error:
        print(error, file=sys.stderr)
        return 1
    return 0


def list_package(package: str) -> int:
    found: set[str] = set()
    for prefix in prefixes():
        root = prefix / 'share' / package
        for kind in ('msg', 'srv', 'action'):
            for path in (root / kind).glob(f'*.{kind}'):
                found.add(f'{package}/{kind}/{path.stem}')
    if not found:
        print(f"Unknown package '{package}'", file=sys.stderr)
        return 1
    print('\n'.join(sorted(found)))
    return 0
