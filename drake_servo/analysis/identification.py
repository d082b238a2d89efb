"""Identification of the geometry the laws need, from vision (thesis §2.2.3.1 and §3.7).

- Pose-and-joint identification (2.44): from N platform (target) poses measured by vision and the
  joint readings, each leg's base point (camera frame), platform point (target frame) and joint
  offset by Levenberg–Marquardt (SciPy ``least_squares``, analytic Jacobian). Legs whose length is
  the joint ("leg_length": Gough-Stewart, Space).
- Joint-invariant identification (3.75–3.77): a joint centre A fixed in the camera frame lies at
  distance R from every limb plane of its leg, nᵀA = −R (3.11): linear least squares over the
  limbs of N configurations, then iteratively reweighted (Tukey) against outlying limbs. Base
  joints of "leg_length" legs.
- Nacelle identification (§4.2.2.2, (4.26)–(4.31)): two legs on one half of an articulated
  nacelle (Par4, H4, I4R, I4L: legs 1–2 and 3–4) keep a constant offset between their joints,
  A¹2a = A¹2b + d with d = γ x_b − H z_pa (4.29, written in the thesis for the Par4 and the
  I4R). Each limb is tangent to its cylinder (4.26), so over N configurations the stacked system
  (4.31) is linear in the points A¹2b (one per configuration) and in the nacelle's parameters
  (γ, H) (or a free d): linear least squares, then Tukey reweighting. With d known, (4.31) alone
  gives the points cA¹2i of one image.

`calibrate` simulates the measurements (noise-free or with the thesis's limb noise), identifies,
and returns a robot description holding the identified geometry, in the robot-file format, so
that simulate / linearize / montecarlo run on it (``--estimates FILE``).
"""

from __future__ import annotations

import dataclasses as dc
import json

import numpy as np
from scipy.optimize import least_squares

from drake_servo.diagrams.rendered import measure_in_image, measure_target
from drake_servo.diagrams.scenario import (
    CAMERAS,
    Scenario,
    ScenarioError,
    check_pose,
    resolve,
)
from drake_servo.errors import InputError
from drake_servo.features.limb_tracking import LegStatus
from drake_servo.features.limbs import limb_noise_rotations
from drake_servo.features.omni_limb_tracking import measure_sphere_limbs, predicted_sphere_limbs
from drake_servo.features.target_detection import TargetStatus
from drake_servo.math.lines import camera_line_from_image_line, cylinder_limbs
from drake_servo.math.rotation import rotation_from_theta_u
from drake_servo.robots.camera import UnifiedCamera
from drake_servo.robots.description import RobotDescription, load_robot_description
from drake_servo.systems.camera import analytic_target_pose
from drake_servo.systems.limb_extractor import grey_image
from drake_servo.systems.rendered_camera import build_rendered_camera
from drake_servo.systems.rendered_omni_camera import build_rendered_omni_camera

METHODS = ("pose-joint", "joint-invariant", "nacelle")
OFFSET_MODELS = ("thesis", "free")


class IdentificationError(InputError):
    """Data that cannot identify the parameters (too few or degenerate configurations)."""


def design_configurations(setup, count: int, spread_m: float, spread_rad: float, seed: int):
    """``count`` configurations spread uniformly about the goal (translation ±spread_m, each angle
    ±spread_rad), reachable, regular and seen (legs and target): the experiment design."""
    rng = np.random.default_rng(seed)
    dof = setup.model.dof
    scale = np.r_[np.full(3, spread_m), np.full(dof - 3, spread_rad)]
    pose_setup = setup.updated({"law.name": "pose"})
    configurations = []
    for _ in range(1000 * count):
        x = setup.goal + rng.uniform(-1.0, 1.0, dof) * scale
        try:
            check_pose(pose_setup, x, "configuration")
        except ValueError:
            continue
        configurations.append(x)
        if len(configurations) == count:
            return np.array(configurations)
    raise IdentificationError(f"only {len(configurations)} usable configurations in the spread")


