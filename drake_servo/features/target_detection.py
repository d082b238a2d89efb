"""The pose of the dot target in a grey image: dot detection and PnP (float only, OpenCV).

The target of the pose law (§2.2) is a plane pattern of white dots on a dark plate. One frame of
estimation, from a prediction of the target's pose (the previous frame's estimate):

1. projects each dot's rim with the prediction and searches a window around it: the window's
   components clearly lighter than the plate that do not touch its border are dot candidates
   (what touches the border is the surroundings past the plate's edge); the one nearest the
   predicted centre is kept if its contrast is high enough and its area at half its own light
   level is that of the predicted ellipse (within a tolerance) — an obliquely lit dot is grey,
   not white. Its centre is the grey-level-weighted centroid of the component grown by a pixel
   (the coverage of the edge pixels counts), which is the image of the disc's centre to within
   (r/z)² of the focal length (a few hundredths of a pixel here);
2. the correspondence is the prediction's: dot k of the pattern is the one found in window k;
3. solves the PnP problem of the found centres (``cv2.solvePnPGeneric`` with IPPE, the planar
   solver; of its two solutions the one nearer the prediction), refines it with
   Levenberg–Marquardt (``cv2.solvePnPRefineLM``), and accepts it if the RMS reprojection error
   is small.

An omnidirectional camera (the unified model of math.unified, ξ > 0) is handled by the same
steps: the rims are projected through it; as its image scale varies across a dot, a dot's
centroid is farther from the image of its centre (0.02–0.05 px at gough-stewart-omni's goal,
under 0.015 px at the pinhole gough-stewart's, tests/test_omni_camera.py), and each found
centre is corrected by the predicted offset, the centroid of its predicted rim polygon less the
projection of its centre (ours; the pinhole's centres are kept as found); and the centres are
lifted to the sphere and seen through the camera's tangent pinhole (:func:`perspective_view`)
for the PnP, whose reprojection error is then checked in the omni image (ours: OpenCV's
unified-model tools are in its contrib modules, which the project does not install).

The target is reported not seen (and its previous pose kept) as soon as one dot is not found:
the pattern must be fully seen (issue 4), and a partial pattern of the 3×3 grid is ambiguous.
"""

from __future__ import annotations

import dataclasses as dc
import enum

import cv2
import numpy as np

from drake_servo.math.rotation import theta_u_from_rotation
from drake_servo.math.unified import lifted_to_sphere

# Points on a dot's rim used to predict its image ellipse.
RIM_POINTS = 24
# An omni camera's PnP: the smallest cosine of a dot's angle to the optical axis (78°) that its
# tangent pinhole (:func:`perspective_view`) takes; farther off axis, it would see the pattern
# stretched without bound.
MIN_AXIS_COSINE = 0.2


class TargetStatus(enum.IntEnum):
    """Whether the target's pose was measured, and why not."""

    VALID = 0
    OUT_OF_IMAGE = 1  # a dot's search window leaves the image, or the target is behind
    DOT_NOT_FOUND = 2  # no light blob of the right size where a dot is expected
    POSE_FAILED = 3  # the found dots do not fit one pose of the pattern
    DOTS_TOO_SMALL = 4  # the predicted dots are too small in the image to be located

    def reason(self) -> str:
        """The status in words: why the target's pose was not measured (or that it was)."""
        return {
            TargetStatus.VALID: "measured",
            TargetStatus.OUT_OF_IMAGE: "a dot leaves the image",
            TargetStatus.DOT_NOT_FOUND: "a dot is not found where expected",
            TargetStatus.POSE_FAILED: "the dots found fit no pose of the pattern",
            TargetStatus.DOTS_TOO_SMALL: "its dots are too small in the image to be located",
        }[self]


@dc.dataclass(frozen=True)
class DotDetectionParameters:
    """Tuning of the dot detection (pixels and grey levels).

    Args:
        search_margin: how far beyond its predicted rim a dot is searched, px: the largest
            motion of a dot between two frames.
        min_contrast: smallest difference between the light and dark levels of a window.
        area_tolerance: largest ratio (either way) between a blob's area and the predicted
            ellipse's.
        min_radius_px: smallest predicted dot radius that can be located, px.
        max_reprojection_rms: largest RMS reprojection error of an accepted pose, px.
    """

    search_margin: float = 10.0
    min_contrast: float = 60.0
    area_tolerance: float = 1.8
    min_radius_px: float = 1.5
    max_reprojection_rms: float = 0.5


