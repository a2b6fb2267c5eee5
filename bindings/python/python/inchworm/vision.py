"""Vision: a bench camera's frame -> the robot's profile, position and roof line, in mm.

The pipeline (numpy only, see "Why numpy" below)::

    from inchworm.vision import camera_setup, measure_frame

    setup = camera_setup()                      # where the marks are (world m), the frame size
    frame = measure_frame(image, setup, thickness_mm=0.36)
    frame.back_x_mm, frame.underside_mm, frame.roof_mm
    frame.profile_m(points=64)                  # body frame, what the hardware's frames hold

1. **Calibration marks** (:func:`find_marks`): green discs at known world points (the lab
   measures them once). Each mark's centre is the greenness-weighted centroid of its disc
   (greenness ``G - (R + B) / 2``), one mark per image quadrant (two marks: one per half).
2. **Pixels -> mm** (:class:`Calibration`): four or more marks give the homography of the
   plane (normalised DLT), which undoes a perspective tilt and a rotation of the camera; two
   marks give a similarity (scale, rotation, offset; no tilt).
3. **Rectification** (:func:`rectify`): the image resampled (bilinear) on a metric grid,
   ``step_mm`` apart in x and a finer ``row_mm`` in y.
4. **The strip** is the one red-orange thing in view: redness ``R - (G + B) / 2`` is zero on
   the grey floor, the white backdrop and the slate roof. The strip is about one pixel thick
   at these scales, so its two edges are not resolved; each column's edge pair is found as the
   redness ridge: the peak, then the centroid of redness above 30 % of the peak within
   ±``window_mm`` (unbiased under symmetric blur, independent of a smooth lighting gain). The
   underside is the ridge minus half the thickness along the normal.
5. **Robot position**: the strip's ends are where its column strength (redness summed over
   the column) falls to half its level near the end (sub-sample, linear).
6. **The roof line**: each column's luminance, from above the strip (or the floor) upward,
   crosses half-way between the backdrop's level just above the strip and the roof's level
   (the darkest ``roof_depth_mm`` above): the lower edge of the dark plate. Columns without
   such a crossing have no roof in view.

Why numpy and not OpenCV: every step above is a few array operations (a 4-point DLT, a
bilinear gather, column reductions); OpenCV would add a 50 MB wheel for functions we would
still have to wrap in the same sub-pixel logic. A lab with a lens to undistort first runs
``cv2.undistort`` on the frame (the pipeline takes any RGB array).

:func:`render_frame` draws the test frames with the project's rasteriser
(``inchworm::render::camera``); :func:`degrade` adds blur, sensor noise and uneven lighting;
:class:`RenderedCamera` is both plus the pipeline, as the twin's camera
(``SimulatedRobot(frame_source=...)``), so a replay runs on vision output.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from inchworm._native import camera_setup_json, render_camera_frame

__all__ = [
    "Calibration",
    "RenderedCamera",
    "VisionFrame",
    "camera_setup",
    "degrade",
    "find_marks",
    "measure_frame",
    "rectify",
    "render_frame",
]


def camera_setup(**overrides) -> dict:
    """The bench camera's setup (``inchworm::render::camera::CameraSetup``) with every default
    filled in; keyword arguments override (``tilt=(0.1, 0.05)``, ``rotation_deg=2`` ...)."""
    return json.loads(camera_setup_json(json.dumps(overrides)))


def render_frame(underside_m, thickness_m: float, roof_m=None, setup: Optional[dict] = None) -> np.ndarray:
    """The camera frame (``(H, W, 3)`` uint8) of the strip whose underside is ``underside_m``
    (world, ``(n, 2)`` m), with the roof line ``roof_m`` (``(k, 2)`` m) if given."""
    under = np.ascontiguousarray(underside_m, dtype=np.float64)
    roof = None if roof_m is None else np.ascontiguousarray(roof_m, dtype=np.float64)
    return render_camera_frame(under, float(thickness_m), roof, json.dumps(setup or {}))


def _gaussian_blur(image: np.ndarray, sigma_px: float) -> np.ndarray:
    """``image`` (H, W, C) blurred by a separable Gaussian of ``sigma_px``, edges repeated."""
    radius = max(1, int(np.ceil(3.0 * sigma_px)))
    k = np.exp(-0.5 * (np.arange(-radius, radius + 1) / sigma_px) ** 2)
    k /= k.sum()
    h, w = image.shape[:2]
    padded = np.pad(image, ((radius, radius), (radius, radius), (0, 0)), mode="edge").astype(np.float32)
    rows = np.zeros((h + 2 * radius, w, image.shape[2]), np.float32)
    for i, wk in enumerate(k):
        rows += np.float32(wk) * padded[:, i : i + w]
    out = np.zeros((h, w, image.shape[2]), np.float32)
    for i, wk in enumerate(k):
        out += np.float32(wk) * rows[i : i + h]
    return out.astype(np.float64)


def degrade(
    image: np.ndarray,
    blur_px: float = 1.0,
    noise: float = 3.0,
    lighting: float = 0.3,
    seed: int = 0,
) -> np.ndarray:
    """A real camera's frame of a perfect one: Gaussian blur (``blur_px`` standard deviation),
    uneven lighting (a smooth gain from ``1 - lighting`` to ``1 + lighting / 2`` across the
    frame: a lamp off to one side, falling off towards the other corner), then sensor noise
    (``noise`` 8-bit levels standard deviation per channel), rounded to uint8."""
    rng = np.random.default_rng(seed)
    img = image.astype(np.float64)
    if blur_px > 0:
        img = _gaussian_blur(img, blur_px)
    h, w = img.shape[:2]
    yy, xx = np.mgrid[0:h, 0:w]
    dist = np.hypot((xx - 0.15 * w) / w, (yy - 0.2 * h) / h)
    gain = 1.0 + 0.5 * lighting - lighting * dist / dist.max()
    img = img * gain[..., None] + rng.normal(0.0, noise, img.shape)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


def _greenness(image: np.ndarray) -> np.ndarray:
    f = image.astype(np.float64)
    return f[..., 1] - 0.5 * (f[..., 0] + f[..., 2])


def _redness(image: np.ndarray) -> np.ndarray:
    f = image.astype(np.float64)
    return f[..., 0] - 0.5 * (f[..., 1] + f[..., 2])


def find_marks(image: np.ndarray, marks_m: Sequence[Sequence[float]]) -> np.ndarray:
    """Pixel centres ``(k, 2)`` (x right, y down) of the green calibration marks whose world
    points are ``marks_m``, in the same order: one mark per image quadrant for four marks
    (by where its world point lies among the others), one per half for two. Raises
    ValueError if a region holds no mark."""
    marks = np.asarray(marks_m, dtype=np.float64)
    if marks.shape not in ((2, 2), (4, 2)):
        raise ValueError(f"marks_m must be 2 or 4 world points (k, 2), got shape {marks.shape}")
    g = _greenness(image)
    h, w = g.shape
    right = marks[:, 0] > np.median(marks[:, 0])
    upper = marks[:, 1] > np.median(marks[:, 1]) if len(marks) == 4 else np.zeros(2, bool)
    found = np.empty((len(marks), 2))
    for k in range(len(marks)):
        xs = slice(w // 2, w) if right[k] else slice(0, w // 2)
        ys = (slice(0, h // 2) if upper[k] else slice(h // 2, h)) if len(marks) == 4 else slice(0, h)
        region = g[ys, xs]
        peak = region.max()
        if not peak > 40.0:
            raise ValueError(f"no calibration mark found for marks_m[{k}] = {tuple(marks[k])} (greenness {peak:.0f})")
        weight = np.clip(region - 0.5 * peak, 0.0, None)
        yy, xx = np.nonzero(weight)
        wv = weight[yy, xx]
        found[k] = (xs.start + (xx * wv).sum() / wv.sum() + 0.5, ys.start + (yy * wv).sum() / wv.sum() + 0.5)
    return found


def _normaliser(points: np.ndarray) -> np.ndarray:
    c = points.mean(axis=0)
    s = np.sqrt(2.0) / max(np.mean(np.linalg.norm(points - c, axis=1)), 1e-12)
    return np.array([[s, 0.0, -s * c[0]], [0.0, s, -s * c[1]], [0.0, 0.0, 1.0]])


class Calibration:
    """World (mm, y up) <-> pixel (x right, y down) map from calibration marks: a homography
    from four or more marks (perspective tilt and rotation undone), a similarity from two."""

    def __init__(self, world_mm, pixels):
        world = np.asarray(world_mm, dtype=np.float64)
        pix = np.asarray(pixels, dtype=np.float64)
        if world.shape != pix.shape or world.ndim != 2 or world.shape[1] != 2 or len(world) < 2 or len(world) == 3:
            raise ValueError(f"need 2 or ≥ 4 marks as (k, 2) world and pixel points, got {world.shape} and {pix.shape}")
        if not (np.isfinite(world).all() and np.isfinite(pix).all()):
            raise ValueError("mark coordinates must be finite")
        self.homography = self._similarity(world, pix) if len(world) == 2 else self._dlt(world, pix)
        self._inverse = np.linalg.inv(self.homography)
        self.residual_px = float(np.max(np.linalg.norm(self.pixel(world) - pix, axis=1)))

    @staticmethod
    def _dlt(world: np.ndarray, pix: np.ndarray) -> np.ndarray:
        tw, tp = _normaliser(world), _normaliser(pix)
        a = np.c_[world, np.ones(len(world))] @ tw.T
        b = np.c_[pix, np.ones(len(pix))] @ tp.T
        rows = []
        for (x, y, _), (u, v, _) in zip(a, b):
            rows.append([-x, -y, -1, 0, 0, 0, u * x, u * y, u])
            rows.append([0, 0, 0, -x, -y, -1, v * x, v * y, v])
        _, sv, vt = np.linalg.svd(np.asarray(rows))
        if sv[-2] < 1e-9 * sv[0]:
            raise ValueError("the marks are degenerate (collinear or coincident): no homography")
        h = np.linalg.inv(tp) @ vt[-1].reshape(3, 3) @ tw
        return h / h[2, 2]

    @staticmethod
    def _similarity(world: np.ndarray, pix: np.ndarray) -> np.ndarray:
        # Pixel y points down: flip the world's y, then a complex-number similarity.
        zw = world[:, 0] - 1j * world[:, 1]
        zp = pix[:, 0] + 1j * pix[:, 1]
        if abs(zw[1] - zw[0]) == 0:
            raise ValueError("the two marks coincide: no scale")
        a = (zp[1] - zp[0]) / (zw[1] - zw[0])
        b = zp[0] - a * zw[0]
        return np.array([[a.real, a.imag, b.real], [a.imag, -a.real, b.imag], [0.0, 0.0, 1.0]])

    def pixel(self, world_mm) -> np.ndarray:
        """Pixels ``(..., 2)`` of world points ``(..., 2)`` (mm)."""
        p = np.asarray(world_mm, dtype=np.float64)
        q = p @ self.homography[:, :2].T + self.homography[:, 2]
        return q[..., :2] / q[..., 2:3]

    def world(self, pixels) -> np.ndarray:
        """World points (mm) of pixels ``(..., 2)``."""
        p = np.asarray(pixels, dtype=np.float64)
        q = p @ self._inverse[:, :2].T + self._inverse[:, 2]
        return q[..., :2] / q[..., 2:3]


def rectify(channel: np.ndarray, calibration: Calibration, x_mm: np.ndarray, y_mm: np.ndarray) -> np.ndarray:
    """``channel`` (an (H, W) image) sampled bilinearly at the world grid ``x_mm`` × ``y_mm``:
    an array ``(len(y_mm), len(x_mm))``, row ``i`` at height ``y_mm[i]``. Outside the image:
    NaN."""
    gx, gy = np.meshgrid(x_mm, y_mm)
    pix = calibration.pixel(np.stack([gx, gy], axis=-1)) - 0.5  # pixel centres at +0.5
    h, w = channel.shape
    px, py = pix[..., 0], pix[..., 1]
    inside = (px >= 0) & (px <= w - 1) & (py >= 0) & (py <= h - 1)
    x0 = np.clip(np.floor(px).astype(int), 0, w - 2)
    y0 = np.clip(np.floor(py).astype(int), 0, h - 2)
    fx, fy = np.clip(px - x0, 0, 1), np.clip(py - y0, 0, 1)
    c = channel.astype(np.float64)
    out = (
        c[y0, x0] * (1 - fx) * (1 - fy)
        + c[y0, x0 + 1] * fx * (1 - fy)
        + c[y0 + 1, x0] * (1 - fx) * fy
        + c[y0 + 1, x0 + 1] * fx * fy
    )
    return np.where(inside, out, np.nan)


@dataclass
class VisionFrame:
    """What the pipeline measured in one frame (world mm, y up from the floor)."""

    back_x_mm: float
    front_x_mm: float
    #: The underside: ``(n, 2)`` world (x_mm, y_mm), back to front.
    underside_mm: np.ndarray
    #: The roof line's lower edge: ``(m, 2)`` world (x_mm, y_mm), empty if no roof in view.
    roof_mm: np.ndarray
    #: The calibration's largest reprojection error of a mark (px).
    calibration_residual_px: float

    def profile_m(self, points: int = 64) -> np.ndarray:
        """The underside in the body frame (x from the back end, height; m), ``points`` samples
        evenly spaced in x: what a hardware frame's profile holds."""
        if points < 2:
            raise ValueError(f"points must be at least 2, got {points}")
        x, y = self.underside_mm[:, 0], self.underside_mm[:, 1]
        xs = np.linspace(self.back_x_mm, self.front_x_mm, points)
        # The ends: the nearest measured heights (the columns at the very ends are skipped).
        ys = np.interp(xs, x, y)
        return 1e-3 * np.c_[xs - self.back_x_mm, ys]


