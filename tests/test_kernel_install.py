"""The compiled kernels as installed (setup.py, core/native/kernels.py): loaded from the package, never
from a cache; a damaged module or note is refused (numpy bakes, the status line says why) instead
of crashing the process; the build gives up a broken or hanging compiler and still installs.

Damage is done to a copy of the package (put first on PYTHONPATH of a child process), so a
crash fails the test instead of killing pytest and the real install is never touched.
"""

from __future__ import annotations

import json
import os
import shutil
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import unavailable

from litsphere.core.native import kernels

REPO = Path(__file__).resolve().parents[1]

CHILD = """
import sys, warnings
import numpy as np
from litsphere.core.native import kernels
from litsphere.core.geometry import synthetic
from litsphere.core.baking.bake import BakeSettings, bake_sphere
sph, images = synthetic.synthetic_sphere(4, 12, 64, 128)
st = BakeSettings(resolution=64, blur=1.0)
warnings.simplefilter("ignore")
got = bake_sphere(sph, images, st)
with kernels.using("numpy"):
    want = bake_sphere(sph, images, st)
assert np.array_equal(got.rgb, want.rgb) and np.array_equal(got.coverage, want.coverage)
print(kernels.status())
"""


def note_of(pkg: Path) -> dict:
    return json.loads((pkg / "litsphere" / "core" / "native" / kernels.NOTE.name).read_text())


@pytest.fixture(scope="module")
def installed():
    """The note of the real install (skipped, or failed in CI, when nothing was built)."""
    if not kernels.NOTE.is_file() or not json.loads(kernels.NOTE.read_text()).get("modules"):
        unavailable("the compiled kernels", "LITSPHERE_REQUIRE_KERNELS", kernels.status())
    return json.loads(kernels.NOTE.read_text())


@pytest.fixture
def copy(tmp_path, installed) -> Path:
    """A copy of the installed package under tmp_path/pkg (the child imports it)."""
    pkg = tmp_path / "pkg"
    shutil.copytree(REPO / "litsphere", pkg / "litsphere",
                    ignore=shutil.ignore_patterns("__pycache__"))
    return pkg


def run_child(pkg: Path, tmp_path: Path, *args: str, code: str = CHILD, **env: str):
    cache = tmp_path / "cache"
    full = {**os.environ, "PYTHONPATH": str(pkg), "LITSPHERE_CACHE_DIR": str(cache),
            "LITSPHERE_KERNEL": "auto", **env}
    full.pop("LITSPHERE_KERNEL_ISA", None)
    full.update(env)
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True,
                          env=full, cwd=tmp_path, timeout=120)


def module_path(pkg: Path, isa: str) -> Path:
    return pkg / "litsphere" / "core" / "native" / note_of(pkg)["modules"][isa]["file"]


def text_section(data: bytes) -> tuple[int, int]:
    """(offset, size) of the .text section of a 64-bit little-endian ELF file."""
    assert data[:4] == b"\x7fELF" and data[4] == 2
    shoff, = struct.unpack_from("<Q", data, 0x28)
    shentsize, shnum, shstrndx = struct.unpack_from("<HHH", data, 0x3A)
    def header(i):
        name, _, _, _, off, size = struct.unpack_from("<IIQQQQ", data, shoff + i * shentsize)
        return name, off, size
    strtab = header(shstrndx)[1]
    for i in range(shnum):
        name, off, size = header(i)
        if data[strtab + name : strtab + name + 6] == b".text\0":
            return off, size
    raise AssertionError("no .text section")


def picked(pkg: Path) -> str:
    """The build this CPU loads from the installed ones."""
    with kernels.using_isa("auto"):
        lib = kernels.ensure()
    return lib.isa if lib is not None else "portable"


def test_the_copy_loads_the_kernels_and_writes_no_cache(copy, tmp_path):
    (tmp_path / "cache" / "kernels").mkdir(parents=True)
    planted = tmp_path / "cache" / "kernels" / "litsphere-kernel-0123456789abcdef.so"
    planted.write_bytes(b"\x7fELF" + b"\0" * 2000)  # an old cache's damaged library
    before = sorted(p.name for p in (tmp_path / "cache").rglob("*"))
    run = run_child(copy, tmp_path)
    assert run.returncode == 0, run.stderr
    assert run.stdout.startswith("compiled kernels"), run.stdout
    assert sorted(p.name for p in (tmp_path / "cache").rglob("*")) == before


@pytest.mark.parametrize("damage", ["truncate-2000", "truncate-32768", "zero-code", "garbage",
                                    "symlink", "missing"])
