"""Moving-edge tracking of the limbs of cylindrical legs in a grey image (float only, OpenCV).

Each limb j of leg i is tracked as an image segment: its line ⁱᵐnᵢʲ (docs/conventions.md §Image
lines; the leg lies on the negative side, ⁱᵐn · (u, v, 1) < 0) and its two extremities in
pixels. From the previous frame's segments (or a prediction), one frame of tracking

1. masks what cannot be measured: the part of a limb outside the image, and its sites that lie
   within ``occlusion_margin`` px of another leg's predicted silhouette (dark on dark legs, the
   edge there has no contrast or is the other leg's, whichever leg is in front);
2. samples sites every ``sample_step`` px along each limb and searches each site's edge along the
   limb normal within ± ``search_range`` px: the intensity profile (bilinear, three parallel
   profiles averaged) is differentiated, the strongest rise of the expected polarity (dark leg,
   light surroundings) is kept if it is an unambiguous edge along the limb (contrast, orientation,
   no rival of the same polarity), and located to sub-pixel accuracy by a parabola through the
   derivative's peak;
3. fits the line robustly: the best two-site hypothesis (most sites within 1 px), then iteratively
   reweighted total least squares with Tukey's biweight and a MAD scale;
4. accepts a limb only if enough inliers spread over the limb fit it tightly, and a leg only if
   both limbs are accepted and its apparent width is kept; otherwise the leg is reported invalid
   with its reason, and its previous lines are kept (never a doubtful line);
5. moves each extremity along the new line to where the edge ends (a leg slides along its axis).

This follows ViSP's moving-edge line tracker (vpMeSite, vpMeLine: sites along the line, search
along the normal with a contrast sign, Tukey M-estimator, extremity seeking) and adds sub-pixel
edge location (ViSP keeps the best integer pixel), an orthogonal rather than one-coordinate
regression, occlusion reasoning between the legs and explicit validity checks.
"""

from __future__ import annotations

import dataclasses as dc
import enum
import itertools

import cv2
import numpy as np

from drake_servo.features.limbs import LIMBS_PER_LEG
from drake_servo.math.lines import limb_ends
from drake_servo.math.scalar import kernels_for

IRLS_ITERATIONS = 5


class LegStatus(enum.IntEnum):
    """Whether a leg's limbs are measured, and why not (the first reason that applies)."""

    VALID = 0
    OUT_OF_IMAGE = 1  # too little of a limb inside the image
    OCCLUDED = 2  # too little of a limb clear of the other legs' silhouettes
    LOST = 3  # the edges found do not make a trustworthy line


@dc.dataclass(frozen=True)
class MovingEdgeParameters:
    """Tuning of the limb tracker (pixels and grey levels).

    Args:
        search_range: half-length of the search along a limb's normal, px: the largest motion
            of a limb between two frames.
        sample_step: distance between sites along a limb, px.
        end_margin: length kept free of sites at each extremity (end caps, joints), px.
        image_margin: distance kept between the image border and the search windows, px.
        min_step: smallest intensity step across a limb accepted as its edge, grey levels.
        polarity: +1 when the intensity rises from the leg outwards (dark legs), −1 otherwise.
        max_tangential_gradient: largest intensity gradient along the limb at an accepted edge,
            relative to the gradient across it (rejects edges that cross the limb).
        max_rival: largest derivative of another edge of the same polarity in a search window,
            relative to the chosen one (rejects ambiguous sites).
        occlusion_margin: clearance kept around other legs' predicted silhouettes, px.
        min_visible_fraction: smallest fraction of a limb's sites inside the image (else
            OUT_OF_IMAGE) and clear of the other legs (else OCCLUDED).
        min_sites: smallest number of inlier sites of a limb.
        min_inlier_fraction: smallest fraction of the searched sites that are inliers.
        min_span_fraction: smallest extent of the inliers along the limb, as a fraction of the
            extent of the searched sites.
        max_rms: largest RMS distance of the inliers to the fitted line, px.
        max_width_change: largest change of a leg's apparent width between frames, px.
        max_end_shift: largest motion of an extremity along its line between frames, px.
    """

    search_range: float = 12.0
    sample_step: float = 3.0
    end_margin: float = 6.0
    image_margin: float = 2.0
    min_step: float = 40.0
    polarity: float = 1.0
    max_tangential_gradient: float = 0.5
    max_rival: float = 0.5
    occlusion_margin: float = 4.0
    min_visible_fraction: float = 0.4
    min_sites: int = 10
    min_inlier_fraction: float = 0.4
    min_span_fraction: float = 0.5
    max_rms: float = 0.5
    max_width_change: float = 3.0
    max_end_shift: float = 25.0


