"""Issue 22 class 1 (the config half): every file the program reads from its own config folder
is read like a user's file (regular, bounded, no recursion: ``core.cache_files`` for the recent
list, the project reader for the autosave); a broken one is ignored and rewritten. Fuzzed like
the readers (tests/test_trust_readers_fuzz.py)."""

from __future__ import annotations

import json
import os
import signal
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from litsphere.core.files.cache_files import nesting, read_json
from litsphere.editor.state import userdirs


@pytest.fixture(autouse=True)
def _no_hang():
    """A read that blocks (a FIFO) fails the test instead of hanging the suite."""
    def fail(*_):
        raise TimeoutError("a read of an own file blocked")

    old = signal.signal(signal.SIGALRM, fail)
    signal.alarm(20)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)


def _plant(path: Path, kind: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "dev-zero":
        path.symlink_to("/dev/zero")
    elif kind == "dev-null":
        path.symlink_to(os.devnull)
    elif kind == "folder":
        path.mkdir()
    elif kind == "loop":
        path.symlink_to(path.name)
    elif kind == "dangling":
        path.symlink_to("nowhere")
    elif kind == "recovery 100k deep":
        path.write_bytes(b'{"project": ' + b"[" * 100_000 + b"}")
    elif kind == "sparse 5 GB":
        with open(path, "wb") as fh:
            fh.truncate(5 * 2**30)
    else:
        path.write_bytes(CONTENT[kind])


CONTENT = {
    "empty": b"", "junk": bytes(range(256)) * 4, "nested 100k": b"[" * 100_000,
    "nested 100k closed": b"[" * 100_000 + b"]" * 100_000, "nested dict": b'{"a":' * 50_000,
    "big int": b"[" + b"9" * 100_000 + b"]", "nan": b"[NaN]", "object": b'{"a": 1}',
    "number": b"5", "strings in brackets": b'["[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[["]',
    "not utf-8": b'["\xff\xfe"]', "bom": b'\xef\xbb\xbf["/x.json"]',
    "list of junk": b'[1, null, {}, [], "", "/ok.json"]', "truncated": b'["/a.json", "/b',
    "huge string": b'["' + b"a" * (2 << 20) + b'"]',
}
KINDS = ["fifo", "dev-zero", "dev-null", "folder", "loop", "dangling", "sparse 5 GB",
         "recovery 100k deep", *CONTENT]
GOOD = {"list of junk": [Path("/ok.json")],
        "strings in brackets": [Path("[" * 40)]}


@pytest.mark.parametrize("kind", KINDS)
def test_recent_files_planted(tmp_path, monkeypatch, kind):
    monkeypatch.setenv("LITSPHERE_CONFIG_DIR", str(tmp_path / "cfg"))
    path = tmp_path / "cfg" / "recent.json"
    _plant(path, kind)
    assert userdirs.recent_files() == GOOD.get(kind, [])
    if kind == "folder":
        return
    items = userdirs.add_recent(tmp_path / "new.json")  # ignored, then rewritten as ours
    assert items[0] == (tmp_path / "new.json").resolve()
    assert path.is_file() and not path.is_symlink()
    assert json.loads(path.read_text())[0] == str((tmp_path / "new.json").resolve())
    if kind == "dev-null":
        assert os.path.exists(os.devnull) and not Path(os.devnull).is_file()


@pytest.mark.parametrize("kind", KINDS)
def test_recovery_planted(tmp_path, monkeypatch, kind):
    monkeypatch.setenv("LITSPHERE_CONFIG_DIR", str(tmp_path / "cfg"))
    _plant(userdirs.recovery_path(), kind)
    assert userdirs.read_recovery() is None


@pytest.mark.parametrize("depth,limit,ok", [(32, 32, True), (33, 32, False), (2, 2, True),
                                            (3, 2, False)])
def test_read_json_depth(tmp_path, depth, limit, ok):
    p = tmp_path / "f.json"
    p.write_text("[" * depth + "]" * depth)
    assert (read_json(p, max_nesting=limit) is not None) == ok


@pytest.mark.parametrize("text,depth", [("[]", 1), ('["[[["]', 1), ('{"a": [{}]}', 3),
                                        (r'["\"[[", [1]]', 2), ("", 0), ("]]]", 0)])
def test_nesting_ignores_brackets_in_strings(text, depth):
    assert nesting(text) == depth


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.binary(max_size=2000))
def test_read_json_fuzz(tmp_path, data):
    p = tmp_path / "fuzz.json"
    p.write_bytes(data)
    value = read_json(p, limit=1000, max_nesting=8)  # never raises
    if value is not None:
        assert len(data) <= 1000 and nesting(data.decode("utf-8")) <= 8


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.recursive(st.none() | st.booleans() | st.integers() | st.text(max_size=5),
                    lambda c: st.lists(c, max_size=3) | st.dictionaries(st.text(max_size=3), c,
                                                                        max_size=3),
                    max_leaves=20))
def test_read_json_round_trip(tmp_path, value):
    p = tmp_path / "v.json"
    p.write_text(json.dumps(value))
    assert read_json(p, max_nesting=64) == value
