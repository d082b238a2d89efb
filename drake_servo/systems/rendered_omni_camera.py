"""The rendered omnidirectional camera: a cube of perspective renders remapped to the unified model.

Drake renders perspective views. A central omnidirectional camera (robots.camera.UnifiedCamera)
sees the directions around its centre: its image is made from the renders of pinhole cameras at
its optical centre looking along the faces of a cube (90° each, and MARGIN pixels beyond, so that
bilinear sampling never reads across a face's edge), the faces its field of view reaches. Each
pixel of the omni image is lifted to the unit sphere (math.unified.lifted_to_sphere) and looked
up, bilinearly, in the face its direction falls on (``cv2.remap`` on the faces side by side);
directions outside the mirror's field of view are the background. As for the pinhole
(systems.rendered_camera), a real sensor integrates light over each pixel: with ``supersampling``
s > 1 the omni image is made s times finer from faces fine enough for it and each pixel is the
mean of its s × s subpixels.

The faces' resolution matches the omni image's finest: a face's focal length is the largest
number of omni pixels per radian over the field of view, along and across the radius. The scene
is lit by two lights fixed in the base, one shining down and one up (OMNI_LIGHTS, ours), instead
of the renderer's default light at each camera: the faces must see one lighting, and a light at
the centre would leave the surfaces seen at grazing angles around the camera black.
"""

from __future__ import annotations

import dataclasses as dc

import cv2
import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import LightParameter, SceneGraph
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem, OutputPort
from pydrake.systems.sensors import ImageRgba8U, RgbdSensor

from drake_servo.math.lines import intrinsic_matrix_inverse
from drake_servo.math.unified import lifted_to_sphere
from drake_servo.rendering.scene import (
    DEFAULT_APPEARANCE,
    RobotGeometry,
    SceneAppearance,
)
from drake_servo.robots.camera import PinholeCamera, UnifiedCamera
from drake_servo.systems import unowned
from drake_servo.systems.rendered_camera import (
    add_renderer,
    add_robot_scene,
    add_sensor,
    area_sampled,
)
from drake_servo.systems.scene_poses import RobotScenePoses

# Two directional lights fixed in the base, shining down and up (ours; module docstring).
OMNI_LIGHTS = [
    LightParameter(type="directional", frame="world", direction=direction, intensity=1.0)
    for direction in ([0.0, 0.0, -1.0], [0.0, 0.0, 1.0])
]
# Pixels rendered beyond each face's 90° (bilinear lookups stay within a face).
MARGIN = 2
# The cube's faces: the columns are the face camera's x, y, z axes in the omni camera's frame C
# (x right, y down, z forward for each, as every camera of the project).
FACE_ROTATIONS = {
    "front": np.eye(3),
    "right": np.array([[0.0, 0, 1], [0, 1, 0], [-1, 0, 0]]),
    "left": np.array([[0.0, 0, -1], [0, 1, 0], [1, 0, 0]]),
    "down": np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]]),
    "up": np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]]),
    "back": np.array([[-1.0, 0, 0], [0, 1, 0], [0, 0, -1]]),
}


def face_focal_length(camera: UnifiedCamera) -> float:
    """The omni image's most pixels per radian over its field of view: radially
    f (1 + ξ cos θ)/(cos θ + ξ)² and tangentially f/(cos θ + ξ) (f the larger focal length)."""
    low, high = camera.field_of_view_rad
    theta = np.linspace(low, high, 512)
    c, xi = np.cos(theta), camera.xi
    f = max(camera.K[0, 0], camera.K[1, 1])
    return float(f * np.max(np.maximum((1.0 + xi * c) / (c + xi) ** 2, 1.0 / (c + xi))))


@dc.dataclass(frozen=True)
class CubeMap:
    """Where each omni pixel is found among the rendered faces.

    Attributes: faces, the faces rendered (names of FACE_ROTATIONS), side by side in that order;
    face_size, their side (px); map_x and map_y (height, width), float32, each omni pixel's
    coordinates in the side-by-side faces (cv2.remap's maps); seen, the pixels in the field of
    view.
    """

    faces: tuple[str, ...]
    face_size: int
    map_x: np.ndarray
    map_y: np.ndarray
    seen: np.ndarray


def face_camera(camera: UnifiedCamera, face: str, size: int) -> PinholeCamera:
    """The pinhole camera of a cube face at the omni camera's centre: ``size`` px square, 90°
    across its inner size − 2·MARGIN pixels."""
    f = 0.5 * (size - 2 * MARGIN)
    c = 0.5 * (size - 1)  # our pixel centres at integers
    K = np.array([[f, 0.0, c], [0.0, f, c], [0.0, 0.0, 1.0]])
    X_CF = RigidTransform(RotationMatrix(FACE_ROTATIONS[face]), np.zeros(3))
    return PinholeCamera(K=K, width=size, height=size, X_BC=camera.X_BC.multiply(X_CF))


