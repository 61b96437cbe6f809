"""amslam_sim is built in layers, bottom up: no module imports from a layer above its own."""

from __future__ import annotations

import ast
from pathlib import Path

import amslam_sim

PACKAGE = Path(amslam_sim.__file__).parent
# Bottom to top; a module may import from its own layer and the ones below.
LAYERS: tuple[tuple[str, ...], ...] = (
    ('errors',),
    ('world',),
    ('render',),
    ('actions',),
    ('simulator',),
    ('scenes',),
    ('benchmark',),
    ('expert',),
    ('language',),
    ('tasks', 'alfred'),
    ('session',),
    ('sim_node', 'tools'),
)
LEVEL = {part: level for level, parts in enumerate(LAYERS) for part in parts}


def _part(path: Path) -> str:
    """The first component below amslam_sim: a subpackage or a top-level module."""
    rel = path.relative_to(PACKAGE)
    return rel.parts[0] if len(rel.parts) > 1 else rel.stem


def _imported_parts(tree: ast.Module) -> set[str]:
    found: set[str] = set()
    for node in ast.walk(tree):
        names: list[str] = []
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module] + [f'{node.module}.{a.name}' for a in node.names]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        for name in names:
            parts = name.split('.')
            if parts[0] == 'amslam_sim' and len(parts) > 1 and parts[1] in LEVEL:
                found.add(parts[1])
    return found


def test_every_module_has_a_layer() -> None:
    parts = {_part(p) for p in PACKAGE.rglob('*.py')} - {'__init__'}
    assert parts <= set(LEVEL), f'modules outside LAYERS: {sorted(parts - set(LEVEL))}'


def test_no_module_imports_from_a_layer_above_its_own() -> None:
    upward = []
    for path in sorted(PACKAGE.rglob('*.py')):
        part = _part(path)
        if part == '__init__':
            continue
        for target in _imported_parts(ast.parse(path.read_text())):
            if LEVEL[target] > LEVEL[part]:
                upward.append(f'{path.relative_to(PACKAGE)} imports amslam_sim.{target}')
    assert not upward, '\n'.join(upward)


def test_the_top_level_stays_small() -> None:
    modules = [p for p in PACKAGE.glob('*.py')]
    assert len(modules) <= 12, sorted(p.name for p in modules)
