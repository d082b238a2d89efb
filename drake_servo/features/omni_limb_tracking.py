"""Limbs measured in an omnidirectional image (float only, OpenCV): great circles fitted to edges.

On a central omnidirectional camera (robots.camera.UnifiedCamera) a limb is the great circle
ᶜn · s = 0 of the unit sphere, an arc of a conic in the image. From a predicted limb (its
normal ᶜn and the ends A1 + R ᶜn, A2 + R ᶜn of the generator along which its plane touches the
leg, math.lines.limb_ends), one measurement

1. places sites along the predicted arc, every ``sample_step`` px of the image and
   ``end_margin`` px clear of its ends, keeps those whose search window lies in the field of view
   and the image and whose sight line passes clear of the other legs (by ``occlusion_margin``
   leg radii, in space: the legs are cylinders of known radius);
2. searches each site's edge along the arc's image normal, outwards from the leg, as the pinhole
   tracker does (features.limb_tracking: the profile's strongest rise of the expected polarity,
   unambiguous, located to sub-pixel accuracy);
3. lifts the edge points to the sphere with the camera's K and ξ (math.unified.lifted_to_sphere)
   and fits the plane through the sphere's centre robustly: the best plane through two edge
   points, then iteratively reweighted least squares (Tukey's biweight, MAD scale) of the
   points' distances to the plane, the normal being the least eigenvector of their weighted
   scatter;
4. accepts a limb when enough inliers, spread over the arc, fit it within ``max_rms`` px (the
   residuals measured in the image, each edge point against its projection on the plane), and a
   leg when both limbs are accepted; the normal is signed as the predicted one (docs/
   conventions.md §Limb signs).
"""

from __future__ import annotations

import numpy as np

from drake_servo.features.limb_tracking import (
    DEFAULT_PARAMETERS,
    IRLS_ITERATIONS,
    LegStatus,
    MovingEdgeParameters,
    edge_points,
)
from drake_servo.features.limbs import LIMBS_PER_LEG
from drake_servo.math.lines import cylinder_limbs, limb_ends, segment_distances
from drake_servo.robots.camera import UnifiedCamera

# Points per arc where its image length and its sites are computed.
ARC_SAMPLES = 64
# Sight lines closer than this many leg radii to another leg's axis are occluded.
OCCLUSION_RADII = 1.5
# Step along the generator for an arc's image tangent, m.
TANGENT_STEP = 1e-3


def predicted_sphere_limbs(model, camera: UnifiedCamera, x):
    """(ᶜn (legs, 2, 3), limb ends (legs, 2, 2, 3), axis ends (legs, 2, 3)) that the model
    predicts at coordinates x, in the camera frame."""
    legs = model.legs(x, X_FB=camera.X_CB)
    n_C = cylinder_limbs(legs.p_FA1, legs.u_F, model.leg_radius)
    ends = limb_ends(legs.p_FA1, legs.p_FA2, n_C, model.leg_radius)
    return n_C, ends, np.stack([legs.p_FA1, legs.p_FA2], axis=1)


