"""Registries of implementations: by name, lazily, loud on a miss."""

from __future__ import annotations

import pytest

from amslam_common.registry import Registry, UnknownImplementationError


def test_register_create_and_list() -> None:
    reg: Registry[object] = Registry('widget')

    @reg.register('plain', 'a plain one', services=('/a',))
    class Plain:
        def __init__(self, size: int) -> None:
            self.size = size

    reg.register_lazy('dict', 'builtins:dict')
    assert reg.names() == ('dict', 'plain') and 'plain' in reg and 'nope' not in reg
    assert reg.create('plain', 3).size == 3  # type: ignore[attr-defined]
    assert reg.create('dict', a=1) == {'a': 1}
    assert reg.note('plain') == 'a plain one' and reg.meta('plain') == {'services': ('/a',)}


def test_a_miss_names_the_role_and_the_known_names() -> None:
    reg: Registry[object] = Registry('local_predictor')
    reg.register('oracle')(object)
    with pytest.raises(UnknownImplementationError) as info:
        reg.create('neural')
    assert str(info.value) == "unknown local_predictor 'neural' (known: oracle)"


def test_a_name_cannot_be_taken_twice_and_lazy_targets_are_checked() -> None:
    reg: Registry[object] = Registry('policy')
    reg.register('a')(int)
    with pytest.raises(ValueError, match='twice'):
        reg.register('a')(float)
    with pytest.raises(ValueError, match='module:attribute'):
        reg.register_lazy('b', 'no_colon')
