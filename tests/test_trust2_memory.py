"""Issue 22 class 4 (the memory check): what a bake may allocate is the lowest of free memory,
the address-space limit (RLIMIT_AS) and the cgroup's limit, each read from planted files."""

from __future__ import annotations

import os
import resource
import sys
from pathlib import Path

import pytest
from trust2_helpers import assert_one_error, tiny_project

from litsphere.core.baking import headroom

GB = 10**9


def _proc(tmp_path: Path, meminfo: str | None = "MemAvailable:   8000000 kB\n",
          status: str | None = "VmSize:  1000000 kB\n", cgroup: str | None = None) -> Path:
    proc = tmp_path / "proc"
    (proc / "self").mkdir(parents=True)
    for rel, text in (("meminfo", meminfo), ("self/status", status), ("self/cgroup", cgroup)):
        if text is not None:
            (proc / rel).write_text(text)
    return proc


@pytest.mark.parametrize("text,want", [
    ("MemTotal: 1 kB\nMemAvailable:   8000000 kB\n", 8_192_000_000),
    ("MemAvailable: 0 kB\n", 0),
    ("MemAvailable: lots kB\n", None), ("MemAvailable:\n", None), ("", None),
    ("MemAvailable: " + "9" * 400 + " kB\n", None), ("MemAvailable: -5 kB\n", None),
    ("MemAvailable: ٥ kB\n", None), ("\x00" * 1000, None),
])
def test_system_available(tmp_path, text, want):
    assert headroom.system_available(_proc(tmp_path, meminfo=text)) == want


def test_meminfo_that_is_a_fifo_or_folder_is_ignored(tmp_path):
    proc = _proc(tmp_path, meminfo=None)
    os.mkfifo(proc / "meminfo")
    assert headroom.system_available(proc) is None
    (proc / "meminfo").unlink()
    (proc / "meminfo").mkdir()
    assert headroom.system_available(proc) is None


@pytest.mark.parametrize("status,limit,want", [
    ("VmSize:  1000000 kB\n", 3 * GB, 3 * GB - 1_024_000_000),
    ("VmSize:  9000000 kB\n", 3 * GB, 0),  # over the limit already: nothing left
    ("", 3 * GB, 3 * GB), ("VmSize: x kB\n", 2 * GB, 2 * GB),
])
def test_address_space_left(tmp_path, status, limit, want):
    assert headroom.address_space_left(_proc(tmp_path, status=status), limit) == want


def _cg(root: Path, rel: str, files: dict[str, str]) -> None:
    d = root / rel
    d.mkdir(parents=True, exist_ok=True)
    for name, text in files.items():
        (d / name).write_text(text)


@pytest.mark.parametrize("case,want", [
    ("v2 limit", 2 * GB - 500_000_000), ("v2 max", None), ("v2 parent tighter", GB - 100),
    ("v2 over", 0), ("v2 garbage", None), ("v1 limit", 3 * GB - 1000), ("v1 unlimited", None),
    ("no cgroup file", None), ("not memory v1", None),
])
def test_cgroup_left(tmp_path, case, want):
    root = tmp_path / "cg"
    line = "0::/user.slice/app\n"
    if case == "v2 limit":
        _cg(root, "user.slice/app", {"memory.max": f"{2 * GB}\n", "memory.current": "500000000\n"})
    elif case == "v2 max":
        _cg(root, "user.slice/app", {"memory.max": "max\n", "memory.current": "5\n"})
    elif case == "v2 parent tighter":
        _cg(root, "user.slice/app", {"memory.max": f"{4 * GB}\n", "memory.current": "100\n"})
        _cg(root, "user.slice", {"memory.max": f"{GB}\n", "memory.current": "100\n"})
    elif case == "v2 over":
        _cg(root, "user.slice/app", {"memory.max": "100\n", "memory.current": "5000\n"})
    elif case == "v2 garbage":
        _cg(root, "user.slice/app", {"memory.max": "1e9\n", "memory.current": "x"})
    elif case in ("v1 limit", "v1 unlimited"):
        line = "4:memory:/docker/abc\n2:cpu:/x\n"
        limit = 3 * GB if case == "v1 limit" else 9223372036854771712
        _cg(root, "memory/docker/abc", {"memory.limit_in_bytes": f"{limit}\n",
                                        "memory.usage_in_bytes": "1000\n"})
    elif case == "no cgroup file":
        line = None
    else:
        line = "3:cpu,cpuacct:/x\n"
        _cg(root, "cpu/x", {"memory.limit_in_bytes": "5\n"})
    assert headroom.cgroup_left(_proc(tmp_path, cgroup=line), root) == want


def test_headroom_is_the_lowest_and_says_which(tmp_path):
    root = tmp_path / "cg"
    _cg(root, "app", {"memory.max": f"{GB}\n", "memory.current": "0\n"})
    proc = _proc(tmp_path, cgroup="0::/app\n")
    assert headroom.headroom(proc, root, rlimit_as=10 * GB) == (GB, headroom.headroom(
        proc, root, 10 * GB)[1])
    assert "control group" in headroom.headroom(proc, root, 10 * GB)[1]
    n, what = headroom.headroom(proc, root, rlimit_as=2 * GB)
    assert n == 2 * GB - 1_024_000_000 and "ulimit -v" in what
    n, what = headroom.headroom(_proc(tmp_path / "b", meminfo="MemAvailable: 1 kB\n"), root)
    assert n == 1024 and "machine" in what


def test_headroom_unknown_everywhere_refuses_nothing(tmp_path, monkeypatch):
    if resource.getrlimit(resource.RLIMIT_AS)[0] != resource.RLIM_INFINITY:
        pytest.skip("this test process runs under an address-space limit")
    proc = _proc(tmp_path, meminfo=None, status=None)
    monkeypatch.delattr(headroom.os, "sysconf")
    assert headroom.headroom(proc, tmp_path / "none") == (None, "")


def _limit_as(n: int):
    return lambda: resource.setrlimit(resource.RLIMIT_AS, (n, n))


@pytest.mark.skipif(sys.platform != "linux", reason="RLIMIT_AS as Linux counts it")
def test_bake_under_an_address_space_limit_is_refused_first(tmp_path):
    import subprocess

    from trust2_helpers import REPO

    project = tiny_project(tmp_path)
    code = "import sys; from litsphere.cli import main; sys.exit(main())"
    r = subprocess.run([sys.executable, "-c", code, "bake", str(project), "-o",
                        str(tmp_path / "o.png"), "--resolution", "8192"],
                       capture_output=True, timeout=120, cwd=REPO, preexec_fn=_limit_as(3 * 2**30),
                       env={**os.environ, "LITSPHERE_KERNEL": "numpy"})
    assert_one_error(r.returncode, r.stderr, "8192", "address-space limit")
    assert not (tmp_path / "o.png").exists()
    small = subprocess.run([sys.executable, "-c", code, "bake", str(project), "-o",
                            str(tmp_path / "s.png")], capture_output=True, timeout=120, cwd=REPO,
                           preexec_fn=_limit_as(3 * 2**30))
    assert small.returncode == 0, small.stderr  # the limit leaves room for a small one
