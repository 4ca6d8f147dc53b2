"""The offscreen framebuffers SceneRenderer draws into: a frame's colour targets (the two most
recently used sizes kept), and the id target of the picking pass."""

from __future__ import annotations

from dataclasses import dataclass

GL_SRGB8_ALPHA8 = 0x8C43
GL_LINEAR = 0x2601


@dataclass
class Target:
    """Framebuffers of one (size, samples).

    ``colour``/``fbo``: the plain RGBA8 result. With samples > 1 also ``ms_fbo`` (an sRGB
    multisample colour texture + depth) and ``mid_fbo`` (its single-sample sRGB resolve); their
    objects are in ``extra`` for release.
    """

    colour: object
    depth: object
    fbo: object
    ms_fbo: object | None = None
    mid_fbo: object | None = None
    extra: tuple = ()

    def release(self) -> None:
        for obj in (self.colour, self.depth, self.fbo, self.ms_fbo, self.mid_fbo, *self.extra):
            if obj is not None:
                obj.release()


def make_target(ctx, size: tuple[int, int], samples: int) -> Target:
    """New framebuffers of ``size`` (W, H) with ``samples`` per pixel on ``ctx``."""
    colour = ctx.texture(size, 4)
    colour.filter = (GL_LINEAR, GL_LINEAR)
    depth = ctx.depth_renderbuffer(size)
    t = Target(colour, depth, ctx.framebuffer(color_attachments=[colour], depth_attachment=depth))
    if samples > 1:
        ms_c = ctx.texture(size, 4, samples=samples, internal_format=GL_SRGB8_ALPHA8)
        ms_d = ctx.depth_renderbuffer(size, samples=samples)
        mid = ctx.texture(size, 4, internal_format=GL_SRGB8_ALPHA8)
        t.ms_fbo = ctx.framebuffer(color_attachments=[ms_c], depth_attachment=ms_d)
        t.mid_fbo = ctx.framebuffer(color_attachments=[mid])
        t.extra = (ms_c, ms_d, mid)
    return t


class TargetCache:
    """Targets by (W, H, samples); the two most recently used are kept (a window being resized
    does not pile up targets)."""

    KEEP = 2

    def __init__(self, ctx):
        self.ctx = ctx
        self._targets: dict[tuple[int, int, int], Target] = {}  # least recently used first

    def __len__(self) -> int:
        return len(self._targets)

    def get(self, size: tuple[int, int], samples: int) -> Target:
        key = (size[0], size[1], samples)
        t = self._targets.pop(key, None)
        if t is None:
            while len(self._targets) >= self.KEEP:
                self._targets.pop(next(iter(self._targets))).release()
            t = make_target(self.ctx, size, samples)
        self._targets[key] = t  # (re)inserted last
        return t

    def release(self) -> None:
        for t in self._targets.values():
            t.release()
        self._targets.clear()


@dataclass
class PickTarget:
    """The picking pass's framebuffer: part ids (float32, one channel) and depth."""

    ids: object
    depth: object
    fbo: object

    @classmethod
    def make(cls, ctx, size: tuple[int, int]) -> PickTarget:
        ids = ctx.texture(size, 1, dtype="f4")
        depth = ctx.depth_renderbuffer(size)
        return cls(ids, depth, ctx.framebuffer(color_attachments=[ids], depth_attachment=depth))

    @property
    def size(self) -> tuple[int, int]:
        return self.ids.size

    def release(self) -> None:
        for obj in (self.ids, self.depth, self.fbo):
            obj.release()
