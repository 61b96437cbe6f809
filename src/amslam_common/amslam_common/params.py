"""Typed node parameters: one frozen dataclass per node, declared once with descriptors.

    @dataclass(frozen=True)
    class MappingParameters:
        local_predictor: str = param('oracle', 'the local-map predictor',
                                     choices=LOCAL_PREDICTORS.names)
        small_object_tau: float = param(0.8, 'confidence a small-object mask needs', low=0.0,
                                        high=1.0)

    self.params = declare_parameters(self, MappingParameters)   # in the node's __init__

Every field becomes a ROS parameter of the field's type with a ``ParameterDescriptor``
(description, ``read_only`` unless the node honours runtime changes, ranges, the allowed choices
in ``additional_constraints``). :func:`declare_parameters` reads every value once and raises
:class:`ParameterError` naming the parameter and what is allowed when a value is of the wrong
type, out of range, not among the choices, or when the command line / a parameter file sets a
parameter the node does not declare (a typo such as ``local_predictr`` would otherwise be
silently ignored and an ablation would run the baseline). :func:`amslam_common.spin.spin_node`
turns that error into a one-line message and exit code 2.

Parameters that are not read-only are checked the same way when set at runtime; the node's
``on_change`` receives the new dataclass.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

P = TypeVar('P')
Choices = Sequence[str] | Callable[[], Sequence[str]]
# Parameters every rclpy node has or accepts without declaring them here.
_BUILTIN = ('use_sim_time', 'start_type_description_service')
_BUILTIN_PREFIXES = ('qos_overrides.',)


class ParameterError(ValueError):
    """A node parameter is unknown, of the wrong type, out of range or not an allowed choice."""


@dataclass(frozen=True)
class ParamSpec:
    """What a field's metadata says about its ROS parameter."""

    description: str
    choices: Choices | None = None
    low: float | None = None
    high: float | None = None
    read_only: bool = True

    def allowed(self) -> tuple[str, ...] | None:
        if self.choices is None:
            return None
        return tuple(self.choices() if callable(self.choices) else self.choices)


def param(default: Any, description: str, *, choices: Choices | None = None,
          low: float | None = None, high: float | None = None, read_only: bool = True) -> Any:
    """A dataclass field that is a ROS parameter (see the module docstring)."""
    spec = ParamSpec(description, choices, low, high, read_only)
    if isinstance(default, list):
        return dataclasses.field(default_factory=lambda: list(default), metadata={'param': spec})
    return dataclasses.field(default=default, metadata={'param': spec})


def specs(cls: type) -> dict[str, tuple[Any, ParamSpec]]:
    """Name -> (default, spec) of every parameter field of a parameters dataclass."""
    out: dict[str, tuple[Any, ParamSpec]] = {}
    for f in dataclasses.fields(cls):
        spec = f.metadata.get('param')
        if spec is None:
            raise TypeError(f'{cls.__name__}.{f.name} is not declared with param()')
        if f.default is not dataclasses.MISSING:
            default = f.default
        elif f.default_factory is not dataclasses.MISSING:
            default = f.default_factory()
        else:
            raise TypeError(f'{cls.__name__}.{f.name} has no default')
        out[f.name] = (default, spec)
    return out


def check_value(name: str, value: Any, default: Any, spec: ParamSpec) -> Any:
    """The value as the field's type; ParameterError naming the parameter otherwise."""
    expected = type(default)
    if expected is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if not isinstance(value, expected) or (expected is int and isinstance(value, bool)):
        raise ParameterError(f"parameter '{name}' must be {_type_name(expected)}, got "
                             f'{value!r} ({_type_name(type(value))})')
    allowed = spec.allowed()
    if allowed is not None and value not in allowed:
        raise ParameterError(f"parameter '{name}' is {value!r}, not one of: "
                             f"{', '.join(allowed)}")
    if (spec.low is not None and value < spec.low) or (spec.high is not None and value > spec.high):
        raise ParameterError(f"parameter '{name}' is {value!r}, outside "
                             f"[{_bound(spec.low, '-inf')}, {_bound(spec.high, 'inf')}]")
    return value