def _plane_through_centre(points: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """The unit normal of the weighted least-squares plane through the origin."""
    scatter = (points * weights[:, None]).T @ points
    return np.linalg.eigh(scatter)[1][:, 0]


def robust_great_circle(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Robust great circle through sphere points ordered along it (N ≥ 2, 3): (unit normal,
    residuals n · s, inliers). The two-point hypothesis with the most points within 2e-3 of it
    (first points × last points) seeds iteratively reweighted least squares with Tukey's
    biweight, c = 4.685 σ, σ = 1.4826 MAD (at least 1e-5), re-estimated after the first
    iteration."""
    m = len(points)
    first = np.unique(np.linspace(0, m // 3, 6).astype(int))
    last = np.unique(np.linspace(m - 1 - m // 3, m - 1, 4).astype(int))
    a, b = (idx.ravel() for idx in np.meshgrid(first, last, indexing="ij"))
    normals = np.cross(points[a], points[b])
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-15)
    residuals = normals @ points.T
    r = residuals[np.argmax(np.sum(np.abs(residuals) < 2e-3, axis=1))]
    normal = normals[0]
    for iteration in range(IRLS_ITERATIONS):
        if iteration < 2:
            c = 4.685 * max(1.4826 * np.median(np.abs(r - np.median(r))), 1e-5)
        weights = np.where(np.abs(r) < c, (1.0 - (r / c) ** 2) ** 2, 0.0)
        normal = _plane_through_centre(points, weights)
        r = points @ normal
    return normal, r, weights > 0.0


def _arc_sites(camera: UnifiedCamera, ends: np.ndarray, axis: np.ndarray, p):
    """Sites of one predicted arc: (pixels (N, 2), outward normals ν (N, 2), tangents τ (N, 2),
    their points in space (N, 3)), or None when the arc is too short for ``min_sites``."""
    t = np.linspace(0.0, 1.0, ARC_SAMPLES)[:, None]
    pixels = camera.pixels(ends[0] + t * (ends[1] - ends[0]))
    steps = np.nan_to_num(np.linalg.norm(np.diff(pixels, axis=0), axis=1), nan=0.0)
    arc = np.concatenate([[0.0], np.cumsum(steps)])
    length = arc[-1] - 2.0 * p.end_margin
    if length < p.min_sites * p.sample_step:
        return None
    count = int(length // p.sample_step) + 1
    s = np.interp(p.end_margin + np.linspace(0.0, length, count), arc, t[:, 0])[:, None]
    points = ends[0] + s * (ends[1] - ends[0])
    sites = camera.pixels(points)
    direction = (ends[1] - ends[0]) / np.linalg.norm(ends[1] - ends[0])
    forward = camera.pixels(points + TANGENT_STEP * direction)
    backward = camera.pixels(points - TANGENT_STEP * direction)
    tau = forward - backward
    tau /= np.linalg.norm(tau, axis=1, keepdims=True)
    nu = np.stack([-tau[:, 1], tau[:, 0]], axis=1)
    centre = camera.pixels(axis[0] + s * (axis[1] - axis[0]))  # the axis's image: the leg's inside
    nu *= np.where(np.sum(nu * (sites - centre), axis=1, keepdims=True) < 0.0, -1.0, 1.0)
    return sites, nu, tau, points


def measure_sphere_limb(gray, camera: UnifiedCamera, n_predicted, ends, axis, others, radius, p):
    """One limb: (status, ᶜn) — ᶜn None unless VALID. ``others``: the other legs' axis ends
    (K, 2, 3), camera frame."""
    arc = _arc_sites(camera, ends, axis, p)
    if arc is None:
        return LegStatus.LOST, None
    sites, nu, tau, points = arc
    height, width = gray.shape
    margin = p.search_range + 2.0 + p.image_margin
    finite = np.nan_to_num(sites, nan=-1.0)  # a site outside the field of view is not inside
    finite[~np.all(np.isfinite(nu), axis=1)] = -1.0  # nor one whose arc leaves it there
    inside = np.all(
        (finite >= margin) & (finite <= np.array([width, height]) - 1.0 - margin), axis=1
    )
    if inside.mean() < p.min_visible_fraction:
        return LegStatus.OUT_OF_IMAGE, None
    clear = inside.copy()
    if len(others):
        distance = segment_distances(
            np.zeros(3), points[:, None, :], others[None, :, 0], others[None, :, 1]
        )
        clear &= np.all(distance > OCCLUSION_RADII * radius, axis=1)
    if clear.mean() < p.min_visible_fraction:
        return LegStatus.OCCLUDED, None
    edges, found = edge_points(gray, sites[clear], nu[clear], tau[clear], p)
    if found.sum() < max(p.min_sites, 2):
        return LegStatus.LOST, None
    s = camera.limb_features.lifted(edges[found])
    normal, _, inliers = robust_great_circle(s)
    if normal @ n_predicted < 0.0:
        normal = -normal
    on_plane = s - (s @ normal)[:, None] * normal
    residuals_px = np.linalg.norm(camera.pixels(on_plane) - edges[found], axis=1)
    searched = np.flatnonzero(clear)
    along = searched[found][inliers]
    span = np.ptp(along) if len(along) else 0
    if (
        inliers.sum() < p.min_sites
        or inliers.sum() < p.min_inlier_fraction * clear.sum()
        or span < p.min_span_fraction * np.ptp(searched)
        or np.sqrt(np.mean(residuals_px[inliers] ** 2)) > p.max_rms
    ):
        return LegStatus.LOST, None
    return LegStatus.VALID, normal


def measure_sphere_limbs(
    gray: np.ndarray,
    camera: UnifiedCamera,
    n_predicted: np.ndarray,
    ends: np.ndarray,
    axes: np.ndarray,
    radius: float,
    parameters: MovingEdgeParameters = DEFAULT_PARAMETERS,
) -> tuple[np.ndarray, np.ndarray]:
    """The limbs' great-circle normals ᶜnᵢʲ measured in an omni image (module docstring) from
    predicted ones: (normals (legs, 2, 3), the predicted ones where not measured; status
    (legs,), LegStatus). ``ends``: the predicted limbs' ends (legs, 2, 2, 3); ``axes``: the
    legs' axis ends (legs, 2, 3), camera frame; ``radius``: the legs' radius, m."""
    normals = np.array(n_predicted, dtype=float, copy=True)
    status = np.full(len(axes), LegStatus.VALID)
    for i in range(len(axes)):
        others = np.delete(axes, i, axis=0)
        measured = []
        for j in range(LIMBS_PER_LEG):
            leg_status, n = measure_sphere_limb(
                gray, camera, n_predicted[i, j], ends[i, j], axes[i], others, radius, parameters
            )
            if leg_status != LegStatus.VALID:
                status[i] = leg_status
                break
            measured.append(n)
        if status[i] == LegStatus.VALID:
            normals[i] = measured
    return normals, status
