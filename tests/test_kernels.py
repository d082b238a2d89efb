"""The compiled float kernels (drake_servo.math.kernels) against the NumPy formulas they stand in
for (issue 17): each kernel to 1e-12 at random inputs, every block of every robot's loops at
random configurations, the checks the formulas make (raised on the kernel path too), and that the
loop does take the kernels."""

from __future__ import annotations

import contextlib
import functools

import cv2
import numpy as np
import pytest

from drake_servo.analysis.montecarlo import (
    MonteCarloStudy,
    ParameterErrors,
    sample_inputs,
    sample_setup,
)
from drake_servo.diagrams.scenario import LawConfig, Scenario, resolve, stacked_setup
from drake_servo.diagrams.servo import build_servo_diagram
from drake_servo.features import limb_tracking
from drake_servo.features.laws import LAW_NAMES
from drake_servo.features.limbs import limb_servo_matrix
from drake_servo.math import kernels
from drake_servo.math.limb_features import ImageLineLimbs, SphereLimbs
from drake_servo.math.lines import (
    camera_line_and_scale,
    cylinder_limbs,
    direction_from_limbs,
    image_line_from_camera_line,
)
from drake_servo.math.pose import coordinate_rates, rotation_from_rpy
from drake_servo.math.scalar import (
    batch_kernels_for,
    condition_numbers,
    ill_conditioned,
    kernels_disabled,
    kernels_for,
    least_squares_solution,
    normalized,
    solve,
)
from drake_servo.robots.camera import PinholeCamera
from drake_servo.robots.description import available_robots
from drake_servo.robots.legs import (
    LegGeometry,
    actuated_joint_rate_row,
    direction_interaction,
    rigid_nacelle_point_velocity_matrix,
)
from drake_servo.robots.model import UnreachablePoseError, _in_frame
from drake_servo.robots.nacelles import RigidNacelle
from drake_servo.systems.controller import TWIST_PORT
from drake_servo.systems.limb_extractor import grey_image, predicted_limb_tracks
from drake_servo.systems.rendered_camera import build_rendered_camera

TOLERANCE = 1e-12  # relative, in the 2-norm of each result
LAWS = LAW_NAMES
STATES = 10  # random configurations per robot and law


def relative_error(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-300))


def both_ways(formula, *arguments):
    """(the formula's result with the kernels, without them)."""
    fast = formula(*arguments)
    with kernels_disabled():
        reference = formula(*arguments)
    return fast, reference


def assert_same(formula, *arguments):
    fast, reference = both_ways(formula, *arguments)
    if isinstance(reference, tuple | LegGeometry):
        pairs = zip(
            (fast.u_F, fast.length) if isinstance(fast, LegGeometry) else fast,
            (reference.u_F, reference.length) if isinstance(reference, LegGeometry) else reference,
            strict=True,
        )
    else:
        pairs = [(fast, reference)]
    for a, b in pairs:
        assert relative_error(a, b) < TOLERANCE


@pytest.fixture
def rng():
    return np.random.default_rng(17)


def unit_rows(rng, *shape):
    v = rng.normal(size=(*shape, 3))
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


CAMERA_K = np.array([[800.0, 0.3, 512.0], [0.0, 790.0, 390.0], [0.0, 0.0, 1.0]])


# Each kernel against its formula ----------------------------------------------------------------
def test_the_kernels_apply_to_one_loops_float_arrays_only():
    assert kernels_for(np.zeros((6, 3)), ndim=2) is kernels
    assert kernels_for(np.zeros((2, 6, 3)), ndim=2) is None  # a batch: the NumPy formula
    assert kernels_for(np.zeros((6, 3), dtype=object), ndim=2) is None  # AutoDiffXd
    assert kernels_for(np.zeros((6, 3), dtype=int), ndim=2) is None
    with kernels_disabled():
        assert kernels_for(np.zeros((6, 3)), ndim=2) is None
    assert kernels_for(np.zeros((6, 3)), ndim=2) is kernels