# Pose-and-joint identification (2.44) -----------------------------------------------------------
def _leg_residuals(parameters, R_CP, p_CP, q):
    """r_k = (q_k + q0) − ‖R_k a + t_k − b‖ for one leg: the square root form of (2.44)."""
    b, a, offset = parameters[:3], parameters[3:6], parameters[6]
    d = np.einsum("kij,j->ki", R_CP, a) + p_CP - b
    return q + offset - np.linalg.norm(d, axis=1)


def _leg_jacobian(parameters, R_CP, p_CP, q):
    b, a = parameters[:3], parameters[3:6]
    d = np.einsum("kij,j->ki", R_CP, a) + p_CP - b
    unit = d / np.linalg.norm(d, axis=1, keepdims=True)
    J = np.empty((len(q), 7))
    J[:, :3] = unit  # ∂r/∂b
    J[:, 3:6] = -np.einsum("ki,kij->kj", unit, R_CP)  # ∂r/∂a
    J[:, 6] = 1.0  # ∂r/∂q0
    return J


def pose_joint_identification(R_CP, p_CP, q, b_guess_C, a_guess_P):
    """Per leg, (b_C, a_P, offset) minimising Σ_k ((q_k + q0) − ‖R_k a + t_k − b‖)² ((2.44)).

    Args:
        R_CP, p_CP: the measured target poses, (N, 3, 3) and (N, 3).
        q: the joint readings (N, legs).
        b_guess_C, a_guess_P: initial base points (camera frame) and platform points (target
            frame), (legs, 3), e.g. the nominal design.
    Returns (b_C (legs, 3), a_P (legs, 3), offsets (legs,), rms residual m).
    """
    R_CP, p_CP, q = np.asarray(R_CP), np.asarray(p_CP), np.asarray(q)
    if len(q) < 7:
        raise IdentificationError(f"{len(q)} configurations cannot identify 7 unknowns per leg")
    b, a, offsets, residuals = [], [], [], []
    for i in range(q.shape[1]):
        x0 = np.r_[b_guess_C[i], a_guess_P[i], 0.0]
        J = _leg_jacobian(x0, R_CP, p_CP, q[:, i])
        s = np.linalg.svd(J, compute_uv=False)
        if s[-1] < 1e-9 * s[0]:
            raise IdentificationError(
                f"leg {i + 1}: the configurations do not excite its parameters "
                f"(Jacobian of rank < 7, σ_min/σ_max = {s[-1] / s[0]:.2g}); spread them more"
            )
        fit = least_squares(
            _leg_residuals,
            x0,
            jac=_leg_jacobian,
            method="lm",
            args=(R_CP, p_CP, q[:, i]),
            xtol=1e-15,
            ftol=1e-15,
            gtol=1e-15,
        )
        b.append(fit.x[:3])
        a.append(fit.x[3:6])
        offsets.append(fit.x[6])
        residuals.append(fit.fun)
    rms = float(np.sqrt(np.mean(np.square(residuals))))
    return np.array(b), np.array(a), np.array(offsets), rms


# Linear least squares robust to outlying limbs -------------------------------------------------
def tukey_least_squares(solve, residuals, iterations: int = 20) -> np.ndarray:
    """z minimising Σ ρ(r(z)), ρ Tukey's biweight (c = 4.685 times the residuals' median absolute
    deviation): ``solve(w)``, the least squares solution with row weights w (ones first), then
    iteratively reweighted against outlying limbs: the refinement of (3.77) and (4.31)."""
    z = solve(None)
    for _ in range(iterations):
        r = residuals(z)
        scale = 1.4826 * np.median(np.abs(r - np.median(r)))
        if scale < 1e-15:
            break
        u = r / (4.685 * scale)
        z_new = solve(np.sqrt(np.where(np.abs(u) < 1.0, (1.0 - u * u) ** 2, 0.0)))
        converged = np.linalg.norm(z_new - z) < 1e-15
        z = z_new
        if converged:
            break
    return z