def _crossing(values: np.ndarray, level: float, start: int, step: int) -> Optional[float]:
    """Fractional index where ``values`` first falls below ``level`` walking from ``start``."""
    k = start
    while 0 <= k + step < len(values):
        a, b = values[k], values[k + step]
        if a >= level > b:
            return k + step * (a - level) / (a - b)
        k += step
    return None


def _ends(strength: np.ndarray, present: np.ndarray, x: np.ndarray, reach: int) -> tuple[float, float]:
    """Back and front x (mm) where the column strength falls to half its level over the
    ``reach`` columns just inside each end (found walking outward from there)."""
    idx = np.nonzero(present)[0]
    first, last = idx[0], idx[-1]
    if last - first < 3 * reach:
        raise ValueError("the strip seen is too short to find its ends")
    ends = []
    for start, inner, step in ((first + reach, strength[first + reach : first + 2 * reach], -1),
                               (last - reach, strength[last - 2 * reach : last - reach], 1)):
        k = _crossing(strength, 0.5 * float(np.median(inner)), start, step)
        if k is None:
            raise ValueError("the strip runs out of the field of view")
        ends.append(float(np.interp(k, np.arange(len(x)), x)))
    return ends[0], ends[1]


def measure_frame(
    image: np.ndarray,
    setup: dict,
    thickness_mm: float,
    step_mm: float = 0.25,
    row_mm: float = 0.05,
    window_mm: float = 1.5,
    y_range_mm: tuple[float, float] = (-3.0, 45.0),
    roof_depth_mm: float = 4.0,
    roof: bool = True,
) -> VisionFrame:
    """The profile, position and roof line in ``image`` (``(H, W, 3)`` uint8, a frame of the
    camera of ``setup``: see :func:`camera_setup`), for a strip ``thickness_mm`` thick.

    Columns ``step_mm`` apart over the marks' x span, rows ``row_mm`` apart over
    ``y_range_mm``; ``roof=False`` skips the roof line (``roof_mm`` empty; about half the
    time). Raises ValueError if the marks or the strip are not found."""
    if not (thickness_mm > 0 and step_mm > 0 and row_mm > 0 and window_mm > 0):
        raise ValueError("thickness_mm, step_mm, row_mm and window_mm must be positive")
    marks_mm = 1e3 * np.asarray(setup["marks_m"], dtype=np.float64)
    calibration = Calibration(marks_mm, find_marks(image, setup["marks_m"]))
    x = np.arange(marks_mm[:, 0].min() + 10.0, marks_mm[:, 0].max() - 10.0, step_mm)
    y = np.arange(y_range_mm[0], y_range_mm[1], row_mm)
    red = np.nan_to_num(rectify(_redness(image), calibration, x, y))
    peak_row = red.argmax(axis=0)
    peak = red[peak_row, np.arange(len(x))]
    present = peak > 0.3 * np.percentile(peak, 99)
    if present.sum() < 10:
        raise ValueError("no strip found in the frame (no red-orange columns)")
    half = int(round(window_mm / row_mm))
    rows = np.arange(len(y))[:, None]
    near = np.abs(rows - peak_row[None, :]) <= half
    # Unclipped redness (zero-mean noise away from the strip) keeps the centroid unbiased.
    weight = np.where(near, red, 0.0)
    total = weight.sum(axis=0)
    ridge = np.where(total > 0, (weight * y[:, None]).sum(axis=0) / np.maximum(total, 1e-12), np.nan)
    strength = weight.sum(axis=0)
    back, front = _ends(strength, present, x, reach=int(round(10.0 / step_mm)))
    # Skip a blur's width at each end, where the ridge has only part of the strip in it.
    keep = (x > back + 2 * window_mm) & (x < front - 2 * window_mm) & np.isfinite(ridge)
    xs, ridge_k = x[keep], ridge[keep]
    slope = np.gradient(ridge_k, xs)
    underside = np.c_[xs, ridge_k - 0.5 * thickness_mm * np.sqrt(1.0 + slope**2)]
    roof_line = np.empty((0, 2))
    if roof:
        luminance = image.astype(np.float64) @ np.array([0.299, 0.587, 0.114])
        gray = rectify(luminance, calibration, x, y)
        # Where the backdrop starts: a blur's reach above the strip's top, or above the floor.
        clear_mm = 0.6 + 3.0 * row_mm
        strip_top = np.where(present, y[peak_row] + 0.5 * thickness_mm, 0.0) + clear_mm
        roof_line = _roof_line(gray, x, y, strip_top, roof_depth_mm)
    return VisionFrame(back, front, underside, roof_line, calibration.residual_px)


