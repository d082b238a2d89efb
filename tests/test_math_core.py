"""Property-based tests of the scalar-generic math core (drake_servo.math).

Equation numbers refer to the thesis (docs/conventions.md §The thesis). Conventions
(docs/conventions.md): twists are [v; ω]; image lines are unit normals of interpretation planes;
limbs follow (3.9) with A·n = −R, so n¹ × n² is anti-parallel to u.

Derivatives are checked against central finite differences (step 1e-6); AutoDiffXd paths are
checked against the float path (values) and against finite differences of the float path
(gradients), as ``Linearize`` requires (docs/conventions.md §Scalar types).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
from hypothesis import example, given, settings
from hypothesis import strategies as st
from pydrake.autodiffutils import AutoDiffXd, InitializeAutoDiff
from pydrake.math import RollPitchYaw

from drake_servo.math.lines import (
    camera_line_from_image_line,
    cylinder_limbs,
    direction_from_limbs,
    image_line_from_camera_line,
    image_line_jacobian,
    intrinsic_matrix_inverse,
    plucker_normal,
)
from drake_servo.math.points import intrinsic_matrix, point_interaction_matrix, project_point
from drake_servo.math.pose import (
    angular_velocity_from_rpy_rate_matrix,
    pose_error,
    pose_from_xyz_rpy,
    rpy_rate_from_angular_velocity,
    xyz_rpy_from_pose,
)
from drake_servo.math.rotation import (
    angular_interaction_matrix,
    angular_interaction_matrix_inverse,
    rotation_from_theta_u,
    skew,
    theta_u_from_rotation,
    vee,
)
from drake_servo.math.scalar import (
    condition_number,
    cross,
    dot,
    inv,
    is_float_array,
    left_pseudo_inverse,
    norm,
    normalized,
    outer,
    singular_values,
    smallest_value,
    value_of,
    values_of,
)
from drake_servo.math.twist import pose_increment, twist_rotation_matrix, twist_shift_matrix

# ---------------------------------------------------------------------------------------------
# Settings, strategies and helpers
# ---------------------------------------------------------------------------------------------

SETTINGS = settings(max_examples=40, deadline=None, derandomize=True)
FEW = settings(max_examples=15, deadline=None, derandomize=True)

H = 1e-6  # finite-difference step
FD_RTOL = 1e-6  # relative tolerance of finite-difference checks
PI = math.pi


def reals(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


def vectors(bound: float = 2.0) -> st.SearchStrategy[np.ndarray]:
    return st.tuples(reals(-bound, bound), reals(-bound, bound), reals(-bound, bound)).map(
        lambda t: np.array(t, dtype=float)
    )


unit_vectors = (
    vectors(1.0).filter(lambda v: np.linalg.norm(v) > 0.1).map(lambda v: v / np.linalg.norm(v))
)

# Rotation angles in [0, π): exactly 0, tiny (Taylor branch), generic, and close to π.
angles = st.one_of(
    st.just(0.0),
    st.sampled_from([1e-12, 1e-9, 1e-7, PI - 1e-4, PI - 1e-6]),
    reals(1e-12, 1e-6),
    reals(1e-3, PI - 1e-3),
    reals(PI - 1e-3, PI - 1e-7),
)
rotation_vectors = st.builds(lambda u, a: a * u, unit_vectors, angles)


def _quaternion_rotation(q: tuple[float, float, float, float]) -> np.ndarray:
    w, x, y, z = np.array(q) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


random_rotations = (
    st.tuples(reals(-1, 1), reals(-1, 1), reals(-1, 1), reals(-1, 1))
    .filter(lambda q: np.linalg.norm(q) > 0.1)
    .map(_quaternion_rotation)
)
# Rotations by π − ε, ε ∈ [0, 1e-3] (the θ ≈ π branch of the log map), including exactly π.
near_pi_rotations = st.builds(
    lambda u, eps: rotation_from_theta_u((PI - eps) * u),
    unit_vectors,
    st.one_of(st.just(0.0), reals(0.0, 1e-3)),
)


@st.composite
def cylinders(draw, margin: float = 0.05):
    """(A, u, R): a cylinder axis through A with unit direction u, whose distance to the
    optical centre exceeds the radius R by at least ``margin``."""
    u = draw(unit_vectors)
    r = draw(unit_vectors.filter(lambda r: np.linalg.norm(r - (r @ u) * u) > 0.2))
    q = r - (r @ u) * u
    q /= np.linalg.norm(q)
    radius = draw(reals(0.005, 0.2))
    distance = draw(reals(radius + margin, 3.0))
    s = draw(reals(-2.0, 2.0))
    return distance * q + s * u, u, radius


@st.composite
def intrinsics(draw):
    """An intrinsic matrix K (2.4): positive focal lengths, small skew."""
    return intrinsic_matrix(
        draw(reals(200.0, 2000.0)),
        draw(reals(200.0, 2000.0)),
        draw(reals(0.0, 1200.0)),
        draw(reals(0.0, 1000.0)),
        draw(reals(-5.0, 5.0)),
    )


def assert_close(actual, expected, atol: float, msg: str = "") -> None:
    actual, expected = np.asarray(actual, dtype=float), np.asarray(expected, dtype=float)
    assert actual.shape == expected.shape, (actual.shape, expected.shape)
    err = float(np.max(np.abs(actual - expected))) if actual.size else 0.0
    assert err <= atol, f"{msg} max error {err:.3g} > {atol:.3g}\n{actual}\n!=\n{expected}"


def assert_derivative_close(analytic, fd, scale: float = 1.0, rtol: float = FD_RTOL) -> None:
    """‖analytic − fd‖ ≤ rtol · max(‖fd‖, scale)."""
    analytic, fd = np.asarray(analytic, dtype=float), np.asarray(fd, dtype=float)
    assert analytic.shape == fd.shape, (analytic.shape, fd.shape)
    err = np.linalg.norm(analytic - fd)
    tol = rtol * max(np.linalg.norm(fd), scale)
    assert err <= tol, f"derivative error {err:.3g} > {tol:.3g}\n{analytic}\n!=\n{fd}"


def central_difference(f, h: float = H):
    """(f(h) − f(−h)) / 2h for a function of a scalar t."""
    return (np.asarray(f(h), dtype=float) - np.asarray(f(-h), dtype=float)) / (2.0 * h)


def flat(out) -> np.ndarray:
    """Concatenate the flattened arrays of ``out`` (an array or a tuple of arrays)."""
    if isinstance(out, tuple):
        return np.concatenate([np.asarray(o).reshape(-1) for o in out])
    return np.asarray(out).reshape(-1)


def fd_jacobian(f, x: np.ndarray, h=H) -> np.ndarray:
    """Central finite-difference Jacobian of the flattened float output of f at x; ``h`` is a
    step or one step per coordinate."""
    steps = np.broadcast_to(np.asarray(h, dtype=float), x.shape)
    columns = []
    for i in range(x.size):
        e = np.zeros_like(x)
        e[i] = steps[i]
        columns.append(
            (flat(f(x + e)).astype(float) - flat(f(x - e)).astype(float)) / (2 * steps[i])
        )
    return np.stack(columns, axis=-1)


def autodiff_value_and_jacobian(f, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Evaluate f on AutoDiffXd seeded with the identity at x: (values, Jacobian)."""
    x_ad = InitializeAutoDiff(x).flatten()
    assert x_ad.dtype == object
    out = flat(f(x_ad))
    values = np.array([value_of(y) for y in out])
    jac = np.zeros((out.size, x.size))
    for k, y in enumerate(out):
        if isinstance(y, AutoDiffXd):
            d = y.derivatives()
            jac[k, : d.size] = d
    return values, jac