# Joint-invariant identification (3.75–3.77) -------------------------------------------------------
def joint_invariant_identification(n_C: np.ndarray, radius: float, iterations: int = 20):
    """The fixed joint centre A (camera frame) with nᵀA = −R for every limb plane n (3.11), (3.77).

    Args:
        n_C: unit camera-frame limb normals of one leg over the configurations, (m, 3).
        radius: the leg's radius R.
    Returns (A (3,), rms residual m). Linear least squares, then Tukey reweighting.
    """
    n_C = np.asarray(n_C, dtype=float).reshape(-1, 3)
    s = np.linalg.svd(n_C, compute_uv=False)
    if len(n_C) < 3 or s[-1] < 1e-6 * s[0]:
        raise IdentificationError(
            f"the {len(n_C)} limb planes span rank < 3 (σ_min/σ_max = {s[-1] / s[0]:.2g}): the leg "
            "hardly moves or the configurations are degenerate"
        )
    b = np.full(len(n_C), -radius)

    def solve(w):
        w = np.ones(len(b)) if w is None else w
        return np.linalg.lstsq(w[:, None] * n_C, w * b, rcond=None)[0]

    A = tukey_least_squares(solve, lambda A: n_C @ A - b, iterations)
    return A, float(np.sqrt(np.mean((n_C @ A - b) ** 2)))


# Nacelle identification (4.26)–(4.31) ------------------------------------------------------------
# Below this ratio of the smallest to the largest singular value, configurations do not fix the
# nacelle's offset: the stacked (4.31) is numerically rank deficient.
NACELLE_CONDITIONING = 1e-7


def nacelle_pairs(levers: np.ndarray) -> list[tuple[int, int]]:
    """Pairs (a, b) of legs on one half of an articulated nacelle, the first two legs of equal
    lever λ (nacelles.py): their joints keep a constant offset A¹2a − A¹2b (4.29)."""
    pairs = []
    for lever in dict.fromkeys(np.round(np.asarray(levers, dtype=float), 12)):
        legs = np.flatnonzero(np.isclose(levers, lever, rtol=0.0, atol=1e-12))
        if len(legs) >= 2:
            pairs.append((int(legs[0]), int(legs[1])))
    return pairs


def nacelle_limb_residuals(z: np.ndarray, n_a: np.ndarray, n_b: np.ndarray, radius, basis_C):
    """Residuals of the stacked (4.31) for z = (A¹2b,1 … A¹2b,N, g), d = D g (4.29):
    n_aʲᵀ (A¹2b,k + d) + R (4.30) and n_bʲᵀ A¹2b,k + R (4.28), (4N,)."""
    N = len(n_a)
    A_b = z[: 3 * N].reshape(N, 3)
    d = np.asarray(basis_C) @ z[3 * N :]
    r_a = np.einsum("kjc,kc->kj", n_a, A_b + d) + radius
    r_b = np.einsum("kjc,kc->kj", n_b, A_b) + radius
    return np.concatenate([r_a, r_b], axis=1).reshape(-1)


def nacelle_limb_system(n_a: np.ndarray, n_b: np.ndarray, radius, basis_C: np.ndarray):
    """(M, c) with M z − c the residuals of :func:`nacelle_limb_residuals`: M is their Jacobian,
    the matrix of (4.31) stacked over the configurations with the unknown parameters g."""
    N, k = len(n_a), basis_C.shape[1]
    M = np.zeros((N, 4, 3 * N + k))
    frames = np.arange(N)
    for c in range(3):
        M[frames, :2, 3 * frames + c] = n_a[:, :, c]
        M[frames, 2:, 3 * frames + c] = n_b[:, :, c]
    M[:, :2, 3 * N :] = n_a @ basis_C
    return M.reshape(4 * N, 3 * N + k), np.full(4 * N, -float(radius))


