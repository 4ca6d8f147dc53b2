"""Finding the round region of an artwork by itself (``litsphere capture`` without ``--circle``).

Two ways in, both ending in the same robust geometric fit:

- **Transparency** (the art has an alpha mask): the largest opaque region; its area and centroid
  give a first circle (r = √(A/π)), then a trimmed least-squares fit to the mask's boundary drops
  what sticks out (a stem, a leaf) -- unless too little of the boundary is round (a pear, a
  lemon), when the largest circle inside the region is taken.
  (The disk of the fit must be 95% opaque: a capture that samples the background is a poor one.)
- **Edges** (opaque art): the gradient-directed Hough transform of the colour edges (every
  edge pixel votes for centres along its gradient line; the peak is the centre), the radius from
  a histogram of the edge pixels' distances (weighted by how radial their gradient is), then the
  fit to the edge pixels near that circle weighted by gradient magnitude.

Everything here works in pixel coordinates of the image (centre of pixel (0, 0) at (0.5, 0.5)) on
plain arrays and returns ``(cx, cy, r)`` floats; :func:`litsphere.core.geometry.circle.find_circle` wraps it.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from litsphere.core.files.colour import linear_to_srgb

#: Images are searched at most this many pixels on their longer side (then refined at full size).
SEARCH_SIZE = 640
#: At most this many edge pixels vote in the Hough transform (strongest first).
MAX_VOTERS = 6000
#: An edge pixel is one whose gradient magnitude is above this fraction of the 99.5th percentile.
EDGE_FRACTION = 0.25
#: A mask is round when the disk of its trimmed circle fit is at least this opaque (mean alpha
#: over the disk's pixels in the image); otherwise the capture takes the largest circle inside it.
ROUND_COVERAGE = 0.95
#: Smallest circle searched, as a fraction of the image's shorter side.
MIN_RADIUS_FRACTION = 0.05
#: An image whose shorter side is under this many pixels holds no round region to find.
MIN_SIDE = 8
#: Largest circle searched, as a multiple of the image's shorter side (a longer image holds only
#: a sliver of a larger one; an unbounded radius made the Hough votes of a 20 x 100,000 image
#: a (voters x 50,000) array).
MAX_RADIUS_SIDES = 1.5


class NoCircle(ValueError):
    """No round region could be found (a flat image, an empty mask, a line of pixels)."""


def check_shape(h: int, w: int) -> None:
    """NoCircle for an image too thin to hold a round region (1 x 100,000, 100,000 x 1...)."""
    if min(h, w) < MIN_SIDE:
        raise NoCircle(f"the image is {w}x{h} pixels, too thin to hold a round region: its "
                       f"shorter side is under {MIN_SIDE} pixels")


def fit_circle(
    points: np.ndarray, weights: np.ndarray | None = None, start=None, iterations: int = 20
):
    """Weighted geometric least-squares circle through points (n, 2): (cx, cy, r) floats.

    Minimizes Σ w·(|p − c| − r)² by Gauss-Newton from ``start`` (default: the algebraic fit).
    """
    p = np.asarray(points, dtype=np.float64)
    w = np.ones(len(p)) if weights is None else np.asarray(weights, dtype=np.float64)
    if start is None:
        # Kåsa: x² + y² = 2·cx·x + 2·cy·y + k, linear in (cx, cy, k).
        a = np.column_stack([2 * p[:, 0], 2 * p[:, 1], np.ones(len(p))]) * np.sqrt(w)[:, None]
        b = (p**2).sum(axis=1) * np.sqrt(w)
        (cx, cy, k), *_ = np.linalg.lstsq(a, b, rcond=None)
        start = (cx, cy, np.sqrt(max(k + cx * cx + cy * cy, 1e-12)))
    c = np.array(start[:2], dtype=np.float64)
    r = float(start[2])
    sw = np.sqrt(w)
    for _ in range(iterations):
        d = p - c
        dist = np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-12)
        res = dist - r
        jac = np.column_stack([-d[:, 0] / dist, -d[:, 1] / dist, -np.ones(len(p))])
        step, *_ = np.linalg.lstsq(jac * sw[:, None], -res * sw, rcond=None)
        c += step[:2]
        r += step[2]
        if np.abs(step).max() < 1e-6:
            break
    return float(c[0]), float(c[1]), float(abs(r))


def robust_fit(points: np.ndarray, weights: np.ndarray, start, rounds: int = 4, cut: float = 3.0):
    """Trimmed fit: refit after dropping points whose residual exceeds ``cut`` robust sigmas
    (1.4826·MAD, at least 0.5 px). Returns ((cx, cy, r), kept fraction of the weight)."""
    keep = np.ones(len(points), dtype=bool)
    circle = start
    for _ in range(rounds):
        circle = fit_circle(points[keep], weights[keep], start=circle)
        res = np.hypot(points[:, 0] - circle[0], points[:, 1] - circle[1]) - circle[2]
        sigma = max(1.4826 * float(np.median(np.abs(res[keep]))), 0.5)
        keep = np.abs(res) <= cut * sigma
        if keep.sum() < 8:
            break
    return circle, float(weights[keep].sum() / max(weights.sum(), 1e-12))


def _pixel_centres(mask_idx: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    rows, cols = mask_idx
    return np.column_stack([cols + 0.5, rows + 0.5]).astype(np.float64)


def circle_from_alpha(alpha: np.ndarray) -> tuple[float, float, float]:
    """The round opaque region of an alpha mask (H, W) in [0, 1]: (cx, cy, r) in pixels."""
    a = np.clip(np.nan_to_num(np.asarray(alpha, dtype=np.float64)), 0.0, 1.0)
    check_shape(*a.shape[:2])
    solid = a >= 0.5
    labels, count = ndimage.label(solid, structure=np.ones((3, 3)))
    if count == 0:
        raise NoCircle("the image is transparent everywhere")
    sizes = ndimage.sum_labels(np.ones_like(a), labels, index=np.arange(1, count + 1))
    region = ndimage.binary_fill_holes(labels == (1 + int(np.argmax(sizes))))
    # The region's anti-aliased rim belongs to it: weights are alpha within one pixel of it.
    near = ndimage.binary_dilation(region, structure=np.ones((3, 3)))
    w = np.where(region, 1.0, np.where(near, a, 0.0))
    total = float(w.sum())
    if total < 8.0:
        raise NoCircle("the opaque region is too small to hold a circle")
    idx = np.nonzero(w)
    pts = _pixel_centres(idx)
    wts = w[idx]
    cx, cy = (pts * wts[:, None]).sum(axis=0) / total
    moment = (float(cx), float(cy), float(np.sqrt(total / np.pi)))
    # Boundary: the anti-aliased rim (0 < alpha < 1), or for a hard mask the region's outermost
    # pixels, each moved along the radius to where coverage crosses 1/2 (alpha − 1/2 pixels
    # outwards); pixels on the image's border are no boundary of the ball (it is cut off there).
    solid_edge = region & ~ndimage.binary_erosion(region, np.ones((3, 3)))
    soft_edge = near & (a > 0.0) & (a < 1.0)
    edge = soft_edge if soft_edge.sum() >= 0.5 * solid_edge.sum() else solid_edge
    edge[[0, -1], :] = False
    edge[:, [0, -1]] = False
    bidx = np.nonzero(edge)
    if len(bidx[0]) < 16:
        return moment
    bpts = _pixel_centres(bidx)
    out = bpts - np.array(moment[:2])
    out /= np.maximum(np.hypot(out[:, 0], out[:, 1]), 1e-9)[:, None]
    bpts += (a[bidx] - 0.5)[:, None] * out
    fitted, _ = robust_fit(bpts, np.ones(len(bpts)), moment)
    if disk_coverage(a, fitted) >= ROUND_COVERAGE:
        return fitted
    return inscribed_circle(region)


def disk_coverage(alpha: np.ndarray, circle: tuple[float, float, float]) -> float:
    """Mean alpha (H, W) over the pixels of the image whose centres lie in the circle."""
    cx, cy, r = circle
    h, w = alpha.shape
    x0, x1 = max(0, int(cx - r)), min(w, int(cx + r) + 1)
    y0, y1 = max(0, int(cy - r)), min(h, int(cy + r) + 1)
    if x0 >= x1 or y0 >= y1:
        return 0.0
    yy, xx = np.mgrid[y0:y1, x0:x1] + 0.5
    inside = np.hypot(xx - cx, yy - cy) <= r
    return float(alpha[y0:y1, x0:x1][inside].mean()) if inside.any() else 0.0


def inscribed_circle(region: np.ndarray) -> tuple[float, float, float]:
    """The largest circle inside a boolean region (H, W): (cx, cy, r), to a pixel (the peak of
    its Euclidean distance transform). What a shape that is not round (a pear, a lemon) gives:
    the capture stays on the shape instead of sampling the background."""
    dist = ndimage.distance_transform_edt(np.pad(region, 1))[1:-1, 1:-1]
    top = float(dist.max())
    # The peak is often a ridge (a lemon's long axis): take the middle of its top half pixel,
    # within the largest connected piece of it.
    ridge, count = ndimage.label(dist >= top - 0.5, structure=np.ones((3, 3)))
    if count > 1:
        sizes = ndimage.sum_labels(np.ones_like(dist), ridge, index=np.arange(1, count + 1))
        ridge = ridge == 1 + int(np.argmax(sizes))
    j, i = ndimage.center_of_mass(ridge > 0)
    jj, ii = int(round(j)), int(round(i))
    r = float(dist[jj, ii]) if region[jj, ii] else top
    return float(i + 0.5), float(j + 0.5), r


def _encoded(rgb_linear: np.ndarray) -> np.ndarray:
    """(H, W, 3) linear -> (H, W, 3) float64 sRGB-encoded (edges as the eye sees them)."""
    return linear_to_srgb(np.clip(np.nan_to_num(rgb_linear), 0.0, 1.0)).astype(np.float64)


def _shrink(img: np.ndarray, factor: int) -> np.ndarray:
    """Box-average (H, W, C) by an integer factor (the remainder rows/columns dropped)."""
    if factor == 1:
        return img
    h, w = (img.shape[0] // factor) * factor, (img.shape[1] // factor) * factor
    c = img.shape[2]
    return img[:h, :w].reshape(h // factor, factor, w // factor, factor, c).mean(axis=(1, 3))


def _gradients(img: np.ndarray, sigma: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Derivative-of-Gaussian gradient of a colour image (H, W, C): per pixel, the gradient of
    the channel that changes most (a red ball on a blue ground of equal luma still has an edge).
    Returns gx, gy, magnitude, each (H, W) float64."""
    gx = np.stack(
        [ndimage.gaussian_filter(img[..., k], sigma, order=(0, 1)) for k in range(img.shape[2])]
    )
    gy = np.stack(
        [ndimage.gaussian_filter(img[..., k], sigma, order=(1, 0)) for k in range(img.shape[2])]
    )
    mag = np.hypot(gx, gy)
    best = np.argmax(mag, axis=0)[None]
    pick = lambda a: np.take_along_axis(a, best, axis=0)[0]  # noqa: E731
    return pick(gx), pick(gy), pick(mag)