def test_line_and_cylinder_kernels_match_their_formulas(rng):
    for _ in range(50):
        u_C = unit_rows(rng, 6)
        across = np.cross(u_C, unit_rows(rng, 6))  # axes 0.2 to 3 m from the optical centre
        across *= rng.uniform(0.2, 3.0, (6, 1)) / np.linalg.norm(across, axis=-1, keepdims=True)
        p_CA = across + rng.normal(size=(6, 1)) * u_C
        assert_same(cylinder_limbs, p_CA, u_C, 0.05)
        n_C = unit_rows(rng, 6, 2)
        assert_same(image_line_from_camera_line, n_C, CAMERA_K)
        assert_same(camera_line_and_scale, n_C, CAMERA_K)
        assert_same(direction_from_limbs, n_C[:, 0], n_C[:, 1])
        assert_same(normalized, rng.normal(size=(6, 2, 3)))
        assert_same(normalized, rng.normal(size=(4, 3)))


def test_limb_servo_matrix_kernel_matches_the_formula_for_both_limb_features(rng):
    for features in (ImageLineLimbs(CAMERA_K), SphereLimbs(CAMERA_K, 0.8)):
        for dof in (6, 4, 3):
            for _ in range(20):
                arguments = (
                    unit_rows(rng, 6, 2),
                    unit_rows(rng, 6, 2),
                    features,
                    unit_rows(rng, 6),
                    rng.normal(size=(6, 3)) + np.array([0.0, 0.0, 2.0]),
                    rng.normal(size=(6, 3, dof)),
                    rng.normal(size=(6, 3, dof)),
                )
                assert_same(limb_servo_matrix, *arguments)


def test_linear_algebra_kernels_match_their_formulas(rng):
    for _ in range(50):
        A, b = rng.normal(size=(36, 6)), rng.normal(size=36)
        assert_same(least_squares_solution, A, b)
        assert_same(condition_numbers, A)
        D, q = rng.normal(size=(6, 6)), rng.normal(size=6)
        assert_same(solve, D, q)
        assert_same(condition_numbers, D)


def test_ill_conditioned_decides_as_the_condition_number_does(rng):
    """The kernel's bound skips the SVD only where it proves the matrix well conditioned: every
    decision is the SVD's, also just above and below the limit and for singular matrices."""
    limit = 1e6
    U, _ = np.linalg.qr(rng.normal(size=(36, 6)))
    V, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    for target in (1.0, 10.0, 1e3, limit / 3, limit * 0.999, limit * 1.001, 3 * limit, 1e12):
        A = U @ np.diag(np.geomspace(1.0, 1.0 / target, 6)) @ V
        fast, reference = both_ways(ill_conditioned, A, limit)
        assert bool(fast) == bool(reference) == (condition_numbers(A) > limit)
    for singular in (np.zeros((36, 6)), np.outer(rng.normal(size=36), rng.normal(size=6))):
        assert bool(ill_conditioned(singular, limit))
        assert np.isinf(condition_numbers(singular)) or condition_numbers(singular) > limit


def test_ill_conditioned_decides_a_batch_as_the_condition_numbers_do(rng):
    """A batch's bound (a stack of matrices, the batched loops) skips the SVD only where it proves
    a matrix well conditioned: each decision is its SVD's, mixed in one stack and with a singular
    matrix among them (then every matrix goes to the SVD)."""
    limit = 1e6
    targets = (1.0, 10.0, 1e3, limit / 3, limit * 0.999, limit * 1.001, 3 * limit, 1e12)
    stack = []
    for target in targets * 4:
        U, _ = np.linalg.qr(rng.normal(size=(36, 6)))
        V, _ = np.linalg.qr(rng.normal(size=(6, 6)))
        stack.append(U @ np.diag(np.geomspace(1.0, 1.0 / target, 6)) @ V)
    stack = np.array(stack)
    expected = condition_numbers(stack) > limit
    assert 0 < expected.sum() < len(stack)
    np.testing.assert_array_equal(ill_conditioned(stack, limit), expected)
    with_singular = np.concatenate([stack, np.zeros((1, 36, 6))])
    np.testing.assert_array_equal(ill_conditioned(with_singular, limit), [*expected, True])
    square = stack[:, :6, :]
    np.testing.assert_array_equal(ill_conditioned(square, limit), condition_numbers(square) > limit)


