"""Which shader features, programs, textures and passes a scene calls for (no GL here).

The renderer never compiles an "uber-shader" with switches: each draw gets the program variant
made of exactly the features it uses, and a scene's plan lists only the variants, textures and
passes its draws need. A feature no object uses adds no shader code (the preprocessor drops its
branches, see :mod:`litsphere.render.shaders`), no pass and no texture.

Features:

- ``perspective``: the perspective-corrected lookup; only under a perspective camera with
  ``lookup="perspective"`` (with an orthographic camera it equals ``plain`` and is not used);
- ``flat``: facet normals from screen derivatives (a mesh loaded with ``flat=True``);
- ``solid``: a part with no lit sphere is drawn in one flat colour (no texture);
- ``pick``: the integer-id pass, planned only when a pick is asked for;
- ``lookup_buffer``: the geometry pass of a re-shadable frame (``render(...,
  reuse_geometry=True)``): every part writes its lookup (uv, derivatives, part id) instead of a
  colour, and a full-screen ``reshade`` pass shades it (:mod:`litsphere.render.reshade`); a
  later frame with the same geometry runs the ``reshade`` pass alone. Without
  ``reuse_geometry`` there is no such pass and no lookup target;
- ``stick``: texture that sticks (issue 13, :mod:`litsphere.core.shading.detail`): the part's lit
  sphere is split into lighting and detail; the lighting is looked up by the view-space normal,
  the detail by the normal in the part's reference view (``u_view_to_ref``), and added. Only a
  part given a reference view (``SceneRenderer.stick_detail``) gets it: its two textures
  (``NAME#lighting``, ``NAME#detail``) replace the sphere's, in the same colour pass;
- ``tint``: a part given a colour (issue 23, ``SceneRenderer.tint``): shaded as Blender's
  Workbench shades a two-pass MatCap, ``diffuse · colour + specular``; its two textures
  (``NAME#diffuse``, ``NAME#specular``, :mod:`litsphere.render.tint`) replace the sphere's.
  A tinted part's detail does not stick (the two are not combined);
- ``light``: the light turned (issue 23, ``SceneRenderer.set_light``; the editor's Preview):
  every textured part samples its sphere's two passes as ``tint`` does, the diffuse at the
  turned normal (and past the rim its spherical-harmonic fit, ``u_sh``), the specular at the
  normal moved with the half vector (:mod:`litsphere.core.shading.light`, the same maths on the
  CPU). No light set: no code, no uniform, no second texture;
- MSAA: only when ``msaa > 1``: a multisample sRGB target the shader writes linear colour to
  (``encode`` off), a resolve pass that averages in linear light, and a copy of the encoded
  bytes into the plain RGBA8 texture; single-sample frames encode in the shader instead.

Back-face culling is draw state, not code: it is on for parts that are closed and wound
outwards (``MeshPart.closed``), whose back faces are always hidden; open parts are drawn
two-sided with their back faces' normals flipped.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from litsphere.core.projectfile.options import LOOKUPS
from litsphere.render.shaders import preprocess

PROGRAM = "matcap.glsl"
#: Suffixes of the two textures a sticky part samples instead of its sphere's.
LIGHTING = "#lighting"
DETAIL = "#detail"
#: Suffixes of the two textures a tinted part samples instead of its sphere's.
DIFFUSE = "#diffuse"
SPECULAR = "#specular"


@dataclass(frozen=True)
class Variant:
    """One program variant of ``matcap.glsl``: the features one draw needs."""

    perspective: bool = False
    flat: bool = False
    solid: bool = False
    pick: bool = False
    encode: bool = True
    lookup_buffer: bool = False
    stick: bool = False
    tint: bool = False
    light: bool = False

    def defines(self) -> dict[str, object]:
        """The feature defines of this variant (absent features are not defined at all)."""
        if self.lookup_buffer:  # every part writes its lookup: no colour, no texture
            return {
                k: True
                for k, on in (("LOOKUP_PERSPECTIVE", self.perspective), ("FLAT_NORMALS", self.flat),
                              ("LOOKUP_BUFFER", True))
                if on
            }
        names = {
            "LOOKUP_PERSPECTIVE": self.perspective and not (self.solid or self.pick),
            "FLAT_NORMALS": self.flat and not (self.solid or self.pick),
            "SOLID_COLOUR": self.solid and not self.pick,
            "PICK_ID": self.pick,
            "ENCODE_SRGB": self.encode and not self.pick,
            "STICK_DETAIL": self.stick and not (self.solid or self.pick or self.tint),
            "TINT": self.tint and not (self.solid or self.pick),
            "TURN_LIGHT": self.light and not (self.solid or self.pick),
        }
        return {k: True for k, on in names.items() if on}

    @property
    def needs_normals(self) -> bool:
        """Whether the draw reads the mesh's normal buffer."""
        if self.lookup_buffer:
            return not self.flat
        return not (self.flat or self.solid or self.pick)

    @property
    def needs_texture(self) -> bool:
        """Whether the draw samples a lit sphere."""
        return not (self.solid or self.pick or self.lookup_buffer)


@dataclass(frozen=True)
class Draw:
    """One draw call: part ``part`` of mesh ``mesh`` with ``variant`` and sphere (None: solid);
    ``cull``: back faces culled (closed part); ``stick``: the reference view's world-to-view
    rotation, 9 floats row by row, for a part whose detail sticks (``variant.stick``);
    ``tint``: the part's colour, 3 linear floats (``variant.tint``)."""

    mesh: int
    part: int
    variant: Variant
    sphere: str | None
    cull: bool = False
    stick: tuple[float, ...] | None = None
    tint: tuple[float, float, float] | None = None


