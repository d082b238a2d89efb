"""The unified (sphere) model of omnidirectional cameras (issue 19, drake_servo.math.unified):
finite-difference and AutoDiffXd checks of its Jacobians at 50 seeded points per ξ, its lifting
as the projection's inverse, the conics of great circles, and ξ = 0 as the pinhole."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.autodiffutils import ExtractGradient, InitializeAutoDiff

from drake_servo.math.lines import cylinder_limbs
from drake_servo.math.unified import (
    great_circle_conic,
    lifted_to_sphere,
    sphere_point,
    sphere_point_rate_matrix,
    unified_normalized,
    unified_pixels,
    unified_projection_jacobian,
)
from drake_servo.robots.camera import PinholeCamera
from drake_servo.robots.description import load_robot_description
from drake_servo.robots.model import ParallelRobotModel

POINTS = 50
MIRRORS = (0.0, 0.3, 0.8, 1.0)  # ξ: pinhole, hyperbolic mirrors, parabolic
STEP = 1e-6
RELATIVE = 1e-6  # finite differences (acceptance 1 of issue 19)


def seen_points(xi: float, seed: int) -> np.ndarray:
    """Seeded points 0.3–3 m away that the model sees (s_z + ξ > 0.1), in every direction."""
    rng = np.random.default_rng(seed)
    points = []
    while len(points) < POINTS:
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        if direction[2] + xi > 0.1:
            points.append(rng.uniform(0.3, 3.0) * direction)
    return np.array(points)


def central_difference(function, p: np.ndarray) -> np.ndarray:
    columns = []
    for k in range(3):
        dp = np.zeros(3)
        dp[k] = STEP
        columns.append((function(p + dp) - function(p - dp)) / (2 * STEP))
    return np.stack(columns, axis=-1)


@pytest.mark.parametrize("xi", MIRRORS)
def test_the_projection_jacobian_is_the_projections_derivative(xi):
    points = seen_points(xi, seed=int(10 * xi))
    analytic = unified_projection_jacobian(points, xi)
    for p, J in zip(points, analytic, strict=True):
        numeric = central_difference(lambda q: unified_normalized(q, xi)[:2], p)
        assert np.abs(numeric - J).max() <= RELATIVE * max(1.0, np.abs(J).max())


@pytest.mark.parametrize("xi", MIRRORS)
def test_autodiff_through_the_projection_gives_the_analytic_jacobian(xi):
    for p in seen_points(xi, seed=1 + int(10 * xi))[:10]:
        m = unified_normalized(InitializeAutoDiff(p)[:, 0], xi)
        gradient = ExtractGradient(m[:2])
        np.testing.assert_allclose(gradient, unified_projection_jacobian(p, xi), atol=1e-12)


def test_the_sphere_points_rate_matrix_is_its_derivative():
    for p in seen_points(0.5, seed=7):
        numeric = central_difference(sphere_point, p)
        assert np.abs(numeric - sphere_point_rate_matrix(p)).max() <= RELATIVE


@pytest.mark.parametrize("xi", MIRRORS)
def test_lifting_inverts_the_projection(xi):
    points = seen_points(xi, seed=3)
    np.testing.assert_allclose(
        lifted_to_sphere(unified_normalized(points, xi), xi), sphere_point(points), atol=1e-12
    )


@pytest.mark.parametrize("xi", MIRRORS)
def test_a_great_circle_images_as_its_conic(xi):
    """Points of the great circle n · s = 0 (n of random lines) that the model sees lie on the
    conic of n, in normalised and in pixel coordinates."""
    rng = np.random.default_rng(5)
    K = np.array([[400.0, 0.0, 320.0], [0.0, 410.0, 240.0], [0.0, 0.0, 1.0]])
    K_inverse = np.linalg.inv(K)
    for _ in range(POINTS):
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        a = np.cross(n, rng.normal(size=3))
        a /= np.linalg.norm(a)
        b = np.cross(n, a)
        angles = np.linspace(0.0, 2 * np.pi, 36, endpoint=False)
        circle = np.cos(angles)[:, None] * a + np.sin(angles)[:, None] * b
        circle = circle[circle[:, 2] + xi > 0.05]
        m = unified_normalized(circle, xi)
        conic = great_circle_conic(n, xi)
        assert np.abs(np.einsum("ki,ij,kj->k", m, conic, m)).max() < 1e-12
        pixels = np.column_stack([unified_pixels(circle, xi, K), np.ones(len(circle))])
        in_pixels = K_inverse.T @ conic @ K_inverse
        scale = np.abs(in_pixels).max()
        assert np.abs(np.einsum("ki,ij,kj->k", pixels, in_pixels, pixels)).max() < 1e-9 * scale


def test_xi_zero_is_the_pinhole():
    """ξ = 0 projects as the robot file's pinhole camera, and a limb's conic is its image line
    twice (the limbs of the Gough-Stewart's legs at its goal)."""
    d = load_robot_description("gough-stewart")
    camera = PinholeCamera.from_description(d.camera)
    points = seen_points(0.0, seed=9)
    np.testing.assert_allclose(
        unified_pixels(points, 0.0, camera.K), camera.pixels(points), rtol=1e-14, atol=1e-10
    )
    model = ParallelRobotModel(d)
    legs = model.legs(np.asarray(d.goal), X_FB=camera.X_CB)
    limbs = cylinder_limbs(legs.p_FA1, legs.u_F, model.leg_radius)
    conics = great_circle_conic(limbs, 0.0)
    np.testing.assert_allclose(conics, limbs[..., :, None] * limbs[..., None, :], atol=1e-15)


def test_a_point_outside_the_field_of_view_is_refused():
    with pytest.raises(ValueError, match="outside the camera's field of view"):
        unified_normalized(np.array([0.0, 0.1, -1.0]), 0.5)  # s_z + ξ < 0
    unified_normalized(np.array([0.0, 1.0, -0.2]), 0.5)  # behind the image plane, yet seen
