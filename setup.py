"""Builds the compiled kernels (litsphere/core/native/kernel.c) when litsphere is installed.

Everything else is in pyproject.toml. kernel.c becomes one cffi (API mode) extension module per
instruction set: ``litsphere.core.native._kernel_portable`` (the architecture's baseline: any CPU of
it) and, for x86-64 targets, ``_kernel_avx2`` (x86-64-v3) and ``_kernel_avx512`` (x86-64-v4),
of which litsphere/core/native/kernels.py loads the best the CPU runs. cffi generates each module's
wrappers from kernel.h, which kernel.c includes, so the C compiler checks every declaration
against its definition and Python calls go through the declared types.

Both modules are optional: with no working C compiler the install still succeeds and the numpy
code bakes. Each built module must pass a self-test in a fresh interpreter (a known answer;
skipped when cross-compiling) or it is deleted; what was built (size and SHA-256, checked again
before every load) and why anything was not go into ``litsphere/core/native/_kernels.json``. A compiler
that does not finish in ``LITSPHERE_BUILD_TIMEOUT`` seconds (180) is given up.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import signal
import struct
import subprocess
import sys
import sysconfig
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext
from setuptools.errors import ExecError, SetupError  # what an optional extension may raise

CORE = Path("litsphere") / "core" / "native"
NOTE = "_kernels.json"
#: No fused multiply-add and no fast-math: the numpy code's bits (docs/core.md).
COMMON = ["-O3", "-g0", "-std=c99", "-ffp-contract=off", "-fno-math-errno", "-fno-trapping-math",
          "-Werror=incompatible-pointer-types", "-Werror=int-conversion",
          "-Werror=implicit-function-declaration"]
ISA_FLAGS = {"portable": [], "avx2": ["-march=x86-64-v3"],
             "avx512": ["-march=x86-64-v4", "-mprefer-vector-width=512"]}
SELFTEST = """
import importlib.util, sys
spec = importlib.util.spec_from_file_location(sys.argv[2], sys.argv[1])
mod = importlib.util.module_from_spec(spec)
spec.loader.exec_module(mod)
lib = mod.lib
if lib.ls_selftest() != 1:
    sys.exit("wrong answer")
