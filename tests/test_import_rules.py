"""Which package may import the simulator (docs/architecture.md, "Who imports the simulator").

- amslam_mapping, amslam_planning and amslam_exploration import nothing from amslam_sim, at the
  top of a module or inside a function;
- amslam_interaction imports it only in modules whose file name says so: ``alfred_*`` (reading
  ALFRED or replaying it in the replica, for training and the offline figures) or ``*oracle*``
  (the ground truth that ORACLE parts use);
- none of the four imports amslam_learning, the simulator side of the learning pipeline;
- and their package.xml files say the same (no ``exec_depend`` on amslam_sim for the first three,
  on amslam_learning for any).

Pure: the sources are parsed with :mod:`ast`, nothing is imported.
"""

from __future__ import annotations

import ast
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / 'src'
NO_SIMULATOR = ('amslam_mapping', 'amslam_planning', 'amslam_exploration')
INTERACTION = 'amslam_interaction'
NODE_PACKAGES = (*NO_SIMULATOR, INTERACTION)
IMPORT_CALLS = frozenset({'import_module', '__import__'})


def _modules(package: str) -> list[Path]:
    return sorted((SRC / package / package).rglob('*.py'))


def _imports(tree: ast.AST) -> Iterator[tuple[int, str]]:
    """(line, absolute module name) of every import statement, wherever it stands, and of
    ``importlib.import_module('...')`` / ``__import__('...')`` and lazy registry targets
    (``'module:attribute'``) given as string constants."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom):
            if node.level == 0 and node.module:
                yield node.lineno, node.module
        elif isinstance(node, ast.Call):
            func = node.func
            name = func.attr if isinstance(func, ast.Attribute) else getattr(func, 'id', '')
            for arg in node.args:
                if not (isinstance(arg, ast.Constant) and isinstance(arg.value, str)):
                    continue
                text = arg.value
                if name in IMPORT_CALLS:
                    yield node.lineno, text
                elif name == 'register_lazy' and ':' in text:
                    yield node.lineno, text.partition(':')[0]


def _is(module: str, package: str) -> bool:
    return module == package or module.startswith(package + '.')


def _offences(package: str, forbidden: str, allowed: bool = False) -> list[str]:
    found = []
    for path in _modules(package):
        stem = path.stem
        if allowed and (stem.startswith('alfred_') or 'oracle' in stem):
            continue
        for line, module in _imports(ast.parse(path.read_text(), str(path))):
            if _is(module, forbidden):
                found.append(f'{path.relative_to(SRC.parent)}:{line}: imports {module}')
    return found


def test_the_rule_finds_imports_anywhere() -> None:
    code = ('import amslam_sim\n'
            'def f():\n'
            '    from amslam_sim.alfred import data\n'
            '    importlib.import_module("amslam_sim.session")\n'
            'R.register_lazy("x", "amslam_sim.tools:main", "doc")\n'
            'from . import amslam_sim_like\n'
            'import amslam_simulator\n')
    found = sorted((line, m) for line, m in _imports(ast.parse(code)) if _is(m, 'amslam_sim'))
    assert found == [(1, 'amslam_sim'), (3, 'amslam_sim.alfred'), (4, 'amslam_sim.session'),
                     (5, 'amslam_sim.tools')]


def test_mapping_planning_exploration_import_no_simulator() -> None:
    found = [o for package in NO_SIMULATOR for o in _offences(package, 'amslam_sim')]
    assert not found, ('amslam_mapping, amslam_planning and amslam_exploration import nothing '
                       'from amslam_sim (move simulator code to amslam_learning):\n'
                       + '\n'.join(found))


def test_interaction_imports_the_simulator_only_in_alfred_and_oracle_modules() -> None:
    found = _offences(INTERACTION, 'amslam_sim', allowed=True)
    assert not found, ("amslam_interaction imports amslam_sim only in modules named alfred_* or "
                       "*oracle*:\n" + '\n'.join(found))


def test_node_packages_import_no_learning_tools() -> None:
    found = [o for package in NODE_PACKAGES for o in _offences(package, 'amslam_learning')]
    assert not found, 'amslam_learning is imported by no node package:\n' + '\n'.join(found)


def _exec_depends(package: str) -> set[str]:
    root = ET.parse(SRC / package / 'package.xml').getroot()
    return {(e.text or '').strip() for tag in ('exec_depend', 'depend') for e in root.iter(tag)}


def test_package_xml_files_agree() -> None:
    wrong = [f'src/{p}/package.xml: exec_depend amslam_sim' for p in NO_SIMULATOR
             if 'amslam_sim' in _exec_depends(p)]
    wrong += [f'src/{p}/package.xml: exec_depend amslam_learning' for p in NODE_PACKAGES
              if 'amslam_learning' in _exec_depends(p)]
    assert not wrong, '\n'.join(wrong)
    assert 'amslam_sim' in _exec_depends('amslam_learning')
