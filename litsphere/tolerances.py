"""Every numerical tolerance of litsphere, in one place shared by code and tests."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Tolerances:
    #: A normal whose length is below this is "zero" (an error in a project file).
    zero_normal: float = 1e-12
    #: A normal with z below -this is back-facing (an error); within it, z is clamped to 0.
    back_facing_z: float = 1e-6
    #: A spherical triangle with |det(S0, S1, S2)| below this is degenerate (its vertices lie on
    #: one great circle, or two coincide / are antipodal) and is skipped with a warning.
    spherical_det: float = 1e-12
    #: Twice the area (pixels²) under which a planar triangle is collinear; it still bakes
    #: (the pieces collapse to a segment, sampled continuously), but the editor warns.
    planar_area: float = 1e-3
    #: Barycentric slack when testing whether a normal is inside a spherical piece, so that
    #: texels on a shared edge are claimed by at least one piece (no cracks).
    inside_slack: float = 1e-9
    #: float32 and float64 inputs must bake to the same 8-bit image within this (fraction of 1).
    dtype_agreement: float = 1.0 / 255.0
    #: ... and cover the same texels: mean |coverage difference| over the map (edge texels only).
    dtype_coverage_agreement: float = 1e-4
    #: Agreement required between the GPU bake and the numpy bake (fraction of 1).
    gpu_bake_agreement: float = 1.0 / 255.0
    #: A wide blur (core.blur_fft, by FFT) against scipy's direct sum, absolute, on values in
    #: [0, 1]: float64 transforms, rounded to float32 after each pass as scipy is.
    wide_blur: float = 1e-6
    #: A mesh face whose twice-area is below this times the mesh radius squared has zero area;
    #: the renderer drops it (with a DegenerateWarning) before computing normals.
    mesh_face_area: float = 1e-14
    #: Two unit normals closer than this (chord length) coincide; |Si + Sj| below it: antipodal.
    coincident_chord: float = 1e-12
    #: Scale-free flatness test of a spherical triangle: |det(S0, S1, S2)| / (longest chord)²
    #: below this means its vertices lie on one great circle (tiny but well-shaped triangles,
    #: with edges of 1e-6 rad, stay valid; ``spherical_det`` alone would reject them).
    spherical_shape: float = 1e-9
    #: Slack of the inside test when it runs in float32 over a triangle's bounding box (the bake
    #: does; shared edges stay crack-free because both sides compute exactly negated values).
    inside_slack_f32: float = 1e-6
    #: A re-shaded frame (``render(reuse_geometry=True)`` with the geometry unchanged) against a
    #: fresh render of the same scene: largest difference in sRGB codes, and the mean over all
    #: pixels and channels (uv kept as unorm16 and derivatives as bfloat16; with MSAA the
    #: GPU's own sRGB encode of each stored sample and its resolve round differently from ours).
    reshade_max_codes: int = 2
    reshade_mean_codes: float = 0.15
    #: Ridge damping of the lighting fit of ``core.detail`` (times the Gram matrix's mean
    #: diagonal): small enough to leave the fit unchanged where the disk holds it, large enough
    #: that orders up to 24 do not ring at the rim.
    detail_ridge: float = 1e-7
    #: Lighting + detail against the original lit sphere, read back from their PNGs: largest
    #: difference in 8-bit sRGB codes.
    detail_reconstruction_codes: int = 1
    #: Diffuse/specular split (core/shading/specular.py): the smallest robust scale of the fit's residual
    #: (linear light; about the 8-bit quantum of a mid-grey), and the split against painted
    #: Lambert + Blinn-Phong spheres: largest RMS of each pass, linear light x 255.
    split_floor: float = 1.0 / 1024.0
    split_diffuse_rms: float = 6.0
    split_specular_rms: float = 6.0
    #: The turned light (core/shading/light.py) against painted spheres, 8-bit sRGB RMS at 0 deg (the
    #: capture's own error bound) and at 30 / 60 deg.
    light_rms_0: float = 2.0
    light_rms_30: float = 10.0
    light_rms_60: float = 18.0
    #: Blender (Workbench) against litsphere render --ortho of the same MatCap on a sphere, in
    #: 8-bit levels inside the disk: mean and 99th percentile (issue 23: within 2 levels).
    blender_mean_levels: float = 2.0
    blender_p99_levels: float = 8.0
    #: Half-float EXR round trip (core/files/exr.py), relative.
    exr_half: float = 1.0 / 1024.0


TOL = Tolerances()