def check_autodiff(
    f, x: np.ndarray, atol_value: float = 1e-12, scale: float = 1.0, h=H
) -> np.ndarray:
    """AutoDiffXd path of f: values equal the float path, gradients are finite and equal
    finite differences of the float path. Returns the AutoDiff Jacobian."""
    values, jac = autodiff_value_and_jacobian(f, x)
    assert np.all(np.isfinite(jac)), f"non-finite derivatives:\n{jac}"
    assert_close(values, flat(f(x)), atol_value, "AutoDiff value vs float path:")
    assert_derivative_close(jac, fd_jacobian(f, x, h), scale=scale)
    return jac


def theta_of(R: np.ndarray) -> float:
    return float(np.arccos(np.clip(0.5 * (np.trace(R) - 1.0), -1.0, 1.0)))


def sinc(x: float) -> float:
    return 1.0 if x == 0.0 else math.sin(x) / x


# ---------------------------------------------------------------------------------------------
# 1. Identities — rotation.py
# ---------------------------------------------------------------------------------------------


@SETTINGS
@given(vectors(), vectors())
def test_skew_times_vector_is_cross_product(v, w):
    """[v]× w = v × w, and [v]× is antisymmetric."""
    S = skew(v)
    assert_close(S @ w, np.cross(v, w), 1e-14)
    assert_close(S, -S.T, 0.0)


@SETTINGS
@given(vectors(), st.lists(st.lists(reals(-2, 2), min_size=3, max_size=3), min_size=3, max_size=3))
def test_vee_inverts_skew_and_takes_the_skew_part(v, M):
    """vee([v]×) = v; vee(M) = vee((M − Mᵀ)/2)."""
    M = np.array(M)
    assert_close(vee(skew(v)), v, 0.0)
    assert_close(vee(M), vee(0.5 * (M - M.T)), 1e-15)
    assert_close(skew(vee(0.5 * (M - M.T))), 0.5 * (M - M.T), 1e-15)


@SETTINGS
@given(st.one_of(rotation_vectors, vectors(10.0)))
@example(np.zeros(3))
def test_rotation_from_theta_u_is_a_rotation(w):
    """Rodrigues (4.2): R is orthonormal with det 1, and Rw = w (w is the axis)."""
    R = rotation_from_theta_u(w)
    assert_close(R.T @ R, np.eye(3), 1e-14)
    assert abs(np.linalg.det(R) - 1.0) < 1e-14
    assert_close(R @ w, w, 1e-13 * max(1.0, np.linalg.norm(w)))


@SETTINGS
@given(st.one_of(rotation_vectors, vectors(4.0)))
@example(np.zeros(3))
@example(np.array([1e-9, 0.0, 0.0]))
@example(np.array([0.0, PI - 1e-4, 0.0]))
def test_rotation_from_theta_u_matches_matrix_exponential(w):
    """R = exp([θu]×)."""
    assert_close(rotation_from_theta_u(w), scipy.linalg.expm(skew(w)), 1e-13)


@SETTINGS
@given(rotation_vectors)
@example(np.zeros(3))
@example(np.array([1e-9, -2e-9, 0.5e-9]))
@example(np.array([0.0, 0.0, PI - 1e-4]))
@example((PI - 1e-4) * np.array([0.6, -0.8, 0.0]))
@example((PI - 1e-7) * np.array([1.0, 1.0, 1.0]) / math.sqrt(3.0))
def test_log_of_exp_is_identity_below_pi(w):
    """θu(exp([w]×)) = w for ‖w‖ < π (log map inverts Rodrigues)."""
    assert_close(theta_u_from_rotation(rotation_from_theta_u(w)), w, 1e-12)


@SETTINGS
@given(st.one_of(random_rotations, near_pi_rotations))
@example(np.eye(3))
@example(rotation_from_theta_u(np.array([0.0, PI, 0.0])))
@example(rotation_from_theta_u(PI * np.array([1.0, 2.0, -2.0]) / 3.0))
def test_exp_of_log_is_identity(R):
    """exp([θu(R)]×) = R, with θ ∈ [0, π]; near π the axis comes from the symmetric part."""
    w = theta_u_from_rotation(R)
    assert np.linalg.norm(w) <= PI + 1e-12
    assert abs(np.linalg.norm(w) - theta_of(R)) < 1e-7
    assert_close(rotation_from_theta_u(w), R, 1e-12)


@SETTINGS
@given(st.builds(lambda u, a: a * u, unit_vectors, st.one_of(reals(0.0, 1e-6), reals(1e-2, 3.1))))
@example(np.zeros(3))
def test_angular_interaction_matrix_times_its_inverse_is_identity(w):
    """L_w (2.8) · L_w⁻¹ (2.12) = I, and L_w θu = θu (L_w = I at the goal)."""
    L = angular_interaction_matrix(w)
    Linv = angular_interaction_matrix_inverse(w)
    assert_close(L @ Linv, np.eye(3), 1e-12)
    assert_close(Linv @ L, np.eye(3), 1e-12)
    assert_close(L @ w, w, 1e-13)
    assert_close(Linv @ w, w, 1e-13)


@SETTINGS
@given(unit_vectors, reals(1e-2, PI - 1e-2))
def test_angular_interaction_matrix_matches_printed_formula(u, theta):
    """(2.8): L_w = I − θ/2 [u]× + (1 − sinc θ / sinc²(θ/2)) [u]²×."""
    U = skew(u)
    expected = np.eye(3) - 0.5 * theta * U + (1.0 - sinc(theta) / sinc(0.5 * theta) ** 2) * U @ U
    assert_close(angular_interaction_matrix(theta * u), expected, 1e-12)


@SETTINGS
@given(unit_vectors, reals(1e-2, PI - 1e-2))
def test_angular_interaction_matrix_inverse_matches_printed_formula(u, theta):
    """(2.12): L_w⁻¹ = I + θ/2 sinc²(θ/2) [u]× + (1 − sinc θ) [u]²×."""
    U = skew(u)
    expected = np.eye(3) + 0.5 * theta * sinc(0.5 * theta) ** 2 * U + (1.0 - sinc(theta)) * U @ U
    assert_close(angular_interaction_matrix_inverse(theta * u), expected, 1e-12)