def hough_centre(img: np.ndarray, rmin: float, rmax: float) -> tuple[float, float, float]:
    """Gradient-directed Hough transform on an image (H, W, C): (cx, cy, r) in its pixels."""
    h, w = img.shape[:2]
    gx, gy, mag = _gradients(img, 1.0)
    top = float(np.percentile(mag, 99.5))
    if not top > 1e-4:
        raise NoCircle("the image has no edges (it is flat)")
    strong = np.nonzero(mag > EDGE_FRACTION * top)
    order = np.argsort(mag[strong])[::-1][:MAX_VOTERS]
    ys, xs = strong[0][order], strong[1][order]
    m = mag[ys, xs]
    ux, uy = gx[ys, xs] / m, gy[ys, xs] / m
    steps = np.arange(rmin, rmax, 1.0)
    acc = np.zeros(h * w)
    for sign in (1.0, -1.0):
        vx = np.rint(xs[:, None] + 0.5 + sign * ux[:, None] * steps[None, :] - 0.5).astype(np.int64)
        vy = np.rint(ys[:, None] + 0.5 + sign * uy[:, None] * steps[None, :] - 0.5).astype(np.int64)
        ok = (vx >= 0) & (vx < w) & (vy >= 0) & (vy < h)
        acc += np.bincount(
            (vy * w + vx)[ok], weights=np.broadcast_to(m[:, None], ok.shape)[ok], minlength=h * w
        )
    acc = ndimage.gaussian_filter(acc.reshape(h, w), 1.5)
    j, i = np.unravel_index(int(np.argmax(acc)), acc.shape)
    cx, cy = i + 0.5, j + 0.5
    # Radius: edge pixels' distance to the centre, weighted by how radial their gradient is.
    px, py = xs + 0.5 - cx, ys + 0.5 - cy
    dist = np.hypot(px, py)
    radial = np.abs(px * ux + py * uy) / np.maximum(dist, 1e-9)
    ok = (dist >= rmin) & (dist < rmax)
    hist = np.bincount(
        np.rint(dist[ok]).astype(np.int64), weights=(m * radial**4)[ok], minlength=int(rmax) + 2
    )
    hist = ndimage.gaussian_filter1d(hist, 1.0)
    return float(cx), float(cy), float(np.argmax(hist))