def nacelle_points(n_a: np.ndarray, n_b: np.ndarray, offset_C: np.ndarray, radius):
    """(4.31) in each configuration: A¹2b from the four limb planes of legs a and b, with the
    nacelle's offset A¹2a = A¹2b + d known (4.29); least squares. n_a, n_b: (N, 2, 3) camera-frame
    limb normals. Returns (A¹2a, A¹2b), (N, 3) each, in the camera frame."""
    n_a, n_b = np.asarray(n_a, dtype=float), np.asarray(n_b, dtype=float)
    n = np.concatenate([n_a, n_b], axis=1)
    rhs = np.concatenate([-radius - n_a @ offset_C, np.full(n_b.shape[:2], -float(radius))], 1)
    s = np.linalg.svd(n, compute_uv=False)
    bad = np.flatnonzero(s[:, -1] < 1e-9 * s[:, 0])
    if bad.size:
        raise IdentificationError(
            f"configuration(s) {', '.join(str(k + 1) for k in bad)}: the four limb planes "
            "of the two legs do not fix their nacelle points (rank < 3)"
        )
    A_b = np.array(
        [np.linalg.lstsq(n_k, r_k, rcond=None)[0] for n_k, r_k in zip(n, rhs, strict=True)]
    )
    return A_b + offset_C, A_b


def check_nacelle_design(
    n_a: np.ndarray, n_b: np.ndarray, radius: float, basis_C: np.ndarray, legs=(1, 2)
) -> None:
    """Raise :class:`IdentificationError` when limbs of legs a, b (N, 2, 3) cannot identify the
    offset d = D g (4.29): too few configurations, a leg that does not move, or the stacked
    (4.31) (nearly) rank deficient (identical or collinear configurations). Run it on the
    nominal model's limbs to check an experiment design: noise hides a rank deficiency."""
    k = basis_C.shape[1]
    if len(n_a) <= k:
        raise IdentificationError(
            f"{len(n_a)} configurations cannot identify the {k} offset parameters of legs "
            f"{legs[0]} and {legs[1]}: each configuration constrains them once; give at least "
            f"{k + 1}"
        )
    for leg, n in zip(legs, (n_a, n_b), strict=True):
        s = np.linalg.svd(n.reshape(-1, 3), compute_uv=False)
        if s[-1] < 1e-6 * s[0]:
            raise IdentificationError(
                f"leg {leg} does not move over the configurations (its limb planes span rank < "
                f"3, σ_min/σ_max = {s[-1] / s[0]:.2g}): its nacelle point cannot be identified"
            )
    M, _ = nacelle_limb_system(n_a, n_b, radius, basis_C)
    s, vt = np.linalg.svd(M, full_matrices=False)[1:]
    if s[-1] < NACELLE_CONDITIONING * s[0]:
        g = vt[-1, -k:] / max(np.linalg.norm(vt[-1, -k:]), 1e-300)
        raise IdentificationError(
            f"the configurations do not fix the offset of legs {legs[0]} and {legs[1]} "
            f"(σ_min/σ_max = {s[-1] / s[0]:.2g} of (4.31) stacked; weakest parameter direction "
            f"{np.round(g, 3).tolist()} of {k}): identical or collinear configurations, or an "
            "offset the limbs cannot see"
        )


def nacelle_identification(
    n_a: np.ndarray,
    n_b: np.ndarray,
    radius: float,
    basis_C: np.ndarray,
    legs: tuple[int, int] = (1, 2),
    iterations: int = 20,
):
    """The nacelle's parameters g, d = D g of (4.29), and the points A¹2b of every configuration,
    from the limbs of the legs a, b over N configurations: (4.31) stacked (linear in A¹2b,k and g),
    least squares then Tukey reweighting.

    Args:
        n_a, n_b: camera-frame limb normals of legs a and b, (N, 2, 3).
        radius: the legs' radius R.
        basis_C: D (3, k): the thesis's [x_b, −z_pa] (g = (γ, H)), or the identity (a free d).
        legs: the legs' numbers, for the messages.
    Returns (g (k,), A¹2b (N, 3) in C, rms residual m).

    Each configuration's A¹2b is eliminated exactly (its 4 × 3 block's left null vector): one
    equation on g per configuration, the same least squares as the stacked system.
    """
    n_a, n_b = np.asarray(n_a, dtype=float), np.asarray(n_b, dtype=float)
    basis_C = np.asarray(basis_C, dtype=float).reshape(3, -1)
    check_nacelle_design(n_a, n_b, radius, basis_C, legs)
    count, k = len(n_a), basis_C.shape[1]
    N = np.concatenate([n_a, n_b], axis=1)  # (count, 4, 3): the columns of A¹2b,k
    G = np.concatenate([n_a @ basis_C, np.zeros((count, 2, k))], axis=1)  # those of g
    c = np.full((count, 4), -float(radius))

    def split(w):
        w = np.ones((count, 4)) if w is None else w.reshape(count, 4)
        return w[..., None] * N, w[..., None] * G, w * c

    def solve(w):
        Nw, Gw, cw = split(w)
        null = np.linalg.svd(Nw, full_matrices=True)[0][:, :, 3]  # (count, 4)
        g = np.linalg.lstsq(
            np.einsum("kr,krj->kj", null, Gw), np.einsum("kr,kr->k", null, cw), rcond=None
        )[0]
        A_b = (np.linalg.pinv(Nw) @ (cw - Gw @ g)[..., None])[..., 0]
        return np.concatenate([A_b.reshape(-1), g])

    def residuals(z):
        return nacelle_limb_residuals(z, n_a, n_b, radius, basis_C)

    z = tukey_least_squares(solve, residuals, iterations)
    rms = float(np.sqrt(np.mean(residuals(z) ** 2)))
    return z[3 * count :], z[: 3 * count].reshape(count, 3), rms


