"""ros2 run <package> <executable> [args]: start a package's executable in place of this process."""

from __future__ import annotations

import os
import sys
from importlib import metadata
from pathlib import Path

from amslam_common.dds import use_loopback
from amslam_ros2cli.interfaces import prefixes


class RunError(LookupError):
    """The package or executable does not exist."""


def _normalise(name: str) -> str:
    return name.replace('-', '_').lower()


def _distribution(package: str) -> metadata.Distribution | None:
    for dist in metadata.distributions():
        if _normalise(dist.metadata['Name'] or '') == _normalise(package):
            return dist
    return None


def _prefix_executables(package: str) -> dict[str, Path]:
    """Executables installed the colcon way: <prefix>/lib/<package>/<exe>."""
    found: dict[str, Path] = {}
    for prefix in prefixes():
        folder = prefix / 'lib' / package
        if folder.is_dir():
            for path in folder.iterdir():
                if path.is_file() and os.access(path, os.X_OK):
                    found.setdefault(path.name, path)
    return found


def executables(package: str) -> dict[str, list[str]]:
    """Executable name -> argv prefix that runs it, for one package; RunError if unknown."""
    found: dict[str, list[str]] = {}
    for name, path in _prefix_executables(package).items():
        found[name] = [str(path)]
    dist = _distribution(package)
    if dist is not None:
        bin_dir = Path(sys.executable).parent
        for entry in dist.entry_points.select(group='console_scripts'):
            script = bin_dir / entry.name
            if script.is_file():
                found[entry.name] = [str(script)]
            else:
                module, _, attr = entry.value.partition(':')
                code = f'import sys; from {module} import {attr} as m; sys.exit(m())'
                found[entry.name] = [sys.executable, '-c', code]
    if dist is None and not found and not (Path(sys.prefix) / 'share' / package).is_dir():
        raise RunError(f"Package '{package}' not found")
    return found


def command_for(package: str, executable: str) -> list[str]:
    """The argv that starts package/executable; RunError with ros2cli's wording otherwise."""
    found = executables(package)
    if executable not in found:
        raise RunError('No executable found')
    return found[executable]


def main(package: str, executable: str, args: list[str]) -> int:
    try:
        argv = command_for(package, executable)
    except RunError as error:
        print(error, file=sys.stderr)
        return 1
    use_loopback()
    sys.stdout.flush()
    os.execv(argv[0], [*argv, *args])
    return 0  # not reached
