"""Assembly modes of the hidden robot: the platform poses that give the same observed features
(issue 18).

A servo on the features of only some legs controls a "hidden robot" whose actuators are those
features (Briot, Martinet, Rosenzveig, "The hidden robot: an efficient concept contributing to
the analysis of the controllability of parallel robots in advanced visual servoing
techniques", IEEE T-RO 31(6), 2015): a Gough-Stewart leg whose direction is observed acts as
a UPS leg whose universal joint at the base is actuated (its two angles are the direction).
Those actuators can be assembled in several
ways, the hidden robot's assembly modes: several platform poses give the features of a
configuration x, and a servo started in the basin of another mode stops there, its features at
the goal and its pose not (the "wrong pose" outcome of a run, analysis.simulation.outcome).

The features of an observed leg i (the TRUE model and camera: what the camera sees), per law:

- "directions": ᶜu_i, the unit direction of the leg's axis in the camera frame (3.8);
- "limbs": its two image limbs ⁱᵐnᵢʲ (3.9), (3.7). The search compares them with their sign
  (the leg on the negative side of both, docs/conventions.md §Limb signs) through the oriented
  axis that they determine; the modes are verified up to sign, as the limb error n × n* (3.55)
  sees them. Where the axis passes through a base point fixed in B ("leg_length" legs:
  Gough-Stewart, Space) both comparisons give one set: the limbs fix the axis, the line
  through A1i parallel to n¹ × n², and −u_i swaps them. Elsewhere "up to sign" also admits a
  leg turned by π about the ray of its vanishing point (both normals flipped), which is not
  searched; one normal flipped would need the optical centre within √2 R of the axis ((3.9)
  gives n¹·n² = −cos 2φ).

:func:`assembly_modes` finds the modes of any robot by multi-start least squares;
:func:`three_leg_modes` solves the three-leg case of the "leg_length" robots algebraically, the
independent check that the multi-start search finds them all (tests/test_assembly_modes.py).
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from scipy.optimize import brentq, least_squares, minimize_scalar
from scipy.spatial.transform import Rotation
from scipy.stats import qmc

from drake_servo.analysis.observability import RANK_TOLERANCE
from drake_servo.diagrams.scenario import ServoSetup
from drake_servo.features.laws import LEG_LAWS
from drake_servo.math.pose import rotation_from_rpy, rpy_from_rotation_matrix
from drake_servo.math.rotation import skew
from drake_servo.robots.model import ParallelRobotModel, UnreachablePoseError
from drake_servo.systems.camera import analytic_image_limbs, visibility_of_legs

LAWS = tuple(law.value for law in LEG_LAWS)  # the laws that observe legs
CONVERGED_RMS = 1e-10  # a start has converged when the rms of its residual is below this
SAME_POSE = 1e-6  # m and rad: two solutions closer than this are one pose
FEATURE_TOLERANCE = 1e-9  # a mode's features, reprojected, equal x's to this
INVALID_RESIDUAL = 10.0  # residual components where the legs cannot be assembled
MAX_EVALUATIONS = 100  # residual evaluations per start
MAX_START_BLOCKS = 64  # Sobol blocks drawn to find the assemblable starts
ROOT_SAMPLES = 20_000  # samples of l1 in three_leg_modes


@dc.dataclass
class AssemblyModes:
    """The distinct platform poses whose observed features are those of a configuration x.

    Args:
        robot, law: the set-up's.
        observed_legs: the observed legs (0-based).
        poses: (modes, dof) coordinates (drake_servo.math.pose; 6 DOF: roll-pitch-yaw through
            the rotation matrix, pitch in [−π/2, π/2]; a rotating-link nacelle's θ in (−π, π]);
            poses[0] is x, the others by their distance from x.
        residuals: rms of the solver's residual (camera-frame features) at each pose.
        feature_errors: max |f(x') − f(x)| of the reprojected features at each pose: ᶜu_i, or the
            image limbs ⁱᵐnᵢʲ, each with the sign that brings it closest to x's.
        within_ranges: whether every joint of the pose is inside its range.
        legs_in_image: whether both ends of every observed leg are in front of the camera and
            inside the image.
        hits: how many starts converged to each pose (x may have none).
        starts: the starts run (assemblable Sobol points).
        unconverged: the starts that converged to no pose (local minima, evaluations spent).
    """

    robot: str
    law: str
    observed_legs: tuple[int, ...]
    poses: np.ndarray
    residuals: np.ndarray
    feature_errors: np.ndarray
    within_ranges: np.ndarray
    legs_in_image: np.ndarray
    hits: np.ndarray
    starts: int
    unconverged: int


class _ObservedFeatures:
    """The observed legs' camera-frame features f(x), flat, and their Jacobian ∂f/∂x.

    "directions": ᶜu_i. "limbs": the Plücker coordinates (ᶜu_i, ᶜA2i × ᶜu_i) of the oriented
    axes, which equal x's exactly where the signed limbs do ((3.9) is a function of the oriented
    axis; back, u = −n¹ × n²/‖n¹ × n²‖ and the axis is {X: nʲ·X = −R}, (3.10)–(3.11)), and see
    the axis's depth linearly where the limb normals see it through R/d only. The Jacobian is
    the library's, ᶜu̇_i = M_i V (3.41) and ᶜȦ2i = G^1_2i V, with V = S(x) ẋ the reduced twist at
    E in C (tests/test_kinematics_all_robots.py checks M, G12 and S at E against finite
    differences)."""

    def __init__(self, setup: ServoSetup, legs: tuple[int, ...]) -> None:
        self.model, self.camera, self.law = setup.model, setup.camera, setup.law
        self.index = list(legs)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """Raises UnreachablePoseError where the legs cannot be assembled."""
        legs_C = self.model.legs(x, X_FB=self.camera.X_CB)
        u = legs_C.u_F[self.index]
        if self.law == "limbs":
            return np.concatenate([u, np.cross(legs_C.p_FA2[self.index], u)], axis=-1).reshape(-1)
        return u.reshape(-1)

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        X_CB, model, index = self.camera.X_CB, self.model, self.index
        p_CE = X_CB.multiply(x[:3])
        kinematics = model.kinematics(x, X_CB, p_CE)
        S = model.twist_from_coordinate_rates(x, X_CB, p_CE)
        M = kinematics.M[index]
        if self.law == "limbs":  # (A2 × u)˙ = −[u]× Ȧ2 + [A2]× u̇
            u, p_CA2 = kinematics.legs.u_F[index], kinematics.legs.p_FA2[index]
            moment = -skew(u) @ kinematics.G12[index] + skew(p_CA2) @ M
            M = np.concatenate([M, moment], axis=-2)
        return (M @ S).reshape(-1, model.dof)


def _wrap(angle):
    return np.mod(np.asarray(angle) + np.pi, 2.0 * np.pi) - np.pi


def canonical_coordinates(model: ParallelRobotModel, x) -> np.ndarray:
    """The coordinates of x's pose in one form: roll-pitch-yaw through the rotation matrix (6
    DOF), a rotating-link nacelle's θ wrapped to [−π, π) (its joints repeat with period 2π); a
    rack-and-pinion θ is a displacement, kept."""
    x = np.array(x, dtype=float)
    if model.dof == 6:
        x[3:] = rpy_from_rotation_matrix(rotation_from_rpy(x[3:]))
    elif model.nacelle.kind == "rotating_link":
        x[3] = _wrap(x[3])
    return x


def pose_distance(model: ParallelRobotModel, x, y) -> float:
    """max(translation distance, rotation angle) between the poses of x and y (m, rad)."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    distance = float(np.linalg.norm(x[:3] - y[:3]))
    if model.dof == 6:
        R = rotation_from_rpy(x[3:]).T @ rotation_from_rpy(y[3:])
        return max(distance, float(Rotation.from_matrix(R).magnitude()))
    if model.dof == 4:
        turn = x[3] - y[3]
        return max(
            distance, abs(float(_wrap(turn) if model.nacelle.kind == "rotating_link" else turn))
        )
    return distance


