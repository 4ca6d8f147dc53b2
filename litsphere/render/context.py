"""A headless OpenGL context (EGL, no display needed) for offscreen rendering and tests."""

from __future__ import annotations

from litsphere.errors import SetupError

#: The renderer's programs are GLSL 330 core.
REQUIRED_VERSION = 330


def create_headless_context():
    """A standalone moderngl context through EGL.

    Raises
    ------
    SetupError
        When no OpenGL 3.3 context can be created (no EGL, no driver), with the reason.
    """
    try:
        import moderngl

        ctx = moderngl.create_standalone_context(backend="egl", require=REQUIRED_VERSION)
    except Exception as exc:  # noqa: BLE001 - any failure here means "no GL"
        raise SetupError(
            f"cannot create a headless OpenGL {REQUIRED_VERSION // 100}.{REQUIRED_VERSION % 100 // 10} "
            f"context through EGL ({type(exc).__name__}: {exc}); install Mesa's EGL "
            "(libegl1, libgl1-mesa-dri) or run on a machine with a GPU driver"
        ) from exc
    return ctx


def with_current_context(method):
    """Decorate a method of an object with a ``ctx``: run it with that context made current.

    moderngl issues every call to whichever context is current on the thread, so once a second
    context has been made (a CLI render or a bench inside a session that has one already), GL work
    for the first silently draws nothing. This makes ``self.ctx`` current and leaves it so, as
    creating it did: restoring the previous one could bring back a context since released.
    """
    import functools

    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        self.ctx.__enter__()
        return method(self, *args, **kwargs)

    return wrapper
