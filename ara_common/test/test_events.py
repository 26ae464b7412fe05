"""The event names: unique snake_case, and every event the switching machine emits is one of them."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from ara_common.events import ALL_EVENTS, FAILURE_EVENTS, MissionEvent


def test_names_are_unique_snake_case():
    values = [v for k, v in vars(MissionEvent).items() if not k.startswith("_")]
    assert len(values) == len(set(values)) == len(ALL_EVENTS)
    assert all(re.fullmatch(r"[a-z]+(_[a-z]+)*", v) for v in values)
    assert FAILURE_EVENTS < ALL_EVENTS
    assert MissionEvent.JUMP_DONE == "jump_done" and MissionEvent.JUMP_FAILED == "jump_failed"


def test_every_event_the_machine_emits_is_named_here():
    # The machine passes its event as the second argument of its transition helpers; a literal
    # string there (or a MissionEvent attribute) must be a known name.
    sc = pytest.importorskip("ara_switching.switching_control")
    tree = ast.parse(Path(sc.__file__).read_text())
    emitted = set()
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Attribute)
            and node.func.attr in ("_go", "_to_hold", "_enter_assess", "_enter_mobile", "_enter_approach")
            and len(node.args) >= 3
        ):
            ev = node.args[2] if node.func.attr == "_go" else node.args[1]
            if isinstance(ev, ast.Constant) and isinstance(ev.value, str):
                emitted.add(ev.value)
            elif isinstance(ev, ast.Attribute) and isinstance(ev.value, ast.Name) and ev.value.id == "MissionEvent":
                emitted.add(getattr(MissionEvent, ev.attr))
    assert emitted, "found no transitions in switching_control.py"
    assert emitted <= ALL_EVENTS, f"events not in ara_common.events: {sorted(emitted - ALL_EVENTS)}"
