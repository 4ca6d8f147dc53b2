"""Output names from sphere names (core/files/filenames.py, issue 9 item 3): any string gives one plain
name inside the chosen folder; names that collide after sanitizing get distinct, stable names."""

from __future__ import annotations

import os
import unicodedata
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from litsphere.core.files.filenames import (
    MAX_STEM_BYTES,
    RESERVED,
    output_paths,
    output_stems,
    safe_stem,
)
from litsphere.errors import InputError

# Any code point, lone surrogates included (JSON can spell them: "\ud800").
ANY_TEXT = st.text(alphabet=st.characters(blacklist_categories=()), max_size=300)
NASTY = st.lists(st.sampled_from(["..", ".", "/", "\\", "\x00", " ", "CON", "a", "É", "e\u0301",
                                  "\u202e", "\ud800", ":", "nul", "Skin", "skin", "ﬁ", "fi"]),
                 max_size=12).map("".join)
NAMES = st.one_of(ANY_TEXT, NASTY)


def assert_plain(stem: str) -> None:
    assert stem and stem not in (".", "..")
    assert not stem.startswith(".") and not stem.endswith((".", " "))
    assert "/" not in stem and "\\" not in stem and "\x00" not in stem
    assert all(not unicodedata.category(c).startswith("C") for c in stem)
    assert len(stem.encode("utf-8")) <= MAX_STEM_BYTES
    os.fsencode(stem)  # the file system can spell it


@settings(max_examples=400, deadline=None)
@given(NAMES)
def test_any_string_is_a_plain_stem(name):
    stem = safe_stem(name)
    assert_plain(stem)
    assert safe_stem(stem) == stem  # idempotent


@given(st.from_regex(r"[A-Za-z0-9àéü_-]([A-Za-z0-9àéü _.-]{0,40}[A-Za-z0-9àéü_-])?", fullmatch=True))
def test_plain_names_stay_as_they_are(name):
    device = name.split(".")[0].rstrip(" ").casefold() in RESERVED  # CON, com1.txt: get a "_"
    assert safe_stem(name) == ("_" + name if device else name)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(NAMES, min_size=1, max_size=8, unique=True))
def test_any_names_are_written_inside_the_folder_each_to_its_own_file(tmp_path, names):
    folder = tmp_path / "out"
    folder.mkdir(exist_ok=True)
    for old in folder.iterdir():
        old.unlink()
    paths = output_paths(folder, names)
    assert set(paths) == set(names)
    for name, path in paths.items():
        assert path.parent == folder
        assert path.resolve().parent == folder.resolve()
        path.write_bytes(name.encode("utf-8", "surrogatepass"))
    files = list(folder.iterdir())  # each name its own file: none overwrote another
    assert len(files) == len(names)
    assert len({unicodedata.normalize("NFKC", f.name).casefold() for f in files}) == len(names)
    assert all(f.parent == folder for f in files) and not list(tmp_path.glob("*.png"))


@settings(max_examples=100, deadline=None)
@given(st.lists(NAMES, min_size=1, max_size=8, unique=True), st.randoms())
def test_names_do_not_depend_on_order(names, rnd):
    shuffled = list(names)
    rnd.shuffle(shuffled)
    assert output_stems(names) == output_stems(shuffled)


@pytest.mark.parametrize("name, stem", [
    ("skin", "skin"),
    ("skin tone", "skin tone"),
    ("peau-été", "peau-été"),
    ("../../x", "_.._x"),
    ("/etc/passwd", "_etc_passwd"),
    ("C:\\Windows\\x", "C__Windows_x"),
    ("a\x00b", "a_b"),
    ("", "unnamed"),
    ("..", "unnamed"),
    (" . ", "unnamed"),
    (".hidden", "hidden"),
    ("trailing.", "trailing"),
    ("CON", "_CON"),
    ("nul.txt", "_nul.txt"),
    ("com1", "_com1"),
    ("console", "console"),
    ("\u202egnp.exe", "_gnp.exe"),  # right-to-left override: no spoofed suffix
    ("\ud800", "_"),
    ("tab\there", "tab_here"),
])
def test_known_stems(name, stem):
    assert safe_stem(name) == stem


def test_long_names_are_cut_between_characters():
    stem = safe_stem("é" * 300)
    assert stem == "é" * (MAX_STEM_BYTES // 2)
    assert safe_stem("x" * 1000) == "x" * MAX_STEM_BYTES


def test_collisions_after_sanitizing_get_stable_distinct_names():
    stems = output_stems(["a/b", "a_b", "a:b", "Skin", "skin", "e\u0301", "é"])
    assert stems["a_b"] == "a_b"  # already safe: keeps its name
    assert stems["a/b"] == "a_b-c14cddc0" and stems["a:b"] == "a_b-6783a31e"
    assert stems["Skin"] == "Skin" and stems["skin"] == "skin-2a0070d0"  # case-insensitive folders
    assert len({s.casefold() for s in stems.values()}) == 7
    # A sphere keeps its file whatever else the project holds.
    assert output_stems(["a/b"])["a/b"] == "a_b"
    assert output_stems(["a/b", "other"])["a/b"] == "a_b"


def test_a_contrived_collision_is_refused():
    # "a_b-c14cddc0" is what "a/b" becomes next to "a_b": a sphere with that very name clashes.
    with pytest.raises(InputError, match="would both be written as 'a_b-c14cddc0'"):
        output_stems(["a/b", "a_b", "a_b-c14cddc0"])


def test_prefix_and_suffix(tmp_path):
    paths = output_paths(tmp_path, ["../x"], prefix="proj_", suffix=".png")
    assert paths == {"../x": tmp_path / "proj__x.png"}
    long = output_paths(tmp_path, ["s"], prefix="p" * 500)["s"]
    assert long.parent == tmp_path and len(os.fsencode(long.name)) <= 255
    assert Path(long).name.endswith("s.png")