@dataclass(frozen=True)
class ScenePlan:
    """Everything one frame (or one pick) needs, and nothing else."""

    draws: tuple[Draw, ...]
    msaa: int
    pick: bool = False
    #: A re-shadable frame (``reuse_geometry``): ``geometry`` says whether its meshes are drawn
    #: (into the lookup buffer) or the buffer of an earlier frame is re-shaded as it is.
    reshade: bool = False
    geometry: bool = True

    @property
    def variants(self) -> tuple[Variant, ...]:
        """Distinct program variants, in first-use order."""
        return tuple(dict.fromkeys(d.variant for d in self.draws))

    @property
    def textures(self) -> tuple[str, ...]:
        """Distinct textures sampled, in first-use order: lit sphere names, and for a part whose
        detail sticks its sphere's ``NAME#lighting`` and ``NAME#detail`` instead, for a tinted
        part ``NAME#diffuse`` and ``NAME#specular``."""
        names = []
        for d in self.draws:
            if d.sphere is None:
                continue
            if d.variant.tint or d.variant.light:
                names.extend((d.sphere + DIFFUSE, d.sphere + SPECULAR))
            elif d.variant.stick:
                names.extend((d.sphere + LIGHTING, d.sphere + DETAIL))
            else:
                names.append(d.sphere)
        return tuple(dict.fromkeys(names))

    @property
    def passes(self) -> tuple[str, ...]:
        """GPU passes of the frame: ``pick``; ``colour``; or ``colour``, ``resolve`` (linear
        light) and ``copy`` (encoded bytes into the plain texture) when multisampled. A
        re-shadable frame: ``lookup`` (the meshes into the lookup buffer) and ``reshade``, or
        ``reshade`` alone when the geometry is unchanged (it resolves MSAA itself)."""
        if self.pick:
            return ("pick",)
        if self.reshade:
            return ("lookup", "reshade") if self.geometry else ("reshade",)
        return ("colour", "resolve", "copy") if self.msaa > 1 else ("colour",)

    def sources(self) -> dict[Variant, tuple[str, str]]:
        """(vertex, fragment) GLSL of every variant, as compiled."""
        return {v: program_sources(v) for v in self.variants}


def program_sources(variant: Variant) -> tuple[str, str]:
    """The preprocessed (vertex, fragment) sources of one variant."""
    defs = variant.defines()
    return preprocess(PROGRAM, "VERTEX_SHADER", defs), preprocess(PROGRAM, "FRAGMENT_SHADER", defs)


def check_lookup(lookup: str) -> str:
    if lookup not in LOOKUPS:
        raise ValueError(f"lookup must be one of {LOOKUPS}, got {lookup!r}")
    return lookup


def plan_scene(
    meshes: Sequence,
    sphere_of: Callable[[int, object], str | None],
    *,
    lookup: str = "plain",
    ortho: bool = False,
    msaa: int = 1,
    pick: bool = False,
    reshade: bool = False,
    geometry: bool = True,
    stick_of: Callable[[int, object], tuple[float, ...] | None] | None = None,
    tint_of: Callable[[int, object], tuple[float, float, float] | None] | None = None,
    light: bool = False,
) -> ScenePlan:
    """The plan of a frame.

    Parameters
    ----------
    meshes : sequence of Mesh
        Anything with ``.parts`` and ``.flat``.
    sphere_of : callable (mesh index, part) -> sphere name or None
        The part's lit sphere after assignment and the ``"*"`` default; None: no sphere.
    lookup, ortho, msaa
        As in :meth:`SceneRenderer.render`.
    pick : bool
        Plan the id pass instead of the colour pass.
    reshade, geometry : bool
        A re-shadable frame: every draw writes the lookup buffer (``Variant.lookup_buffer``,
        whatever its sphere, so that a later assignment needs no redraw) and its ``sphere`` is
        the one the re-shade uses; ``geometry=False``: the buffer is reused, nothing is drawn.
    stick_of : callable (mesh index, part) -> 9 floats or None, optional
        The reference rotation of a part whose detail sticks (None, or no callable: it does
        not). Not in re-shadable frames (the renderer draws those the normal way).
    tint_of : callable (mesh index, part) -> 3 linear floats or None, optional
        The colour of a tinted part (None, or no callable: untinted). Likewise not in
        re-shadable frames.
    light : bool
        The light is turned (every textured part; not in re-shadable frames either).
    """
    check_lookup(lookup)
    if int(msaa) < 1:
        raise ValueError(f"msaa must be >= 1, got {msaa!r}")
    perspective = lookup == "perspective" and not ortho
    encode = int(msaa) == 1
    draws = []
    for mi, mesh in enumerate(meshes):
        for pi, part in enumerate(mesh.parts):
            cull = bool(getattr(part, "closed", False))
            if pick:
                draws.append(Draw(mi, pi, Variant(pick=True), None, cull))
                continue
            sphere = sphere_of(mi, part)
            if reshade:
                variant = Variant(perspective=perspective, flat=bool(mesh.flat), encode=False,
                                  lookup_buffer=True)
                draws.append(Draw(mi, pi, variant, sphere, cull))
            elif sphere is None:
                draws.append(Draw(mi, pi, Variant(solid=True, encode=encode), None, cull))
            else:
                tint = tint_of(mi, part) if tint_of is not None else None
                plain = tint is None and not light
                stick = stick_of(mi, part) if stick_of is not None and plain else None
                variant = Variant(perspective=perspective, flat=bool(mesh.flat), encode=encode,
                                  stick=stick is not None, tint=tint is not None,
                                  light=bool(light))
                draws.append(Draw(mi, pi, variant, sphere, cull, stick, tint))
    return ScenePlan(draws=tuple(draws), msaa=1 if pick else int(msaa), pick=pick,
                     reshade=bool(reshade) and not pick, geometry=bool(geometry) or not reshade)