def circle_from_edges(rgb_linear: np.ndarray) -> tuple[float, float, float]:
    """The dominant circle of an opaque image (H, W, 3) linear: (cx, cy, r) in pixels."""
    h, w = rgb_linear.shape[:2]
    check_shape(h, w)
    img = _encoded(rgb_linear)
    # shrunk to SEARCH_SIZE on the longer side, but the shorter one kept at MIN_SIDE or more
    factor = max(1, min(int(np.ceil(max(h, w) / SEARCH_SIZE)), min(h, w) // MIN_SIDE))
    small = _shrink(img, factor)
    sh, sw = small.shape[:2]
    rmin = max(4.0, MIN_RADIUS_FRACTION * min(sh, sw))
    rmax = min(0.5 * float(np.hypot(sh, sw)), MAX_RADIUS_SIDES * min(sh, sw))
    if not rmax > rmin:
        raise NoCircle(f"the image is {w}x{h} pixels: too thin to hold a round region")
    cx, cy, r = hough_centre(small, rmin, rmax)
    cx, cy, r = cx * factor, cy * factor, r * factor
    # Refine at full size, in the circle's bounding box only: edge pixels within a band around
    # the circle whose gradient is nearly radial.
    band = max(3.0, 0.04 * r, 2.0 * factor)
    pad = int(band) + 4
    x0, x1 = max(0, int(cx - r) - pad), min(w, int(cx + r) + pad + 1)
    y0, y1 = max(0, int(cy - r) - pad), min(h, int(cy + r) + pad + 1)
    if x0 >= x1 or y0 >= y1:
        return cx, cy, r
    gx, gy, mag = _gradients(img[y0:y1, x0:x1].astype(np.float32), 1.0)
    yy, xx = np.mgrid[y0:y1, x0:x1]
    px, py = xx + 0.5 - cx, yy + 0.5 - cy
    dist = np.hypot(px, py)
    radial = np.abs(px * gx + py * gy) / np.maximum(dist * mag, 1e-12)
    sel = (np.abs(dist - r) <= band) & (radial > 0.8) & (mag > 0.1 * float(mag.max()))
    if sel.sum() < 16:
        return cx, cy, r
    pts = np.column_stack([xx[sel] + 0.5, yy[sel] + 0.5]).astype(np.float64)
    fitted, _ = robust_fit(pts, mag[sel].astype(np.float64), (cx, cy, r))
    return fitted
