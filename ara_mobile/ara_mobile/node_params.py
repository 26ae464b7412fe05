"""Shared rclpy helpers of the ara_mobile nodes: typed parameter declaration and validation."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult


@dataclasses.dataclass(frozen=True)
class Spec:
    """One parameter: description (with units) and an optional numeric range."""

    description: str
    lo: float | None = None
    hi: float | None = None
    read_only: bool = False


def ros_name(field_name: str) -> str:
    """ROS parameter name of a dataclass field: ``a__b`` -> ``a.b`` (nested YAML groups)."""
    return field_name.replace("__", ".")


def field_name(ros_param: str) -> str:
    return ros_param.replace(".", "__")


def declare(node, params_cls, specs: dict[str, Spec]):
    """Declare every field of the dataclass ``params_cls`` and return the filled instance."""
    defaults = params_cls()
    for f in dataclasses.fields(params_cls):
        spec = specs[f.name]
        desc = ParameterDescriptor(description=spec.description, read_only=spec.read_only)
        value = getattr(defaults, f.name)
        if spec.lo is not None and isinstance(value, bool) is False and isinstance(value, int):
            desc.integer_range = [IntegerRange(from_value=int(spec.lo), to_value=int(spec.hi), step=1)]
        elif spec.lo is not None and isinstance(value, float):
            desc.floating_point_range = [FloatingPointRange(from_value=float(spec.lo), to_value=float(spec.hi))]
        node.declare_parameter(ros_name(f.name), value, desc)
    values = {f.name: node.get_parameter(ros_name(f.name)).value for f in dataclasses.fields(params_cls)}
    return params_cls(**values)


def check_value(name: str, value: Any, spec: Spec, default: Any) -> str | None:
    """Why ``value`` is unacceptable for parameter ``name`` (None when fine)."""
    if spec.read_only:
        return f"{name} is read-only"
    if isinstance(default, bool):
        return None if isinstance(value, bool) else f"{name} must be a bool"
    if isinstance(default, (int, float)) and not isinstance(default, bool):
        if not isinstance(value, (int, float)) or isinstance(value, bool):
            return f"{name} must be a number, got {value!r}"
        if not math.isfinite(float(value)):
            return f"{name} must be finite, got {value!r}"
        if spec.lo is not None and not (spec.lo <= float(value) <= spec.hi):
            return f"{name}={value} outside [{spec.lo}, {spec.hi}]"
    return None


def on_set(node, params_cls, specs: dict[str, Spec], apply) -> Any:
    """Build an add_on_set_parameters_callback that refuses bad values and calls ``apply(new)``.

    ``apply`` receives the candidate params dataclass and may raise ValueError to refuse it.
    """
    defaults = params_cls()

    def callback(parameters) -> SetParametersResult:
        changes = {}
        for prm in parameters:
            name = field_name(prm.name)
            if name not in specs:
                continue
            reason = check_value(prm.name, prm.value, specs[name], getattr(defaults, name))
            if reason:
                node.get_logger().warning(f"parameter refused: {reason}")
                return SetParametersResult(successful=False, reason=reason)
            changes[name] = prm.value
        if not changes:
            return SetParametersResult(successful=True)
        candidate = dataclasses.replace(node.params, **changes)
        try:
            apply(candidate)
        except ValueError as exc:
            node.get_logger().warning(f"parameter refused: {exc}")
            return SetParametersResult(successful=False, reason=str(exc))
        node.params = candidate
        return SetParametersResult(successful=True)

    return callback