# Catastrophic cancellation in 1 − cos θ just above the Taylor threshold θ² = 1e-10.
_SMALL_ANGLES_ABOVE_THRESHOLD = [1.2e-5, 3e-5, 1e-4, 1e-3]


def _reference_angular_interaction_matrix(w: np.ndarray) -> np.ndarray:
    """L_w with the cancellation-free 1 − sincθ/sinc²(θ/2) = 1 − (θ/2)cot(θ/2)."""
    theta = np.linalg.norm(w)
    half = 0.5 * theta
    x2 = half * half  # Taylor series of 1 − x cot x: x²/3 + x⁴/45 + 2x⁶/945 + ...
    one_minus_x_cot_x = x2 / 3 + x2 * x2 / 45 + 2 * x2**3 / 945 + x2**4 / 4725
    W = skew(w)
    return np.eye(3) - 0.5 * W + (one_minus_x_cot_x / theta**2) * W @ W


@pytest.mark.parametrize("theta", _SMALL_ANGLES_ABOVE_THRESHOLD)
def test_angular_interaction_matrix_is_accurate_just_above_taylor_threshold(theta):
    """L_w (2.8) to 1e-12 at small θ, against the Taylor series of 1 − (θ/2)cot(θ/2)."""
    w = theta * np.array([0.6, 0.0, 0.8])
    assert_close(angular_interaction_matrix(w), _reference_angular_interaction_matrix(w), 1e-12)


@pytest.mark.parametrize("theta", [1.2e-5, 2e-5])
@pytest.mark.parametrize("function", ["angular_interaction_matrix_inverse", "pose_increment"])
def test_first_order_coefficient_is_accurate_just_above_taylor_threshold(function, theta):
    """L_w⁻¹ (2.12) and δp of (4.2): the [φ]× coefficient (1 − cos θ)/θ² to 1e-14 relative."""
    w = theta * np.array([0.6, 0.0, 0.8])
    W = skew(w)
    b = 0.5 * sinc(0.5 * theta) ** 2  # (1 − cos θ)/θ², cancellation-free
    c = 1.0 / 6.0 - theta**2 / 120.0 + theta**4 / 5040.0  # (θ − sin θ)/θ³
    J = np.eye(3) + b * W + c * W @ W
    if function == "pose_increment":
        v = np.array([0.3, -0.5, 0.8])
        _, dp = pose_increment(v, w, 1.0)
        assert_close(dp / np.linalg.norm(v), J @ v / np.linalg.norm(v), 1e-14)
    else:
        assert_close(angular_interaction_matrix_inverse(w), J, 1e-14)


# ---------------------------------------------------------------------------------------------
# 2. Derivatives against finite differences
# ---------------------------------------------------------------------------------------------

# Away from θ = π, where θu jumps.
moderate_rotation_vectors = st.builds(
    lambda u, a: a * u, unit_vectors, st.one_of(st.just(0.0), reals(1e-3, 3.0))
)
angular_velocities = st.builds(lambda u, s: s * u, unit_vectors, reals(0.1, 2.0))


@SETTINGS
@given(moderate_rotation_vectors, angular_velocities)
def test_theta_u_rate_is_L_w_times_space_angular_velocity(w0, omega):
    """(2.7–2.8): for Ṙ = [ω]× R (ω in the parent frame), d(θu)/dt = L_w ω."""
    R0 = rotation_from_theta_u(w0)
    fd = central_difference(lambda t: theta_u_from_rotation(rotation_from_theta_u(omega * t) @ R0))
    expected = angular_interaction_matrix(theta_u_from_rotation(R0)) @ omega
    assert_derivative_close(expected, fd, scale=np.linalg.norm(omega))


@SETTINGS
@given(moderate_rotation_vectors, angular_velocities)
def test_theta_u_rate_for_body_angular_velocity(w0, omega_body):
    """For Ṙ = R [ω_b]× the space angular velocity is R ω_b: d(θu)/dt = L_w R ω_b."""
    R0 = rotation_from_theta_u(w0)
    fd = central_difference(
        lambda t: theta_u_from_rotation(R0 @ rotation_from_theta_u(omega_body * t))
    )
    expected = angular_interaction_matrix(w0) @ (R0 @ omega_body)
    assert_derivative_close(expected, fd, scale=np.linalg.norm(omega_body))


@SETTINGS
@given(moderate_rotation_vectors, vectors(1.0))
def test_L_w_inverse_maps_theta_u_rate_to_angular_velocity(w0, wdot):
    """(2.12): for θu(t) = w0 + t ẇ, ω = vee(Ṙ Rᵀ) = L_w⁻¹ ẇ."""
    R0 = rotation_from_theta_u(w0)
    Rdot = central_difference(lambda t: rotation_from_theta_u(w0 + t * wdot))
    omega = vee(Rdot @ R0.T)
    assert_derivative_close(angular_interaction_matrix_inverse(w0) @ wdot, omega, scale=1.0)


@SETTINGS
@given(vectors(1.0), vectors(2.0), vectors(1.0), random_rotations)
def test_twist_shift_matrix_gives_velocity_of_another_body_point(v_P, omega, p_PQ, R0):
    """(2.34): a body moving with twist τ_P = [v_P; ω] at P moves its point Q with
    v_Q = v_P + ω × p_PQ, i.e. τ_Q = T(p_PQ) τ_P (all in one frame)."""
    P0 = np.array([0.1, -0.2, 0.3])
    q_body = R0.T @ p_PQ  # Q in body coordinates, so that p_PQ(0) = p_PQ

    def p_Q(t):
        return P0 + v_P * t + rotation_from_theta_u(omega * t) @ R0 @ q_body

    tau_Q = twist_shift_matrix(p_PQ) @ np.concatenate([v_P, omega])
    assert_derivative_close(tau_Q[:3], central_difference(p_Q), scale=1.0)
    assert_close(tau_Q[3:], omega, 0.0)
    # Shifting back undoes the shift.
    assert_close(twist_shift_matrix(-p_PQ) @ twist_shift_matrix(p_PQ), np.eye(6), 1e-15)


@SETTINGS
@given(random_rotations, vectors(1.0), vectors(2.0), random_rotations)
def test_twist_rotation_matrix_reexpresses_a_twist(R_AB, v_B, omega_B, R_BE0):
    """τ_A = diag(R_AB, R_AB) τ_B: a point velocity and an angular velocity measured with
    frame B's axes, re-expressed in frame A (A, B fixed to each other)."""
    p_AB = np.array([0.5, 0.1, -0.3])
    p_B0 = np.array([0.2, 0.4, 1.0])
    tau_A = twist_rotation_matrix(R_AB) @ np.concatenate([v_B, omega_B])
    v_A = central_difference(lambda t: p_AB + R_AB @ (p_B0 + t * v_B))
    Rdot_AE = central_difference(lambda t: R_AB @ rotation_from_theta_u(omega_B * t) @ R_BE0)
    omega_A = vee(Rdot_AE @ (R_AB @ R_BE0).T)
    assert_derivative_close(tau_A[:3], v_A)
    assert_derivative_close(tau_A[3:], omega_A)
    assert_close(twist_rotation_matrix(R_AB).T @ twist_rotation_matrix(R_AB), np.eye(6), 1e-14)


