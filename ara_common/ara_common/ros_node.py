"""The rclpy side of every ARA node: declare a typed parameter dataclass, refuse bad updates with a
reason, and :func:`run_node`, the one ``main`` (init, spin, clean shutdown on SIGINT / SIGTERM,
exit code).

rclpy is imported inside the functions, so ``import ara_common`` stays ROS-free.
"""

from __future__ import annotations

import dataclasses
import signal
import sys
import traceback
from typing import Any, Callable, Mapping, Sequence

from .params import ParamError, Spec, check_specs, coerce, field_name, ros_name, updated, validate

#: Exit code of a node that refused its configuration (bad parameter, bad world file ...).
EXIT_CONFIG = 2


def declare(node: Any, params_cls: type, specs: Mapping[str, Spec], *, check: Callable[[Any], Any] | None = None):
    """Declare every field of the dataclass ``params_cls`` on ``node`` (with description, range and
    read-only flag) and return the filled, checked instance.

    ``check(params)`` may raise ``ValueError`` for a bad combination of values.

    Raises:
        ParamError: a value out of its range or of the wrong type (from the launch file or YAML), or
            refused by ``check``.
    """
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
    from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException

    check_specs(params_cls, specs)
    defaults = params_cls()
    for f in dataclasses.fields(params_cls):
        spec = specs[f.name]
        value = getattr(defaults, f.name)
        desc = ParameterDescriptor(description=spec.description, read_only=spec.read_only)
        if spec.lo is not None and isinstance(value, int) and not isinstance(value, bool):
            desc.integer_range = [IntegerRange(from_value=int(spec.lo), to_value=int(spec.hi), step=1)]
        elif spec.lo is not None and isinstance(value, float):
            desc.floating_point_range = [FloatingPointRange(from_value=float(spec.lo), to_value=float(spec.hi))]
        if isinstance(value, tuple):
            value = list(value)  # rclpy declares arrays from lists
        if isinstance(value, list) and not value:
            value = _array_type(f.type)  # an empty list has no type in ROS: declare the type, unset
        try:
            node.declare_parameter(ros_name(f.name), value, desc)
        except (InvalidParameterValueException, InvalidParameterTypeException) as exc:
            raise ParamError(f"{ros_name(f.name)}: {exc}") from exc
    values = {}
    for f in dataclasses.fields(params_cls):
        value = node.get_parameter_or(ros_name(f.name)).value  # an unset typed array: None
        default = getattr(defaults, f.name)
        values[f.name] = default if value is None else coerce(default, value)
    params = validate(params_cls(**values), specs)
    if check is not None:
        try:
            check(params)
        except ParamError:
            raise
        except ValueError as exc:
            raise ParamError(str(exc)) from exc
    return params


def _array_type(annotation: Any):
    """The ROS array type of an empty list / tuple field, from its annotation (``tuple[str, ...]``:
    strings; ``int``, ``bool`` likewise; anything else: doubles)."""
    from rclpy.parameter import Parameter

    text = str(annotation)
    for word, kind in (
        ("str", Parameter.Type.STRING_ARRAY),
        ("bool", Parameter.Type.BOOL_ARRAY),
        ("int", Parameter.Type.INTEGER_ARRAY),
    ):
        if f"[{word}" in text:
            return kind
    return Parameter.Type.DOUBLE_ARRAY


def on_set(
    node: Any,
    params_cls: type,
    specs: Mapping[str, Spec],
    apply: Callable[[Any], Any] | None = None,
    *,
    attr: str = "params",
):
    """An ``add_on_set_parameters_callback`` callback: refuses a bad value with its reason, else
    calls ``apply(candidate)`` (which may raise ``ValueError`` to refuse) and stores the candidate
    as ``node.<attr>``. Every refusal is logged as a warning with the offending value."""
    from rcl_interfaces.msg import SetParametersResult

    del params_cls  # the candidate is built from the current node.<attr>

    def callback(parameters) -> SetParametersResult:
        changes = {p.name: p.value for p in parameters if field_name(p.name) in specs}
        if not changes:
            return SetParametersResult(successful=True)
        try:
            candidate = updated(getattr(node, attr), specs, changes)
            if apply is not None:
                apply(candidate)
        except ValueError as exc:  # ParamError, or apply's own refusal
            node.get_logger().warning(f"parameter refused: {exc}")
            return SetParametersResult(successful=False, reason=str(exc))
        setattr(node, attr, candidate)
        return SetParametersResult(successful=True)

    return callback


def run_node(
    make_node: Callable[[], Any],
    *,
    args: Sequence[str] | None = None,
    name: str | None = None,
    num_threads: int = 1,
    config_errors: tuple[type[BaseException], ...] = (),
    on_stop: Callable[[Any], None] | None = None,
) -> int:
    """Run one node until SIGINT / SIGTERM / an external shutdown; return the process exit code.

    - ``make_node()`` builds the node after ``rclpy.init``; ``num_threads`` > 1 spins it on a
      ``MultiThreadedExecutor``.
    - SIGINT and SIGTERM shut the context down (rclpy's handler) and end the spin; no
      ``KeyboardInterrupt`` is raised, so a second signal cannot break the cleanup. Exit code 0.
    - :class:`~ara_common.params.ParamError` and ``config_errors`` (a bad world file ...) are the
      user's errors: one line ``<name>: cannot start: <message>`` on stderr, no traceback, exit code 2.
    - ``on_stop(node)`` runs before ``destroy_node`` (e.g. command the wheels to stop); it is
      called while the context may already be shut down, so it must check ``rclpy.ok()`` to publish.

    A node's ``main`` is ``return run_node(MyNode, ...)``; console scripts pass the return value to
    ``sys.exit``.
    """
    import rclpy
    from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
    from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor, SingleThreadedExecutor

    label = name or getattr(make_node, "__name__", "node")
    received: list[int] = []

    def _note(signum, _frame) -> None:
        received.append(signum)  # rclpy's handler (installed below, chaining to this) stops the spin

    # Installed before rclpy.init, so rclpy's handler chains to this one instead of Python's
    # default SIGINT handler (which would raise KeyboardInterrupt anywhere, even in the cleanup).
    previous = {s: signal.signal(s, _note) for s in (signal.SIGINT, signal.SIGTERM)}
    user_errors = (ParamError, InvalidParameterValueException, InvalidParameterTypeException) + tuple(config_errors)
    code = 0
    node = None
    executor = None
    try:
        rclpy.init(args=args)
        executor = MultiThreadedExecutor(num_threads=num_threads) if num_threads > 1 else SingleThreadedExecutor()
        node = make_node()
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except user_errors as exc:
        print(f"{label}: cannot start: {exc}", file=sys.stderr, flush=True)
        code = EXIT_CONFIG
    except Exception:  # noqa: BLE001 - a bug: show it, exit non-zero, still clean up
        if not received:  # else a signal during the start shut the context under the node: a stop
            traceback.print_exc()
            code = 1
    finally:
        if executor is not None:
            executor.shutdown(timeout_sec=2.0)
        if node is not None:
            if on_stop is not None:
                try:
                    on_stop(node)
                except Exception:  # noqa: BLE001 - the cleanup must go on
                    traceback.print_exc()
            node.destroy_node()
        rclpy.try_shutdown()
        for s, h in previous.items():
            signal.signal(s, h)
    return code


__all__ = ["EXIT_CONFIG", "declare", "on_set", "run_node"]