def test_pose_and_leg_kernels_match_their_formulas(rng):
    for _ in range(50):
        x, V = rng.normal(size=6), rng.normal(size=6)
        x[4] = np.clip(x[4], -1.2, 1.2)  # away from the roll-pitch-yaw singularity
        assert_same(rotation_from_rpy, x[3:])
        assert_same(coordinate_rates, x, V, 6)
        p_FA2, p_FA1 = rng.normal(size=(6, 3)), rng.normal(size=(6, 3))
        for p_FR in (rng.normal(size=3), rng.normal(size=(1, 3)), rng.normal(size=(6, 3))):
            assert_same(rigid_nacelle_point_velocity_matrix, p_FA2, p_FR)
        u, G1 = unit_rows(rng, 6), rng.normal(size=(6, 3))
        for dof in (6, 4, 3):
            G12 = rng.normal(size=(6, 3, dof))
            assert_same(actuated_joint_rate_row, u, G1, G12)
            assert_same(direction_interaction, u, rng.uniform(0.5, 2.0, 6), G1, G12)
            assert_same(direction_interaction, u, 1.3, G1, G12)
        R = rotation_from_rpy(rng.normal(size=3))
        assert_same(_in_frame, p_FA1, R, rng.normal(size=3))
        assert_same(LegGeometry.between, p_FA1, p_FA2)
        nacelle = RigidNacelle(list(rng.normal(size=(6, 3))), [None] * 6)
        assert_same(nacelle.attachment_points, x)


SAMPLES = 5  # loops of a batch


def test_the_batch_kernels_apply_to_a_leading_sample_axis_with_shared_values_broadcast():
    compiled, (a, shared) = batch_kernels_for((np.zeros((4, 6, 3)), 2), (np.ones((3, 3)), 2))
    assert compiled is kernels
    assert shared.shape == (4, 3, 3) and a.shape == (4, 6, 3)
    assert batch_kernels_for((np.zeros((6, 3)), 2)) is None  # one loop: its own kernels
    assert batch_kernels_for((np.zeros((4, 6, 3)), 2), (np.zeros((5, 3, 3)), 2)) is None
    assert batch_kernels_for((np.zeros((4, 6, 3), dtype=object), 2)) is None  # AutoDiffXd
    with kernels_disabled():
        assert batch_kernels_for((np.zeros((4, 6, 3)), 2)) is None


def test_the_batch_kernels_match_their_formulas(rng):
    """Each formula on a batch of loops (a leading sample axis, some values shared by the batch)
    with the batch kernels and without, to 1e-12."""
    S = SAMPLES
    for features in (ImageLineLimbs(CAMERA_K), SphereLimbs(CAMERA_K, 0.8)):
        for dof in (6, 4, 3):
            arguments = (
                unit_rows(rng, S, 6, 2),
                unit_rows(rng, S, 6, 2),
                features,
                unit_rows(rng, S, 6),
                rng.normal(size=(S, 6, 3)) + np.array([0.0, 0.0, 2.0]),
                rng.normal(size=(S, 6, 3, dof)),
                rng.normal(size=(S, 6, 3, dof)),
            )
            assert_same(limb_servo_matrix, *arguments)
    per_sample_K = ImageLineLimbs(np.stack([CAMERA_K + k for k in range(S)]))
    assert_same(limb_servo_matrix, arguments[0], arguments[1], per_sample_K, *arguments[3:])
    x = rng.normal(size=(S, 6))
    x[:, 4] = np.clip(x[:, 4], -1.2, 1.2)
    assert_same(rotation_from_rpy, x[:, 3:])
    p_FA2, p_FA1 = rng.normal(size=(S, 6, 3)), rng.normal(size=(S, 6, 3))
    for p_FR in (rng.normal(size=3), rng.normal(size=(S, 1, 3)), rng.normal(size=(S, 6, 3))):
        assert_same(rigid_nacelle_point_velocity_matrix, p_FA2, p_FR)
    u, G1 = unit_rows(rng, S, 6), rng.normal(size=(S, 6, 3))
    for dof in (6, 4, 3):
        G12 = rng.normal(size=(S, 6, 3, dof))
        assert_same(actuated_joint_rate_row, u, G1, G12)
        assert_same(direction_interaction, u, rng.uniform(0.5, 2.0, (S, 6)), G1, G12)
        assert_same(direction_interaction, u, 1.3, G1, G12)
    R = rotation_from_rpy(rng.normal(size=(S, 3)))
    assert_same(_in_frame, p_FA1, R, rng.normal(size=(S, 3)))
    assert_same(_in_frame, p_FA1, R[0], rng.normal(size=3))
    nacelle = RigidNacelle(list(rng.normal(size=(6, 3))), [None] * 6)
    assert_same(nacelle.attachment_points, x)