def check_overrides(node_name: str, declared: Sequence[str], given: Sequence[str]) -> None:
    """ParameterError when parameters are set that the node does not declare."""
    unknown = [n for n in given if n not in declared and n not in _BUILTIN
               and not n.startswith(_BUILTIN_PREFIXES)]
    if unknown:
        raise ParameterError(
            f"{node_name} has no parameter {', '.join(repr(n) for n in sorted(unknown))} "
            f"(its parameters: {', '.join(sorted(declared))})")


def describe(cls: type) -> str:
    """A text listing of the parameters (for --help-like output and docs)."""
    lines = []
    for name, (default, spec) in specs(cls).items():
        extra = ''
        allowed = spec.allowed()
        if allowed is not None:
            extra = f" (one of: {', '.join(allowed)})"
        lines.append(f'{name} [{_type_name(type(default))}, default {default!r}]: '
                     f'{spec.description}{extra}')
    return '\n'.join(lines)


def declare_parameters(node: Any, cls: type[P],
                       on_change: Callable[[P], None] | None = None) -> P:
    """Declare every field of ``cls`` on ``node``, read the values once, return the dataclass.

    ParameterError (see the module docstring) when a value or an override is not allowed.
    """
    from rcl_interfaces.msg import SetParametersResult
    from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException

    values: dict[str, Any] = {}
    table = specs(cls)
    for name, (default, spec) in table.items():
        try:
            value = node.declare_parameter(name, default, _descriptor(name, default, spec)).value
        except InvalidParameterTypeException:
            given = node._parameter_overrides.get(name)
            shown = given.value if given is not None else '?'
            hint = (f' (write {float(shown)!r}: ROS does not take an integer for a double)'
                    if isinstance(default, float) and isinstance(shown, int) else '')
            raise ParameterError(f"parameter '{name}' must be {_type_name(type(default))}, got "
                                 f'{shown!r}{hint}') from None
        except InvalidParameterValueException as error:
            raise ParameterError(f"parameter '{name}': {error}") from None
        values[name] = check_value(name, value, default, spec)
    overrides = getattr(node, '_parameter_overrides', {})
    check_overrides(node.get_name(), list(table), list(overrides))
    current = [cls(**values)]

    def on_set(parameters: list[Any]) -> Any:
        changed: dict[str, Any] = {}
        for p in parameters:
            if p.name not in table:
                continue
            default, spec = table[p.name]
            try:
                changed[p.name] = check_value(p.name, p.value, default, spec)
            except ParameterError as error:
                return SetParametersResult(successful=False, reason=str(error))
        if changed:
            current[0] = dataclasses.replace(current[0], **changed)  # type: ignore[type-var]
            if on_change is not None:
                on_change(current[0])
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(on_set)
    return current[0]


def _descriptor(name: str, default: Any, spec: ParamSpec) -> Any:
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

    descriptor = ParameterDescriptor(name=name, description=spec.description,
                                     read_only=spec.read_only)
    allowed = spec.allowed()
    if allowed is not None:
        descriptor.additional_constraints = f"one of: {', '.join(allowed)}"
    if spec.low is not None and spec.high is not None:
        if isinstance(default, float):
            descriptor.floating_point_range = [FloatingPointRange(
                from_value=float(spec.low), to_value=float(spec.high), step=0.0)]
        elif isinstance(default, int) and not isinstance(default, bool):
            descriptor.integer_range = [IntegerRange(
                from_value=int(spec.low), to_value=int(spec.high), step=1)]
    elif spec.low is not None or spec.high is not None:
        descriptor.additional_constraints = (
            f'>= {_bound(spec.low, "-inf")}' if spec.high is None
            else f'<= {_bound(spec.high, "inf")}')
    return descriptor


def _type_name(kind: type) -> str:
    return {bool: 'a bool', int: 'an integer', float: 'a double', str: 'a string',
            list: 'a list'}.get(kind, kind.__name__)


def _bound(value: float | None, unbounded: str) -> str:
    return unbounded if value is None else f'{value:g}'