@pytest.mark.parametrize("which", ["picked", "portable"])
def test_a_damaged_module_is_refused_not_loaded(copy, tmp_path, damage, which):
    isa = picked(copy) if which == "picked" else "portable"
    path = module_path(copy, isa)
    data = path.read_bytes()
    if damage.startswith("truncate"):
        path.write_bytes(data[: int(damage.split("-")[1])])
    elif damage == "zero-code":
        off, size = text_section(data)
        path.write_bytes(data[:off] + bytes(size) + data[off + size :])
    elif damage == "garbage":
        path.write_bytes(os.urandom(len(data)))
    elif damage == "symlink":
        other = tmp_path / "elsewhere.so"
        other.write_bytes(data)
        path.unlink()
        path.symlink_to(other)
    else:
        path.unlink()
    run = run_child(copy, tmp_path)
    assert run.returncode == 0, f"exit {run.returncode}: {run.stderr[-800:]}"
    if isa == "portable":  # the others are never loaded without the portable one
        assert run.stdout.startswith("numpy (compiled kernels: "), run.stdout
    else:  # the best build refused: the next one bakes, and says why
        assert run.stdout.startswith("compiled kernels (") and "; " in run.stdout, run.stdout
        assert not run.stdout.startswith(f"compiled kernels ({dict(kernels.TIERS).get(isa)}")
    assert path.name in run.stdout or damage == "missing", run.stdout


@pytest.mark.parametrize("note", ["absent", "not-json", "deep", "fifo", "dev-zero", "huge",
                                  "escape", "list"])
def test_a_damaged_note_is_refused(copy, tmp_path, note):
    path = copy / "litsphere" / "core" / "native" / kernels.NOTE.name
    good = note_of(copy)
    path.unlink()
    if note == "not-json":
        path.write_text("{not json")
    elif note == "deep":
        path.write_text("[" * 100_000)
    elif note == "fifo":
        os.mkfifo(path)
    elif note == "dev-zero":
        path.symlink_to("/dev/zero")
    elif note == "huge":
        path.write_text(" " * (kernels.NOTE_LIMIT + 1) + "{}")
    elif note == "escape":  # a note that names a file outside the package
        entry = dict(good["modules"]["portable"], file="../../../elsewhere.so")
        path.write_text(json.dumps({"modules": {"portable": entry}}))
    elif note == "list":
        path.write_text("[1, 2]")
    start = time.monotonic()
    run = run_child(copy, tmp_path)
    assert run.returncode == 0, run.stderr[-800:]
    assert run.stdout.startswith("numpy (compiled kernels: "), run.stdout
    assert time.monotonic() - start < 60


def test_a_failed_build_is_named_in_the_version_line(copy, tmp_path):
    path = copy / "litsphere" / "core" / "native" / kernels.NOTE.name
    path.write_text(json.dumps({"modules": {}, "failed": {"portable": "cc: not found"}}))
    run = run_child(copy, tmp_path, code="from litsphere.cli import main; raise SystemExit("
                    "main(['--version']))")
    assert run.returncode == 0, run.stderr
    assert run.stdout.splitlines()[1] == ("bake code: numpy (compiled kernels: the portable "
                                         "build failed at install: cc: not found)")


def test_the_portable_build_is_forced_by_the_environment(copy, tmp_path):
    run = run_child(copy, tmp_path, LITSPHERE_KERNEL_ISA="portable")
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "compiled kernels (portable)"


# ---------------------------------------------------------------- the build (setup.py)


def build(tmp_path: Path, cc: str, **env: str) -> tuple[subprocess.CompletedProcess, Path]:
    """``setup.py build_ext`` with CC=cc into tmp_path/lib; (the run, the built package dir)."""
    lib = tmp_path / "lib"
    full = {**os.environ, "CC": cc, **env}
    run = subprocess.run([sys.executable, "setup.py", "-q", "build_ext", "--build-lib", str(lib),
                          "--build-temp", str(tmp_path / "temp")], cwd=REPO, env=full,
                         capture_output=True, text=True, timeout=300)
    return run, lib / "litsphere" / "core" / "native"


def fake_cc(tmp_path: Path, body: str) -> str:
    path = tmp_path / "fakecc"
    path.write_text("#!/bin/sh\n" + body)
    path.chmod(0o755)
    return str(path)


@pytest.fixture
def compiler(installed):
    cc = shutil.which(os.environ.get("CC", "cc") or "cc") or shutil.which("gcc")
    if cc is None:
        unavailable("a C compiler", "LITSPHERE_REQUIRE_KERNELS", "none found")
    return cc


#: What a broken compiler does to the library it "successfully" links, and the check that
#: catches it: cut short (the ELF check, before anything loads it) or its code zeroed (the
#: self-test in a child process, which dies or answers wrong).
DAMAGE = {
    "truncated": ('truncate -s 4096 "$out"', "is incomplete"),
    "code zeroed": ('dd if=/dev/zero of="$out" bs=1024 seek=8 count=24 conv=notrunc 2>/dev/null',
                    "failed its self-test"),
}