def cube_map(camera: UnifiedCamera, face_size: int | None = None) -> CubeMap:
    """The faces the camera's field of view reaches and the maps from its pixels into them."""
    size = face_size or int(np.ceil(2.0 * face_focal_length(camera))) + 2 * MARGIN
    u, v = np.meshgrid(np.arange(camera.width), np.arange(camera.height))
    pixels = np.stack([u, v, np.ones_like(u)], axis=-1).astype(float)
    m = pixels @ intrinsic_matrix_inverse(camera.K).T
    r2 = m[..., 0] ** 2 + m[..., 1] ** 2
    inside = 1.0 + (1.0 - camera.xi**2) * r2 >= 0.0  # the model's image disc
    m[~inside] = 0.0
    s = lifted_to_sphere(m, camera.xi)
    low, high = camera.field_of_view_rad
    seen = inside & (s[..., 2] <= np.cos(low)) & (s[..., 2] >= np.cos(high))
    names = list(FACE_ROTATIONS)
    along = np.stack([s @ FACE_ROTATIONS[name][:, 2] for name in names], axis=-1)
    nearest = np.argmax(along, axis=-1)
    faces = tuple(name for k, name in enumerate(names) if np.any(seen & (nearest == k)))
    map_x = np.full(seen.shape, -1.0, dtype=np.float32)
    map_y = np.full(seen.shape, -1.0, dtype=np.float32)
    for slot, name in enumerate(faces):
        mine = seen & (nearest == names.index(name))
        d = s[mine] @ FACE_ROTATIONS[name]  # the directions in the face camera's frame
        K = face_camera(camera, name, size).K
        uv = (d / d[:, 2:3]) @ K.T
        map_x[mine] = uv[:, 0] + slot * size
        map_y[mine] = uv[:, 1]
    return CubeMap(faces, size, map_x, map_y, seen)


class OmniRemap(LeafSystem):
    """The omni image from the cube faces' renders (:class:`CubeMap`).

    Inputs ``<face>_image`` (ImageRgba8U, one per rendered face); output ``color_image``
    (ImageRgba8U, the omni camera's size), the background where the camera does not see.
    """

    def __init__(self, camera: UnifiedCamera, cubes: CubeMap, background) -> None:
        super().__init__()
        self.camera, self.cubes = camera, cubes
        rgb = np.round(255.0 * np.asarray(background, dtype=float)[:3]).astype(np.uint8)
        self.background = np.append(rgb, np.uint8(255))  # RGBA, opaque
        size = cubes.face_size
        self._faces = [
            self.DeclareAbstractInputPort(
                f"{face}_image", AbstractValue.Make(ImageRgba8U(size, size))
            )
            for face in cubes.faces
        ]
        self.DeclareAbstractOutputPort(
            "color_image",
            lambda: AbstractValue.Make(ImageRgba8U(camera.width, camera.height)),
            unowned(self._calc),
            prerequisites_of_calc={port.ticket() for port in self._faces},
        )

    def _calc(self, context, output) -> None:
        faces = [np.asarray(port.Eval(context).data) for port in self._faces]
        atlas = np.concatenate(faces, axis=1)
        omni = cv2.remap(
            atlas,
            self.cubes.map_x,
            self.cubes.map_y,
            interpolation=cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_CONSTANT,
            borderValue=tuple(int(c) for c in self.background),
        )
        omni[~self.cubes.seen] = self.background
        image = output.get_mutable_value()
        image.resize(self.camera.width, self.camera.height)
        image.mutable_data[:] = omni


@dc.dataclass(frozen=True)
class RenderedOmniCamera:
    """The systems :func:`add_rendered_omni_camera` added.

    Args:
        sensors: the faces' RgbdSensors, by face.
        scene_graph: the SceneGraph holding the robot's geometry and the renderer.
        poses: the RobotScenePoses system that poses the geometry.
        geometry: the registered frames.
        cubes: the faces and the maps of the omni image into them.
        color_image: the camera's ImageRgba8U output (what extraction reads).
    """

    sensors: dict[str, RgbdSensor]
    scene_graph: SceneGraph
    poses: RobotScenePoses
    geometry: RobotGeometry
    cubes: CubeMap
    color_image: OutputPort


def add_rendered_omni_camera(
    builder: DiagramBuilder,
    model,
    camera: UnifiedCamera,
    platform_pose: OutputPort | None,
    appearance: SceneAppearance = DEFAULT_APPEARANCE,
    name: str = "rendered_camera",
    supersampling: int = 1,
    renderer: str = "vtk",
) -> RenderedOmniCamera:
    """Add the robot's scene (TRUE geometry), a renderer, the cube faces' sensors at the TRUE
    camera's centre and the remap to its image; the arguments are those of
    systems.rendered_camera.add_rendered_camera."""
    scene_graph, geometry, poses = add_robot_scene(
        builder, model, camera, platform_pose, appearance, name, supersampling
    )
    add_renderer(scene_graph, appearance.background, renderer, OMNI_LIGHTS)
    fine = camera.scaled(supersampling) if supersampling > 1 else camera
    cubes = cube_map(fine)
    remap = builder.AddNamedSystem(
        f"{name}_cube_remap", OmniRemap(fine, cubes, appearance.background)
    )
    sensors = {}
    for face in cubes.faces:
        sensor = add_sensor(
            builder, scene_graph, face_camera(fine, face, cubes.face_size), f"{name}_{face}"
        )
        builder.Connect(sensor.color_image_output_port(), remap.GetInputPort(f"{face}_image"))
        sensors[face] = sensor
    color_image = area_sampled(builder, remap.get_output_port(), camera, supersampling, name)
    return RenderedOmniCamera(sensors, scene_graph, poses, geometry, cubes, color_image)


def build_rendered_omni_camera(model, camera: UnifiedCamera, **options) -> Diagram:
    """A Diagram with input ``platform_pose`` and output ``color_image``; ``options`` go to
    :func:`add_rendered_omni_camera`."""
    builder = DiagramBuilder()
    rendered = add_rendered_omni_camera(builder, model, camera, None, **options)
    builder.ExportInput(rendered.poses.GetInputPort("platform_pose"), "platform_pose")
    builder.ExportOutput(rendered.color_image, "color_image")
    diagram = builder.Build()
    diagram.set_name("rendered_omni_camera")
    return diagram