def start_box(model: ParallelRobotModel) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) of the starts: the robot file's goal ± the largest distance from its
    controlled point to a base point A0i in translation; every orientation (roll and yaw in
    [−π, π], pitch in [−π/2, π/2]) for 6 DOF, θ within π of the goal's for 4 DOF."""
    goal = model.home
    reach = float(np.max(np.linalg.norm(model.base_points_B - goal[:3], axis=-1)))
    low, high = goal - reach, goal + reach
    if model.dof == 6:
        low[3:], high[3:] = (-np.pi, -np.pi / 2, -np.pi), (np.pi, np.pi / 2, np.pi)
    elif model.dof == 4:
        low[3], high[3] = goal[3] - np.pi, goal[3] + np.pi
    return low, high


def _starts(features: _ObservedFeatures, count: int, seed: int) -> np.ndarray:
    """``count`` scrambled-Sobol points of :func:`start_box` where the legs can be assembled."""
    low, high = start_box(features.model)
    sobol = qmc.Sobol(features.model.dof, scramble=True, seed=seed)
    block = 2 ** int(np.ceil(np.log2(count)))  # Sobol's balance needs powers of 2
    found = []
    for _ in range(MAX_START_BLOCKS):
        for y in qmc.scale(sobol.random(block), low, high):
            try:
                features(y)
            except UnreachablePoseError:
                continue
            found.append(y)
            if len(found) == count:
                return np.array(found)
    raise ValueError(
        f"only {len(found)} of {MAX_START_BLOCKS * block} starts in the box {low}–{high} can be "
        f"assembled; {count} asked"
    )


