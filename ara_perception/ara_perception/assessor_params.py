"""The ``surface_assessor`` node's parameters on ara_common's typed Spec helper (no rclpy).

:class:`SurfaceAssessorParams` is the node's one typed, frozen parameter dataclass; :data:`SPECS`
gives each field its description (units first), range and allowed values; the node declares them
with :func:`ara_common.ros_node.declare` and refuses bad updates with
:func:`ara_common.ros_node.on_set`. Field ``a__b`` is the ROS parameter ``a.b`` (the YAML group
``a:`` / ``b:``); the names, defaults, ranges and descriptions are those of :mod:`.params` (shared
with ``ara-assess``), so the node and the CLI cannot drift apart.
:meth:`SurfaceAssessorParams.core` gives the pipeline's :class:`~.params.AssessorParams` and is
the cross-field check (pass-through box, unit quaternion, raster cell vs foot).
"""

from __future__ import annotations

import dataclasses

from ara_common.params import ParamError, Spec, field_name, ros_name

from .params import (
    AREA_METHODS,
    DESCRIPTIONS,
    PARAM_NAMES,
    RANGES,
    REACH_METHODS,
    AssessorParams,
    ParameterError,
    from_dict,
)

_CHOICES = {"area.method": AREA_METHODS, "reach.method": REACH_METHODS}


def _fields() -> list[tuple[str, type, dataclasses.Field]]:
    defaults = AssessorParams()
    out = []
    for name, attr in PARAM_NAMES.items():
        value = getattr(defaults, attr)
        if isinstance(value, list):  # ROS double arrays; a tuple keeps the dataclass frozen
            out.append((field_name(name), tuple[float, ...], dataclasses.field(default=tuple(value))))
        else:
            out.append((field_name(name), type(value), dataclasses.field(default=value)))
    return out


def _core(self) -> AssessorParams:
    """The pipeline's parameters, validated as a whole.

    Raises:
        ParamError: the first refused value or combination, with the reason.
    """
    values = {ros_name(f.name): getattr(self, f.name) for f in dataclasses.fields(self)}
    try:
        return from_dict({k: list(v) if isinstance(v, tuple) else v for k, v in values.items()})
    except ParameterError as exc:
        raise ParamError(str(exc)) from exc


def _from_core(cls, p: AssessorParams):
    """The node parameters holding ``p``'s values."""
    return cls(**{field_name(k): tuple(v) if isinstance(v, list) else v for k, v in p.to_dict().items()})


SurfaceAssessorParams = dataclasses.make_dataclass(
    "SurfaceAssessorParams",
    _fields(),
    frozen=True,
    namespace={"core": _core, "from_core": classmethod(_from_core), "__module__": __name__},
)
SurfaceAssessorParams.__doc__ = (
    "Every parameter of the surface_assessor node (the names of params.PARAM_NAMES, '.' -> '__' in the field "
    "names; defaults of params.AssessorParams)."
)

SPECS: dict[str, Spec] = {
    field_name(name): Spec(DESCRIPTIONS[name], *RANGES.get(name, (None, None)), choices=_CHOICES.get(name))
    for name in PARAM_NAMES
}

__all__ = ["SPECS", "SurfaceAssessorParams"]
