"""Kinematics of the Gough-Stewart model against finite differences (thesis §2.2, §3.3, Tab. 4.1).

Every interaction matrix X with ṡ = X τ is checked against central differences of s along rigid
motions of the platform. The twist τ = [v; ω] (linear first, docs/conventions.md §Twists) is the
platform's at a reference point R, expressed in a frame F fixed in the base: F = B with R = E (the
platform origin), or F = C (the camera) with R = the camera's origin.

A rigid motion with twist τ at R, in F, moves the platform pose X_FE to

    R_FE(h) = exp([ω h]×) R_FE,   p_FE(h) = p_FR + exp([ω h]×)(p_FE − p_FR) + v h,

so that every platform point P moves as P(h) = p_FR + exp([ω h]×)(P − p_FR) + v h, whose
derivative at h = 0 is v + ω × (P − p_FR): the velocity field of τ. Central differences
(s(+h) − s(−h))/(2h) then converge to X τ with an O(h²) error (removed by one Richardson step).

All checks run at ≥ 50 random reachable poses around the robot file's goal (seeded), and
the limb-servo matrix also at the goal. The relative criterion is
‖analytic − FD‖ ≤ 1e-6 · max(‖FD‖, floor), per leg (or per limb) block.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from scipy.spatial.transform import Rotation

from drake_servo.features.limbs import limb_error, limb_servo_matrix, limb_velocity_matrix
from drake_servo.math.lines import (
    camera_line_from_image_line,
    cylinder_limbs,
    image_line_jacobian,
    plucker_normal,
)
from drake_servo.math.pose import coordinates_from_pose, pose_from_xyz_rpy
from drake_servo.robots.camera import PinholeCamera
from drake_servo.robots.description import (
    RobotFileError,
    load_robot_description,
    robot_file_path,
)
from drake_servo.robots.legs import rigid_nacelle_point_velocity_matrix
from drake_servo.robots.model import (
    ParallelRobotModel,
    SingularConfigurationError,
    UnreachablePoseError,
)
from drake_servo.systems.camera import analytic_image_limbs

ROBOT_FILE = robot_file_path("gough-stewart")
DESCRIPTION = load_robot_description("gough-stewart")


class GoughStewartView:
    """The generic model seen through the Gough-Stewart's own terms (poses as RigidTransforms,
    leg lengths, base and platform points), so that its formulas are checked as in Tab. 4.1."""

    def __init__(self, description):
        self.model = ParallelRobotModel(description)
        self.base_points_B = self.model.base_points_B
        self.platform_points_E = self.model.nacelle.platform_points
        self.leg_radius = self.model.leg_radius
        self.stroke = tuple(self.model.ranges[0])

    def legs(self, X_BE, X_FB=None):
        return self.model.legs(coordinates_from_pose(X_BE, 6), X_FB)

    def leg_lengths(self, X_BE):
        return self.model.joint_positions(coordinates_from_pose(X_BE, 6))

    def point_velocity_matrices(self, legs, p_FR):
        return self.model.point_velocity_matrices(legs, p_FR)

    def inverse_kinematic_matrix(self, legs, p_FR):
        G1 = self.model.actuated_joint_columns(legs, legs.length)
        return self.model.inverse_kinematic_matrix(
            legs, G1, self.point_velocity_matrices(legs, p_FR)
        )

    def direction_interaction_matrices(self, legs, p_FR):
        G1 = self.model.actuated_joint_columns(legs, legs.length)
        return self.model.direction_interaction_matrices(
            legs, G1, self.point_velocity_matrices(legs, p_FR)
        )

    def check_reachable(self, X_BE):
        self.model.check_reachable(coordinates_from_pose(X_BE, 6))

    def check_regular(self, X_BE):
        self.model.check_regular(coordinates_from_pose(X_BE, 6))

    def forward_kinematics(self, q, X_guess):
        x = self.model.forward_kinematics(q, coordinates_from_pose(X_guess, 6))
        return pose_from_xyz_rpy(x)


MODEL = GoughStewartView(DESCRIPTION)
CAMERA = PinholeCamera.from_description(DESCRIPTION.camera)
X_CB = CAMERA.X_CB
GOAL = pose_from_xyz_rpy(np.asarray(DESCRIPTION.goal, dtype=float))

POSE_COUNT = 50
SEED = 2007
TRANSLATION_SPREAD = 0.08  # m, about the goal
ANGLE_SPREAD = np.deg2rad(12.0)  # rad, about the goal
RELATIVE_TOLERANCE = 1e-6
FD_STEP = 1e-4  # s, for unit twists (1 m/s, 1 rad/s)

# Worst relative error seen per checked matrix (printed at the end with `pytest -s`).
WORST: dict[str, float] = {}


def _random_reachable_poses(count: int, seed: int) -> list[RigidTransform]:
    rng = np.random.default_rng(seed)
    goal = np.asarray(DESCRIPTION.goal, dtype=float)
    spread = np.array([TRANSLATION_SPREAD] * 3 + [ANGLE_SPREAD] * 3)
    poses: list[RigidTransform] = []
    for _ in range(50 * count):
        X = pose_from_xyz_rpy(goal + rng.uniform(-1.0, 1.0, 6) * spread)
        try:
            MODEL.check_reachable(X)
        except UnreachablePoseError:
            continue
        poses.append(X)
        if len(poses) == count:
            return poses
    raise AssertionError(f"only {len(poses)} reachable poses out of {50 * count} draws")


POSES = _random_reachable_poses(POSE_COUNT, SEED)


@pytest.fixture(scope="module", autouse=True)
def _report_worst_errors():
    yield
    if WORST:
        print("\nworst relative errors (analytic vs central differences):")
        for name, value in sorted(WORST.items()):
            print(f"  {name:<40s} {value:.3e}")


# Helpers ---------------------------------------------------------------------------------------
def _identity() -> RigidTransform:
    return RigidTransform()


def moved_pose(X_BE: RigidTransform, tau: np.ndarray, h: float, X_FB: RigidTransform, p_FR):
    """X_BE after the rigid motion of twist τ = [v; ω] at the point R (in F) for a time h."""
    X_FE = X_FB.multiply(X_BE)
    rotation = Rotation.from_rotvec(tau[3:] * h).as_matrix()
    R_FE = rotation @ X_FE.rotation().matrix()
    p_FE = p_FR + rotation @ (X_FE.translation() - p_FR) + tau[:3] * h
    # Re-orthonormalise the product of two rotation matrices (rounding only).
    u, _, vt = np.linalg.svd(R_FE)
    X_FE_h = RigidTransform(RotationMatrix(u @ vt), p_FE)
    return X_FB.inverse().multiply(X_FE_h)


def _central_difference(f, X_BE, X_FB, p_FR, h: float) -> np.ndarray:
    columns = []
    for k in range(6):
        tau = np.zeros(6)
        tau[k] = 1.0
        plus = np.asarray(f(moved_pose(X_BE, tau, h, X_FB, p_FR)))
        minus = np.asarray(f(moved_pose(X_BE, tau, -h, X_FB, p_FR)))
        columns.append((plus - minus) / (2.0 * h))
    return np.stack(columns, axis=-1)


def fd_jacobian(f, X_BE, X_FB, p_FR, h: float = FD_STEP) -> np.ndarray:
    """Central-difference matrix of s = f(X_BE) w.r.t. the twist at R in F: shape s.shape + (6,).

    One Richardson step, (4 D(h/2) − D(h))/3, removes the O(h²) term of the central
    differences D, so that the comparison measures the analytic matrix, not the step.
    """
    coarse = _central_difference(f, X_BE, X_FB, p_FR, h)
    fine = _central_difference(f, X_BE, X_FB, p_FR, 0.5 * h)
    return (4.0 * fine - coarse) / 3.0


def relative_error(analytic: np.ndarray, fd: np.ndarray, block_ndim: int, floor: float) -> float:
    """Largest ‖A − F‖/max(‖F‖, floor) over the blocks of the last ``block_ndim`` axes."""
    analytic = np.asarray(analytic, dtype=float)
    assert analytic.shape == fd.shape, (analytic.shape, fd.shape)
    block = analytic.shape[analytic.ndim - block_ndim :]
    a = analytic.reshape((-1, *block)).reshape(-1, int(np.prod(block)))
    b = fd.reshape(a.shape)
    num = np.linalg.norm(a - b, axis=-1)
    den = np.maximum(np.linalg.norm(b, axis=-1), floor)
    return float(np.max(num / den))


def check_all_poses(name: str, errors: list[float]) -> None:
    worst = max(errors)
    WORST[name] = max(WORST.get(name, 0.0), worst)
    k = int(np.argmax(errors))
    assert worst <= RELATIVE_TOLERANCE, (
        f"{name}: relative error {worst:.3e} > {RELATIVE_TOLERANCE:g} at pose #{k} "
        f"(xyz rpy = {_xyz_rpy(POSES[k] if k < len(POSES) else GOAL)})"
    )


def _xyz_rpy(X: RigidTransform) -> list[float]:
    return np.round(
        np.concatenate([X.translation(), RollPitchYaw(X.rotation()).vector()]), 6
    ).tolist()


def legs_B(X_BE):
    return MODEL.legs(X_BE)


def legs_C(X_BE):
    return MODEL.legs(X_BE, X_FB=X_CB)


def frames():
    """(name, X_FB, p_FR(X_BE), legs(X_BE)) for the two twist conventions checked."""
    return [
        ("B at E", _identity(), lambda X: X.translation(), legs_B),
        ("C at camera origin", X_CB, lambda X: np.zeros(3), legs_C),
    ]


def limbs_C(X_BE) -> np.ndarray:
    """True camera-frame limbs (legs, 2, 3): functions of the leg axis only (3.9)."""
    legs = legs_C(X_BE)
    return cylinder_limbs(legs.p_FA1, legs.u_F, MODEL.leg_radius)


def limb_matrices_C(X_BE) -> tuple[np.ndarray, ...]:
    """(legs, n_C, G12, M, L_C) in C for twists at the camera origin."""
    legs = legs_C(X_BE)
    origin = np.zeros(3)
    G12 = MODEL.point_velocity_matrices(legs, origin)
    M = MODEL.direction_interaction_matrices(legs, origin)
    n_C = limbs_C(X_BE)
    L_C = limb_velocity_matrix(
        n_C, legs.u_F[:, None, :], legs.p_FA2[:, None, :], G12[:, None], M[:, None]
    )
    return legs, n_C, G12, M, L_C


# 1. Geometric model ----------------------------------------------------------------------------
def test_random_poses_are_reachable_and_regular():
    assert len(POSES) >= 50
    for X in POSES:
        MODEL.check_reachable(X)
        MODEL.check_regular(X)
    MODEL.check_reachable(GOAL)
    MODEL.check_regular(GOAL)


def test_leg_lengths_are_distances_between_joint_centres():
    for X in POSES:
        q = MODEL.leg_lengths(X)
        assert q.shape == (6,)
        for i in range(6):
            p_BA2 = X.multiply(MODEL.platform_points_E[i])
            direct = np.linalg.norm(p_BA2 - MODEL.base_points_B[i])
            assert abs(q[i] - direct) < 1e-14
        # The same lengths in the camera frame (rigid change of frame).
        np.testing.assert_allclose(legs_C(X).length, q, rtol=0, atol=1e-13)


def test_leg_geometry_is_consistent():
    for X in POSES:
        for legs in (legs_B(X), legs_C(X)):
            np.testing.assert_allclose(np.linalg.norm(legs.u_F, axis=1), 1.0, atol=1e-14)
            np.testing.assert_allclose(
                legs.p_FA2 - legs.p_FA1, legs.length[:, None] * legs.u_F, atol=1e-14
            )


def _pose_distance(X: RigidTransform, Y: RigidTransform) -> tuple[float, float]:
    translation = np.linalg.norm(X.translation() - Y.translation())
    R = X.rotation().matrix().T @ Y.rotation().matrix()
    angle = np.linalg.norm(Rotation.from_matrix(R).as_rotvec())
    return float(translation), float(angle)


def test_forward_kinematics_recovers_the_pose_from_a_perturbed_guess():
    rng = np.random.default_rng(SEED + 1)
    worst = 0.0
    for X in POSES:
        q = MODEL.leg_lengths(X)
        delta = np.concatenate([rng.uniform(-0.02, 0.02, 3), rng.uniform(-0.05, 0.05, 3)])
        guess = moved_pose(X, delta, 1.0, _identity(), X.translation())
        assert max(_pose_distance(X, guess)) > 1e-3
        Y = MODEL.forward_kinematics(q, guess)
        error = max(_pose_distance(X, Y))
        worst = max(worst, error)
        assert error < 1e-9, f"pose error {error:.3e} at {_xyz_rpy(X)}"
        np.testing.assert_allclose(MODEL.leg_lengths(Y), q, atol=1e-11)
    WORST["forward kinematics pose error (m | rad)"] = worst


def test_forward_kinematics_rejects_lengths_no_pose_satisfies():
    # |A1_1 − A1_4| ≈ 0.584 m but |A2_1 − A2_4| ≈ 0.290 m: legs of 5 cm cannot close.
    p1, p4 = MODEL.base_points_B[0], MODEL.base_points_B[3]
    e1, e4 = MODEL.platform_points_E[0], MODEL.platform_points_E[3]
    assert np.linalg.norm(p1 - p4) - 0.1 > np.linalg.norm(e1 - e4)
    with pytest.raises((UnreachablePoseError, SingularConfigurationError)):
        MODEL.forward_kinematics(np.full(6, 0.05), GOAL)
    # Two neighbouring legs whose lengths differ by more than the joint spacing allows.
    q = np.full(6, 0.5)
    q[0], q[1] = 0.1, 0.64
    gap = np.linalg.norm(MODEL.base_points_B[0] - MODEL.base_points_B[1]) + np.linalg.norm(
        MODEL.platform_points_E[0] - MODEL.platform_points_E[1]
    )
    assert q[1] - q[0] > gap
    with pytest.raises((UnreachablePoseError, SingularConfigurationError)):
        MODEL.forward_kinematics(q, GOAL)


@pytest.mark.parametrize("length", [10.0, 0.30])
def test_forward_kinematics_rejects_lengths_outside_the_stroke(length):
    """Lengths outside the stroke [0.36, 0.64] m are impossible for the robot, even where a
    platform pose of the same geometry would have them (UnreachablePoseError's contract: "a pose
    that needs a leg length outside the stroke")."""
    low, high = MODEL.stroke
    assert not low <= length <= high
    with pytest.raises((UnreachablePoseError, SingularConfigurationError)):
        X = MODEL.forward_kinematics(np.full(6, length), GOAL)
        pytest.fail(
            f"forward_kinematics returned the pose {_xyz_rpy(X)} for legs of {length} m "
            f"outside the stroke {MODEL.stroke}"
        )


# 2. Inverse kinematic matrix D_inv ---------------------------------------------------------------
@pytest.mark.parametrize("frame", frames(), ids=lambda f: f[0])
def test_inverse_kinematic_matrix_against_finite_differences(frame):
    name, X_FB, reference, legs_of = frame
    errors = []
    for X in POSES:
        p_FR = reference(X)
        D = MODEL.inverse_kinematic_matrix(legs_of(X), p_FR)
        fd = fd_jacobian(MODEL.leg_lengths, X, X_FB, p_FR)
        errors.append(relative_error(D, fd, block_ndim=1, floor=1e-3))
    check_all_poses(f"D_inv ({name})", errors)


@pytest.mark.parametrize("frame", frames(), ids=lambda f: f[0])
def test_inverse_kinematic_matrix_closed_form(frame):
    """(2.38) / Tab. 4.1: row i = [u_iᵀ, ((A2i − R) × u_i)ᵀ]."""
    _, _, reference, legs_of = frame
    for X in POSES:
        legs, p_FR = legs_of(X), reference(X)
        D = MODEL.inverse_kinematic_matrix(legs, p_FR)
        rows = np.array(
            [
                np.concatenate([u, np.cross(a2 - p_FR, u)])
                for u, a2 in zip(legs.u_F, legs.p_FA2, strict=True)
            ]
        )
        np.testing.assert_allclose(D, rows, rtol=0, atol=1e-14)
        # (4.12): with A1i in place of A2i the rows are unchanged ((A2 − A1) ∥ u).
        rows_A1 = np.array(
            [
                np.concatenate([u, np.cross(a1 - p_FR, u)])
                for u, a1 in zip(legs.u_F, legs.p_FA1, strict=True)
            ]
        )
        np.testing.assert_allclose(D, rows_A1, rtol=0, atol=1e-13)


# 3. Direction interaction matrices M_i ---------------------------------------------------------
@pytest.mark.parametrize("frame", frames(), ids=lambda f: f[0])
def test_direction_interaction_matrices_against_finite_differences(frame):
    name, X_FB, reference, legs_of = frame
    errors = []
    for X in POSES:
        p_FR = reference(X)
        M = MODEL.direction_interaction_matrices(legs_of(X), p_FR)
        fd = fd_jacobian(lambda Y, legs_of=legs_of: legs_of(Y).u_F, X, X_FB, p_FR)
        errors.append(relative_error(M, fd, block_ndim=2, floor=1e-3))
    check_all_poses(f"M_i ({name})", errors)


@pytest.mark.parametrize("frame", frames(), ids=lambda f: f[0])
def test_direction_interaction_matrices_closed_form(frame):
    """Gough-Stewart M_i = (1/L_i)(I − u_i u_iᵀ)[I, −[A2i − R]×] ((3.41) with Tab. 4.1)."""
    _, _, reference, legs_of = frame
    for X in POSES:
        legs, p_FR = legs_of(X), reference(X)
        M = MODEL.direction_interaction_matrices(legs, p_FR)
        for i in range(6):
            u, a2 = legs.u_F[i], legs.p_FA2[i]
            r = a2 - p_FR
            skew_r = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
            expected = (np.eye(3) - np.outer(u, u)) @ np.hstack([np.eye(3), -skew_r])
            np.testing.assert_allclose(M[i], expected / legs.length[i], rtol=0, atol=1e-12)


@pytest.mark.parametrize("frame", frames(), ids=lambda f: f[0])
def test_point_velocity_matrices_against_finite_differences(frame):
    """G^1_2i (Tab. 4.1): Ȧ2i = G^1_2i τ."""
    name, X_FB, reference, legs_of = frame
    errors = []
    for X in POSES[:10]:
        p_FR = reference(X)
        G12 = MODEL.point_velocity_matrices(legs_of(X), p_FR)
        fd = fd_jacobian(lambda Y, legs_of=legs_of: legs_of(Y).p_FA2, X, X_FB, p_FR)
        errors.append(relative_error(G12, fd, block_ndim=2, floor=1e-3))
    check_all_poses(f"G12 ({name})", errors)


# 4. Camera-frame limbs ---------------------------------------------------------------------------
def test_limbs_follow_the_sign_convention():
    """docs/conventions.md §Limb signs: A·nʲ = −R for every axis point A, n¹ × n² anti-parallel
    to u."""
    for X in POSES:
        legs = legs_C(X)
        n = limbs_C(X)
        assert n.shape == (6, 2, 3)
        np.testing.assert_allclose(np.linalg.norm(n, axis=-1), 1.0, atol=1e-14)
        for A in (legs.p_FA1, legs.p_FA2):
            np.testing.assert_allclose(
                np.einsum("lk,ljk->lj", A, n), -MODEL.leg_radius, rtol=0, atol=1e-13
            )
        np.testing.assert_allclose(np.einsum("lk,ljk->lj", legs.u_F, n), 0.0, atol=1e-14)
        c = np.cross(n[:, 0], n[:, 1])
        c /= np.linalg.norm(c, axis=-1, keepdims=True)
        np.testing.assert_allclose(c, -legs.u_F, atol=1e-12)


def test_camera_limb_velocity_matrix_against_finite_differences():
    """ᶜṅᵢʲ = (R₁ᵢʲ G^1_2i + R₂ᵢʲ Mᵢ) τ (3.51–3.52), twist at the camera origin in C."""
    errors = []
    for X in POSES:
        _, _, _, _, L_C = limb_matrices_C(X)
        assert L_C.shape == (6, 2, 3, 6)
        fd = fd_jacobian(limbs_C, X, X_CB, np.zeros(3))
        errors.append(relative_error(L_C, fd, block_ndim=2, floor=1e-3))
    check_all_poses("L_C (3.51-3.52)", errors)


def test_camera_limb_velocity_matrix_with_the_fixed_base_point():
    """(3.45)–(3.47) hold for any point of the axis with its own velocity: A1i lies on the axis
    and is fixed in C (Ȧ1i = 0, (4.4)), so (A1i, G = 0) must give the same ᶜLᵢʲ as (A2i, G^1_2i).
    (A2i and A1i give the same denominator Aᵀ(u × n) = nᵀ(A × u) since A2 − A1 ∥ u.)"""
    for X in POSES:
        legs, n_C, G12, M, L_C = limb_matrices_C(X)
        L_A1 = limb_velocity_matrix(
            n_C,
            legs.u_F[:, None, :],
            legs.p_FA1[:, None, :],
            np.zeros_like(G12)[:, None],
            M[:, None],
        )
        scale = np.linalg.norm(L_C, axis=(-2, -1))
        assert np.max(np.linalg.norm(L_A1 - L_C, axis=(-2, -1)) / scale) < 1e-9


# 5. Image limbs ----------------------------------------------------------------------------------
def image_limbs(X_BE) -> np.ndarray:
    return analytic_image_limbs(MODEL, CAMERA, X_BE)


def test_analytic_image_limbs_are_the_projected_camera_limbs():
    for X in POSES:
        n_im = image_limbs(X)
        assert n_im.shape == (6, 2, 3)
        np.testing.assert_allclose(np.linalg.norm(n_im, axis=-1), 1.0, atol=1e-14)
        # (3.7): n_C ∝ Kᵀ n_im, same orientation.
        n_C = limbs_C(X)
        np.testing.assert_allclose(camera_line_from_image_line(n_im, CAMERA.K), n_C, atol=1e-12)
        # Each projected axis point p̃ = K A / Z (pixels) is on the inner side of both
        # outgoing limbs: ⁱᵐnᵀ p̃ = ᶜnᵀ A ‖Kᵀ ⁱᵐn‖ / Z = −R ‖Kᵀ ⁱᵐn‖ / Z (3.7, 3.9).
        legs = legs_C(X)
        scale = np.linalg.norm(n_im @ CAMERA.K, axis=-1)
        for A in (legs.p_FA1, legs.p_FA2):
            pixel = (A @ CAMERA.K.T) / A[:, 2:3]
            d = np.einsum("lk,ljk->lj", pixel, n_im)
            expected = -MODEL.leg_radius * scale / A[:, 2:3]
            np.testing.assert_allclose(d, expected, rtol=1e-9, atol=0)


def test_image_limb_interaction_matrix_against_finite_differences():
    """ⁱᵐṅ = ⁱᵐJ_c ᶜL τ (3.62, 3.69)."""
    errors = []
    for X in POSES:
        n_im = image_limbs(X)
        _, _, _, _, L_C = limb_matrices_C(X)
        L_im = image_line_jacobian(n_im, CAMERA.K) @ L_C
        fd = fd_jacobian(image_limbs, X, X_CB, np.zeros(3))
        errors.append(relative_error(L_im, fd, block_ndim=2, floor=1e-6))
    check_all_poses("L_im (3.62, 3.69)", errors)


# 6. Stacked limb-servo matrix N -------------------------------------------------------------------
def _servo_matrix_error(X: RigidTransform, n_im_star: np.ndarray) -> float:
    legs, _, G12, M, _ = limb_matrices_C(X)
    n_im = image_limbs(X)
    N = limb_servo_matrix(n_im, n_im_star, CAMERA.limb_features, legs.u_F, legs.p_FA2, G12, M)
    assert N.shape == (36, 6)

    def error(Y):
        return limb_error(image_limbs(Y), n_im_star).reshape(-1)

    assert error(X).shape == (36,)
    fd = fd_jacobian(error, X, X_CB, np.zeros(3))
    # Rows in the order leg, limb, component: compare per limb (3×6 blocks).
    return relative_error(N.reshape(12, 3, 6), fd.reshape(12, 3, 6), block_ndim=2, floor=1e-6)


def test_limb_servo_matrix_against_finite_differences():
    """ė = N τ, N = −[ⁱᵐn*]× ⁱᵐL (3.72), e = ⁱᵐn × ⁱᵐn* (3.55), at random poses."""
    n_im_star = image_limbs(GOAL)
    errors = [_servo_matrix_error(X, n_im_star) for X in POSES]
    check_all_poses("N (3.72), random poses", errors)


def test_limb_servo_matrix_at_the_goal():
    n_im_star = image_limbs(GOAL)
    assert np.max(np.abs(limb_error(n_im_star, n_im_star))) == 0.0
    error = _servo_matrix_error(GOAL, n_im_star)
    WORST["N (3.72), at the goal"] = error
    assert error <= RELATIVE_TOLERANCE, f"N at the goal: relative error {error:.3e}"
    # The goal is observable: N has full column rank there (the limb servo can converge).
    legs, _, G12, M, _ = limb_matrices_C(GOAL)
    N = limb_servo_matrix(n_im_star, n_im_star, CAMERA.limb_features, legs.u_F, legs.p_FA2, G12, M)
    s = np.linalg.svd(N, compute_uv=False)
    assert s[-1] > 1e-6 * s[0]


def test_limb_servo_matrix_does_not_depend_on_the_camera_normal_route():
    """limb_servo_matrix recovers ᶜn from ⁱᵐn by (3.7); the result must equal −[ⁱᵐn*]× J ᶜL."""
    n_im_star = image_limbs(GOAL)
    for X in POSES[:10]:
        legs, _, G12, M, L_C = limb_matrices_C(X)
        n_im = image_limbs(X)
        N = limb_servo_matrix(n_im, n_im_star, CAMERA.limb_features, legs.u_F, legs.p_FA2, G12, M)
        L_im = image_line_jacobian(n_im, CAMERA.K) @ L_C
        ref = np.empty((6, 2, 3, 6))
        for i in range(6):
            for j in range(2):
                ref[i, j] = -np.cross(n_im_star[i, j][:, None], L_im[i, j], axis=0)
        np.testing.assert_allclose(N, ref.reshape(36, 6), rtol=1e-10, atol=1e-12 * np.abs(N).max())


# 7. Degenerate input -----------------------------------------------------------------------------
ROBOT_TEXT = ROBOT_FILE.read_text()
BASE_POINT_1 = "base_point_B: [0.289778, -0.077646, 0.0]"
BASE_POINT_2 = "base_point_B: [0.289778, 0.077646, 0.0]"
LAST_LEG = (
    "  - base_point_B: [-0.077646, -0.289778, 0.0]\n"
    "    platform_point: [0.038823, -0.144889, 0.0]\n"
    "    actuator: {kind: leg_length, range: [0.36, 0.64]}\n"
)
FIRST_ACTUATOR = "actuator: {kind: leg_length, range: [0.36, 0.64]}"

CORRUPTIONS = {
    # name: (old, new, words the message must contain besides the path); the first occurrence
    # of ``old`` is replaced.
    "misspelt key": ("platform_point: [0.106066", "platform_pont: [0.106066", ["platform_pont"]),
    "misspelt top-level key": ("\ngoal:", "\ngaol:", ["gaol"]),
    "string radius": ("leg_radius: 0.015", "leg_radius: thick", ["leg_radius"]),
    "five legs": (LAST_LEG, "", ["legs", "5 actuators", "6-DOF"]),
    "coincident base points": (BASE_POINT_2, BASE_POINT_1, ["base_point_B", "legs 1 and 2"]),
    "zero radius": ("leg_radius: 0.015", "leg_radius: 0.0", ["leg_radius"]),
    "reversed stroke": (
        FIRST_ACTUATOR,
        "actuator: {kind: leg_length, range: [0.6, 0.4]}",
        ["legs[0].actuator.range"],
    ),
    "unknown actuator": (
        FIRST_ACTUATOR,
        "actuator: {kind: hydraulic, range: [0.36, 0.64]}",
        ["legs[0].actuator.kind", "hydraulic"],
    ),
    "unknown nacelle": ("nacelle: {kind: rigid}", "nacelle: {kind: wobbly}", ["nacelle.kind"]),
    "non-finite goal": ("goal: [0.0, 0.0, 0.45", "goal: [.nan, 0.0, 0.45", ["goal", "finite"]),
    "short goal": ("goal: [0.0, 0.0, 0.45, 0.0, 0.0, 0.0]", "goal: [0.0, 0.0, 0.45]", ["goal"]),
    "look_at at the optical centre": (
        "look_at_B: [0.0, 0.0, 0.22]",
        "look_at_B: [0.4532, -0.7849, 0.6426]",
        ["look_at_B"],
    ),
}


def test_shipped_robot_file_loads():
    d = load_robot_description(ROBOT_FILE)
    assert d.name == "gough-stewart"
    assert len(d.legs) == 6


@pytest.mark.parametrize("case", sorted(CORRUPTIONS))
def test_corrupt_robot_file_names_the_file_and_the_field(case, tmp_path: Path):
    old, new, words = CORRUPTIONS[case]
    assert old in ROBOT_TEXT, f"{case}: the shipped file changed; update the test"
    path = tmp_path / "corrupt-robot.yaml"
    path.write_text(ROBOT_TEXT.replace(old, new, 1))
    with pytest.raises(RobotFileError) as info:
        load_robot_description(path)
    message = str(info.value)
    assert str(path) in message, message
    for word in words:
        assert word in message, f"{case}: {word!r} not in {message!r}"


def test_cylinder_limbs_reject_an_optical_centre_inside_the_cylinder():
    radius = MODEL.leg_radius
    A = np.array([0.5 * radius, 0.0, 1.0])
    u = np.array([0.0, 0.0, 1.0])
    with pytest.raises(ValueError):
        cylinder_limbs(A, u, radius)
    # The same in a stack with healthy legs.
    legs = legs_C(GOAL)
    p = legs.p_FA1.copy()
    normal = np.cross(legs.u_F[2], [1.0, 0.0, 0.0])
    p[2] = 0.5 * radius * normal / np.linalg.norm(normal)  # axis 3 at R/2 from the centre
    with pytest.raises(ValueError):
        cylinder_limbs(p, legs.u_F, radius)


def test_plucker_normal_rejects_a_line_through_the_optical_centre():
    u = np.array([1.0, 2.0, 3.0]) / np.sqrt(14.0)
    with pytest.raises(ValueError):
        plucker_normal(0.4 * u, u)
    with pytest.raises(ValueError):
        plucker_normal(np.zeros(3), u)


# 8. Stacked and batched shapes -----------------------------------------------------------------
@pytest.mark.parametrize("frame", frames(), ids=lambda f: f[0])
def test_stacked_shapes_and_per_leg_agreement(frame):
    _, _, reference, legs_of = frame
    X = POSES[0]
    legs, p_FR = legs_of(X), reference(X)
    G12 = MODEL.point_velocity_matrices(legs, p_FR)
    D = MODEL.inverse_kinematic_matrix(legs, p_FR)
    M = MODEL.direction_interaction_matrices(legs, p_FR)
    assert G12.shape == (6, 3, 6)
    assert D.shape == (6, 6)
    assert M.shape == (6, 3, 6)
    for i in range(6):
        np.testing.assert_allclose(
            rigid_nacelle_point_velocity_matrix(legs.p_FA2[i], p_FR), G12[i], atol=0
        )