def _reprojection_error(setup: ServoSetup, legs: tuple[int, ...], y, x) -> float:
    """max |f(y) − f(x)| of the observed features recomputed by the camera model: image limbs
    (analytic_image_limbs), each signed to match x's, or the directions ᶜu_i."""
    model, camera, index = setup.model, setup.camera, list(legs)
    if setup.law == "limbs":
        a = analytic_image_limbs(model, camera, y)[index]
        b = analytic_image_limbs(model, camera, x)[index]
        a = a * np.where(np.sum(a * b, axis=-1) < 0.0, -1.0, 1.0)[..., None]
    else:
        a = model.legs(y, X_FB=camera.X_CB).u_F[index]
        b = model.legs(x, X_FB=camera.X_CB).u_F[index]
    return float(np.max(np.abs(a - b)))


def assembly_modes(
    setup: ServoSetup, x, observed_legs, starts: int = 512, seed: int = 0
) -> AssemblyModes:
    """The distinct poses x' whose observed features (the set-up's law) are those of x.

    Method: multi-start Levenberg–Marquardt (scipy.optimize.least_squares, "lm", the library's
    analytic Jacobian) on f(x') − f(x), the camera-frame features of the observed legs, from
    ``starts`` scrambled-Sobol points of :func:`start_box` where the legs can be assembled (the
    model's inverse kinematics with the robot file's working modes is real). A start has
    converged when its rms residual is below 1e-10; converged starts within 1e-6 of each other
    (:func:`pose_distance`) are one pose, which is polished (the same solver from it, tolerances
    at round-off) and kept if its reprojected features equal x's to 1e-9. x itself is always a
    mode. Joint ranges and visibility do not restrict the search; each pose is flagged.

    Completeness is not proved by the search itself: each mode is found by ``hits`` starts, and
    for three legs of the Gough-Stewart platform the set equals the algebraic one of
    :func:`three_leg_modes` (tests/test_assembly_modes.py).

    Raises ValueError for a law without leg features, legs out of range, fewer than one start,
    an x where the legs cannot be assembled, and where the features do not fix the pose (a
    Jacobian of rank below the DOF: a continuum of poses).
    """
    model = setup.model
    if setup.law not in LAWS:
        raise ValueError(f"law {setup.law!r} observes no legs; assembly modes need one of {LAWS}")
    legs = tuple(sorted({int(i) for i in observed_legs}))
    if not legs or legs[0] < 0 or legs[-1] >= model.leg_count:
        raise ValueError(
            f"observed legs {observed_legs}: expected indices in 0–{model.leg_count - 1}"
        )
    if starts < 1:
        raise ValueError(f"starts: expected at least 1, got {starts}")
    features = _ObservedFeatures(setup, legs)
    x = canonical_coordinates(model, x)
    target = features(x)
    singular_values = np.linalg.svd(features.jacobian(x), compute_uv=False)
    rank = int(np.sum(singular_values > RANK_TOLERANCE * singular_values[0]))
    if rank < model.dof:
        raise ValueError(
            f"the {setup.law} of legs {[i + 1 for i in legs]} (numbered from 1) fix {rank} of "
            f"the {model.dof} DOF at "
            f"{np.round(x, 6).tolist()}: the poses with these features form a continuum"
        )

    def residual(y):
        try:
            return features(y) - target
        except UnreachablePoseError:  # a step that LM rejects: the cost grows
            return np.full(target.size, INVALID_RESIDUAL)

    def rms(y) -> float:
        return float(np.sqrt(np.mean(residual(y) ** 2)))

    def solve(y0, tolerance: float, evaluations: int) -> np.ndarray:
        fit = least_squares(
            residual,
            y0,
            jac=features.jacobian,
            method="lm",
            xtol=tolerance,
            ftol=tolerance,
            gtol=tolerance,
            max_nfev=evaluations,
        )
        return canonical_coordinates(model, fit.x)

    poses, hits = [x], [0]
    for y0 in _starts(features, starts, seed):
        y = solve(y0, 1e-12, MAX_EVALUATIONS)
        if not rms(y) < CONVERGED_RMS:
            continue
        distances = [pose_distance(model, y, pose) for pose in poses]
        k = int(np.argmin(distances))
        if distances[k] < SAME_POSE:
            hits[k] += 1
        else:
            poses.append(y)
            hits.append(1)

    modes = []
    for k, (pose, count) in enumerate(zip(poses, hits, strict=True)):
        polished = pose if k == 0 else solve(pose, 1e-15, 20 * MAX_EVALUATIONS)
        error = _reprojection_error(setup, legs, polished, x)
        if error < FEATURE_TOLERANCE:
            modes.append((pose_distance(model, polished, x), polished, rms(polished), error, count))
    modes.sort(key=lambda mode: mode[0])
    poses = np.array([mode[1] for mode in modes])
    legs_C = [model.legs(pose, X_FB=setup.camera.X_CB) for pose in poses]
    hits = np.array([mode[4] for mode in modes])
    return AssemblyModes(
        robot=setup.robot,
        law=setup.law,
        observed_legs=legs,
        poses=poses,
        residuals=np.array([mode[2] for mode in modes]),
        feature_errors=np.array([mode[3] for mode in modes]),
        within_ranges=np.array(
            [bool(model.joints_in_range(model.joint_positions(p))) for p in poses]
        ),
        legs_in_image=np.array(
            [bool(np.all(visibility_of_legs(setup.camera, c)[list(legs)])) for c in legs_C]
        ),
        hits=hits,
        starts=starts,
        unconverged=starts - int(hits.sum()),
    )


