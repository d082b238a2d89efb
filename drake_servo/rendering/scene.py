"""Scene geometry of a parallel robot for Drake's renderer, posed from the robot's coordinates.

The observed legs are cylinders of the robot's true radius R on the true joint centres A1i–A2i
(docs/conventions.md §Legs). Drake's rigid shapes have a fixed size (SceneGraph cannot rescale a
registered shape), so a leg whose length is the actuated joint (the prismatic legs of the
Gough-Stewart platform) is drawn as two coaxial cylinders of radius R and of its minimum length ℓ: a
body from A1i towards A2i and a rod from A2i towards A1i. Their union is exactly the cylinder
A1i–A2i for every length L ∈ [ℓ, 2ℓ] (they overlap by 2ℓ − L ≥ 0 and neither passes the other's
end); a longer stroke, up to 3ℓ (the Space robot's legs), adds a third cylinder centred on the leg's
middle, which closes the gap [ℓ, L − ℓ] without passing either end; a leg of fixed length is one
cylinder. Each is posed through a frame (at its joint centre, or at the middle) whose z axis is u_i,
by a LeafSystem feeding SceneGraph a FramePoseVector (systems.scene_poses.RobotScenePoses).

The target of the pose law (§2.2) is a dark square plate in the target frame P carrying white
discs (the dots of ``model.target_points_P``) whose top faces lie in P's plane z = 0, the plate's
face a little below them, posed at X_BP (true geometry).

Appearance (:class:`SceneAppearance`): near-black legs on light plates and a white background.
A dark diffuse colour stays dark under any lighting, so the silhouette of a leg is a high-contrast
step exactly at the limb, whatever the shading of the cylinder (a light leg would darken towards
its limbs, where the surface turns away from the light, and shift the apparent edge inwards).
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from pydrake.geometry import (
    Box,
    Cylinder,
    FrameId,
    GeometryFrame,
    GeometryInstance,
    PerceptionProperties,
    RenderLabel,
    Rgba,
    SceneGraph,
    SourceId,
)
from pydrake.math import RigidTransform

# Render labels of the scene: ground truth for tests, and what an unlit image is coloured from
# (:func:`unlit_colours`); extraction never reads labels.
BASE_PLATE_LABEL = 100
PLATFORM_PLATE_LABEL = 101
TARGET_PLATE_LABEL = 102
TARGET_DOT_LABEL = 103


def leg_label(leg: int) -> int:
    """Render label of leg ``leg`` (0-based): leg + 1."""
    return leg + 1


@dc.dataclass(frozen=True)
class SceneAppearance:
    """Colours (RGB in [0, 1]) and plate sizes of the rendered scene.

    Args:
        leg: diffuse colour of the leg cylinders; near black (see the module docstring).
        base_plate: diffuse colour of the base plate (seen behind most of the legs).
        platform_plate: diffuse colour of the platform plate.
        background: the renderer's clear colour, where no geometry is seen.
        plate_thickness: thickness of both plates, m.
        base_margin: base plate radius beyond the farthest base joint centre, in leg radii.
        platform_inset: platform plate radius inside the nearest platform joint centre, in leg
            radii: the plate hides as little of the legs as possible from a camera above it.
        platform_max_radius: the platform plate's largest radius, m: on a wide platform (the
            Space robot's) it is a hub, which leaves the legs in view.
        target_plate: diffuse colour of the target's plate (dark, §2.2).
        target_dot: diffuse colour of the target's dots (white).
        target_margin: the target plate's border beyond the outermost dots, in dot radii.
        target_thickness: thickness of the target plate, m.
        dot_thickness: thickness of a dot (a disc whose top face is in P's plane z = 0), m.
        dot_relief: height of the dots' top faces above the target plate, m: small, so that the
            dots' rims seen obliquely do not shift their image centroids.
    """

    leg: tuple[float, float, float] = (0.06, 0.06, 0.08)
    base_plate: tuple[float, float, float] = (0.9, 0.9, 0.9)
    platform_plate: tuple[float, float, float] = (0.95, 0.95, 0.95)
    background: tuple[float, float, float] = (1.0, 1.0, 1.0)
    plate_thickness: float = 0.012
    base_margin: float = 3.0
    platform_inset: float = 2.0
    platform_max_radius: float = 0.12
    target_plate: tuple[float, float, float] = (0.05, 0.05, 0.05)
    target_dot: tuple[float, float, float] = (1.0, 1.0, 1.0)
    target_margin: float = 3.0
    target_thickness: float = 0.003
    dot_thickness: float = 0.001
    dot_relief: float = 1e-4


DEFAULT_APPEARANCE = SceneAppearance()

# Shadings of the rendered image: "lit", the render engine's colour image (diffuse surfaces under
# its lights); "unlit", each surface its diffuse colour (from the engine's label image).
SHADINGS = ("lit", "unlit")
# Render labels run from 0 to 32767 (RenderLabel's reserved values at the top).
LABEL_COUNT = 32768


def check_shading(shading: str) -> None:
    """Refuse an unknown shading (ValueError, one line)."""
    if shading not in SHADINGS:
        raise ValueError(f"unknown shading {shading!r}; available: {', '.join(SHADINGS)}")


def unlit_colours(leg_count: int, appearance: SceneAppearance = DEFAULT_APPEARANCE) -> np.ndarray:
    """The colour of every render label in an unlit image, RGBA 8-bit packed in one uint32 per
    label (LABEL_COUNT): the diffuse colour of the surfaces that carry it (legs, plates, target
    plate and dots), the background's for every other label (nothing seen)."""
    rgba = np.empty((LABEL_COUNT, 4), dtype=np.uint8)
    rgba[:] = _rgba8(appearance.background)
    for label, rgb in (
        *((leg_label(i), appearance.leg) for i in range(leg_count)),
        (BASE_PLATE_LABEL, appearance.base_plate),
        (PLATFORM_PLATE_LABEL, appearance.platform_plate),
        (TARGET_PLATE_LABEL, appearance.target_plate),
        (TARGET_DOT_LABEL, appearance.target_dot),
    ):
        rgba[label] = _rgba8(rgb)
    return rgba.view(np.uint32)[:, 0]


def _rgba8(rgb) -> np.ndarray:
    return np.round(255.0 * np.array([*rgb, 1.0])).astype(np.uint8)


@dc.dataclass(frozen=True)
class RobotGeometry:
    """What :func:`register_robot_geometry` registered: the source and its moving frames.

    Args:
        source_id: the SceneGraph source of the robot's geometry.
        body_frames: per leg, the frame of the cylinder that starts at A1i (z along u_i).
        rod_frames: per leg, the frame of the cylinder that ends at A2i (z along u_i); None for
            a leg of fixed length.
        middle_frames: per leg, the frame of the cylinder centred on the leg's middle; None
            unless the stroke exceeds twice the minimum length.
        platform_frame: the frame of the platform plate (the platform frame E).
        target_frame: the frame of the target plate and its dots (the target frame P).
    """

    source_id: SourceId
    body_frames: list[FrameId]
    rod_frames: list[FrameId | None]
    middle_frames: list[FrameId | None]
    platform_frame: FrameId
    target_frame: FrameId


def leg_length_ranges(model) -> np.ndarray:
    """[minimum, maximum] length of each observed leg element (legs, 2), m: the actuator's range
    for "leg_length" legs, the fixed length otherwise."""
    if model.actuator_kind == "leg_length":
        return np.asarray(model.ranges, dtype=float)
    return np.column_stack([model.lengths, model.lengths])


def leg_piece_length(low: float, high: float) -> float:
    """Length ℓ of the cylinders that draw a leg of length in [ℓ_min, ℓ_max]: ℓ = ℓ_min.

    Raises ValueError when ℓ_max > 3 ℓ_min: three such pieces could not cover the longest leg.
    """
    if not 0.0 < low <= high:
        raise ValueError(f"expected 0 < minimum ≤ maximum leg length, got [{low}, {high}] m")
    if high > 3.0 * low:
        raise ValueError(
            f"legs of length {low}–{high} m cannot be drawn as three cylinders of {low} m "
            "(the maximum exceeds three times the minimum)"
        )
    return low


def perception_properties(rgb, label: int) -> PerceptionProperties:
    """Renderer properties of an opaque diffuse colour ``rgb`` and a render label."""
    properties = PerceptionProperties()
    properties.AddProperty("phong", "diffuse", Rgba(*rgb, 1.0))
    properties.AddProperty("label", "id", RenderLabel(label))
    return properties


def _cylinder(radius: float, length: float, X_FG: RigidTransform, name: str, rgb, label: int):
    instance = GeometryInstance(X_FG, Cylinder(radius, length), name)
    instance.set_perception_properties(perception_properties(rgb, label))
    return instance


def _register_leg_piece(
    scene_graph: SceneGraph, source_id: SourceId, leg: int, name: str, radius, length, rgb
) -> FrameId:
    """A frame with a cylinder along its +z axis ("body", from the frame's origin A1i), its
    −z axis ("rod", up to the origin A2i), or centred on it ("middle")."""
    part = f"leg{leg + 1}_{name}"
    frame = scene_graph.RegisterFrame(source_id, GeometryFrame(part))
    offset = {"body": length / 2, "rod": -length / 2, "middle": 0.0}[name]
    X_FG = RigidTransform([0.0, 0.0, offset])
    scene_graph.RegisterGeometry(
        source_id, frame, _cylinder(radius, length, X_FG, part, rgb, leg_label(leg))
    )
    return frame


def base_plate_faces_camera(model, camera_position_B) -> bool:
    """Whether a camera at ``camera_position_B`` is on the legs' side of the base plane (that of
    the lowest base point A0i, normal z_B), the legs' side being where the platform joints are
    at the robot's reference pose. Seen from its back (a camera above a hanging robot such as
    the Par4), a solid base plate would hide the legs: a real base is an open frame there."""
    base_z = np.min(np.asarray(model.base_points_B, dtype=float)[:, 2])
    legs_z = np.mean(np.asarray(model.legs(model.home).p_FA2, dtype=float)[:, 2])
    return bool(np.sign(camera_position_B[2] - base_z) == np.sign(legs_z - base_z))


def register_robot_geometry(
    scene_graph: SceneGraph,
    model,
    appearance: SceneAppearance = DEFAULT_APPEARANCE,
    camera_position_B=None,
) -> RobotGeometry:
    """Register the legs, plates and target of ``model`` (true geometry) in ``scene_graph``.

    The base plate is a disc fixed in B whose top face holds the lowest base point A0i and whose
    rim passes ``base_margin`` leg radii beyond the farthest one — left out when a camera at
    ``camera_position_B`` would see its back (:func:`base_plate_faces_camera`); the platform
    plate a disc fixed in E whose bottom face holds the highest platform point a_i and whose rim
    passes ``platform_inset`` leg radii inside the nearest one (at most ``platform_max_radius``).
    """
    source_id = scene_graph.RegisterSource("robot")
    radius = model.leg_radius
    body_frames, rod_frames, middle_frames = [], [], []
    for i, (low, high) in enumerate(leg_length_ranges(model)):
        piece = leg_piece_length(low, high)

        def register(name: str, needed: bool, i=i, piece=piece):
            if not needed:
                return None
            return _register_leg_piece(
                scene_graph, source_id, i, name, radius, piece, appearance.leg
            )

        body_frames.append(register("body", True))
        rod_frames.append(register("rod", high > low))
        middle_frames.append(register("middle", high > 2.0 * low))

    t = appearance.plate_thickness
    base = np.asarray(model.base_points_B, dtype=float)
    platform = np.asarray(model.nacelle.platform_points, dtype=float)
    base_radius = np.max(np.linalg.norm(base[:, :2], axis=1)) + appearance.base_margin * radius
    platform_radius = min(
        np.min(np.linalg.norm(platform[:, :2], axis=1)) - appearance.platform_inset * radius,
        appearance.platform_max_radius,
    )
    if camera_position_B is None or base_plate_faces_camera(model, camera_position_B):
        X_BG = RigidTransform([0.0, 0.0, np.min(base[:, 2]) - t / 2])
        plate = _cylinder(
            base_radius, t, X_BG, "base_plate", appearance.base_plate, BASE_PLATE_LABEL
        )
        scene_graph.RegisterAnchoredGeometry(source_id, plate)
    platform_frame = scene_graph.RegisterFrame(source_id, GeometryFrame("platform"))
    X_EG = RigidTransform([0.0, 0.0, np.max(platform[:, 2]) + t / 2])
    plate = _cylinder(
        platform_radius, t, X_EG, "platform_plate", appearance.platform_plate, PLATFORM_PLATE_LABEL
    )
    scene_graph.RegisterGeometry(source_id, platform_frame, plate)
    target_frame = register_target_geometry(scene_graph, source_id, model, appearance)
    return RobotGeometry(
        source_id, body_frames, rod_frames, middle_frames, platform_frame, target_frame
    )


def register_target_geometry(
    scene_graph: SceneGraph, source_id: SourceId, model, appearance: SceneAppearance
) -> FrameId:
    """The target frame P with its dark plate (a square ``target_margin`` dot radii beyond the
    outermost dots, its face ``dot_relief`` below P's plane) and its white dots (discs of the
    target's dot radius whose top faces lie in P's plane z = 0)."""
    frame = scene_graph.RegisterFrame(source_id, GeometryFrame("target"))
    points = np.asarray(model.target_points_P, dtype=float)
    r, t = model.target_dot_radius, appearance.target_thickness
    half = np.max(np.abs(points[:, :2]), axis=0) + appearance.target_margin * r
    plate = GeometryInstance(
        RigidTransform([0.0, 0.0, -appearance.dot_relief - t / 2]),
        Box(2 * half[0], 2 * half[1], t),
        "target_plate",
    )
    plate.set_perception_properties(
        perception_properties(appearance.target_plate, TARGET_PLATE_LABEL)
    )
    scene_graph.RegisterGeometry(source_id, frame, plate)
    h = appearance.dot_thickness
    for k, p_PD in enumerate(points):
        X_PG = RigidTransform(p_PD - [0.0, 0.0, h / 2])
        dot = _cylinder(r, h, X_PG, f"target_dot{k + 1}", appearance.target_dot, TARGET_DOT_LABEL)
        scene_graph.RegisterGeometry(source_id, frame, dot)
    return frame