DEFAULT_DOT_PARAMETERS = DotDetectionParameters()


@dc.dataclass(frozen=True)
class TargetPoseEstimate:
    """The target's pose in the camera frame and how it was obtained.

    Args:
        R_CP: rotation of the target frame P in the camera frame C.
        p_CP: position of P's origin in C, m.
        status: a TargetStatus.
        centres: the dots' image centres found (dots, 2), px; NaN for a dot not found.
        reprojection_rms: RMS reprojection error of the pose, px (NaN when not estimated).
    """

    R_CP: np.ndarray
    p_CP: np.ndarray
    status: TargetStatus
    centres: np.ndarray
    reprojection_rms: float = float("nan")


def project(
    K: np.ndarray, R_CP: np.ndarray, p_CP: np.ndarray, points_P: np.ndarray, xi: float = 0.0
):
    """Pixels (…, 2) of points of P and their depths d = P_z + ξ‖P‖ in C (the unified model of
    math.unified; ξ = 0, the pinhole, gives the depth P_z): d > 0 where the model sees them."""
    p_C = points_P @ R_CP.T + p_CP
    depth = p_C[..., 2] + xi * np.linalg.norm(p_C, axis=-1)
    uvw = np.concatenate([p_C[..., :2], depth[..., None]], axis=-1) @ K.T
    return uvw[..., :2] / uvw[..., 2:], depth


def predicted_dot_ellipses(
    K: np.ndarray,
    R_CP: np.ndarray,
    p_CP: np.ndarray,
    points_P: np.ndarray,
    radius: float,
    xi: float = 0.0,
):
    """Per dot: the image of its rim (dots, RIM_POINTS, 2) and its smallest depth d
    (:func:`project`; the image scale at the dot is K/d)."""
    angles = np.linspace(0.0, 2 * np.pi, RIM_POINTS, endpoint=False)
    rim = radius * np.column_stack([np.cos(angles), np.sin(angles), np.zeros(RIM_POINTS)])
    pixels, depth = project(K, R_CP, p_CP, points_P[:, None, :] + rim[None], xi)
    return pixels, np.min(depth, axis=1)


def predicted_dot_radius_px(
    K: np.ndarray,
    R_CP: np.ndarray,
    p_CP: np.ndarray,
    points_P: np.ndarray,
    radius: float,
    xi: float = 0.0,
) -> float:
    """The smallest radius (px) of the dots in the image as predicted at a pose: the image scale
    K/d at each dot's nearest rim point (:func:`predicted_dot_ellipses`) times their radius;
    inf where a dot is behind the camera (d ≤ 0: not a size)."""
    depths = predicted_dot_ellipses(K, R_CP, p_CP, points_P, radius, xi)[1]
    if np.any(depths <= 0.0):
        return float("inf")
    return float(np.min(K[0, 0] * radius / depths))


def tangent_pinhole(K: np.ndarray, xi: float) -> np.ndarray:
    """The intrinsics of the pinhole tangent to the unified camera (K, ξ) at its optical axis:
    K with its focal lengths divided by 1 + ξ (the omni image's scale there)."""
    K_t = np.array(K, dtype=float)
    K_t[:2, :2] /= 1.0 + xi
    return K_t