def _se3_exponential(v, w, dt):
    M = np.zeros((4, 4))
    M[:3, :3] = skew(w * dt)
    M[:3, 3] = v * dt
    E = scipy.linalg.expm(M)
    return E[:3, :3], E[:3, 3]


# Rotation angles θ = ‖ω‖dt of an increment: 0, tiny, either side of the series switch at
# θ = 1e-2, and large.
increment_angles = st.one_of(
    st.just(0.0),
    st.sampled_from([1e-12, 1e-9, 1e-7, 9.999e-3, 1.0001e-2]),
    reals(1e-12, 3.0),
)


@SETTINGS
@given(vectors(1.0), unit_vectors, increment_angles, reals(1e-2, 1.0))
@example(np.array([0.3, -0.2, 0.5]), np.array([0.0, 0.0, 1.0]), 0.0, 0.01)
@example(np.array([0.3, -0.2, 0.5]), np.array([0.0, 0.0, 1.0]), 1e-9, 0.01)
def test_pose_increment_is_the_se3_exponential_of_the_body_twist(v, axis, theta, dt):
    """(4.1–4.2): (δR, δp) = exp(dt·[[ω]×, v; 0, 0]), for a body twist [v; ω]."""
    w = (theta / dt) * axis
    dR, dp = pose_increment(v, w, dt)
    dR_ref, dp_ref = _se3_exponential(v, w, dt)
    assert_close(dR, dR_ref, 1e-12)
    assert_close(dp, dp_ref, 1e-12)


@SETTINGS
@given(vectors(1.0), unit_vectors, reals(1e-2, 3.0), reals(1e-2, 1.0))
def test_pose_increment_matches_printed_formula(v, a, speed, dt):
    """(4.2) as printed: δR = I + sin(ωδt)[a]× + (1 − cos(ωδt))[a]²×,
    δt = (I + (1 − cos ωδt)/(ωδt) [a]× + (1 − sin(ωδt)/(ωδt)) [a]²×) V δt."""
    theta = speed * dt
    A = skew(a)
    dR_printed = np.eye(3) + math.sin(theta) * A + (1 - math.cos(theta)) * A @ A
    dp_printed = (
        np.eye(3) + (1 - math.cos(theta)) / theta * A + (1 - math.sin(theta) / theta) * A @ A
    ) @ (v * dt)
    dR, dp = pose_increment(v, speed * a, dt)
    assert_close(dR, dR_printed, 1e-13)
    assert_close(dp, dp_printed, 1e-13)


@FEW
@given(vectors(1.0), vectors(2.0), random_rotations)
def test_pose_increment_integrates_the_body_twist(v, w, R0):
    """X(t0 + dt) = X(t0)·δX: composing n increments of dt/n gives the increment over dt, and
    its time derivative at dt = 0 is the body twist (Ẋ = X [τ]^)."""
    dt, n = 0.5, 8
    R, p = R0, np.array([0.1, 0.2, 0.3])
    for _ in range(n):
        dR, dp = pose_increment(v, w, dt / n)
        R, p = R @ dR, R @ dp + p
    dR, dp = pose_increment(v, w, dt)
    assert_close(R, R0 @ dR, 1e-13)
    assert_close(p, np.array([0.1, 0.2, 0.3]) + R0 @ dp, 1e-13)
    assert_derivative_close(central_difference(lambda t: pose_increment(v, w, t)[1]), v)
    assert_derivative_close(vee(central_difference(lambda t: pose_increment(v, w, t)[0])), w)


# ---------------------------------------------------------------------------------------------
# Lines and cylinders (§3.1)
# ---------------------------------------------------------------------------------------------


@SETTINGS
@given(cylinders(), reals(-3.0, 3.0))
def test_plucker_normal_is_the_unit_normal_of_the_interpretation_plane(cyl, s):
    """(3.8): n ⟂ A, n ⟂ u, ‖n‖ = 1, ‖A × u‖ the distance of the line to the centre; n
    does not depend on which point of the line is used."""
    A, u, _ = cyl
    n, distance = plucker_normal(A, u)
    assert abs(np.linalg.norm(n) - 1.0) < 1e-14
    assert abs(n @ A) < 1e-13 and abs(n @ u) < 1e-14
    assert abs(distance - np.linalg.norm(A - (A @ u) * u)) < 1e-13
    n2, distance2 = plucker_normal(A + s * u, u)
    assert_close(n2, n, 1e-13)
    assert abs(distance2 - distance) < 1e-13


@SETTINGS
@given(cylinders())
def test_cylinder_limbs_follow_the_outgoing_convention(cyl):
    """(3.9), docs/conventions.md §Limb signs: ‖nʲ‖ = 1, nʲ·u = 0, A·nʲ = −R, n¹ × n² ∥ −u."""
    A, u, radius = cyl
    limbs = cylinder_limbs(A, u, radius)
    assert limbs.shape == (2, 3)
    n1, n2 = limbs
    for n in (n1, n2):
        assert abs(np.linalg.norm(n) - 1.0) < 1e-13
        assert abs(n @ u) < 1e-13
        assert abs(n @ A + radius) < 1e-13
    c = np.cross(n1, n2)
    assert np.linalg.norm(c) > 1e-3
    assert_close(c / np.linalg.norm(c), -u, 1e-10)