print(lib.ls_isa(), lib.ls_cpu_avx2(), lib.ls_cpu_avx512())
"""


def _isas() -> list[str]:
    target = sysconfig.get_platform()  # honours cibuildwheel's cross-compiling settings
    x86 = target.endswith(("x86_64", "amd64"))
    return ["portable", "avx2", "avx512"] if x86 else ["portable"]


def _cross() -> bool:
    """Whether the target (cibuildwheel's settings) is another architecture than this machine."""
    target, machine = sysconfig.get_platform().lower(), platform.machine().lower()
    same = {machine, {"x86_64": "amd64", "amd64": "x86_64"}.get(machine, machine)}
    return not target.endswith(tuple(same))


def _elf_incomplete(data: bytes) -> str | None:
    """Why an ELF file is cut short (a segment or the section table beyond its end), or None
    (also for other formats: the self-test is their check)."""
    if data[:4] != b"\x7fELF" or len(data) < 64 or data[4] != 2:
        return None if data[:4] != b"\x7fELF" else f"{len(data)} bytes"
    order = "<" if data[5] == 1 else ">"
    phoff, shoff = struct.unpack_from(order + "QQ", data, 0x20)
    phentsize, phnum, shentsize, shnum = struct.unpack_from(order + "HHHH", data, 0x36)
    if phoff + phnum * phentsize > len(data) or shoff + shnum * shentsize > len(data):
        return f"its headers reach beyond its {len(data)} bytes"
    for k in range(phnum):
        kind, _, offset, _, _, filesz = struct.unpack_from(order + "IIQQQQ", data,
                                                           phoff + k * phentsize)
        if kind == 1 and offset + filesz > len(data):  # PT_LOAD
            return f"a segment ends at {offset + filesz}, the file at {len(data)}"
    return None


def _timeout() -> float:
    try:
        return max(1.0, float(os.environ.get("LITSPHERE_BUILD_TIMEOUT", "180")))
    except ValueError:
        return 180.0


def _cffi_source(isa: str, folder: Path) -> str:
    """cffi's C file for module _kernel_<isa>: wrappers over kernel.h's declarations."""
    import cffi

    header = (CORE / "kernel.h").read_text()
    decls = header.split("/* BEGIN DECLARATIONS */")[1].split("/* END DECLARATIONS */")[0]
    ffi = cffi.FFI()
    ffi.cdef("typedef int64_t i64;\n" + decls)
    ffi.set_source(f"litsphere.core.native._kernel_{isa}", '#include "kernel.c"')
    folder.mkdir(parents=True, exist_ok=True)
    out = folder / f"_kernel_{isa}.c"
    ffi.emit_c_code(str(out))
    return str(out)


class BuildKernels(build_ext):
    """build_ext with cffi sources, per-ISA flags, a compiler timeout, a self-test and a note."""

    def run(self) -> None:
        self._note: dict = {"modules": {}, "failed": {}}
        try:
            super().run()
        finally:
            self._write_note()

    def build_extensions(self) -> None:
        if self.compiler.compiler_type == "unix":  # the compiler runs with a time limit
            limit = _timeout()

            def call(cmd, env=None, **kwargs):  # setuptools >= 75 (raises as it does)
                try:  # its own process group: a hanging compiler's children are stopped too
                    proc = subprocess.Popen(cmd, env=env, start_new_session=True)
                except OSError as exc:
                    raise OSError(f"{cmd[0]}: {exc.strerror or exc}") from exc
                try:
                    code = proc.wait(timeout=limit)
                except subprocess.TimeoutExpired:
                    os.killpg(proc.pid, signal.SIGKILL)
                    proc.wait()
                    print(f"litsphere: the C compiler did not finish in {limit:g} s: given up "
                          "(the numpy code will bake)", file=sys.stderr)
                    raise OSError(f"the C compiler did not finish in {limit:g} s: given up"
                                  ) from None
                if code != 0:
                    raise subprocess.CalledProcessError(code, cmd)

            def spawn(cmd, **kwargs):  # older setuptools
                try:
                    call(cmd)
                except (OSError, subprocess.CalledProcessError) as exc:
                    raise ExecError(str(exc)) from exc

            self.compiler.call, self.compiler.spawn = call, spawn
        super().build_extensions()

    def build_extension(self, ext: Extension) -> None:
        isa = ext.name.rsplit("_", 1)[1]
        unix = self.compiler.compiler_type == "unix"
        if not unix and isa != "portable":  # MSVC: no -march; its portable build is the one
            self._note["failed"][isa] = "the AVX builds need GCC or Clang (-march)"
            raise SetupError(self._note["failed"][isa])
        ext.sources = [_cffi_source(isa, Path(self.build_temp))]
        ext.include_dirs = [str(CORE)]
        msvc = ["/O2", "/fp:precise", "/std:c11"]  # /fp:precise: no contraction into FMA
        ext.extra_compile_args = [*COMMON, *ISA_FLAGS[isa]] if unix else msvc
        ext.libraries = ["m"] if unix and sys.platform != "darwin" else []
        try:
            super().build_extension(ext)
            self._check(ext, isa)
        except Exception as exc:  # e.g. no cffi: still only this optional module fails
            why = (str(exc).strip().splitlines() or [repr(exc)])[-1][:300]
            self._note["failed"][isa] = why
            raise SetupError(why) from exc

    def _check(self, ext: Extension, isa: str) -> None:
        path = Path(self.get_ext_fullpath(ext.name))
        why = _elf_incomplete(path.read_bytes())
        if why is not None:
            path.unlink(missing_ok=True)
            raise SetupError(f"{path.name} is incomplete ({why}): not installed")
        # The self-test loads and runs the module: not when cross-compiling, and the AVX2 and
        # AVX-512 modules only where this CPU has them (elsewhere even loading could fault).
        cpu = self._note["modules"].get("portable", {}).get("cpu", {})
        runs = isa == "portable" or isinstance(cpu, dict) and cpu.get(isa) == 1
        if not _cross() and runs:
            try:
                done = subprocess.run([sys.executable, "-c", SELFTEST, str(path), ext.name,
                                       "run"], capture_output=True, text=True, timeout=60)
                why = None if done.returncode == 0 else (
                    f"exit {done.returncode}: {(done.stderr or '').strip()[-200:]}")
            except subprocess.TimeoutExpired:
                done, why = None, "the self-test did not finish in 60 s"
            if why is not None:
                path.unlink(missing_ok=True)
                raise SetupError(f"{path.name} failed its self-test ({why}): not installed")
            words = done.stdout.split()
            cpu = {"avx2": int(words[1]), "avx512": int(words[2])}
        else:
            cpu = None
        data = path.read_bytes()
        self._note["modules"][isa] = {"file": path.name, "size": len(data),
                                      "sha256": hashlib.sha256(data).hexdigest(), "cpu": cpu}

    def _write_note(self) -> None:
        folder = Path(self.get_ext_fullpath("litsphere.core.native._kernel_portable")).parent
        folder.mkdir(parents=True, exist_ok=True)
        (folder / NOTE).write_text(json.dumps(self._note, indent=1) + "\n")

    def get_outputs(self) -> list[str]:
        folder = Path(self.get_ext_fullpath("litsphere.core.native._kernel_portable")).parent
        return [*super().get_outputs(), str(folder / NOTE)]


setup(
    ext_modules=[
        Extension(f"litsphere.core.native._kernel_{isa}", sources=[str(CORE / "kernel.c")],
                  depends=[str(CORE / "kernel.c"), str(CORE / "kernel.h")], optional=True)
        for isa in _isas()
    ],
    cmdclass={"build_ext": BuildKernels},
)
