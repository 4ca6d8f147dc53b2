"""Output file names made from user data (sphere names): one plain name inside the chosen folder.

A sphere name is any string of a project file (``"../../x"``, ``"/etc/passwd"``, ``"a\\x00b"``,
``""``, ``"CON"``). :func:`safe_stem` turns it into a file-name stem that cannot leave the folder:

- ``/ \\ : * ? " < > |`` and every control, format (bidi overrides, zero-width) and surrogate
  character become ``_``;
- leading and trailing dots and spaces go (no ``.``/``..``, no hidden file, none that Windows
  trims); nothing left is ``unnamed``;
- a Windows device name (``CON``, ``nul.x``, ``COM1``...) gets a leading ``_``;
- at most MAX_STEM_BYTES bytes of UTF-8, cut at a character.

:func:`output_stems` makes the stems of a set of names distinct, ignoring case and Unicode
normalization (macOS and Windows folders do): within a group that would collide, the name that is
already safe (else the smallest) keeps the plain stem, each other gets ``-<8 hex>`` (the start of
the SHA-256 of its name). The result depends only on the set of names (the project's spheres), so
baking one sphere or all gives it the same file.

:func:`derived_paths` does the same for the files made beside each output (``x_lighting.png``,
``x_detail.png`` of ``bake --split``): one that would meet another output, or another derived
file, gets ``-<8 hex>`` of its sphere's name, so that spheres ``a`` and ``a_lighting`` never
write one file.
"""

from __future__ import annotations

import hashlib
import os
import unicodedata
from collections.abc import Iterable
from pathlib import Path

from litsphere.errors import InputError

#: Longest stem in bytes (UTF-8): room for a prefix, ``-<hash>``, ``.png`` and the temp name.
MAX_STEM_BYTES = 120
FALLBACK = "unnamed"
UNSAFE = frozenset('/\\:*?"<>|')
RESERVED = frozenset(
    ["con", "prn", "aux", "nul", "conin$", "conout$"]
    + [f"com{i}" for i in range(10)] + [f"lpt{i}" for i in range(10)]
)


def _safe_char(c: str) -> str:
    if c in UNSAFE or unicodedata.category(c).startswith("C"):
        return "_"
    try:
        os.fsencode(c)
    except UnicodeError:  # a file-system encoding that cannot spell it
        return "_"
    return c


def _cut(text: str, limit: int) -> str:
    """``text`` shortened to at most ``limit`` bytes of UTF-8, cut between characters."""
    data = text.encode("utf-8")
    if len(data) <= limit:
        return text
    return data[:limit].decode("utf-8", "ignore")


def safe_stem(name: str) -> str:
    """Any string -> a non-empty file-name stem with no path in it (see the module docstring)."""
    text = "".join(_safe_char(c) for c in unicodedata.normalize("NFC", str(name)))
    text = _cut(text.strip(" ."), MAX_STEM_BYTES).strip(" .")
    if not text:
        text = FALLBACK
    if text.split(".")[0].rstrip(" ").casefold() in RESERVED:
        text = "_" + text
    return text


def _fold(stem: str) -> str:
    """The key two names collide on in a case-insensitive, normalizing folder."""
    return unicodedata.normalize("NFKC", stem).casefold()


def _digest(name: str) -> str:
    return hashlib.sha256(name.encode("utf-8", "surrogatepass")).hexdigest()[:8]


def output_stems(names: Iterable[str]) -> dict[str, str]:
    """Each name -> a safe stem, distinct from the others' ignoring case; deterministic.

    Raises InputError in the (contrived) case that a ``-<hash>`` stem still meets another.
    """
    names = list(dict.fromkeys(names))
    stems = {n: safe_stem(n) for n in names}
    groups: dict[str, list[str]] = {}
    for n in names:
        groups.setdefault(_fold(stems[n]), []).append(n)
    out: dict[str, str] = {}
    for members in groups.values():
        members.sort(key=lambda n: (stems[n] != n, n))
        out[members[0]] = stems[members[0]]
        for n in members[1:]:
            out[n] = f"{stems[n]}-{_digest(n)}"
    seen: dict[str, str] = {}
    for n, stem in out.items():
        other = seen.setdefault(_fold(stem), n)
        if other != n:
            raise InputError(
                f"spheres {other!r} and {n!r} would both be written as {stem!r}: rename one"
            )
    return out


def output_paths(
    folder: str | Path, names: Iterable[str], suffix: str = ".png", prefix: str = ""
) -> dict[str, Path]:
    """Each name -> ``folder / (prefix + stem + suffix)``, always directly inside ``folder``.

    ``prefix`` (e.g. ``"<project>_"``) is cut to MAX_STEM_BYTES bytes.
    """
    folder = Path(folder)
    head = _cut(prefix, MAX_STEM_BYTES)
    out = {}
    for n, stem in output_stems(names).items():
        path = folder / f"{head}{stem}{suffix}"
        if path.parent != folder or path.name in ("", ".", ".."):  # cannot happen: a safe stem
            raise AssertionError(f"unsafe output name for {n!r}: {path}")
        out[n] = path
    return out


def derived_paths(
    primary: dict[str, Path], tails: tuple[str, ...], taken: Iterable[Path] = ()
) -> tuple[dict[str, tuple[Path, ...]], list[tuple[str, Path, Path]]]:
    """Each name's files beside its output ``primary[name]``: ``<stem><tail>.png`` per tail, made
    distinct (ignoring case and normalization) from every output, from ``taken`` (other files
    the command writes, e.g. every sphere's output in the folder) and from each other.

    Returns (name -> paths in the order of ``tails``, [(name, plain path, path used)] for each
    one renamed: a sphere name's derived file that another output already has).
    """
    used = {(p.parent, _fold(p.name)) for p in [*primary.values(), *taken]}
    out: dict[str, tuple[Path, ...]] = {}
    renamed = []
    for name, path in primary.items():
        stem = path.name[: -len(path.suffix)] if path.suffix else path.name
        paths = []
        for tail in tails:
            plain = path.with_name(f"{stem}{tail}.png")
            chosen = plain
            if (plain.parent, _fold(plain.name)) in used:
                chosen = path.with_name(f"{stem}{tail}-{_digest(name)}.png")
                renamed.append((name, plain, chosen))
            if (chosen.parent, _fold(chosen.name)) in used:  # a hash meeting a name: contrived
                raise InputError(f"sphere {name!r}: {chosen.name!r} would be written twice: "
                                 "rename a sphere")
            used.add((chosen.parent, _fold(chosen.name)))
            paths.append(chosen)
        out[name] = tuple(paths)
    return out, renamed