@SETTINGS
@given(cylinders())
def test_cylinder_limbs_are_tangent_planes_with_the_cylinder_behind_them(cyl):
    """Every point of the cylinder surface lies on the negative side of both limb planes
    (n·x ≤ 0, "outgoing" normals), and each plane touches it (max n·x = 0)."""
    A, u, radius = cyl
    e1 = np.cross(u, [1.0, 0.0, 0.0] if abs(u[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(u, e1)
    for n in cylinder_limbs(A, u, radius):
        # max over the circle of n·(A + R(cos α e1 + sin α e2)) = n·A + R‖(n·e1, n·e2)‖.
        assert abs(n @ A + radius * math.hypot(n @ e1, n @ e2)) < 1e-12
        alphas = np.linspace(0.0, 2 * PI, 73)
        ring = A + radius * (np.cos(alphas)[:, None] * e1 + np.sin(alphas)[:, None] * e2)
        assert np.max(ring @ n) <= 1e-12


@SETTINGS
@given(cylinders())
def test_direction_from_limbs_recovers_the_axis_direction(cyl):
    """(3.10) with the sign implied by (3.9): u = −(n¹ × n²)/‖n¹ × n²‖ (u, not −u)."""
    A, u, radius = cyl
    n1, n2 = cylinder_limbs(A, u, radius)
    assert_close(direction_from_limbs(n1, n2), u, 1e-10)
    assert_close(direction_from_limbs(n2, n1), -u, 1e-10)


@SETTINGS
@given(unit_vectors, intrinsics())
def test_image_line_and_camera_line_round_trip(n_C, K):
    """(3.7): ᶜn → ⁱᵐn → ᶜn and ⁱᵐn → ᶜn → ⁱᵐn are identities (signs preserved)."""
    n_im = image_line_from_camera_line(n_C, K)
    assert abs(np.linalg.norm(n_im) - 1.0) < 1e-14
    assert_close(camera_line_from_image_line(n_im, K), n_C, 1e-12)
    n_im2 = n_C  # any unit vector is also a valid image line
    assert_close(
        image_line_from_camera_line(camera_line_from_image_line(n_im2, K), K), n_im2, 1e-12
    )


@SETTINGS
@given(unit_vectors, reals(-3.0, 3.0), intrinsics())
def test_image_line_contains_the_pixels_of_the_camera_line(n_C, s, K):
    """A normalised point x = (x, y, 1) with ᶜnᵀx = 0 projects to p = Kx with ⁱᵐnᵀ p = 0."""
    z = np.array([0.0, 0.0, 1.0])
    d0 = z - (z @ n_C) * n_C  # the in-plane direction closest to the optical axis
    if d0[2] < 0.05:
        return  # the interpretation plane is (nearly) parallel to the image plane
    d = d0 + s * np.cross(n_C, d0)  # another in-plane direction, with the same z
    x = d / d[2]
    assert abs(n_C @ x) < 1e-12 * np.linalg.norm(x)
    p = K @ x
    assert abs(image_line_from_camera_line(n_C, K) @ p) < 1e-12 * np.linalg.norm(p)


@SETTINGS
@given(unit_vectors, vectors(1.0), intrinsics())
def test_image_line_jacobian_is_the_derivative_of_the_image_line(n_C, d, K):
    """(3.69): ⁱᵐṅ = ⁱᵐJ_c ᶜṅ for ᶜn(t) = normalized(ᶜn + t d), with ᶜṅ = d − (d·n)n; and
    ⁱᵐJ_c ᶜn = 0 (a change of scale of ᶜn does not move the line)."""
    d_tan = d - (d @ n_C) * n_C
    n_im = image_line_from_camera_line(n_C, K)
    J = image_line_jacobian(n_im, K)
    fd = central_difference(lambda t: image_line_from_camera_line(normalized(n_C + t * d), K))
    # The floor 1e-3 covers the rounding of the central difference of a unit vector (~eps/h).
    assert_derivative_close(J @ d_tan, fd, scale=max(np.linalg.norm(J) * np.linalg.norm(d), 1e-3))
    assert np.linalg.norm(J @ n_C) <= 1e-12 * np.linalg.norm(J)


@SETTINGS
@given(intrinsics())
def test_intrinsic_matrix_inverse_is_the_inverse(K):
    """(2.4): the closed-form K⁻¹ satisfies K⁻¹K = KK⁻¹ = I."""
    Kinv = intrinsic_matrix_inverse(K)
    assert_close(Kinv @ K, np.eye(3), 1e-13)
    assert_close(K @ Kinv, np.eye(3), 1e-12)
    assert_close(Kinv, np.linalg.inv(K), 1e-15)


# ---------------------------------------------------------------------------------------------
# Points (2.2–2.4) and the point interaction matrix
# ---------------------------------------------------------------------------------------------

points_in_front = st.tuples(reals(-2.0, 2.0), reals(-2.0, 2.0), reals(0.3, 5.0)).map(np.array)


@SETTINGS
@given(points_in_front, intrinsics())
def test_project_point_is_the_pinhole_model(p, K):
    """(2.2–2.3): (u, v, 1) ∝ K p."""
    q = K @ p
    assert_close(project_point(p, K), q[:2] / q[2], 1e-10)


def test_project_point_rejects_points_behind_the_camera():
    K = intrinsic_matrix(731.0, 731.0, 509.0, 382.0)
    for z in (0.0, -1.0):
        with pytest.raises(ValueError, match="behind"):
            project_point(np.array([0.1, 0.2, z]), K)


@SETTINGS
@given(points_in_front, vectors(1.0), vectors(1.0), intrinsics())
def test_point_interaction_matrix_for_a_moving_camera(p0, v, omega, K):
    """ẋ = L_x τ_C for a world-fixed point seen by a camera of twist τ_C = [v; ω] (in C):
    ṗ_C = −v − ω × p_C; pixels move with K[:2,:2] ẋ. Eye-to-hand: ẋ = −L_x τ_O."""
    p_dot = -v - np.cross(omega, p0)
    x, y = p0[0] / p0[2], p0[1] / p0[2]
    L = point_interaction_matrix(x, y, p0[2])
    assert L.shape == (2, 6)
    tau = np.concatenate([v, omega])

    def normalized_coordinates(t):
        p = p0 + t * p_dot  # a first-order path suffices for the first derivative
        return p[:2] / p[2]

    fd = central_difference(normalized_coordinates)
    assert_derivative_close(L @ tau, fd, scale=1.0)
    pixel_fd = central_difference(lambda t: project_point(p0 + t * p_dot, K))
    assert_derivative_close(K[:2, :2] @ L @ tau, pixel_fd, scale=np.linalg.norm(K[:2, :2]))
    # Fixed camera, object twist τ_O at the camera origin: ṗ = v_O + ω_O × p = −(−v − ω × p).
    fd_object = central_difference(lambda t: normalized_coordinates(-t))
    assert_derivative_close(-L @ tau, fd_object, scale=1.0)


# ---------------------------------------------------------------------------------------------
# Poses in minimal coordinates (pose.py)
# ---------------------------------------------------------------------------------------------

rpys = st.tuples(
    reals(-PI + 0.01, PI - 0.01), reals(-PI / 2 + 0.05, PI / 2 - 0.05), reals(-PI + 0.01, PI - 0.01)
).map(np.array)
xyz_rpys = st.builds(lambda p, r: np.concatenate([p, r]), vectors(2.0), rpys)


@SETTINGS
@given(xyz_rpys)
def test_xyz_rpy_round_trip(x):
    """pose_from_xyz_rpy and xyz_rpy_from_pose are inverse; R = Rz(yaw) Ry(pitch) Rx(roll)."""
    X = pose_from_xyz_rpy(x)
    assert_close(xyz_rpy_from_pose(X), x, 1e-12)
    r, p, y = x[3:]
    Rx = rotation_from_theta_u(np.array([r, 0.0, 0.0]))
    Ry = rotation_from_theta_u(np.array([0.0, p, 0.0]))
    Rz = rotation_from_theta_u(np.array([0.0, 0.0, y]))
    assert_close(X.rotation().matrix(), Rz @ Ry @ Rx, 1e-14)
    assert_close(X.translation(), x[:3], 0.0)


@SETTINGS
@given(rpys, vectors(2.0))
def test_rpy_rate_and_angular_velocity_are_inverse_maps(rpy, w):
    """E(rpy) · (d rpy/dt)(rpy, ω) = ω and (d rpy/dt)(rpy, E(rpy) ṙ) = ṙ."""
    E = angular_velocity_from_rpy_rate_matrix(rpy)
    assert_close(E @ rpy_rate_from_angular_velocity(rpy, w), w, 1e-12)
    assert_close(rpy_rate_from_angular_velocity(rpy, E @ w), w, 1e-10)


@SETTINGS
@given(rpys, vectors(1.0))
def test_rpy_rate_matrix_gives_the_angular_velocity_in_parent(rpy, rpy_dot):
    """ω = vee(Ṙ Rᵀ) = E(rpy) ṙpy for R(t) = R(rpy + t ṙpy)."""
    R0 = RollPitchYaw(rpy).ToRotationMatrix().matrix()
    Rdot = central_difference(lambda t: RollPitchYaw(rpy + t * rpy_dot).ToRotationMatrix().matrix())
    omega = vee(Rdot @ R0.T)
    assert_derivative_close(angular_velocity_from_rpy_rate_matrix(rpy) @ rpy_dot, omega)


@SETTINGS
@given(xyz_rpys, vectors(0.5), moderate_rotation_vectors)
def test_pose_error_is_distance_and_rotation_angle(x, dp, w):
    """pose_error = (‖p − p*‖, angle of R*ᵀR)."""
    X_desired = pose_from_xyz_rpy(x)
    X_actual = pose_from_xyz_rpy(x)
    X_actual.set_translation(X_desired.translation() + dp)
    X_actual.set_rotation(
        type(X_desired.rotation())(X_desired.rotation().matrix() @ rotation_from_theta_u(w))
    )
    translation, rotation = pose_error(X_actual, X_desired)
    assert abs(translation - np.linalg.norm(dp)) < 1e-14
    assert abs(rotation - np.linalg.norm(w)) < 1e-9


# ---------------------------------------------------------------------------------------------
# scalar.py helpers
# ---------------------------------------------------------------------------------------------


@SETTINGS
@given(st.lists(st.lists(reals(-2, 2), min_size=3, max_size=3), min_size=3, max_size=5))
def test_inverse_and_pseudo_inverse(rows):
    """inv and left_pseudo_inverse match LAPACK on floats and on AutoDiffXd values."""
    A = np.array(rows)  # (m, 3), m ≥ 3
    if np.linalg.svd(A, compute_uv=False)[-1] < 0.1:
        return
    P = left_pseudo_inverse(A)
    assert_close(P, np.linalg.pinv(A), 1e-10)
    assert_close(P @ A, np.eye(3), 1e-10)
    A_ad = InitializeAutoDiff(A.reshape(-1)).reshape(A.shape)
    assert_close(values_of(left_pseudo_inverse(A_ad)), np.linalg.pinv(A), 1e-10)
    B = A.T @ A
    assert_close(inv(B), np.linalg.inv(B), 1e-10)
    assert_close(values_of(inv(A_ad.T @ A_ad)), np.linalg.inv(B), 1e-10)
    s = singular_values(A_ad)
    assert_close(s, np.linalg.svd(A, compute_uv=False), 1e-12)
    assert abs(condition_number(A) - s[0] / s[-1]) < 1e-9 * s[0] / s[-1]


def test_scalar_type_helpers():
    x_ad = InitializeAutoDiff(np.array([1.5, -2.0])).flatten()
    assert is_float_array(np.zeros(3)) and not is_float_array(x_ad)
    assert value_of(x_ad[0]) == 1.5 and value_of(2) == 2.0
    assert_close(values_of(x_ad), [1.5, -2.0], 0.0)
    assert smallest_value(x_ad) == -2.0 and smallest_value(3.0) == 3.0
    assert condition_number(np.diag([1.0, 0.0])) == float("inf")


def test_degenerate_inputs_raise():
    with pytest.raises(ValueError):
        normalized(np.zeros(3))
    with pytest.raises(ValueError, match="optical centre"):
        plucker_normal(np.array([0.0, 0.0, 2.0]), np.array([0.0, 0.0, 1.0]))
    with pytest.raises(ValueError, match="inside"):
        cylinder_limbs(np.array([0.05, 0.0, 1.0]), np.array([0.0, 0.0, 1.0]), 0.1)
    n = np.array([0.0, 1.0, 0.0])
    with pytest.raises(ValueError, match="same plane"):
        direction_from_limbs(n, n)


# ---------------------------------------------------------------------------------------------
# 3. Batched use: stacks (n, 3) give the row-by-row results
# ---------------------------------------------------------------------------------------------


@SETTINGS
@given(st.lists(st.tuples(vectors(), vectors()), min_size=1, max_size=5))
def test_scalar_vector_helpers_act_row_by_row(pairs):
    """dot, cross, outer, norm, normalized, skew on (n, 3) stacks = loops over rows."""
    a = np.array([p[0] for p in pairs])
    b = np.array([p[1] for p in pairs])
    assert_close(dot(a, b), [ai @ bi for ai, bi in zip(a, b, strict=True)], 1e-14)
    assert_close(cross(a, b), np.cross(a, b), 1e-14)
    assert_close(outer(a, b), np.array([np.outer(ai, bi) for ai, bi in zip(a, b, strict=True)]), 0)
    assert_close(norm(a), np.linalg.norm(a, axis=-1), 1e-14)
    assert_close(skew(a), np.array([skew(ai) for ai in a]), 0.0)
    assert_close(skew(a) @ b[..., None], cross(a, b)[..., None], 1e-14)
    nonzero = a[np.linalg.norm(a, axis=-1) > 1e-3]
    if len(nonzero):
        assert_close(normalized(nonzero), np.array([normalized(ai) for ai in nonzero]), 0.0)
    # Stacks of stacks (…, 3).
    a2, b2 = np.stack([a, b]), np.stack([b, a])
    assert_close(cross(a2, b2), np.cross(a2, b2), 1e-14)
    assert_close(dot(a2, b2), np.einsum("ijk,ijk->ij", a2, b2), 1e-13)


@SETTINGS
@given(st.lists(cylinders(), min_size=1, max_size=5), intrinsics())
def test_line_functions_act_row_by_row(cyls, K):
    """plucker_normal, cylinder_limbs, direction_from_limbs, image/camera line maps and
    image_line_jacobian on stacks = loops over rows (also on (n, 2, 3) limb stacks)."""
    A = np.array([c[0] for c in cyls])
    u = np.array([c[1] for c in cyls])
    radius = np.array([c[2] for c in cyls])
    n, d = plucker_normal(A, u)
    loop = [plucker_normal(Ai, ui) for Ai, ui in zip(A, u, strict=True)]
    assert_close(n, np.array([x[0] for x in loop]), 0.0)
    assert_close(d, np.array([x[1] for x in loop]), 0.0)

    limbs = cylinder_limbs(A, u, radius)
    assert limbs.shape == (len(cyls), 2, 3)
    assert_close(limbs, np.array([cylinder_limbs(*c) for c in cyls]), 1e-15)

    u_back = direction_from_limbs(limbs[:, 0], limbs[:, 1])
    assert_close(u_back, np.array([direction_from_limbs(*ln) for ln in limbs]), 1e-15)
    assert_close(u_back, u, 1e-10)

    n_im = image_line_from_camera_line(limbs, K)  # (n, 2, 3)
    assert n_im.shape == limbs.shape
    loop_im = np.array([[image_line_from_camera_line(nj, K) for nj in ln] for ln in limbs])
    assert_close(n_im, loop_im, 1e-15)
    n_C = camera_line_from_image_line(n_im, K)
    loop_C = np.array([[camera_line_from_image_line(nj, K) for nj in ln] for ln in n_im])
    assert_close(n_C, loop_C, 1e-15)
    assert_close(n_C, limbs, 1e-12)

    J = image_line_jacobian(n_im, K)
    assert J.shape == (len(cyls), 2, 3, 3)
    loop_J = np.array([[image_line_jacobian(nj, K) for nj in ln] for ln in n_im])
    assert_close(J, loop_J, 1e-12 * np.max(np.abs(loop_J)))


@SETTINGS
@given(st.lists(cylinders(), min_size=2, max_size=4))
def test_cylinder_limbs_broadcast_a_common_radius(cyls):
    """A scalar radius broadcasts over a stack of axes."""
    A = np.array([c[0] for c in cyls])
    u = np.array([c[1] for c in cyls])
    radius = min(c[2] for c in cyls)
    loop = np.array([cylinder_limbs(a, b, radius) for a, b in zip(A, u, strict=True)])
    assert_close(cylinder_limbs(A, u, radius), loop, 0.0)


# ---------------------------------------------------------------------------------------------
# 4. Scalar genericity: AutoDiffXd values and derivatives (docs/conventions.md §Scalar types)
# ---------------------------------------------------------------------------------------------


@FEW
@given(vectors())
def test_autodiff_skew(v):
    check_autodiff(skew, v)


@FEW
@given(st.one_of(rotation_vectors, vectors(3.0)))
@example(np.zeros(3))
@example(np.array([1e-9, 0.0, -1e-9]))
def test_autodiff_rotation_from_theta_u(w):
    """Rodrigues on AutoDiffXd, including exactly θ = 0."""
    check_autodiff(rotation_from_theta_u, w)


def _diagonal_tie(R, margin: float = 0.05) -> bool:
    """Near θ = π the log map reads the axis from the largest diagonal entry of (R + Rᵀ)/2:
    where two are close, entry-wise finite differences cross the switch."""
    d = np.sort(np.diag(R))
    return d[-1] - d[-2] < margin


def _entries_to_theta_u(r):
    return theta_u_from_rotation(r.reshape(3, 3))


@FEW
@given(
    st.one_of(
        random_rotations.filter(lambda R: 1e-3 < theta_of(R) < PI - 0.2),
        near_pi_rotations.filter(lambda R: theta_of(R) < PI - 1e-4 and not _diagonal_tie(R)),
    )
)
@example(rotation_from_theta_u(1.2 * np.array([0.0, 0.6, 0.8])))  # arctan2 branch
@example(rotation_from_theta_u((PI - 0.05) * np.array([0.6, 0.0, -0.8])))  # θ ≈ π branch
@example(rotation_from_theta_u((PI - 1e-3) * normalized(np.array([0.2, 0.5, -0.84]))))
def test_autodiff_theta_u_from_rotation_at_random_rotations(R):
    """The log map on AutoDiffXd (as a function of the 9 entries of R), both branches.

    (Off the rotation manifold the θ ≈ π branch depends on which diagonal entry of uuᵀ is the
    largest, so entry-wise finite differences are only meaningful away from ties; along the
    manifold see test_autodiff_log_of_exp_has_identity_jacobian.)"""
    check_autodiff(_entries_to_theta_u, R.reshape(-1), atol_value=1e-12, scale=1.0)


def test_autodiff_theta_u_from_rotation_at_exactly_the_identity():
    """At R = I (the goal) the derivatives exist, are finite and equal finite differences:
    ∂θu/∂R = vee (the derivative of the log map at the identity)."""
    jac = check_autodiff(_entries_to_theta_u, np.eye(3).reshape(-1))
    expected = np.zeros((3, 9))
    for k, (i, j) in enumerate([(2, 1), (0, 2), (1, 0)]):
        expected[k, 3 * i + j] = 0.5
        expected[k, 3 * j + i] = -0.5
    assert_close(jac, expected, 1e-12)


@FEW
@given(st.one_of(st.just(np.zeros(3)), moderate_rotation_vectors))
@example(np.zeros(3))
@example((PI - 1e-3) * np.array([1.0, 1.0, 1.0]) / math.sqrt(3.0))  # θ ≈ π, tied diagonal
@example((PI - 0.05) * np.array([0.6, 0.0, -0.8]))
def test_autodiff_log_of_exp_has_identity_jacobian(w):
    """d θu(exp([w]×))/dw = I for ‖w‖ < π, also at exactly w = 0 (no NaN at the goal)."""
    jac = check_autodiff(lambda z: theta_u_from_rotation(rotation_from_theta_u(z)), w)
    assert_close(jac, np.eye(3), 1e-10)


@FEW
@given(
    st.one_of(
        st.just(np.zeros(3)),
        st.builds(lambda u, a: a * u, unit_vectors, st.one_of(reals(0.0, 1e-6), reals(0.1, 3.0))),
    )
)
@example(np.zeros(3))
def test_autodiff_angular_interaction_matrix(w):
    """L_w (2.8) and L_w⁻¹ (2.12) on AutoDiffXd, including exactly θ = 0.

    (For 1e-5 < θ < 0.1 the float path of L_w is too noisy for finite differences: see
    test_angular_interaction_matrix_is_accurate_just_above_taylor_threshold.)"""
    check_autodiff(angular_interaction_matrix, w)
    check_autodiff(angular_interaction_matrix_inverse, w)


@FEW
@given(cylinders())
def test_autodiff_cylinder_limbs_on_stacks(cyl):
    """(3.9) on AutoDiffXd in A, u and R (stack of one cylinder)."""
    A, u, radius = cyl
    x = np.concatenate([A, u, [radius]])
    check_autodiff(lambda z: cylinder_limbs(z[None, :3], z[None, 3:6], z[6]), x, scale=1.0)

    def direction(z):
        limbs = cylinder_limbs(z[None, :3], z[None, 3:6], radius)  # (1, 2, 3)
        return direction_from_limbs(limbs[:, 0], limbs[:, 1])

    check_autodiff(direction, x[:6])


@FEW
@given(unit_vectors, intrinsics())
def test_autodiff_image_line_maps_and_jacobian_on_stacks(n, K):
    """(3.7) and (3.69) on AutoDiffXd in the line and in the intrinsic parameters."""
    params = np.array([K[0, 0], K[1, 1], K[0, 2], K[1, 2], K[0, 1]])

    def K_of(z):
        zero = 0.0 * z[0]
        return np.array(
            [[z[3], z[7], z[5]], [zero, z[4], z[6]], [zero, zero, zero + 1.0]],
            dtype=np.asarray(z).dtype,
        )

    x = np.concatenate([n, params])
    # These maps vary in the line on the scale ‖M n‖/‖M‖ (M = K⁻ᵀ or Kᵀ), as small as
    # 1/cond(K): steps scaled accordingly; relative steps in the intrinsic parameters.
    Kinv_T = np.linalg.inv(K).T

    def steps(M):
        s_n = np.linalg.norm(M @ n) / np.linalg.norm(M, 2)
        return np.concatenate([np.full(3, 1e-5 * s_n), 1e-7 * np.maximum(params, 1.0)])

    for f, h in (
        (lambda z: image_line_jacobian(z[None, :3], K_of(z)), steps(K.T)),
        (lambda z: image_line_from_camera_line(z[None, :3], K_of(z)), steps(Kinv_T)),
        (lambda z: camera_line_from_image_line(z[None, :3], K_of(z)), steps(K.T)),
        (lambda z: intrinsic_matrix_inverse(K_of(z)), steps(K.T)),
    ):
        check_autodiff(f, x, scale=1e-3, h=h)


@FEW
@given(vectors(1.0), st.one_of(st.just(np.zeros(3)), vectors(2.0)), reals(1e-3, 0.5))
@example(np.array([0.3, -0.2, 0.1]), np.zeros(3), 0.01)
def test_autodiff_pose_increment(v, w, dt):
    """(4.2) on AutoDiffXd in [v; ω], including exactly ω = 0."""
    check_autodiff(lambda z: pose_increment(z[:3], z[3:], dt), np.concatenate([v, w]))


@FEW
@given(xyz_rpys, vectors(1.0))
def test_autodiff_pose_functions(x, w):
    """pose.py on AutoDiffXd: xyz-rpy round trip, E(rpy) and the rpy rates."""
    x_ad = InitializeAutoDiff(x).flatten()
    assert_close(values_of(xyz_rpy_from_pose(pose_from_xyz_rpy(x_ad))), x, 1e-12)
    check_autodiff(lambda z: xyz_rpy_from_pose(pose_from_xyz_rpy(z)), x, scale=1.0)
    check_autodiff(angular_velocity_from_rpy_rate_matrix, x[3:])
    check_autodiff(
        lambda z: rpy_rate_from_angular_velocity(z[:3], z[3:]), np.concatenate([x[3:], w])
    )


@FEW
@given(vectors(2.0).filter(lambda v: np.linalg.norm(v) > 0.1), vectors())
def test_autodiff_scalar_helpers_on_stacks(a, b):
    check_autodiff(lambda z: normalized(z[None, :3]), a)
    check_autodiff(lambda z: norm(z[None, :3]), a)
    x = np.concatenate([a, b])
    check_autodiff(lambda z: cross(z[:3], z[3:]), x)
    check_autodiff(lambda z: dot(z[None, :3], z[None, 3:]), x)
    check_autodiff(lambda z: outer(z[:3], z[3:]), x)


@FEW
@given(vectors(1.0), random_rotations, points_in_front, intrinsics())
def test_autodiff_twist_and_point_functions(p, R, q, K):
    """twist_shift_matrix, twist_rotation_matrix, project_point, point_interaction_matrix."""
    check_autodiff(twist_shift_matrix, p)
    check_autodiff(lambda z: twist_rotation_matrix(z.reshape(3, 3)), R.reshape(-1))
    check_autodiff(lambda z: project_point(z, K), q, scale=np.linalg.norm(K), atol_value=1e-9)
    check_autodiff(lambda z: point_interaction_matrix(z[0] / z[2], z[1] / z[2], z[2]), q)


_SINGLE_VECTOR_CASES = {
    "normalized": lambda z: normalized(z[:3]),
    "plucker_normal": lambda z: plucker_normal(z[:3], z[3:6])[0],
    "cylinder_limbs": lambda z: cylinder_limbs(z[:3], z[3:6], 0.05),
    "direction_from_limbs": lambda z: direction_from_limbs(z[:3], z[3:6]),
    "image_line_from_camera_line": lambda z: image_line_from_camera_line(
        z[:3], intrinsic_matrix(731.0, 731.0, 509.0, 382.0)
    ),
    "camera_line_from_image_line": lambda z: camera_line_from_image_line(
        z[:3], intrinsic_matrix(731.0, 731.0, 509.0, 382.0)
    ),
    "image_line_jacobian": lambda z: image_line_jacobian(
        normalized(z[None, :3])[0], intrinsic_matrix(731.0, 731.0, 509.0, 382.0)
    ),
}


@pytest.mark.parametrize("name", sorted(_SINGLE_VECTOR_CASES))
def test_autodiff_line_functions_accept_a_single_vector(name):
    """Vector functions take a single (3,) vector on AutoDiffXd as they do on floats."""
    f = _SINGLE_VECTOR_CASES[name]
    x = np.array([0.3, -0.2, 1.5, 0.1, 0.9, 0.2])
    x[3:] /= np.linalg.norm(x[3:])
    flat(f(x))  # the float path works
    check_autodiff(f, x)


@pytest.mark.parametrize("dof", [6, 4, 3])
def test_pose_errors_of_a_log_equal_pose_error_of_each_pose(dof):
    """The vectorized errors of a logged trajectory (analysis.simulation.pose_errors) equal
    math.pose.pose_error of each pose, near the goal, far from it and near a half turn."""
    from drake_servo.analysis.simulation import pose_errors
    from drake_servo.math.pose import pose_error, pose_from_coordinates

    rng = np.random.default_rng(dof)
    goal = rng.normal(size=dof)
    poses = goal + 0.3 * rng.normal(size=(60, dof))
    poses[0] = goal
    poses[1, 3:] = goal[3:] + 1e-9
    if dof > 3:
        poses[2, 3] = goal[3] + 3.1
    X_goal = pose_from_coordinates(goal, dof)
    expected = [pose_error(pose_from_coordinates(x, dof), X_goal) for x in poses]
    np.testing.assert_allclose(pose_errors(poses, goal, dof), expected, rtol=0, atol=1e-12)
