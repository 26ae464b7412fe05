"""Typed node parameters, the plain-Python part: one :class:`Spec` per field of a node's parameter
dataclass (description with units, range, read-only, allowed values), the range check that refuses a
value with a reason, and a description of the parameters as a table.

The rclpy side (declare with descriptors, the on-set callback) is in :mod:`ara_common.ros_node`;
everything here runs and is tested without ROS.

Nested YAML groups map to dataclass fields with a double underscore: the field ``drive__max_speed``
is the ROS parameter ``drive.max_speed``.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Iterable, Mapping


class ParamError(ValueError):
    """A parameter value is refused (out of range, wrong type, read-only, or a bad combination)."""


@dataclasses.dataclass(frozen=True)
class Spec:
    """One parameter: description (units first, as ``[m] ...``), optional closed range ``[lo, hi]``
    (for a number, or each element of a list of numbers), read-only flag, allowed values."""

    description: str
    lo: float | None = None
    hi: float | None = None
    read_only: bool = False
    choices: tuple | None = None

    def __post_init__(self) -> None:
        if (self.lo is None) != (self.hi is None):
            raise ValueError(f"Spec {self.description!r}: give both lo and hi, or neither")
        if self.lo is not None and not self.lo <= self.hi:
            raise ValueError(f"Spec {self.description!r}: lo {self.lo} > hi {self.hi}")


def ros_name(field_name: str) -> str:
    """ROS parameter name of a dataclass field: ``a__b`` -> ``a.b`` (nested YAML groups)."""
    return field_name.replace("__", ".")


def field_name(ros_param: str) -> str:
    """Dataclass field of a ROS parameter name: ``a.b`` -> ``a__b``."""
    return ros_param.replace(".", "__")


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def check_value(name: str, value: Any, spec: Spec, default: Any, *, initial: bool = False) -> str | None:
    """Why ``value`` is unacceptable for parameter ``name`` (None when fine).

    ``default`` gives the expected type. ``initial`` is the first value (at declaration): a
    read-only parameter accepts it.
    """
    if spec.read_only and not initial:
        return f"{name} is read-only"
    if isinstance(default, bool):
        return None if isinstance(value, bool) else f"{name} must be a bool, got {value!r}"
    if _is_number(default):
        if not _is_number(value):
            return f"{name} must be a number, got {value!r}"
        if isinstance(default, int) and not isinstance(value, int):
            return f"{name} must be an integer, got {value!r}"
        values = [value]
    elif isinstance(default, str):
        if not isinstance(value, str):
            return f"{name} must be a string, got {value!r}"
        values = []
    elif isinstance(default, (list, tuple)):
        if not isinstance(value, (list, tuple)) and not hasattr(value, "__len__"):
            return f"{name} must be a list, got {value!r}"
        values = [v for v in value if _is_number(v)]
    else:
        values = []
    for v in values:
        if not math.isfinite(float(v)):
            return f"{name} must be finite, got {value!r}"
        if spec.lo is not None and not (spec.lo <= float(v) <= spec.hi):
            return f"{name}={value!r} outside [{spec.lo}, {spec.hi}]"
    if spec.choices is not None and value not in spec.choices:
        return f"{name}={value!r} is not one of {list(spec.choices)}"
    return None


def coerce(default: Any, value: Any) -> Any:
    """``value`` in the type of ``default``: an int for a float field becomes a float, a sequence
    for a tuple field a tuple (ROS hands back lists and arrays)."""
    if isinstance(default, float) and _is_number(value):
        return float(value)
    if isinstance(default, tuple) and not isinstance(value, (str, tuple)) and hasattr(value, "__len__"):
        return tuple(value)
    return value


def check_specs(params_cls: type, specs: Mapping[str, Spec]) -> None:
    """Raise ``TypeError`` when ``specs`` and the fields of ``params_cls`` do not match one to one
    (a programming error, found by the node's first test)."""
    names = {f.name for f in dataclasses.fields(params_cls)}
    missing, extra = names - set(specs), set(specs) - names
    if missing or extra:
        raise TypeError(f"{params_cls.__name__}: no Spec for {sorted(missing)}; Spec without field {sorted(extra)}")


def validate(params: Any, specs: Mapping[str, Spec]) -> Any:
    """Check every field of the dataclass instance ``params`` against its spec; return ``params``.

    Raises:
        ParamError: naming the first bad value (in ROS naming).
    """
    defaults = type(params)()
    for f in dataclasses.fields(params):
        reason = check_value(
            ros_name(f.name), getattr(params, f.name), specs[f.name], getattr(defaults, f.name), initial=True
        )
        if reason:
            raise ParamError(reason)
    return params


def updated(params: Any, specs: Mapping[str, Spec], changes: Mapping[str, Any]) -> Any:
    """The parameters with ``changes`` (ROS names -> new values) applied, each checked first.

    Names not in ``specs`` are ignored (another owner's parameter, e.g. ``use_sim_time``).

    Raises:
        ParamError: the first refused change, with the reason.
    """
    defaults = type(params)()
    fields = {}
    for name, value in changes.items():
        key = field_name(name)
        if key not in specs:
            continue
        reason = check_value(name, value, specs[key], getattr(defaults, key))
        if reason:
            raise ParamError(reason)
        fields[key] = coerce(getattr(defaults, key), value)
    return dataclasses.replace(params, **fields) if fields else params


def describe(params_cls: type, specs: Mapping[str, Spec]) -> list[tuple[str, str, str, str]]:
    """Rows ``(name, default, range, description)`` of every parameter, in field order."""
    defaults = params_cls()
    rows = []
    for f in dataclasses.fields(params_cls):
        s = specs[f.name]
        rng = f"[{s.lo}, {s.hi}]" if s.lo is not None else ""
        if s.choices is not None:
            rng = " | ".join(str(c) for c in s.choices)
        if s.read_only:
            rng = (rng + " read-only").strip()
        rows.append((ros_name(f.name), repr(getattr(defaults, f.name)), rng, s.description))
    return rows


def markdown_table(rows: Iterable[tuple[str, str, str, str]]) -> str:
    """The rows of :func:`describe` as a Markdown table (for a README)."""
    lines = ["| parameter | default | range | description |", "| --- | --- | --- | --- |"]
    lines += [f"| `{n}` | `{d}` | {r} | {t} |" for n, d, r, t in rows]
    return "\n".join(lines)


__all__ = [
    "ParamError",
    "Spec",
    "check_specs",
    "check_value",
    "coerce",
    "describe",
    "field_name",
    "markdown_table",
    "ros_name",
    "updated",
    "validate",
]
