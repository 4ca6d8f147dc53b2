"""Undo under load: 10,000 scripted edits keep the history's memory bounded (depth and bytes), and
every step kept undoes and redoes to exactly the project it recorded."""

from __future__ import annotations

import json
import tracemalloc
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from litsphere.core.projectfile.project import Project
from litsphere.editor.state.history import BY_JSON, BY_ORJSON, DEPTH_LIMIT, History, pack, unpack
from litsphere.editor.state.state import EditorState

EDITS = 10_000
#: Edits measured at the end, once the history is full (the steady state).
WINDOW = 1_000


def _edit(state: EditorState, k: int) -> None:
    """Edit k: move a midpoint of the first planar triangle (another value every time)."""
    planar = state.sphere.planar[k % len(state.sphere.planar)]
    planar.midpoints[k % 3] = 0.05 + 0.9 * ((k * 7919) % 10_007) / 10_007
    assert state.commit(f"edit {k}")


@pytest.mark.slow
def test_ten_thousand_edits_stay_bounded_and_undo_exactly(test_data):
    # The apple example (18 triangles): the bounds, not the cost of snapshotting a big project.
    state = EditorState(Project.load(Path(__file__).resolve().parents[1] / "examples" / "apple" / "apple.litsphere.json"))
    kept = []  # the snapshots the last DEPTH_LIMIT + 1 commits left behind
    for k in range(EDITS - 2 * WINDOW):
        _edit(state, k)
    tracemalloc.start()  # it sees only what is allocated after this: replace every step first
    try:
        for k in range(EDITS - 2 * WINDOW, EDITS - WINDOW):
            _edit(state, k)
        start = tracemalloc.get_traced_memory()[0]
        for k in range(EDITS - WINDOW, EDITS):
            _edit(state, k)
            if k >= EDITS - DEPTH_LIMIT - 1:
                kept.append(pack(state.history.current))
        grown = tracemalloc.get_traced_memory()[0] - start - sum(len(b) for b in kept)
    finally:
        tracemalloc.stop()
    history = state.history
    per_step = history.packed_bytes / len(history.undo_stack)
    print(f"\nundo: {len(history.undo_stack)} steps kept of {EDITS}, "
          f"{per_step:.0f} packed bytes a step, {grown} bytes grown over the last {WINDOW} edits")
    assert len(history.undo_stack) == DEPTH_LIMIT
    assert per_step < len(pack(history.current)) * 1.5
    assert grown < 64 * 1024  # steady state: each new step replaces the oldest

    for i in range(DEPTH_LIMIT):  # back through every step kept, exactly
        assert state.undo()
        assert state.project.to_dict() == unpack(kept[-2 - i])
    assert not state.undo()  # the oldest steps are gone, not half-kept
    for i in range(DEPTH_LIMIT):
        assert state.redo()
        assert state.project.to_dict() == unpack(kept[-DEPTH_LIMIT + i])
    assert not state.redo()


def test_the_byte_bound_drops_the_oldest_steps_and_keeps_the_last():
    snap = {"litsphere": 1, "spheres": {"s": {"blur": 0.0, "pad": "x" * 2000}}}
    size = len(pack(snap))
    history = History(snap, max_bytes=10 * size)
    for k in range(50):
        history.commit({**snap, "k": k, "noise": [k * 0.1 + j / 7 for j in range(200)]}, f"e{k}")
    assert history.packed_bytes <= 10 * size * 3 and 1 <= len(history.undo_stack) < 50
    tiny = History(snap, max_bytes=1)
    tiny.commit({**snap, "k": 1}, "a")
    tiny.commit({**snap, "k": 2}, "b")
    assert len(tiny.undo_stack) == 1 and tiny.undo() == {**snap, "k": 1}


def test_packed_snapshots_round_trip_exactly():
    snap = {"a": [0.1, 1e-300, 1.7976931348623157e308, -0.0, 3, True, None], "b": {"z": 1, "y": "é"}}
    back = unpack(pack(snap))
    assert back == snap and list(back["b"]) == ["z", "y"]
    assert repr(back["a"][3]) == "-0.0" and isinstance(back["a"][4], int)


JSON = st.recursive(
    st.none() | st.booleans() | st.floats(allow_nan=False, allow_infinity=False)
    | st.integers(-(2**70), 2**70) | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=5) | st.dictionaries(st.text(max_size=5), inner,
                                                                max_size=5),
    max_leaves=30,
)


@settings(max_examples=300, deadline=None)
@given(JSON)
def test_any_json_snapshot_round_trips_whichever_writer_packs_it(data):
    """orjson writes what it can; ints beyond 64 bits, or a null it would also write for NaN,
    go to json: either way the same data comes back (floats to the bit), and equal data packs
    to equal bytes (what 'unsaved' compares)."""
    snap = {"x": data}
    packed = pack(snap)
    back = unpack(packed)
    assert back == snap
    assert json.dumps(back) == json.dumps(snap)  # -0.0, 1e-300: the same floats, not just ==
    assert pack(json.loads(json.dumps(snap))) == packed


def test_nan_and_huge_ints_are_kept_by_the_json_writer():
    snap = {"blur": float("nan"), "big": 10**30, "inf": float("-inf")}
    packed = pack(snap)
    assert packed[:1] == BY_JSON
    back = unpack(packed)
    assert back["big"] == 10**30 and back["inf"] == float("-inf") and back["blur"] != back["blur"]
    assert pack({"a": [0.5, 1.25]})[:1] == BY_ORJSON  # the fast writer for a plain snapshot