def test_ill_conditioned_decides_a_batch_by_the_kernels_as_without(rng):
    limit = 1e6
    stack = []
    for target in (1.0, 1e3, limit * 0.999, limit * 1.001, 1e12) * 2:
        U, _ = np.linalg.qr(rng.normal(size=(36, 6)))
        V, _ = np.linalg.qr(rng.normal(size=(6, 6)))
        stack.append(U @ np.diag(np.geomspace(1.0, 1.0 / target, 6)) @ V)
    stack = np.array([*stack, np.zeros((36, 6))])
    fast, reference = both_ways(ill_conditioned, stack, limit)
    np.testing.assert_array_equal(fast, reference)
    np.testing.assert_array_equal(fast, [*(condition_numbers(stack[:-1]) > limit), True])


def test_pinhole_visibility_kernel_matches_the_formula(rng):
    camera = PinholeCamera(CAMERA_K, 1024, 780, None)
    points = rng.normal(size=(2000, 3)) * [1.0, 1.0, 1.0] + [0.0, 0.0, 0.5]
    for margin in (0.0, 20.0):
        fast, reference = both_ways(camera.sees, points, margin)
        np.testing.assert_array_equal(fast, reference)
        assert 0 < fast.sum() < len(points)  # points in front, behind and beside the image
    fast, reference = both_ways(camera.sees, points.reshape(-1, 2, 3))
    np.testing.assert_array_equal(fast, reference)


def test_the_kernel_paths_raise_as_the_formulas_do(rng):
    u = unit_rows(rng, 6)
    inside = 0.01 * u + np.cross(u, [1.0, 0.0, 0.0]) * 0.001  # axes 1 mm from the centre
    for path in (contextlib.nullcontext, kernels_disabled):
        with path():
            with pytest.raises(ValueError, match="inside a cylinder"):
                cylinder_limbs(inside, u, 0.05)
            with pytest.raises(ValueError, match="through the optical centre"):
                cylinder_limbs(np.zeros((6, 3)), u, 0.05)
            with pytest.raises(ValueError, match="zero vector"):
                normalized(np.zeros((6, 3)))
            with pytest.raises(ValueError, match="same plane"):
                direction_from_limbs(u, u)


# The limb tracker's kernels ---------------------------------------------------------------------
def test_the_limb_tracker_kernels_match_their_formulas(rng):
    """The robust line fit (hypotheses, IRLS with medians), the edge search along the normals
    and the occlusion test, at random inputs: points along lines with noise and outliers, sites
    across anti-aliased dark bars in noisy images, points about other legs' silhouettes."""
    for m in (2, 3, 4, 7, 17, 60, 200):
        for _ in range(20):
            t = np.sort(rng.uniform(0.0, 300.0, m))
            direction = unit_rows(rng, 1)[0, :2]
            direction /= np.linalg.norm(direction)
            points = rng.uniform(0, 1000, 2) + t[:, None] * direction
            points += rng.normal(scale=0.3, size=(m, 2))
            outliers = rng.random(m) < 0.15
            points[outliers] += rng.normal(scale=8.0, size=(outliers.sum(), 2))
            fast, reference = both_ways(limb_tracking._robust_line, points)
            for a, b in zip(fast[:2], reference[:2], strict=True):  # a point and the normal
                assert relative_error(a, b) < TOLERANCE
            np.testing.assert_allclose(fast[2], reference[2], rtol=0, atol=1e-9)  # residuals, px
            np.testing.assert_array_equal(fast[3], reference[3])

    parameters = limb_tracking.DEFAULT_PARAMETERS
    for _ in range(20):
        image = np.full((200, 300), 220, np.uint8)
        a, b = rng.uniform([20, 20], [280, 180], (2, 2))
        cv2.line(image, a.astype(int), b.astype(int), 30, int(rng.integers(3, 15)), cv2.LINE_AA)
        image = cv2.add(image, rng.integers(0, 25, image.shape, dtype=np.uint8))
        tau = (b - a) / np.linalg.norm(b - a)
        nu = np.array([-tau[1], tau[0]])
        sites = a + np.linspace(0.0, 1.0, 40)[:, None] * (b - a) + rng.normal(scale=3.0) * nu
        for normals in (nu, np.tile(nu, (40, 1))):
            assert_same(limb_tracking.edge_points, image, sites, normals, tau, parameters)

    for _ in range(50):
        segments = rng.uniform(0, 1000, (5, 2, 2, 2))
        silhouettes = limb_tracking._silhouette_edges(segments)
        points = rng.uniform(0, 1000, (100, 2))
        fast, reference = both_ways(limb_tracking._clear_of, points, silhouettes, 3.0)
        np.testing.assert_array_equal(fast, reference)
        assert 0 < fast.sum() < len(points)