@pytest.mark.slow
@pytest.mark.parametrize("damage", sorted(DAMAGE))
def test_a_compiler_that_writes_a_broken_library_installs_without_it(tmp_path, compiler, damage):
    step, caught_by = DAMAGE[damage]
    cc = fake_cc(tmp_path, f'"{compiler}" "$@" || exit $?\nout=""\nfor a in "$@"; do\n'
                 '  case "$prev" in -o) out="$a";; esac\n  prev="$a"\ndone\n'
                 f'case "$out" in *.so) {step};; esac\n')
    run, core = build(tmp_path, cc)
    assert run.returncode == 0, run.stderr[-1500:]
    note = json.loads((core / kernels.NOTE.name).read_text())
    assert "portable" not in note["modules"], note
    assert caught_by in note["failed"]["portable"], note
    assert not list(core.glob("_kernel_portable*.so"))  # deleted, not installed


@pytest.mark.slow
def test_a_hanging_compiler_is_given_up_within_seconds(tmp_path, compiler):
    cc = fake_cc(tmp_path, "sleep 300\n")  # its child, sleep, is stopped too
    start = time.monotonic()
    run, core = build(tmp_path, cc, LITSPHERE_BUILD_TIMEOUT="2")
    took = time.monotonic() - start
    assert run.returncode == 0, run.stderr[-1500:]
    assert "did not finish in 2 s: given up" in run.stderr
    assert took < 60, took
    note = json.loads((core / kernels.NOTE.name).read_text())
    assert note["modules"] == {} and "given up" in note["failed"]["portable"]


@pytest.mark.slow
def test_no_compiler_still_installs(tmp_path, compiler):
    run, core = build(tmp_path, str(tmp_path / "no-such-cc"))
    assert run.returncode == 0, run.stderr[-1500:]
    note = json.loads((core / kernels.NOTE.name).read_text())
    assert note["modules"] == {} and "no-such-cc" in note["failed"]["portable"]


def test_the_compiler_checks_the_declarations(tmp_path, compiler):
    """kernel.c includes kernel.h, so a declaration that does not match its definition (a
    pointer's type, here) does not compile: the table cffi builds from cannot drift."""
    core = REPO / "litsphere" / "core" / "native"
    shutil.copy(core / "kernel.c", tmp_path / "kernel.c")
    header = (core / "kernel.h").read_text()
    wrong = header.replace("void ls_clamp(float *q,", "void ls_clamp(double *q,")
    assert wrong != header
    (tmp_path / "kernel.h").write_text(wrong)
    run = subprocess.run([compiler, "-std=c99", "-fsyntax-only", str(tmp_path / "kernel.c")],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode != 0 and "ls_clamp" in run.stderr
    (tmp_path / "kernel.h").write_text(header)
    run = subprocess.run([compiler, "-std=c99", "-fsyntax-only", str(tmp_path / "kernel.c")],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr


def test_the_gaussian_without_vector_extensions_gives_the_same_bits(tmp_path, compiler):
    """MSVC has no GNU vector extensions: kernel.c's Gaussian blocks then run lane by lane
    (``LS_SCALAR_BLOCKS`` forces that path here). Built as a cffi module like setup.py builds
    the portable one, it blurs to the installed build's bits (sigma 0.7 to 6, odd widths)."""
    import importlib.util

    import cffi

    from litsphere.core.native import compiled, kernels

    core = REPO / "litsphere" / "core" / "native"
    header = (core / "kernel.h").read_text()
    decls = header.split("/* BEGIN DECLARATIONS */")[1].split("/* END DECLARATIONS */")[0]
    ffi = cffi.FFI()
    ffi.cdef("typedef int64_t i64;\n" + decls)
    ffi.set_source("_kernel_scalar_blocks", '#include "kernel.c"', include_dirs=[str(core)],
                   extra_compile_args=["-O1", "-std=c99", "-ffp-contract=off",
                                       "-DLS_SCALAR_BLOCKS"])
    built = ffi.compile(tmpdir=str(tmp_path), verbose=False)
    spec = importlib.util.spec_from_file_location("_kernel_scalar_blocks", built)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    scalar = kernels.Library(module.lib, module.ffi, "portable")
    installed = kernels.ensure()  # the CPU's pick of the installed builds
    assert installed is not None, kernels.status()
    rng = np.random.default_rng(7)
    for sigma, (h, w) in [(0.7, (33, 47)), (2.0, (64, 64)), (3.3, (50, 129)), (6.0, (96, 71))]:
        img = rng.random((3, h, w), dtype=np.float32)
        radius = int(4.0 * sigma + 0.5)
        want = compiled.gaussian(installed, img, sigma, radius)
        got = compiled.gaussian(scalar, img, sigma, radius)
        assert got.tobytes() == want.tobytes(), sigma