# Simulated calibration ---------------------------------------------------------------------------
@dc.dataclass
class CalibrationReport:
    """What ``drake-servo calibrate --json`` prints.

    Args:
        max_parameter_error_m: the largest error of any identified coordinate (m) against the
            true model: base points (joint-invariant, pose-joint), platform points
            (pose-joint), the nacelle offsets d = A¹2a − A¹2b in B (nacelle).
        camera: "analytic" (computed, noise added) or "rendered" (measured in images).
        configurations_used: the configurations whose features were all measured.
        nacelle_parameters: per pair of legs, the identified and true (γ, H) of (4.29), m.
        point_error_rms_m: nacelle: rms error (x, y, z in the camera frame) of the points cA¹2i
            of every configuration by (4.31) with the nacelle's design offsets (the thesis's
            use, §4.2.2.2).
    """

    method: str
    configurations: int
    noise_deg: float
    pose_noise_m: float
    pose_noise_rad: float
    rms_residual: float
    max_parameter_error_m: float
    camera: str = "analytic"
    configurations_used: int | None = None
    joint_offsets: list[float] | None = None
    nacelle_parameters: list[dict] | None = None
    point_error_rms_m: list[float] | None = None

    def summary(self) -> dict:
        return dc.asdict(self)


def simulated_limbs(model, X_CB, xs: np.ndarray, noise_deg: float, seed: int) -> np.ndarray:
    """Camera-frame limb normals (N, legs, 2, 3) of the true legs at the configurations xs (3.9),
    each rotated by the thesis's limb noise of amplitude ``noise_deg``."""
    normals = []
    for k, x in enumerate(xs):
        legs_C = model.legs(x, X_CB)
        n = cylinder_limbs(legs_C.p_FA1, legs_C.u_F, model.leg_radius)
        if noise_deg > 0.0:
            R = limb_noise_rotations(seed, k, n.size // 3, np.deg2rad(noise_deg))
            n = (R.reshape(*n.shape[:2], 3, 3) @ n[..., None])[..., 0]
        normals.append(n)
    return np.array(normals)


def thesis_offset_basis(model, R_CB: np.ndarray, a: int, b: int) -> np.ndarray:
    """D = [x_b, −z_pa] in C with d = D (γ, H) (4.29); z_pa from the observed bar's offset
    −(H/2) z_pa of leg a (robot files). Raises when the design's d is not of that form."""
    bar = model.bar_offsets_B[a]
    d_B = model.nacelle.platform_points[a] + bar - model.nacelle.platform_points[b]
    d_B = d_B - model.bar_offsets_B[b]
    basis_B = np.column_stack([[1.0, 0.0, 0.0], bar / max(np.linalg.norm(bar), 1e-300)])
    g = np.linalg.lstsq(basis_B, d_B, rcond=None)[0]
    if not np.linalg.norm(bar) > 0.0 or np.linalg.norm(basis_B @ g - d_B) > 1e-9:
        raise IdentificationError(
            f"the {model.name}'s offset of legs {a + 1}, {b + 1} is not of the thesis's form "
            "γ x_b − H z_pa (4.29); identify a free offset (offset_model='free')"
        )
    return R_CB @ basis_B


def rendered_measurements(
    model, camera, xs: np.ndarray, supersampling: int = 2, progress=None
) -> tuple:
    """What the rendered camera measures at the configurations xs: camera-frame limb normals
    (N, legs, 2, 3) tracked in each image (from the nominal model's prediction,
    diagrams.rendered.measure_in_image),
    the target poses R_CP (N, 3, 3), p_CP (N, 3) by PnP, and which legs (N, legs) and targets
    (N,) were measured. Pixels only: the renderer's labels are not read. ``progress`` is called
    with the number of images measured so far.

    An omnidirectional camera (robots.camera.UnifiedCamera) renders through a cube of views and
    its limbs' great circles are measured from the model's prediction
    (features.omni_limb_tracking), its target through the unified model
    (features.target_detection)."""
    omni = isinstance(camera, UnifiedCamera)
    build = build_rendered_omni_camera if omni else build_rendered_camera
    diagram = build(model, camera, supersampling=supersampling)
    context = diagram.CreateDefaultContext()
    normals, legs_valid, R_CP, p_CP, target_valid = [], [], [], [], []
    for x in xs:
        diagram.GetInputPort("platform_pose").FixValue(context, x)
        grey = grey_image(diagram.GetOutputPort("color_image").Eval(context))
        if omni:
            predicted, ends, axes = predicted_sphere_limbs(model, camera, x)
            n_C, status = measure_sphere_limbs(
                grey, camera, predicted, ends, axes, model.leg_radius
            )
            target = measure_target(grey, model, camera, x)
        else:
            tracks, target = measure_in_image(grey, model, camera, x)
            n_C, status = camera_line_from_image_line(tracks.limbs, camera.K), tracks.status
        normals.append(n_C)
        legs_valid.append(status == LegStatus.VALID)
        R_CP.append(target.R_CP)
        p_CP.append(target.p_CP)
        target_valid.append(target.status == TargetStatus.VALID)
        if progress is not None:
            progress(len(target_valid))
    return (
        np.array(normals),
        np.array(legs_valid),
        np.array(R_CP),
        np.array(p_CP),
        np.array(target_valid),
    )


def _pose_joint(model, camera, xs, seed, pose_noise_m, pose_noise_rad, description, poses=None):
    X_CB = camera.X_CB
    R_BC, p_BC = camera.X_BC.rotation().matrix(), camera.X_BC.translation()
    true_b_C = model.base_points_B @ X_CB.rotation().matrix().T + X_CB.translation()
    if poses is None:  # the analytic target pose with Gaussian errors
        poses = [analytic_target_pose(model, camera, x) for x in xs]
        noise = np.random.default_rng([seed, 2])
        R_CP = np.array(
            [p[0] @ rotation_from_theta_u(pose_noise_rad * noise.normal(size=3)) for p in poses]
        )
        p_CP = np.array([p[1] + pose_noise_m * noise.normal(size=3) for p in poses])
    else:
        R_CP, p_CP = poses
    q = np.array([model.main_joints(model.joint_positions(x)) for x in xs])
    R_EP, p_EP = model.X_EP.rotation().matrix(), model.X_EP.translation()
    true_a_P = (model.nacelle.platform_points - p_EP) @ R_EP
    rng = np.random.default_rng([seed, 1])
    guess_b = true_b_C + 0.02 * rng.normal(size=true_b_C.shape)  # a rough design guess
    guess_a = true_a_P + 0.02 * rng.normal(size=true_a_P.shape)
    b_C, a_P, offsets, rms = pose_joint_identification(R_CP, p_CP, q, guess_b, guess_a)
    a_E = a_P @ R_EP.T + p_EP
    error = max(np.abs(b_C - true_b_C).max(), np.abs(a_E - model.nacelle.platform_points).max())
    legs = [
        dc.replace(leg, base_point_B=(R_BC @ b + p_BC).tolist(), platform_point=a.tolist())
        for leg, b, a in zip(description.legs, b_C, a_E, strict=True)
    ]
    return legs, rms, error, {"joint_offsets": [float(v) for v in offsets]}


def _joint_invariant(model, camera, normals, description):
    X_CB = camera.X_CB
    R_BC, p_BC = camera.X_BC.rotation().matrix(), camera.X_BC.translation()
    true_b_C = model.base_points_B @ X_CB.rotation().matrix().T + X_CB.translation()
    found, residuals = [], []
    for i in range(model.leg_count):
        A, rms_i = joint_invariant_identification(normals[:, i], model.leg_radius)
        found.append(A)
        residuals.append(rms_i)
    b_C = np.array(found)
    rms = float(np.sqrt(np.mean(np.square(residuals))))
    legs = [
        dc.replace(leg, base_point_B=(R_BC @ b + p_BC).tolist())
        for leg, b in zip(description.legs, b_C, strict=True)
    ]
    return legs, rms, float(np.abs(b_C - true_b_C).max()), {}


def _nacelle(model, camera, xs, normals, description, offset_model):
    R_CB = camera.X_CB.rotation().matrix()
    pairs = nacelle_pairs(model.nacelle.levers)
    nominal = simulated_limbs(model, camera.X_CB, xs, 0.0, 0)  # the experiment design's check
    true_A2_C = np.array([model.legs(x, camera.X_CB).p_FA2 for x in xs])
    points = model.nacelle.platform_points + model.bar_offsets_B
    legs = list(description.legs)
    residuals, errors, parameters, point_errors = [], [], [], []
    for a, b in pairs:
        basis_C = thesis_offset_basis(model, R_CB, a, b) if offset_model == "thesis" else R_CB
        d_true_B = points[a] - points[b]
        check_nacelle_design(
            nominal[:, a], nominal[:, b], model.leg_radius, basis_C, (a + 1, b + 1)
        )
        g, _, rms = nacelle_identification(
            normals[:, a], normals[:, b], model.leg_radius, basis_C, (a + 1, b + 1)
        )
        d_B = R_CB.T @ basis_C @ g
        residuals.append(rms)
        errors.append(np.abs(d_B - d_true_B).max())
        g_true = np.linalg.lstsq(basis_C, R_CB @ d_true_B, rcond=None)[0]
        names = ("gamma_m", "H_m") if offset_model == "thesis" else ("d_x_m", "d_y_m", "d_z_m")
        parameters.append(
            {
                "legs": [a + 1, b + 1],
                "identified": dict(zip(names, g.tolist(), strict=True)),
                "true": dict(zip(names, g_true.tolist(), strict=True)),
            }
        )
        A_a, A_b = nacelle_points(normals[:, a], normals[:, b], R_CB @ d_true_B, model.leg_radius)
        point_errors += [A_a - true_A2_C[:, a], A_b - true_A2_C[:, b]]
        # The pair's midpoint stays at the design's; the bar offsets are the arms' too.
        mid = 0.5 * (model.nacelle.platform_points[a] + model.nacelle.platform_points[b])
        half = 0.5 * (d_B - model.bar_offsets_B[a] + model.bar_offsets_B[b])
        legs[a] = dc.replace(legs[a], platform_point=(mid + half).tolist())
        legs[b] = dc.replace(legs[b], platform_point=(mid - half).tolist())
    point_rms = np.sqrt(np.mean(np.square(np.concatenate(point_errors)), axis=0))
    extras = {"nacelle_parameters": parameters, "point_error_rms_m": point_rms.tolist()}
    return legs, float(np.sqrt(np.mean(np.square(residuals)))), float(max(errors)), extras


def calibrate(
    robot: str,
    method: str,
    configurations: int = 64,
    noise_deg: float = 0.0,
    seed: int = 0,
    spread_m: float = 0.06,
    spread_rad: float = 0.15,
    pose_noise_m: float = 0.0,
    pose_noise_rad: float = 0.0,
    offset_model: str = "thesis",
    camera_kind: str = "analytic",
    supersampling: int = 2,
    progress=None,
):
    """Simulate the measurements of ``configurations`` configurations with the true robot and
    camera, identify with ``method``, and return (identified description, report). ``progress``
    (drake_servo.progress.Progress) is told how many rendered images are measured.

    ``camera_kind`` "rendered": the limbs and target poses are measured in rendered images
    (:func:`rendered_measurements`) instead of computed; configurations where a leg or the
    target is not measured are left out (``configurations_used``).

    Noise: the limb model (``noise_deg``) for the joint-invariant and nacelle methods; Gaussian
    errors of the measured target pose (``pose_noise_m`` per coordinate, ``pose_noise_rad`` per
    angle) for the pose-and-joint method. ``offset_model``: the nacelle's offsets as the thesis's
    γ x_b − H z_pa (4.29) or a free vector.
    """
    if method not in METHODS:
        raise ScenarioError(f"unknown method {method!r}; available: {', '.join(METHODS)}")
    if offset_model not in OFFSET_MODELS:
        raise ScenarioError(f"unknown offset model {offset_model!r}: {', '.join(OFFSET_MODELS)}")
    setup = resolve(Scenario(robot=robot))
    model, camera = setup.model, setup.camera
    if method == "nacelle":
        if model.nacelle.kind not in ("rotating_link", "rack_and_pinion") or not nacelle_pairs(
            model.nacelle.levers
        ):
            raise ScenarioError(
                "nacelle identification needs an articulated nacelle whose halves carry two "
                f"legs each (Par4, H4, I4R, I4L); the {model.name}'s is '{model.nacelle.kind}'"
            )
    elif model.actuator_kind != "leg_length":
        raise ScenarioError(
            f"{method} identification needs legs whose length is the joint (Gough-Stewart, "
            f"Space); the {model.name}'s are '{model.actuator_kind}'"
        )
    if camera_kind not in CAMERAS:
        raise ScenarioError(f"unknown camera {camera_kind!r}; available: {', '.join(CAMERAS)}")
    rendered = camera_kind == "rendered"
    if rendered and (noise_deg > 0.0 or pose_noise_m > 0.0 or pose_noise_rad > 0.0):
        raise ScenarioError("a rendered camera's noise comes from its pixels: no added noise")
    description = load_robot_description(robot)
    xs = design_configurations(setup, configurations, spread_m, spread_rad, seed)
    poses = normals = None
    if rendered:
        normals, legs_valid, R_CP, p_CP, target_valid = rendered_measurements(
            model, camera, xs, supersampling, progress
        )
        kept = target_valid if method == "pose-joint" else np.all(legs_valid, axis=1)
        xs, normals, poses = xs[kept], normals[kept], (R_CP[kept], p_CP[kept])
    if method == "pose-joint":
        legs, rms, error, extras = _pose_joint(
            model, camera, xs, seed, pose_noise_m, pose_noise_rad, description, poses
        )
    else:
        if normals is None:
            normals = simulated_limbs(model, camera.X_CB, xs, noise_deg, seed)
        if method == "joint-invariant":
            legs, rms, error, extras = _joint_invariant(model, camera, normals, description)
        else:
            legs, rms, error, extras = _nacelle(
                model, camera, xs, normals, description, offset_model
            )
    what = "platform points" if method == "nacelle" else "legs"
    identified: RobotDescription = dc.replace(
        description,
        legs=legs,
        sources={
            **description.sources,
            what: f"identified by {method} from {len(xs)} {camera_kind}-camera "
            f"configurations (seed {seed}, limb noise {noise_deg}°)",
        },
    )
    report = CalibrationReport(
        method,
        configurations,
        noise_deg,
        pose_noise_m,
        pose_noise_rad,
        rms,
        float(error),
        camera=camera_kind,
        configurations_used=len(xs),
        **extras,
    )
    return identified, report


def write_robot_file(identified: RobotDescription, report: CalibrationReport, path) -> None:
    """Write the identified description as a robot file (``--estimates``), headed by the report."""
    from pydrake.common.yaml import yaml_dump_typed

    with open(path, "w") as out:
        out.write(
            f"# Identified by drake-servo calibrate --method {report.method}: "
            f"{json.dumps(report.summary())}\n"
        )
        out.write(yaml_dump_typed(identified))