# The algebraic check: three legs through fixed base points --------------------------------------
def _roots(f, grid: np.ndarray, tangent_tolerance: float) -> list[float]:
    """Every root of f on [grid[0], grid[-1]]: brentq on each sign change between samples, and at
    each local minimum of |f| between samples of one sign the extremum, refined (two roots
    where it crosses zero, a double root where it touches it)."""
    values = f(grid)
    roots = [float(r) for r in grid[values == 0.0]]
    for k in np.flatnonzero(values[:-1] * values[1:] < 0.0):
        roots.append(brentq(f, grid[k], grid[k + 1], xtol=1e-15, rtol=1e-15))
    size = np.abs(values)
    for k in np.flatnonzero((size[1:-1] < size[:-2]) & (size[1:-1] < size[2:])) + 1:
        sign = np.sign(values[k])
        if sign == 0.0 or np.sign(values[k - 1]) != sign or np.sign(values[k + 1]) != sign:
            continue
        low, high = grid[k - 1], grid[k + 1]
        best = minimize_scalar(
            lambda s, sign=sign: sign * f(s),
            bounds=(low, high),
            method="bounded",
            options={"xatol": 1e-15},
        )
        if best.fun < 0.0:
            roots += [brentq(f, low, best.x, xtol=1e-15), brentq(f, best.x, high, xtol=1e-15)]
        elif best.fun < tangent_tolerance:
            roots.append(float(best.x))
    return roots