DEFAULT_PARAMETERS = MovingEdgeParameters()


@dc.dataclass(frozen=True)
class LimbTracks:
    """Tracked limbs of every leg.

    Args:
        limbs: image-line normals ⁱᵐnᵢʲ, unit, (legs, 2, 3).
        segments: extremities of each limb, pixels, (legs, 2, 2, 2): leg, limb, end, (u, v).
        status: LegStatus per leg, (legs,).
    """

    limbs: np.ndarray
    segments: np.ndarray
    status: np.ndarray

    @property
    def valid(self) -> np.ndarray:
        return self.status == LegStatus.VALID


def limb_segments(p_CA1: np.ndarray, p_CA2: np.ndarray, n_C: np.ndarray, radius, K) -> np.ndarray:
    """Extremities (legs, 2, 2, 2) of the limbs: the ends A1i + R nʲ and A2i + R nʲ of the
    generators along which the limb planes touch the cylinders (A·nʲ = −R, (3.9)), projected.

    Args:
        p_CA1, p_CA2: leg axis ends in the camera frame, (legs, 3).
        n_C: camera-frame limb normals of (3.9), (legs, 2, 3).
        radius: the leg radius R, m.
        K: the intrinsic matrix (2.4).
    """
    uvw = limb_ends(p_CA1, p_CA2, n_C, radius) @ np.asarray(K).T
    return uvw[..., :2] / uvw[..., 2:3]


