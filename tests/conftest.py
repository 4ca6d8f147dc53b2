"""Shared fixtures: the path to the test data (tests/data, with its licences), a headless GL context, a display check.

GL and GUI tests skip on a developer machine that lacks them, but *fail* in CI, where
`.ci/run` sets LITSPHERE_REQUIRE_GL=1 and LITSPHERE_REQUIRE_GUI=1 (and LITSPHERE_REQUIRE_KERNELS=1:
the compiled-kernel tests fail there, rather than skip, when the install built no kernels).
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

# The suite bakes on the numpy reference unless LITSPHERE_KERNEL says otherwise
# (LITSPHERE_KERNEL=compiled runs it all on the compiled kernels; test_core_kernels compares the
# two either way, on both installed builds), with a cache folder of its own (the bake choice).
os.environ.setdefault("LITSPHERE_KERNEL", "numpy")
if "LITSPHERE_CACHE_DIR" not in os.environ:
    import tempfile

    os.environ["LITSPHERE_CACHE_DIR"] = tempfile.mkdtemp(prefix="litsphere-test-cache-")
TEST_DATA = REPO / "tests" / "data"


def unavailable(what: str, env: str, reason: str):
    if os.environ.get(env) == "1":
        pytest.fail(f"{what} is required here ({env}=1) but cannot run: {reason}", pytrace=False)
    pytest.skip(f"{what} unavailable: {reason}")


@pytest.fixture(scope="session")
def test_data() -> Path:
    """Real art, meshes and MatCaps copied into the repository (tests/data/LICENSES.md)."""
    if not (TEST_DATA / "meshes" / "bunny00.off").is_file():
        pytest.fail(f"test data not found at {TEST_DATA}", pytrace=False)
    return TEST_DATA


@pytest.fixture(scope="session")
def gl_ctx():
    """One headless (EGL) moderngl context for the whole session."""
    try:
        import moderngl

        ctx = moderngl.create_standalone_context(backend="egl")
    except Exception as exc:  # noqa: BLE001
        unavailable("OpenGL (EGL)", "LITSPHERE_REQUIRE_GL", f"{type(exc).__name__}: {exc}")
    yield ctx
    ctx.release()


@pytest.fixture(scope="session")
def display() -> str:
    """The X display the GUI tests run on (Xvfb in CI)."""
    name = os.environ.get("DISPLAY")
    if not name:
        unavailable("a display", "LITSPHERE_REQUIRE_GUI", "DISPLAY is not set (run under xvfb-run)")
    return name


def pytest_collection_modifyitems(config, items):
    """Run the GUI tests before everything else.

    Once a headless EGL context has been made in a process (Mesa 22.3, under Xvfb), every later
    GLX window context fails with ``BadAccess (X_GLXMakeCurrent)`` and Xlib exits the process.
    The other order works, so the editor's tests go first; the editor itself never makes an
    EGL context.
    """
    items.sort(key=lambda item: item.get_closest_marker("gui") is None)