def test_limb_tracking_of_rendered_frames_is_the_same_with_and_without_kernels():
    """Track the Gough-Stewart's limbs through frames rendered along its default motion: the
    same statuses, limbs and segments (to 1e-9 px) with and without the kernels."""
    setup = resolve(Scenario())
    camera = build_rendered_camera(setup.model, setup.camera)
    context = camera.CreateDefaultContext()
    frames = []
    for k in range(6):
        x = setup.start + (setup.goal - setup.start) * k / 5
        camera.GetInputPort("platform_pose").FixValue(context, x)
        frames.append((x, grey_image(camera.GetOutputPort("color_image").Eval(context)).copy()))

    def track():
        tracks = predicted_limb_tracks(setup.model, setup.camera, setup.start)
        for x, grey in frames:
            prediction = predicted_limb_tracks(setup.model, setup.camera, x)
            tracks = limb_tracking.track_limbs(
                grey, limb_tracking.restart_invalid(tracks, prediction)
            )
            yield tracks

    with kernels_disabled():
        references = list(track())
    for fast, reference in zip(track(), references, strict=True):
        np.testing.assert_array_equal(fast.status, reference.status)
        assert fast.valid.sum() >= 5
        np.testing.assert_allclose(fast.limbs, reference.limbs, rtol=0, atol=1e-9)
        np.testing.assert_allclose(fast.segments, reference.segments, rtol=0, atol=1e-9)


# Every block of every robot's loops ---------------------------------------------------------------
@functools.cache
def loop(robot: str, law: str):
    setup = resolve(Scenario(robot=robot, law=LawConfig(name=law)))
    diagram = build_servo_diagram(setup, with_loggers=False)
    return setup, diagram, diagram.CreateDefaultContext()


BLOCK_OUTPUTS = {
    "camera": ("image_limbs", "leg_visibility"),
    "extraction": ("limbs", "leg_directions_C"),
    "controller": (TWIST_PORT, "feature_error", "servo_status"),
    "inverse_kinematics": ("actuated_joint_velocities",),
}


def loop_values(setup, diagram, context, x) -> dict[str, np.ndarray]:
    """Every block output of the loop and the state derivatives at x."""
    context.SetContinuousState(x)
    values = {"derivatives": diagram.EvalTimeDerivatives(context).CopyToVector()}
    for block, ports in BLOCK_OUTPUTS.items():
        system = diagram.GetSubsystemByName(block)
        block_context = system.GetMyContextFromRoot(context)
        for port in ports:
            values[f"{block}.{port}"] = system.GetOutputPort(port).Eval(block_context).copy()
    estimation = diagram.GetSubsystemByName("estimation")
    kinematics = estimation.GetOutputPort("estimated_kinematics").Eval(
        estimation.GetMyContextFromRoot(context)
    )
    values |= {
        "legs.u": kinematics.legs.u_F,
        "legs.A2": kinematics.legs.p_FA2,
        "G1": kinematics.G1,
        "G12": kinematics.G12,
        "D": kinematics.D_inv,
        "M": kinematics.M,
    }
    return values


@pytest.mark.parametrize("robot", available_robots(variants=True))
def test_every_block_matches_the_numpy_formulas_on_every_robot_and_law(robot):
    """The blocks' outputs with and without kernels, 1e-12 relative, at random configurations
    around each robot's goal, for the three laws; the twist, joint velocities and state
    derivatives, which follow from a least-squares solution, to 1e-12 · cond(L̂)."""
    rng = np.random.default_rng(sum(map(ord, robot)))
    for law in LAWS:
        setup, diagram, context = loop(robot, law)
        spread = np.r_[np.full(3, 0.01), np.full(setup.model.dof - 3, 0.03)]
        checked = 0
        while checked < STATES:
            x = setup.start + rng.uniform(-1.0, 1.0, setup.model.dof) * spread
            try:
                setup.model.check_reachable(x)
            except UnreachablePoseError:
                continue
            fast = loop_values(setup, diagram, context, x)
            with kernels_disabled():
                reference = loop_values(setup, diagram, context, x)
            # What follows from the least-squares twist differs by rounding amplified by
            # cond(L̂) (the formulas' products are summed in another order).
            controller = diagram.GetSubsystemByName("controller")
            cond = condition_numbers(
                controller.interaction_matrix(controller.GetMyContextFromRoot(context))
            )
            for name, value in reference.items():
                solved = name in ("derivatives", f"controller.{TWIST_PORT}") or "inverse" in name
                tolerance = TOLERANCE * (float(cond) if solved else 1.0)
                assert relative_error(fast[name], value) < tolerance, (robot, law, name)
            checked += 1