def line_through(p: np.ndarray, q: np.ndarray, like: np.ndarray) -> np.ndarray:
    """Unit image-line normals through pixels p and q (..., 2), with the sign of ``like``:
    (p, 1) × (q, 1)."""
    pu, pv, qu, qv = p[..., 0], p[..., 1], q[..., 0], q[..., 1]
    n = np.stack([pv - qv, qu - pu, pu * qv - pv * qu], axis=-1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    return np.where(np.sum(n * like, axis=-1, keepdims=True) < 0.0, -n, n)


def signed_line_distance(n: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Signed distance (px) of pixels p (..., 2) to image lines n (..., 3): negative on the
    leg's side of a limb."""
    return (np.sum(n[..., :2] * p, axis=-1) + n[..., 2]) / np.linalg.norm(n[..., :2], axis=-1)


def _sample(gray: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Bilinear samples of a uint8 image at float pixel coordinates (any shape), as float."""
    shape = x.shape
    x = np.ascontiguousarray(x.reshape(-1, shape[-1]), dtype=np.float32)
    y = np.ascontiguousarray(y.reshape(-1, shape[-1]), dtype=np.float32)
    values = cv2.remap(gray, x, y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    return values.astype(float).reshape(shape)


def _silhouette_edges(segments: np.ndarray) -> np.ndarray:
    """The edge lines of each leg's silhouette, the quadrilateral bounded by its two limb
    segments: (legs, 4, 3) rows (a, b, c) with a u + b v + c the signed distance beyond the edge
    (unit outward normals)."""
    corners = np.stack(
        [segments[:, 0, 0], segments[:, 0, 1], segments[:, 1, 1], segments[:, 1, 0]], axis=1
    )
    edges = np.roll(corners, -1, axis=1) - corners
    normals = np.stack([edges[..., 1], -edges[..., 0]], axis=-1)
    normals /= np.maximum(np.linalg.norm(normals, axis=-1, keepdims=True), 1e-12)
    centre = corners.mean(axis=1, keepdims=True)
    inward = np.sum((centre - corners) * normals, axis=-1, keepdims=True) > 0.0
    normals = np.where(inward, -normals, normals)
    return np.concatenate([normals, -np.sum(normals * corners, axis=-1, keepdims=True)], axis=-1)


def _clear_of(points: np.ndarray, silhouettes: np.ndarray, margin: float) -> np.ndarray:
    """Points (N, 2) farther than ``margin`` beyond every silhouette (K, 4, 3), (N,) booleans."""
    if len(silhouettes) == 0:
        return np.ones(len(points), dtype=bool)
    if kernels_for(points, ndim=2) and (kernels := kernels_for(silhouettes, ndim=3)):
        return kernels.clear_of(points, silhouettes, margin)
    beyond = np.einsum("nk,smk->nsm", points, silhouettes[..., :2]) + silhouettes[..., 2]
    return np.all(np.max(beyond, axis=2) > margin, axis=1)


def edge_points(gray, sites, nu, tau, p: MovingEdgeParameters) -> tuple[np.ndarray, np.ndarray]:
    """Sub-pixel edge points along the normals ν of the sites (N, 2): (points, found mask). ν
    and τ: one direction (2,) for every site, or one per site (N, 2).

    The profile at offsets s ∈ [−r − 1, r + 1] along ν is the (1, 2, 1)-weighted mean of three
    profiles one pixel apart along τ; its central difference D(s) (times the polarity) peaks at
    the edge; the vertex of the parabola through the peak and its neighbours gives the offset.
    """
    r = int(np.ceil(p.search_range))
    s = np.arange(-r - 1, r + 2, dtype=float)
    t = np.array([-1.0, 0.0, 1.0])[:, None]
    nu, tau = np.broadcast_to(nu, sites.shape), np.broadcast_to(tau, sites.shape)
    # The sample grid (N, 3, 2r + 3): site + s ν + t τ, one coordinate at a time.
    u, v = (
        sites[:, k, None, None] + (s * nu[:, k, None, None] + t * tau[:, k, None, None])
        for k in range(2)
    )
    values = _sample(gray, u, v)
    if kernels := kernels_for(values, ndim=3):
        offset, found = kernels.edge_offsets(
            values, p.polarity, r, p.min_step, p.max_tangential_gradient, p.max_rival
        )
        return sites + offset[:, None] * nu, found
    profile = (values[:, 0] + 2.0 * values[:, 1] + values[:, 2]) / 4.0
    D = p.polarity * (profile[:, 2:] - profile[:, :-2]) / 2.0  # at s = −r … r
    rows = np.arange(len(sites))
    peak_index = np.argmax(D, axis=1)
    inner = (peak_index > 0) & (peak_index < D.shape[1] - 1)  # else the edge may lie beyond
    k = np.clip(peak_index, 1, D.shape[1] - 2)
    peak, before, after = D[rows, k], D[rows, k - 1], D[rows, k + 1]
    tangential = np.abs(values[rows, 2, k + 1] - values[rows, 0, k + 1]) / 2.0
    far = np.abs(np.arange(D.shape[1])[None, :] - k[:, None]) > 2
    rival = np.max(np.where(far, D, -np.inf), axis=1)
    found = (
        inner
        & (peak >= p.min_step / 2.0)
        & (tangential <= p.max_tangential_gradient * peak)
        & (rival <= p.max_rival * peak)
    )
    curvature = before - 2.0 * peak + after
    delta = np.where(curvature < 0.0, 0.5 * (before - after) / np.minimum(curvature, -1e-9), 0.0)
    offset = k - r + np.clip(delta, -0.5, 0.5)
    return sites + offset[:, None] * nu, found


def _weighted_line(points: np.ndarray, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Weighted total-least-squares line: (its centroid, its unit normal), the normal being the
    minor axis of the weighted scatter (closed form for 2 × 2)."""
    centre = weights @ points / weights.sum()
    q = points - centre
    sxx, syy, sxy = (
        weights @ (q[:, 0] ** 2),
        weights @ (q[:, 1] ** 2),
        weights @ (q[:, 0] * q[:, 1]),
    )
    angle = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)  # of the major axis
    return centre, np.array([-np.sin(angle), np.cos(angle)])


def _robust_line(points: np.ndarray):
    """Robust orthogonal line fit of points ordered along a line (N ≥ 2, 2).

    Returns a point of the line, its unit normal, the residuals and the inliers. The two-point
    hypothesis with the most points within 1 px (first points × last points) gives the initial
    residuals; then iteratively reweighted total least squares with Tukey's biweight,
    c = 4.685 σ, the scale σ = 1.4826 MAD (at least 0.05 px) re-estimated once after the
    first iteration.
    """
    if kernels := kernels_for(points, ndim=2):
        return kernels.robust_line(points, IRLS_ITERATIONS)
    m = len(points)
    first = np.unique(np.linspace(0, m // 3, 6).astype(int))
    last = np.unique(np.linspace(m - 1 - m // 3, m - 1, 4).astype(int))
    a, b = (idx.ravel() for idx in np.meshgrid(first, last, indexing="ij"))
    d = points[b] - points[a]
    normals = np.stack([-d[:, 1], d[:, 0]], axis=1)
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
    residuals = np.einsum("hnk,hk->hn", points[None, :, :] - points[a][:, None, :], normals)
    r = residuals[np.argmax(np.sum(np.abs(residuals) < 1.0, axis=1))]
    for iteration in range(IRLS_ITERATIONS):
        if iteration < 2:
            c = 4.685 * max(1.4826 * np.median(np.abs(r - np.median(r))), 0.05)
        weights = np.where(np.abs(r) < c, (1.0 - (r / c) ** 2) ** 2, 0.0)
        centre, normal = _weighted_line(points, weights)
        r = (points - centre) @ normal
    return centre, normal, r, weights > 0.0


def _sites(segment: np.ndarray, p: MovingEdgeParameters):
    """A limb's direction τ along its segment (2, 2) and its sites: every ``sample_step`` px,
    ``end_margin`` px clear of its ends (None when the limb is too short for ``min_sites``)."""
    p0, p1 = segment
    tau = (p1 - p0) / np.linalg.norm(p1 - p0)
    length = np.linalg.norm(p1 - p0) - 2.0 * p.end_margin
    if length < p.min_sites * p.sample_step:
        return tau, None
    count = int(length // p.sample_step) + 1
    return tau, p0 + (p.end_margin + np.linspace(0.0, length, count))[:, None] * tau


def tracking_reach(
    previous: LimbTracks, current: LimbTracks, parameters: MovingEdgeParameters = DEFAULT_PARAMETERS
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Whether :func:`track_limbs`, searching from ``previous``, can reach each leg's limbs at
    ``current``: the geometric part of its acceptance, without the image (contrast and the
    image border aside). The sites it searches are those clear of the other legs' previous
    silhouettes; a site's edge lies where the current line crosses the site's search line along
    the previous normal, and is within reach inside the search's inner range,
    |offset| ≤ ⌈search_range⌉ − 1 (the derivative's extreme samples are refused), and on the
    current segment. A limb is reached when enough sites are clear (``min_visible_fraction``)
    and those within reach meet ``min_sites``, ``min_inlier_fraction`` and
    ``min_span_fraction``; a leg when both limbs are and its apparent width changed by at most
    ``max_width_change``. Returns (reached legs, each leg's largest site offset in px, legs
    whose sites are all clear of the other legs: on those the image adds nothing to this, while
    a limb split by another leg can fail the tracker's span test with less motion).

    The tracker's own reach is checked against this on rendered images
    (tests/test_servo_speed.py)."""
    p = parameters
    reach = np.ceil(p.search_range) - 1.0
    legs = len(previous.limbs)
    silhouettes = _silhouette_edges(previous.segments)
    reached, motion = np.ones(legs, dtype=bool), np.zeros(legs)
    unoccluded = np.ones(legs, dtype=bool)
    for i in range(legs):
        others = np.delete(silhouettes, i, axis=0)
        for j in range(LIMBS_PER_LEG):
            tau, sites = _sites(previous.segments[i, j], p)
            clear = None if sites is None else _clear_of(sites, others, p.occlusion_margin)
            unoccluded[i] &= clear is not None and bool(clear.all())
            if clear is None or clear.mean() < p.min_visible_fraction:
                reached[i] = False
                continue
            searched = sites[clear]
            n_before, n_now = previous.limbs[i, j], current.limbs[i, j]
            nu = n_before[:2] / np.linalg.norm(n_before[:2])
            offsets = -(searched @ n_now[:2] + n_now[2]) / (n_now[:2] @ nu)
            motion[i] = max(motion[i], float(np.abs(offsets).max()))
            # The edge is there only along the limb's current segment.
            start, end = current.segments[i, j]
            length = np.linalg.norm(end - start)
            on_limb = (searched + offsets[:, None] * nu - start) @ ((end - start) / length)
            near = (np.abs(offsets) <= reach) & (on_limb >= 0.0) & (on_limb <= length)
            along = searched[near] @ tau
            reached[i] &= bool(
                near.sum() >= max(p.min_sites, p.min_inlier_fraction * len(searched))
                and along.size > 0
                and np.ptp(along) >= p.min_span_fraction * np.ptp(searched @ tau)
            )
        middle = previous.segments[i, 0].mean(axis=0)
        width_change = _apparent_width(current.limbs[i], middle) - _apparent_width(
            previous.limbs[i], middle
        )
        reached[i] &= abs(width_change) <= p.max_width_change
    return reached, motion, unoccluded


def _limb_sites(n, segment, others, shape, p: MovingEdgeParameters):
    """Where one limb is searched: (status, ν, τ, sites), the status None when its ``sites``
    (inside the image of ``shape`` and clear of the other legs' silhouette edges ``others``
    (K, 4, 3)) are to be searched along its outward normal ν, else why not (sites None)."""
    nu = n[:2] / np.linalg.norm(n[:2])  # outward: ⁱᵐn · p̃ grows along ν
    tau, sites = _sites(segment, p)
    if sites is None:
        return LegStatus.LOST, nu, tau, None
    height, width = shape
    margin = p.search_range + 2.0 + p.image_margin
    inside = np.all((sites >= margin) & (sites <= np.array([width, height]) - 1.0 - margin), axis=1)
    if inside.mean() < p.min_visible_fraction:
        return LegStatus.OUT_OF_IMAGE, nu, tau, None
    clear = inside & _clear_of(sites, others, p.occlusion_margin)
    if clear.mean() < p.min_visible_fraction:
        return LegStatus.OCCLUDED, nu, tau, None
    return None, nu, tau, sites[clear]


def _fit_limb(searched, tau, points, found, p: MovingEdgeParameters):
    """Fit one limb to the edge ``points`` ``found`` at its ``searched`` sites: (status, a point
    of the line, its unit normal), the last two None unless VALID."""
    if found.sum() < max(p.min_sites, 2):
        return LegStatus.LOST, None, None
    centre, normal, residuals, inliers = _robust_line(points[found])
    along = (points[found][inliers] - centre) @ tau
    span = np.ptp(along) if len(along) else 0.0
    if (
        inliers.sum() < p.min_sites
        or inliers.sum() < p.min_inlier_fraction * len(searched)
        or span < p.min_span_fraction * np.ptp((searched - centre) @ tau)
        or np.sqrt(np.mean(residuals[inliers] ** 2)) > p.max_rms
    ):
        return LegStatus.LOST, None, None
    return LegStatus.VALID, centre, normal


def _measure_limbs(gray, limbs, segments, silhouettes, p: MovingEdgeParameters):
    """Fit every limb (legs, 2): per leg and limb (status, a point of the line, its unit normal),
    the last two None unless VALID. The sites of all limbs are searched in one
    :func:`edge_points` call; ``silhouettes``: every leg's silhouette edges (legs, 4, 3)."""
    legs = len(limbs)
    searches = [
        [
            _limb_sites(
                limbs[i, j], segments[i, j], np.delete(silhouettes, i, axis=0), gray.shape, p
            )
            for j in range(LIMBS_PER_LEG)
        ]
        for i in range(legs)
    ]
    searched = [search for row in searches for search in row if search[0] is None]
    if searched:
        counts = [len(search[3]) for search in searched]
        points, found = edge_points(
            gray,
            np.concatenate([search[3] for search in searched]),
            np.repeat([search[1] for search in searched], counts, axis=0),
            np.repeat([search[2] for search in searched], counts, axis=0),
            p,
        )
        bounds = np.cumsum([0, *counts])
        # Each searched limb's edge points, in the order of ``searched``.
        edges = iter((points[a:b], found[a:b]) for a, b in itertools.pairwise(bounds))
    return [
        [
            (status, None, None)
            if status is not None
            else _fit_limb(limb_sites, tau, *next(edges), p)
            for status, _, tau, limb_sites in row
        ]
        for row in searches
    ]


def _apparent_width(limbs: np.ndarray, p: np.ndarray) -> float:
    """Distance between a leg's two limbs (2, 3) near the pixel p."""
    return -float(np.sum(signed_line_distance(limbs, p)))


def _seek_extremities(gray, ends, outward, nu, others, p: MovingEdgeParameters) -> np.ndarray:
    """Where each limb's edge ends (E, 2), searched within ± max_end_shift px of ``ends``
    (E, 2) along the unit ``outward`` directions of their lines: before the first two
    consecutive positions (from the inside) where the step across the limb (along the unit
    normals ``nu``) falls below ``min_step``. An end stays where it is when the inside shows no
    edge or when the search would leave the image or meet another leg (``others``: per end, the
    other legs' silhouette edges (K, 4, 3)). The profiles of all ends are sampled at once."""
    shift = int(np.ceil(p.max_end_shift))
    t = np.arange(-shift, shift + 1, dtype=float)
    q = ends[:, None, :] + t[None, :, None] * outward[:, None, :]  # (E, 2 shift + 1, 2)
    height, width = gray.shape
    margin = p.image_margin + 3.0
    inside = np.all((q >= margin) & (q <= np.array([width, height]) - 1.0 - margin), axis=(1, 2))
    searched = np.array(
        [
            bool(inside[e]) and bool(np.all(_clear_of(q[e], others[e], p.occlusion_margin)))
            for e in range(len(ends))
        ],
        dtype=bool,
    )
    moved = ends.copy()
    if not searched.any():
        return moved
    q, normals = q[searched], nu[searched][:, None, :]
    across = np.stack([q + 2.0 * normals, q - 2.0 * normals], axis=1)  # (S, 2, 2 shift + 1, 2)
    values = _sample(gray, across[..., 0], across[..., 1])
    absent = p.polarity * (values[:, 0] - values[:, 1]) < p.min_step
    pairs = absent[:, :-1] & absent[:, 1:]
    for row, e in enumerate(np.flatnonzero(searched)):
        gaps = np.flatnonzero(pairs[row])
        if len(gaps) == 0:
            moved[e] = ends[e] + shift * outward[e]
        elif gaps[0] > 0:
            moved[e] = ends[e] + (t[gaps[0]] - 0.5) * outward[e]
    return moved


def _moved_segments(gray, lines, segments, others, p: MovingEdgeParameters) -> np.ndarray:
    """The previous extremities (A, 2, 2, 2) of A legs' limbs projected on their new lines
    (A, 2, 3), then moved to where the edges end (:func:`_seek_extremities`; ``others``: per
    leg, the other legs' silhouette edges)."""
    nu = lines[..., :2] / np.linalg.norm(lines[..., :2], axis=-1, keepdims=True)  # (A, 2, 2)
    ends = (
        segments
        - signed_line_distance(lines[..., None, :], segments)[..., None] * (nu[..., None, :])
    )
    along = ends[..., 1, :] - ends[..., 0, :]
    along /= np.linalg.norm(along, axis=-1, keepdims=True)
    outward = np.stack([-along, along], axis=-2)  # (A, 2, 2 ends, 2)
    normals = np.broadcast_to(nu[..., None, :], outward.shape)
    per_end = [leg for leg in others for _ in range(2 * LIMBS_PER_LEG)]
    moved = _seek_extremities(
        gray, ends.reshape(-1, 2), outward.reshape(-1, 2), normals.reshape(-1, 2), per_end, p
    )
    return moved.reshape(segments.shape)


def restart_invalid(tracks: LimbTracks, prediction: LimbTracks) -> LimbTracks:
    """``tracks`` with every leg that is not VALID restarted from ``prediction``."""
    lost = ~tracks.valid
    limbs, segments = tracks.limbs.copy(), tracks.segments.copy()
    limbs[lost], segments[lost] = prediction.limbs[lost], prediction.segments[lost]
    return LimbTracks(limbs, segments, tracks.status)


def track_limbs(
    gray: np.ndarray, previous: LimbTracks, parameters: MovingEdgeParameters = DEFAULT_PARAMETERS
) -> LimbTracks:
    """One frame of limb tracking in the grey image ``gray`` (uint8) from ``previous`` tracks.

    Invalid legs keep their previous lines and extremities (their last measurement or the
    prediction) and are searched again from there in the next frame.
    """
    p = parameters
    limbs, segments = previous.limbs.copy(), previous.segments.copy()
    legs = len(limbs)
    status = np.full(legs, LegStatus.VALID, dtype=int)
    silhouettes = _silhouette_edges(previous.segments)
    measured = _measure_limbs(gray, limbs, segments, silhouettes, p)
    accepted, accepted_others = [], []
    for i in range(legs):
        others = np.delete(silhouettes, i, axis=0)
        fits = measured[i]
        failures = [fit[0] for fit in fits if fit[0] != LegStatus.VALID]
        status[i] = min(failures, default=LegStatus.VALID)  # the first reason of the list
        if status[i] != LegStatus.VALID:
            continue
        new = np.stack(
            [
                line_through(centre, centre + np.array([-normal[1], normal[0]]), limbs[i, j])
                for j, (_, centre, normal) in enumerate(fits)
            ]
        )
        middle = segments[i, 0].mean(axis=0)
        if abs(_apparent_width(new, middle) - _apparent_width(limbs[i], middle)) > (
            p.max_width_change
        ):
            status[i] = LegStatus.LOST
            continue
        limbs[i] = new
        accepted.append(i)
        accepted_others.append(others)
    if accepted:
        segments[accepted] = _moved_segments(
            gray, limbs[accepted], segments[accepted], accepted_others, p
        )
    return LimbTracks(limbs, segments, status)