def three_leg_modes(
    model: ParallelRobotModel, x, observed_legs, samples: int = ROOT_SAMPLES
) -> tuple[np.ndarray, np.ndarray]:
    """Every real placement of the platform with the leg axes of three legs of x, algebraically.

    For "leg_length" legs on a rigid platform (Gough-Stewart, Space), leg i's axis is the line
    through its base point A1i with the direction u_i that the features give, so its platform
    point is Q_i = p + R a_i = P_i + l_i u_i (P_i = A1i − the bar offset) with one unknown l_i,
    and the rigid triangle gives |Q_i − Q_j| = |a_i − a_j|. For l_1 given, each of the equations
    of (1, 2) and (1, 3) is a quadratic in l_2 or l_3, real where l_1 keeps the point Q_1
    within |a_1 − a_j| of line j (an interval); the 2 × 2 branches leave one residual
    |Q_2 − Q_3|² − |a_2 − a_3|² of l_1, whose roots :func:`_roots` finds on ``samples``
    Chebyshev-spaced points of that interval (the branches meet at its ends, which are samples).
    The pose is the rigid transform of a_i onto Q_i (Kabsch).

    Three quadrics in (l_1, l_2, l_3) have at most 8 common solutions (Bézout), and, when no
    solution is at infinity (the u_i not coplanar), exactly 8 complex ones counted with
    multiplicity: the real ones are even in number.

    Returns (poses (n, 6), lengths l (n, 3)), every real solution. The poses with all l_i > 0
    have the directions u_i (and the limbs) of x; l_i < 0 reverses leg i, and at l_i = 0 its
    platform point is on its base point (the Space's platform triangle is its base triangle:
    l = 0 always solves it).
    """
    legs = [int(i) for i in observed_legs]
    if model.actuator_kind != "leg_length" or model.dof != 6 or len(legs) != 3:
        raise ValueError("three_leg_modes: three legs of a leg_length robot with a rigid nacelle")
    a = model.nacelle.platform_points[legs]
    if np.linalg.norm(np.cross(a[1] - a[0], a[2] - a[0])) < 1e-9:
        raise ValueError(f"legs {legs}: their platform points do not make a triangle")
    P = model.base_points_B[legs] - model.bar_offsets_B[legs]
    u = model.legs(np.asarray(x, dtype=float)).u_F[legs]
    d2 = {(i, j): float(np.sum((a[i] - a[j]) ** 2)) for i, j in ((0, 1), (0, 2), (1, 2))}

    low, high = -np.inf, np.inf
    for j in (1, 2):  # |Π_j (P_1 − P_j + l_1 u_1)|² ≤ d_1j², Π_j = I − u_j u_jᵀ
        c = (P[0] - P[j]) - np.dot(P[0] - P[j], u[j]) * u[j]
        e = u[0] - np.dot(u[0], u[j]) * u[j]
        A, B, C = e @ e, c @ e, c @ c - d2[0, j]
        if A < 1e-12:
            raise ValueError(f"legs {legs[0]} and {legs[j]} are parallel")
        discriminant = B * B - A * C
        if discriminant < 0.0:
            return np.zeros((0, 6)), np.zeros((0, 3))
        low = max(low, (-B - np.sqrt(discriminant)) / A)
        high = min(high, (-B + np.sqrt(discriminant)) / A)
    if low >= high:
        return np.zeros((0, 6)), np.zeros((0, 3))

    def lengths(l1, signs):
        """(l1, l2, l3) on the branch ``signs`` of l2, l3 (arrays or floats)."""
        Q1 = P[0] + np.multiply.outer(l1, u[0])
        result = [np.asarray(l1, dtype=float)]
        for j, sign in zip((1, 2), signs, strict=True):
            w = Q1 - P[j]
            along = w @ u[j]
            across = w - np.multiply.outer(along, u[j])
            root = np.sqrt(np.maximum(d2[0, j] - np.sum(across**2, axis=-1), 0.0))
            result.append(along + sign * root)
        return result

    def residual(l1, signs):
        _, l2, l3 = lengths(l1, signs)
        gap = P[1] - P[2] + np.multiply.outer(l2, u[1]) - np.multiply.outer(l3, u[2])
        return np.sum(gap**2, axis=-1) - d2[1, 2]

    grid = 0.5 * (low + high) - 0.5 * (high - low) * np.cos(np.linspace(0.0, np.pi, samples))
    solutions: list[np.ndarray] = []
    for signs in ((1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)):
        for l1 in _roots(lambda s, signs=signs: residual(s, signs), grid, 1e-12 * d2[1, 2]):
            found = np.array([float(v) for v in lengths(l1, signs)])
            if all(np.max(np.abs(found - other)) > 1e-9 for other in solutions):
                solutions.append(found)
    poses = []
    for found in solutions:
        Q = P + found[:, None] * u
        rotation, _ = Rotation.align_vectors(Q - Q.mean(axis=0), a - a.mean(axis=0))
        R = rotation.as_matrix()
        poses.append(np.r_[Q.mean(axis=0) - R @ a.mean(axis=0), rpy_from_rotation_matrix(R)])
    return np.array(poses).reshape(-1, 6), np.array(solutions).reshape(-1, 3)