def perspective_view(
    centres: np.ndarray, K: np.ndarray, xi: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(pixels (N, 2), K_t, cosines (N,)): the unified camera's (K, ξ) image points ``centres``
    lifted to the sphere (math.unified) and seen by its :func:`tangent_pinhole` K_t, and the
    cosines of their angles to the optical axis (that pinhole sees those > 0)."""
    m = np.linalg.solve(K, np.column_stack([centres, np.ones(len(centres))]).T).T
    s = lifted_to_sphere(m, xi)
    K_t = tangent_pinhole(K, xi)
    uvw = s @ K_t.T
    return uvw[:, :2] / uvw[:, 2:], K_t, s[:, 2]


def dot_reach(
    previous_rims: np.ndarray,
    current_rims: np.ndarray,
    parameters: DotDetectionParameters,
) -> tuple[np.ndarray, np.ndarray]:
    """Whether :func:`find_dot`, searching the windows of ``previous_rims`` (dots, points, 2),
    finds each dot now at ``current_rims``: the geometric part of its acceptance, without the
    image. A dot is a candidate of a window when its rim lies inside the window without
    touching its border; a window keeps the candidate nearest its predicted centre, which must
    be its own dot. Returns (found dots, each dot's centre motion in px)."""
    margin = parameters.search_margin
    low = np.floor(previous_rims.min(axis=1) - margin)  # (dots, 2)
    high = np.ceil(previous_rims.max(axis=1) + margin)
    # inside[i, k]: dot k's current rim inside window i.
    inside = np.all(
        (current_rims.min(axis=1)[None] > low[:, None])
        & (current_rims.max(axis=1)[None] < high[:, None]),
        axis=2,
    )
    predicted, now = previous_rims.mean(axis=1), current_rims.mean(axis=1)
    distance = np.linalg.norm(now[None] - predicted[:, None], axis=2)
    nearest = np.argmin(np.where(inside, distance, np.inf), axis=1)
    found = inside[np.arange(len(now)), np.arange(len(now))] & (nearest == np.arange(len(now)))
    return found, np.linalg.norm(now - predicted, axis=1)


def _polygon_area(polygon: np.ndarray) -> float:
    x, y = polygon[:, 0], polygon[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def polygon_centroids(polygons: np.ndarray) -> np.ndarray:
    """The area centroids (…, 2) of closed polygons (…, vertices, 2)."""
    x, y = polygons[..., 0], polygons[..., 1]
    x_next, y_next = np.roll(x, -1, axis=-1), np.roll(y, -1, axis=-1)
    cross = x * y_next - x_next * y
    area6 = 3.0 * cross.sum(axis=-1)
    return (
        np.stack([((x + x_next) * cross).sum(-1), ((y + y_next) * cross).sum(-1)], -1)
        / (area6[..., None])
    )


def find_dot(grey: np.ndarray, rim: np.ndarray, parameters: DotDetectionParameters):
    """The image centre of the dot predicted at ``rim`` (its projected rim, px), or
    (None, status) when it is not found."""
    height, width = grey.shape
    margin = parameters.search_margin
    low = np.floor(rim.min(axis=0) - margin).astype(int)
    high = np.ceil(rim.max(axis=0) + margin).astype(int)
    if low[0] < 0 or low[1] < 0 or high[0] >= width or high[1] >= height:
        return None, TargetStatus.OUT_OF_IMAGE
    window = grey[low[1] : high[1] + 1, low[0] : high[0] + 1].astype(float)
    dark = float(np.percentile(window, 5.0))
    # Anything clearly lighter than the plate: dots, and the surroundings past the plate's border.
    mask = (window > dark + 0.5 * parameters.min_contrast).astype(np.uint8)
    count, labels, stats, centroids = cv2.connectedComponentsWithStats(mask, connectivity=8)
    centre = rim.mean(axis=0) - low
    candidates = [
        k
        for k in range(1, count)
        if stats[k, 0] > 0
        and stats[k, 1] > 0
        and stats[k, 0] + stats[k, 2] < window.shape[1]
        and stats[k, 1] + stats[k, 3] < window.shape[0]
    ]  # a component touching the window's border is not a dot
    if not candidates:
        return None, TargetStatus.DOT_NOT_FOUND
    best = min(candidates, key=lambda k: float(np.linalg.norm(centroids[k] - centre)))
    blob = labels == best
    light = float(np.percentile(window[blob], 90.0))
    area = np.count_nonzero(window[blob] > 0.5 * (dark + light))
    ratio = area / _polygon_area(rim)
    if light - dark < parameters.min_contrast or not (
        1.0 / parameters.area_tolerance <= ratio <= parameters.area_tolerance
    ):
        return None, TargetStatus.DOT_NOT_FOUND
    grown = cv2.dilate(blob.astype(np.uint8), np.ones((3, 3), np.uint8))
    weights = np.clip((window - dark) / (light - dark), 0.0, 1.0) * grown
    rows, columns = np.indices(window.shape)
    total = weights.sum()
    return (
        np.array([(weights * columns).sum() / total, (weights * rows).sum() / total]) + low,
        TargetStatus.VALID,
    )


def solve_target_pose(
    centres: np.ndarray,
    points_P: np.ndarray,
    K: np.ndarray,
    R_guess: np.ndarray,
    p_guess: np.ndarray,
    xi: float = 0.0,
) -> tuple[np.ndarray, np.ndarray, float]:
    """(R_CP, p_CP, RMS reprojection error in px) of the planar pattern ``points_P`` (z = 0)
    seen at ``centres``: IPPE's solution nearest the guess, refined by Levenberg–Marquardt. An
    omni camera's (ξ > 0) are solved in its :func:`perspective_view`, where the cosine of every
    dot's angle to the axis must be at least MIN_AXIS_COSINE (else ValueError, as when PnP finds
    no pose)."""
    object_points = np.ascontiguousarray(points_P, dtype=np.float64)
    image_points, K_pnp = centres, K
    if xi != 0.0:
        image_points, K_pnp, cosines = perspective_view(centres, K, xi)
        if np.min(cosines) < MIN_AXIS_COSINE:
            raise ValueError("a dot too far from the omni camera's axis for its PnP")
    image_points = np.ascontiguousarray(image_points, dtype=np.float64)
    count, rvecs, tvecs, _ = cv2.solvePnPGeneric(
        object_points, image_points, K_pnp, None, flags=cv2.SOLVEPNP_IPPE
    )
    if count == 0:
        raise ValueError("solvePnP found no pose")

    def distance(k: int) -> float:
        R = cv2.Rodrigues(rvecs[k])[0]
        angle = np.linalg.norm(theta_u_from_rotation(R.T @ R_guess))
        return angle + np.linalg.norm(tvecs[k].ravel() - p_guess)

    k = min(range(count), key=distance)
    rvec, tvec = cv2.solvePnPRefineLM(object_points, image_points, K_pnp, None, rvecs[k], tvecs[k])
    R_CP, p_CP = cv2.Rodrigues(rvec)[0], tvec.ravel()
    residual = project(K, R_CP, p_CP, object_points, xi)[0] - centres
    return R_CP, p_CP, float(np.sqrt(np.mean(np.sum(residual**2, axis=1))))


def estimate_target_pose(
    grey: np.ndarray,
    K: np.ndarray,
    points_P: np.ndarray,
    dot_radius: float,
    R_predicted: np.ndarray,
    p_predicted: np.ndarray,
    parameters: DotDetectionParameters = DEFAULT_DOT_PARAMETERS,
    xi: float = 0.0,
) -> TargetPoseEstimate:
    """One frame of the target's pose estimation (module docstring) from a predicted pose, by
    a camera of intrinsics K (and ξ, an omni camera's). When the target is not measured, the
    estimate keeps the predicted pose: DOTS_TOO_SMALL where the predicted dots are under
    ``parameters.min_radius_px`` in radius, POSE_FAILED also where PnP finds no pose."""
    points_P = np.asarray(points_P, dtype=float)
    centres = np.full((len(points_P), 2), np.nan)

    def failed(status: TargetStatus) -> TargetPoseEstimate:
        return TargetPoseEstimate(R_predicted, p_predicted, status, centres)

    rims, depths = predicted_dot_ellipses(K, R_predicted, p_predicted, points_P, dot_radius, xi)
    if np.any(depths <= 0.0):
        return failed(TargetStatus.OUT_OF_IMAGE)
    size = predicted_dot_radius_px(K, R_predicted, p_predicted, points_P, dot_radius, xi)
    if size < parameters.min_radius_px:
        return failed(TargetStatus.DOTS_TOO_SMALL)
    for k, rim in enumerate(rims):
        centre, status = find_dot(grey, rim, parameters)
        if centre is None:
            return failed(status)
        centres[k] = centre
    if xi != 0.0:  # the omni image's centroid offsets (module docstring)
        predicted = project(K, R_predicted, p_predicted, points_P, xi)[0]
        centres -= polygon_centroids(rims) - predicted
    gaps = np.linalg.norm(centres[:, None] - centres[None], axis=2)
    if np.min(gaps[np.triu_indices(len(centres), 1)]) < 1.0:
        return failed(TargetStatus.POSE_FAILED)  # two windows found the same blob
    try:
        R_CP, p_CP, rms = solve_target_pose(centres, points_P, K, R_predicted, p_predicted, xi)
    except ValueError:
        return failed(TargetStatus.POSE_FAILED)
    if not rms <= parameters.max_reprojection_rms:
        return TargetPoseEstimate(R_predicted, p_predicted, TargetStatus.POSE_FAILED, centres, rms)
    return TargetPoseEstimate(R_CP, p_CP, TargetStatus.VALID, centres, rms)