def _roof_line(gray: np.ndarray, x: np.ndarray, y: np.ndarray, above: np.ndarray, depth_mm: float) -> np.ndarray:
    """Each column's crossing into the dark roof plate above height ``above`` (mm): first with
    the brightest backdrop just above ``above`` and the darkest stretch above it as the two
    levels, then again with both levels taken from ``depth_mm`` stretches beside that first
    crossing (a blurred edge's half-way point is where it lies)."""
    row_mm = y[1] - y[0]
    depth = max(2, int(round(depth_mm / row_mm)))
    gap = max(1, int(round(1.0 / row_mm)))  # 1 mm off the edge: past its blur
    found = []
    for j in range(len(x)):
        col = gray[:, j]
        start = int(np.searchsorted(y, above[j]))
        if start + 2 * depth >= len(y) or not np.isfinite(col[start:]).all():
            continue
        backdrop = col[start : start + depth].max()
        darkest = np.convolve(col[start:], np.ones(depth) / depth, mode="valid").min()
        if not backdrop - darkest > 0.3 * backdrop:
            continue
        k = _crossing(col, 0.5 * (backdrop + darkest), start, 1)
        if k is None:
            continue
        below = col[max(start, int(k) - gap - depth) : max(start, int(k) - gap)]
        roof = col[int(k) + gap : int(k) + gap + depth]
        if len(below) >= 3 and len(roof) >= depth // 2:
            k = _crossing(col, 0.5 * (np.median(below) + np.median(roof)), max(start, int(k) - gap), 1) or k
        found.append((x[j], y[0] + k * row_mm))
    return np.asarray(found, dtype=np.float64).reshape(-1, 2)


class RenderedCamera:
    """The twin's camera as a lab's would be: each true underside is rendered
    (:func:`render_frame`, with ``setup``), degraded (:func:`degrade` with ``degradation``,
    a fresh noise seed per frame) and measured (:func:`measure_frame`, without the roof line,
    heights up to 25 mm: what the twin's frames carry). Pass it as
    ``SimulatedRobot(frame_source=RenderedCamera(...))``; it records each frame's measurement
    in ``frames``."""

    def __init__(self, setup: Optional[dict] = None, points: int = 64, seed: int = 0, **degradation):
        self.setup = setup or camera_setup()
        self.points = points
        self.seed = seed
        self.degradation = degradation
        self.frames: list[VisionFrame] = []

    def __call__(self, underside_m: np.ndarray, thickness_m: float, t_s: float):
        image = render_frame(underside_m, thickness_m, None, self.setup)
        image = degrade(image, seed=self.seed + len(self.frames), **self.degradation)
        frame = measure_frame(image, self.setup, 1e3 * thickness_m, y_range_mm=(-3.0, 25.0), roof=False)
        self.frames.append(frame)
        return 1e-3 * frame.back_x_mm, frame.profile_m(self.points)