def counted_kernels(monkeypatch, names) -> dict[str, int]:
    """Calls of each named kernel from now on (the kernels wrapped in counters)."""
    calls: dict[str, int] = {}
    for name in names:
        kernel = getattr(kernels, name)

        def counted(*arguments, _kernel=kernel, _name=name):
            calls[_name] = calls.get(_name, 0) + 1
            return _kernel(*arguments)

        monkeypatch.setattr(kernels, name, counted)
    return calls


def test_the_gough_stewart_limb_loop_takes_the_kernels(monkeypatch):
    """The float loop goes through the kernels it was made for (none silently bypassed)."""
    names = (
        "cylinder_limbs",
        "normalized_row_products",
        "direction_from_limbs",
        "limb_servo_matrix",
        "condition_number_exceeds",
        "least_squares_solution",
        "solve",
        "coordinate_rates_6",
        "rigid_nacelle_point_velocity_matrix",
        "actuated_joint_rate_rows",
        "direction_interaction",
        "pinhole_sees",
        "points_in_frame",
        "directions_between",
        "rigid_attachment_points",
    )
    calls = counted_kernels(monkeypatch, names)
    setup, diagram, context = loop("gough-stewart", "limbs")
    context.SetContinuousState(setup.start)
    diagram.EvalTimeDerivatives(context)
    assert set(calls) == set(names)


BATCH_KERNELS = tuple(name for name in dir(kernels) if name.startswith("batch_"))


def test_batches_of_gough_stewart_loops_take_the_batch_kernels_and_match_without(monkeypatch):
    """Batches of loops with other estimates and starts (Monte Carlo batches), one per law, go
    through every batch kernel, and their blocks give what they give without kernels (1e-12,
    the solved ones 1e-12 · cond(L̂) as above)."""
    calls = counted_kernels(monkeypatch, BATCH_KERNELS)
    for law in LAWS:
        study = MonteCarloStudy(law=law, samples=SAMPLES, errors=ParameterErrors(base_point_m=0.01))
        setups = [sample_setup(study, sample_inputs(study, i)) for i in range(SAMPLES)]
        batch = stacked_setup(setups)
        diagram = build_servo_diagram(batch, with_loggers=False)
        context = diagram.CreateDefaultContext()
        fast = loop_values(batch, diagram, context, batch.start.reshape(-1))
        with kernels_disabled():
            reference = loop_values(batch, diagram, context, batch.start.reshape(-1))
        controller = diagram.GetSubsystemByName("controller")
        cond = condition_numbers(
            controller.interaction_matrix(controller.GetMyContextFromRoot(context))
        ).max()
        for name, value in reference.items():
            solved = name in ("derivatives", f"controller.{TWIST_PORT}") or "inverse" in name
            tolerance = TOLERANCE * (cond if solved else 1.0)
            assert relative_error(fast[name], value) < tolerance, (law, name)
    assert set(calls) == set(BATCH_KERNELS)


def test_the_true_legs_are_kept_for_one_pose_only_and_read_only():
    """The camera and the plant ask the model for the legs at the same pose in turn: the second
    ask returns the first's arrays, read-only; another pose, or the NumPy path, computes anew."""
    setup, _, _ = loop("gough-stewart", "limbs")
    model = setup.model
    x = setup.start.copy()
    first = model.joint_positions(x)
    assert model.joint_positions(x.copy()) is first
    assert not first.flags.writeable
    y = x + 1e-3
    assert model.joint_positions(y) is not first
    np.testing.assert_array_equal(model.joint_positions(x), first)
    with kernels_disabled():
        fresh = model.joint_positions(x)
    assert fresh is not first and fresh.flags.writeable
    np.testing.assert_allclose(fresh, first, rtol=1e-14)
