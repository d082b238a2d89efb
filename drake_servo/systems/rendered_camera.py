"""The rendered camera: the robot's scene in a SceneGraph, seen by an RgbdSensor (RenderEngineVtk,
or RenderEngineGl where an X display is available: ``renderer="gl"``, or ``"auto"`` to take GL
where it can run).

The sensor sits at the camera pose X_BC of the robot's PinholeCamera; B is SceneGraph's world.
Drake's camera frame is x right, y down, z forward, as ours (docs/conventions.md §Frames). Pixel
centres: ours (and OpenCV's; the thesis does not say) are at integer coordinates, pixel (0, 0)
centred at (0, 0). CameraInfo's documentation says the same of Drake's, but RenderEngineVtk
(drake 1.51) draws a point projected at (u, v) by CameraInfo's K centred on pixel (u − ½, v − ½):
the principal point handed to CameraInfo is therefore (u0 + ½, v0 + ½). The tests measure both
facts with rendered spheres.

RenderEngineGl needs an X display (on a headless machine, Xvfb from Debian); it renders the same
images (tests/test_gl_renderer.py compares them) faster. VTK renders through EGL, or through the
X display where there is one (its GLX backend): VTK's EGL context and GL's X context collide in
one process (an X BadAccess error), VTK's GLX context and GL's do not.

The renderer samples each pixel at its centre with little anti-aliasing (FXAA): edges are
staircases, which bounds how well a nearly horizontal or vertical limb can be located from a short
visible stretch. A real sensor integrates the light over each pixel: with ``supersampling`` s > 1
the scene is rendered s times finer and each pixel is the mean of its s × s subpixels
(``cv2.resize`` with INTER_AREA), at about s² times the rendering cost. With
``supersampling_region="target"`` only the rectangle that holds the target's dots is rendered s
times finer (:class:`TargetSupersampler`; its pixels are those of the whole image rendered s times
finer, to the renderer's rounding), the rest of the image at one sample per pixel: the target's PnP
is what needs the finer sampling (docs/rendering.md), the limb tracking's errors at point sampling
are already a few hundredths of a pixel.

With ``shading="unlit"`` each surface shows its diffuse colour, without the engine's lights: the
image is the engine's label image coloured by label (rendering.scene.unlit_colours;
:class:`UnlitColoring`), supersampled and area-averaged as the lit one. The same silhouettes at
a fraction of the cost: Drake's GL engine runs its lighting shader (five light slots) at every
covered pixel, which on Mesa's llvmpipe is most of a lit frame's cost (docs/rendering.md §Speed).

With ``antialiasing="multisampling"`` (lit, the whole image, the GL engine) a supersampled image
is resolved as a GPU's multisample anti-aliasing (MSAA) does: each pixel shaded once, at its
centre (the colour and label images at the camera's resolution), its s × s subsamples' labels
(the label image s times finer, the supersampled image's) giving each surface's coverage
(:func:`multisampled_pixels`, :class:`Multisampler`). The edges are the supersampled image's at
about the point-sampled image's shading cost; inside a pixel the shading is its centre's. VTK's
colour image is already smoothed by its FXAA pass, which the resolve would blur twice: refused.
"""

from __future__ import annotations

import dataclasses as dc
import functools

import cv2
import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import (
    ClippingRange,
    ColorRenderCamera,
    DepthRange,
    DepthRenderCamera,
    LightParameter,
    MakeRenderEngineGl,
    MakeRenderEngineVtk,
    QueryObject,
    RenderCameraCore,
    RenderEngineGlParams,
    RenderEngineVtkParams,
    Rgba,
    SceneGraph,
)
from pydrake.math import RigidTransform
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem, OutputPort
from pydrake.systems.sensors import CameraInfo, ImageLabel16I, ImageRgba8U, RgbdSensor

from drake_servo.math.scalar import image_kernels
from drake_servo.rendering.engines import display_available, resolve_render_engine
from drake_servo.rendering.scene import (
    DEFAULT_APPEARANCE,
    RobotGeometry,
    SceneAppearance,
    check_shading,
    register_robot_geometry,
    unlit_colours,
)
from drake_servo.robots.camera import PinholeCamera
from drake_servo.systems import unowned
from drake_servo.systems.scene_poses import RobotScenePoses

RENDERER = "renderer"
# Depth range rendered (m): everything of a desktop robot seen from a metre or two.
NEAR, FAR = 0.02, 20.0
# Offset from our pixel coordinates (pixel centres at integers) to Drake's (centres at + ½).
PIXEL_CENTRE_OFFSET = 0.5
# Where supersampling applies: the whole image, or the target's window only.
SUPERSAMPLING_REGIONS = ("image", "target")
# How a supersampled image is anti-aliased: every subsample shaded ("supersampling"), or each
# pixel shaded once and its subsamples giving each surface's coverage ("multisampling",
# :func:`multisampled_pixels`).
ANTIALIASINGS = ("supersampling", "multisampling")
# The target's window: pixels beyond the dots' projected discs (VTK's FXAA blurs the window's own
# border), and the step its sides are rounded up to (the engines keep a render target per size).
TARGET_WINDOW_MARGIN_PX = 4
TARGET_WINDOW_STEP_PX = 16


def camera_info(camera: PinholeCamera) -> CameraInfo:
    """Drake's CameraInfo of a PinholeCamera, principal point shifted by half a pixel."""
    K = camera.K
    if K[0, 1] != 0.0:
        raise ValueError(f"Drake's CameraInfo has no skew term: α_uv = {K[0, 1]} must be 0")
    return CameraInfo(
        camera.width,
        camera.height,
        K[0, 0],
        K[1, 1],
        K[0, 2] + PIXEL_CENTRE_OFFSET,
        K[1, 2] + PIXEL_CENTRE_OFFSET,
    )


@dc.dataclass(frozen=True)
class RenderedCamera:
    """The systems and ports :func:`add_rendered_camera` added.

    Args:
        sensor: the RgbdSensor (with multisampling, the one at the camera's resolution).
        scene_graph: the SceneGraph holding the robot's geometry and the renderer.
        poses: the RobotScenePoses system that poses the geometry.
        geometry: the registered frames.
        color_image: the camera's ImageRgba8U output (what extraction reads): the sensor's, its
            area-averaged image with supersampling, or the multisampled image.
        label_image: the sensor's ImageLabel16I output, ground truth for tests only: at the
            rendered resolution (s times finer when the whole image is supersampled; the
            camera's with multisampling, whose sensor renders at the camera's resolution).
    """

    sensor: RgbdSensor
    scene_graph: SceneGraph
    poses: RobotScenePoses
    geometry: RobotGeometry
    color_image: OutputPort
    label_image: OutputPort


def add_renderer(
    scene_graph: SceneGraph,
    background=DEFAULT_APPEARANCE.background,
    renderer: str = "vtk",
    lights: list[LightParameter] | None = None,
) -> None:
    """Add the render engine ``renderer`` ("auto", "vtk" or "gl": rendering.engines; clear
    colour ``background``) to ``scene_graph`` as RENDERER, once for all its sensors; ``lights``:
    the engine's lights (None: its default, a light at each camera). Where an X display is
    available VTK renders through it (its GLX backend), so that VTK and GL engines can live in
    one process; otherwise through EGL. Returns the engine used ("vtk" or "gl")."""
    renderer = resolve_render_engine(renderer)
    options = {} if lights is None else {"lights": lights}
    if renderer == "gl":
        engine = MakeRenderEngineGl(
            RenderEngineGlParams(default_clear_color=Rgba(*background), **options)
        )
    else:
        if display_available():
            options["backend"] = "GLX"
        engine = MakeRenderEngineVtk(
            RenderEngineVtkParams(default_clear_color=list(background), **options)
        )
    scene_graph.AddRenderer(RENDERER, engine)
    return renderer


def render_camera_core(camera: PinholeCamera) -> RenderCameraCore:
    """RENDERER's camera core of ``camera`` (:func:`camera_info`, the depth range NEAR–FAR),
    at its sensor's own frame."""
    return RenderCameraCore(
        RENDERER, camera_info(camera), ClippingRange(NEAR, FAR), RigidTransform()
    )


def check_supersampling_region(region: str) -> None:
    """Refuse an unknown supersampling region (ValueError, one line)."""
    if region not in SUPERSAMPLING_REGIONS:
        raise ValueError(
            f"unknown supersampling region {region!r}; available: "
            f"{', '.join(SUPERSAMPLING_REGIONS)}"
        )


def check_antialiasing(antialiasing: str) -> None:
    """Refuse an unknown anti-aliasing (ValueError, one line)."""
    if antialiasing not in ANTIALIASINGS:
        raise ValueError(
            f"unknown antialiasing {antialiasing!r}; available: {', '.join(ANTIALIASINGS)}"
        )


def check_multisampling(
    supersampling: int, supersampling_region: str, shading: str, renderer: str
) -> None:
    """Refuse multisampling where it does not apply (ValueError, one line); ``renderer``: the
    engine used, "vtk" or "gl"."""
    if supersampling < 2:
        raise ValueError(
            f"antialiasing 'multisampling' needs supersampling 2 or more, got {supersampling!r}: "
            "with one sample per pixel there is no coverage to resolve"
        )
    if supersampling_region != "image":
        raise ValueError(
            "antialiasing 'multisampling' applies to the whole image, not the supersampling "
            f"region {supersampling_region!r}: ask for supersampling region 'image' "
            "(--supersampling-region image)"
        )
    if shading != "lit":
        raise ValueError(
            "antialiasing 'multisampling' applies to a lit image: an unlit one is coloured by "
            "surface, and its supersampling is the same image"
        )
    if renderer != "gl":
        raise ValueError(
            "antialiasing 'multisampling' needs the GL engine (renderer 'gl', an X display): "
            "VTK's colour image is already smoothed by its FXAA pass, which the resolve would "
            "blur twice"
        )


def add_sensor(
    builder: DiagramBuilder, scene_graph: SceneGraph, camera: PinholeCamera, name: str
) -> RgbdSensor:
    """An RgbdSensor of RENDERER at the camera pose X_BC with the camera's intrinsics
    (:func:`camera_info`), wired to ``scene_graph``."""
    core = render_camera_core(camera)
    sensor = builder.AddNamedSystem(
        name,
        RgbdSensor(
            scene_graph.world_frame_id(),
            camera.X_BC,
            ColorRenderCamera(core, show_window=False),
            DepthRenderCamera(core, DepthRange(NEAR, FAR)),
        ),
    )
    builder.Connect(scene_graph.get_query_output_port(), sensor.query_object_input_port())
    return sensor


def add_camera_sensor(
    builder: DiagramBuilder,
    scene_graph: SceneGraph,
    camera: PinholeCamera,
    background=DEFAULT_APPEARANCE.background,
    name: str = "rendered_camera",
    renderer: str = "vtk",
) -> RgbdSensor:
    """Add a renderer (:func:`add_renderer`) to ``scene_graph`` and an RgbdSensor at the camera
    pose X_BC with the camera's intrinsics (:func:`add_sensor`), wired to it."""
    add_renderer(scene_graph, background, renderer)
    return add_sensor(builder, scene_graph, camera, name)


class AreaSampler(LeafSystem):
    """An image ``factor`` times smaller than its input, each pixel the mean of a
    ``factor`` × ``factor`` block (the light a sensor's pixel integrates).

    Input ``fine_image`` and output ``color_image``: ImageRgba8U.
    """

    def __init__(self, width: int, height: int, factor: int) -> None:
        super().__init__()
        self.width, self.height, self.factor = width, height, factor
        self._fine = self.DeclareAbstractInputPort(
            "fine_image", AbstractValue.Make(ImageRgba8U(width * factor, height * factor))
        )
        self.DeclareAbstractOutputPort(
            "color_image",
            lambda: AbstractValue.Make(ImageRgba8U(width, height)),
            unowned(self._calc),
            prerequisites_of_calc={self._fine.ticket()},
        )

    def _calc(self, context, output) -> None:
        fine = np.asarray(self._fine.Eval(context).data)
        image = output.get_mutable_value()
        image.resize(self.width, self.height)
        image.mutable_data[:] = cv2.resize(
            fine, (self.width, self.height), interpolation=cv2.INTER_AREA
        )


def unlit_pixels(labels: ImageLabel16I, colours: np.ndarray) -> np.ndarray:
    """The unlit RGBA pixels (h, w, 4) of a label image: each pixel the colour its label has in
    ``colours`` (rendering.scene.unlit_colours)."""
    label = np.asarray(labels.data)[..., 0]
    return colours[label].view(np.uint8).reshape(*label.shape, 4)


class UnlitColoring(LeafSystem):
    """The unlit colour image of a label image (:func:`unlit_pixels`).

    Input ``label_image`` (ImageLabel16I) and output ``color_image`` (ImageRgba8U), both
    ``width`` × ``height``; ``colours``: rendering.scene.unlit_colours.
    """

    def __init__(self, width: int, height: int, colours: np.ndarray) -> None:
        super().__init__()
        self.width, self.height, self._colours = width, height, colours
        self._labels = self.DeclareAbstractInputPort(
            "label_image", AbstractValue.Make(ImageLabel16I(width, height))
        )
        self.DeclareAbstractOutputPort(
            "color_image",
            lambda: AbstractValue.Make(ImageRgba8U(width, height)),
            unowned(self._calc),
            prerequisites_of_calc={self._labels.ticket()},
        )

    def _calc(self, context, output) -> None:
        image = output.get_mutable_value()
        image.resize(self.width, self.height)
        image.mutable_data[:] = unlit_pixels(self._labels.Eval(context), self._colours)


# Neighbourhood (pixels each side) where a multisampled subsample looks for a pixel centre that
# sees its surface (:func:`multisampled_pixels`).
MULTISAMPLE_REACH = 2


@functools.cache
def subsample_neighbour_offsets(factor: int) -> np.ndarray:
    """(factor², (2·MULTISAMPLE_REACH + 1)², 2) int64, read-only (computed once per factor): for
    each subsample k of a pixel (row k // factor, column k % factor of its factor × factor
    block), the (row, column) offsets of the pixels around it, nearest centre first (ties in
    row-major order)."""
    reach = np.arange(-MULTISAMPLE_REACH, MULTISAMPLE_REACH + 1)
    offsets = np.stack(np.meshgrid(reach, reach, indexing="ij"), axis=-1).reshape(-1, 2)
    position = (np.arange(factor) + 0.5) / factor - 0.5  # a subsample's, from its pixel centre
    order = []
    for k in range(factor * factor):
        at = np.array([position[k // factor], position[k % factor]])
        order.append(offsets[np.argsort(((offsets - at) ** 2).sum(axis=1), kind="stable")])
    ordered = np.stack(order)
    ordered.flags.writeable = False
    return ordered


def multisampled_pixels(
    colour: np.ndarray, labels: np.ndarray, fine_labels: np.ndarray, colours: np.ndarray
) -> np.ndarray:
    """A multisampled image (h, w, 4) uint8: each pixel shaded once, at its centre, and its s × s
    subsamples giving each surface's coverage, as a GPU's multisample anti-aliasing (MSAA)
    resolves it.

    ``colour`` (h, w, 4) and ``labels`` (h, w) are the engine's colour and label images at the
    pixel centres, ``fine_labels`` (s·h, s·w) the label image s times finer (the subsamples, the
    supersampled image's), ``colours`` the colour of each render label
    (rendering.scene.unlit_colours). A pixel whose subsamples all see the surface its centre sees
    keeps its colour; in the others, a subsample takes the colour of the nearest pixel centre
    within MULTISAMPLE_REACH pixels that sees its surface (its own centre first when it does;
    :func:`subsample_neighbour_offsets`), or its surface's diffuse colour when none does, and the
    pixel is the mean of its subsamples' colours (rounded half up).
    """
    colour, labels, fine_labels = (np.ascontiguousarray(a) for a in (colour, labels, fine_labels))
    h, w = labels.shape
    factor = fine_labels.shape[0] // h
    if labels.dtype != np.int16 or fine_labels.dtype != np.int16 or colour.dtype != np.uint8:
        raise ValueError(
            "multisampled_pixels wants uint8 colours and int16 labels (Drake's images), got "
            f"{colour.dtype}, {labels.dtype}, {fine_labels.dtype}"
        )
    if factor < 1 or fine_labels.shape != (factor * h, factor * w) or colour.shape != (h, w, 4):
        raise ValueError(
            f"multisampled_pixels: colour {colour.shape}, labels {labels.shape} and subsample "
            f"labels {fine_labels.shape} are not (h, w, 4), (h, w) and (s·h, s·w)"
        )
    rgba = colours.view(np.uint8).reshape(-1, 4)
    offsets = subsample_neighbour_offsets(factor)
    if kernels := image_kernels():
        return kernels.multisampled_pixels(colour, labels, fine_labels, rgba, offsets)
    count = factor * factor
    blocks = fine_labels.reshape(h, factor, w, factor).transpose(0, 2, 1, 3).reshape(h, w, count)
    rows, cols = np.nonzero(np.any(blocks != labels[..., None], axis=-1))
    total = np.zeros((rows.size, 4), dtype=np.int64)
    for k in range(count):
        wanted = blocks[rows, cols, k]
        found = rgba[wanted].astype(np.int64)
        pending = np.ones(rows.size, dtype=bool)
        for row_offset, column_offset in offsets[k]:
            r, c = rows + row_offset, cols + column_offset
            match = pending & (r >= 0) & (r < h) & (c >= 0) & (c < w)
            match[match] = labels[r[match], c[match]] == wanted[match]
            found[match] = colour[r[match], c[match]]
            pending &= ~match
        total += found
    out = colour.copy()
    out[rows, cols] = (total + count // 2) // count
    return out


class Multisampler(LeafSystem):
    """The camera's multisampled image (:func:`multisampled_pixels`).

    Inputs ``color_image`` (ImageRgba8U) and ``label_image`` (ImageLabel16I), the camera's size,
    and ``fine_label_image`` (ImageLabel16I, ``factor`` times finer); output ``color_image``
    (ImageRgba8U); ``colours``: rendering.scene.unlit_colours.
    """

    def __init__(self, width: int, height: int, factor: int, colours: np.ndarray) -> None:
        super().__init__()
        self.width, self.height, self.factor, self._colours = width, height, factor, colours
        self._colour = self.DeclareAbstractInputPort(
            "color_image", AbstractValue.Make(ImageRgba8U(width, height))
        )
        self._labels = self.DeclareAbstractInputPort(
            "label_image", AbstractValue.Make(ImageLabel16I(width, height))
        )
        self._fine_labels = self.DeclareAbstractInputPort(
            "fine_label_image", AbstractValue.Make(ImageLabel16I(factor * width, factor * height))
        )
        self.DeclareAbstractOutputPort(
            "color_image",
            lambda: AbstractValue.Make(ImageRgba8U(width, height)),
            unowned(self._calc),
            prerequisites_of_calc={
                self._colour.ticket(),
                self._labels.ticket(),
                self._fine_labels.ticket(),
            },
        )

    def _calc(self, context, output) -> None:
        image = output.get_mutable_value()
        image.resize(self.width, self.height)
        image.mutable_data[:] = multisampled_pixels(
            np.asarray(self._colour.Eval(context).data),
            np.asarray(self._labels.Eval(context).data)[..., 0],
            np.asarray(self._fine_labels.Eval(context).data)[..., 0],
            self._colours,
        )


class TargetSupersampler(LeafSystem):
    """The camera's image with the target's window rendered ``factor`` times finer and each of
    its pixels the mean of its ``factor`` × ``factor`` subpixels (AreaSampler's integration,
    where the target's PnP reads it).

    The window is the rectangle of whole pixels that holds every dot's projected disc with
    TARGET_WINDOW_MARGIN_PX to spare and the principal point (Drake's CameraInfo wants the
    principal point inside the image; the window is a camera of its own: the fine camera's
    intrinsics shifted to the window, at the same pose). It is placed where the TRUE target is,
    read from the scene's query object: the simulation renders finely where the measurement
    needs it, as adaptive quadrature refines where the integrand varies. Its sides are rounded
    up to TARGET_WINDOW_STEP_PX (within the image); with a dot behind the camera or no dot in the
    image, the image is passed on as it is.

    Inputs ``color_image`` (ImageRgba8U, the camera's size) and ``query_object`` (the scene
    graph's); output ``color_image``.

    Args:
        camera: the camera (TRUE), whose image ``color_image`` is.
        target_frame: the scene's target frame P (rendering.scene.RobotGeometry).
        world_frame: the scene graph's world frame B, the camera's parent.
        target_points_P: the dots' centres in P (N×3).
        dot_radius: the dots' radius, m.
        factor: subpixels per pixel side in the window.
        colours: for an unlit image, the colour of each render label
            (rendering.scene.unlit_colours); None: lit.
    """

    def __init__(
        self,
        camera: PinholeCamera,
        target_frame,
        world_frame,
        target_points_P: np.ndarray,
        dot_radius: float,
        factor: int,
        colours: np.ndarray | None = None,
    ) -> None:
        super().__init__()
        self.camera, self.factor, self._colours = camera, factor, colours
        self._target_frame, self._world_frame = target_frame, world_frame
        self._points_P = np.asarray(target_points_P, dtype=float)
        self._dot_radius = float(dot_radius)
        self._fine = camera.scaled(factor)
        self._image = self.DeclareAbstractInputPort(
            "color_image", AbstractValue.Make(ImageRgba8U(camera.width, camera.height))
        )
        self._query = self.DeclareAbstractInputPort(
            "query_object", AbstractValue.Make(QueryObject())
        )
        self.DeclareAbstractOutputPort(
            "color_image",
            lambda: AbstractValue.Make(ImageRgba8U(camera.width, camera.height)),
            unowned(self._calc),
            prerequisites_of_calc={self._image.ticket(), self._query.ticket()},
        )

    def window(self, X_CP: RigidTransform) -> tuple[int, int, int, int] | None:
        """(column, row, width, height) of the target's window for the target at X_CP (in the
        camera frame), or None (a dot behind the camera, or none in the image)."""
        camera = self.camera
        p_C = self._points_P @ X_CP.rotation().matrix().T + X_CP.translation()
        depth = p_C[:, 2] - self._dot_radius
        if np.any(depth <= NEAR):
            return None
        uv = camera.pixels(p_C)
        size = np.array([camera.width, camera.height])
        if not np.any(np.all((uv >= 0) & (uv <= size - 1), axis=1)):
            return None
        disc = np.max(camera.K[0, 0] * self._dot_radius / depth) + TARGET_WINDOW_MARGIN_PX
        centre = camera.K[:2, 2]
        low = np.floor(np.minimum(uv.min(axis=0) - disc, centre - 1.0))
        high = np.ceil(np.maximum(uv.max(axis=0) + disc, centre + 1.0))
        low, high = np.clip(low, 0, size - 1), np.clip(high, 0, size - 1)
        step = TARGET_WINDOW_STEP_PX
        extent = np.minimum(np.ceil((high - low + 1) / step) * step, size)
        low = np.minimum(low, size - extent)
        return int(low[0]), int(low[1]), int(extent[0]), int(extent[1])

    def window_in_scene(self, query: QueryObject) -> tuple[int, int, int, int] | None:
        """:meth:`window` for the target where the scene's ``query`` object has it."""
        return self.window(self.camera.X_CB @ query.GetPoseInWorld(self._target_frame))

    def window_camera(self, column: int, row: int, width: int, height: int) -> PinholeCamera:
        """The camera that renders the window (column, row, width, height) ``factor`` times
        finer: the fine camera's image cropped to it."""
        K = self._fine.K.copy()
        K[:2, 2] -= self.factor * np.array([column, row])
        return dc.replace(self._fine, K=K, width=self.factor * width, height=self.factor * height)

    def _calc(self, context, output) -> None:
        image = output.get_mutable_value()
        image.resize(self.camera.width, self.camera.height)
        pixels = image.mutable_data
        pixels[:] = np.asarray(self._image.Eval(context).data)
        query = self._query.Eval(context)
        window = self.window_in_scene(query)
        if window is None:
            return
        column, row, width, height = window
        fine_camera = ColorRenderCamera(
            render_camera_core(self.window_camera(*window)), show_window=False
        )
        if self._colours is None:
            fine = np.asarray(
                query.RenderColorImage(fine_camera, self._world_frame, self.camera.X_BC).data
            )
        else:
            labels = query.RenderLabelImage(fine_camera, self._world_frame, self.camera.X_BC)
            fine = unlit_pixels(labels, self._colours)
        pixels[row : row + height, column : column + width] = cv2.resize(
            fine, (width, height), interpolation=cv2.INTER_AREA
        )


def add_robot_scene(
    builder: DiagramBuilder,
    model,
    camera: PinholeCamera,
    platform_pose: OutputPort | None,
    appearance: SceneAppearance,
    name: str,
    supersampling: int,
) -> tuple[SceneGraph, RobotGeometry, RobotScenePoses]:
    """The robot's scene (TRUE geometry) for a camera at ``camera``'s pose: a SceneGraph, its
    registered geometry and the RobotScenePoses system posing it (from ``platform_pose`` when
    given), named after ``name``; ``supersampling`` checked for the sensors to come."""
    if not (isinstance(supersampling, int) and supersampling >= 1):
        raise ValueError(f"supersampling must be a positive integer, got {supersampling!r}")
    scene_graph = builder.AddNamedSystem(f"{name}_scene_graph", SceneGraph())
    geometry = register_robot_geometry(scene_graph, model, appearance, camera.X_BC.translation())
    poses = builder.AddNamedSystem(f"{name}_poses", RobotScenePoses(model, geometry))
    if platform_pose is not None:
        builder.Connect(platform_pose, poses.GetInputPort("platform_pose"))
    builder.Connect(
        poses.GetOutputPort("geometry_pose"), scene_graph.get_source_pose_port(geometry.source_id)
    )
    return scene_graph, geometry, poses


def area_sampled(
    builder: DiagramBuilder, image: OutputPort, camera: PinholeCamera, supersampling: int, name: str
) -> OutputPort:
    """``image``, rendered ``supersampling`` times finer than ``camera``, averaged to its size by
    an :class:`AreaSampler` (``image`` itself for supersampling 1)."""
    if supersampling == 1:
        return image
    sampler = builder.AddNamedSystem(
        f"{name}_area_sampler", AreaSampler(camera.width, camera.height, supersampling)
    )
    builder.Connect(image, sampler.get_input_port())
    return sampler.get_output_port()


def add_rendered_camera(
    builder: DiagramBuilder,
    model,
    camera: PinholeCamera,
    platform_pose: OutputPort | None,
    appearance: SceneAppearance = DEFAULT_APPEARANCE,
    name: str = "rendered_camera",
    supersampling: int = 1,
    renderer: str = "vtk",
    supersampling_region: str = "image",
    shading: str = "lit",
    antialiasing: str = "supersampling",
) -> RenderedCamera:
    """Add the robot's scene (TRUE geometry), a renderer and the sensor (TRUE camera).

    Args:
        builder: the diagram builder.
        model: the ParallelRobotModel (true geometry).
        camera: intrinsics, image size and pose X_BC of the camera.
        platform_pose: an output port of the robot's coordinates (6 DOF: x, y, z, roll, pitch,
            yaw of E in B), or None to leave the input ``platform_pose`` of ``poses`` free.
        appearance: colours of the scene.
        name: the sensor's name; the other systems are named after it.
        supersampling: render this many times finer and average (module docstring).
        renderer: Drake's render engine, "auto", "vtk" or "gl" (module docstring).
        supersampling_region: "image" (the whole image supersampled) or "target" (the
            target's window only: :class:`TargetSupersampler`).
        shading: "lit" (the engine's colour image) or "unlit" (each surface its diffuse
            colour, from the engine's label image: module docstring).
        antialiasing: "supersampling" (every subsample shaded) or "multisampling" (each pixel
            shaded once, the subsamples' labels giving the coverage: :class:`Multisampler`;
            lit, the whole image).
    """
    check_supersampling_region(supersampling_region)
    check_shading(shading)
    check_antialiasing(antialiasing)
    renderer = resolve_render_engine(renderer)
    if antialiasing == "multisampling":
        check_multisampling(supersampling, supersampling_region, shading, renderer)
    colours = None if shading == "lit" else unlit_colours(model.leg_count, appearance)
    scene_graph, geometry, poses = add_robot_scene(
        builder, model, camera, platform_pose, appearance, name, supersampling
    )
    whole = supersampling if supersampling_region == "image" else 1
    fine = camera.scaled(whole) if whole > 1 else camera
    if antialiasing == "multisampling":
        sensor = add_camera_sensor(
            builder, scene_graph, camera, appearance.background, name, renderer
        )
        subsamples = add_sensor(builder, scene_graph, fine, f"{name}_subsamples")
        multisampler = builder.AddNamedSystem(
            f"{name}_multisampler",
            Multisampler(
                camera.width, camera.height, whole, unlit_colours(model.leg_count, appearance)
            ),
        )
        builder.Connect(sensor.color_image_output_port(), multisampler.GetInputPort("color_image"))
        builder.Connect(sensor.label_image_output_port(), multisampler.GetInputPort("label_image"))
        builder.Connect(
            subsamples.label_image_output_port(), multisampler.GetInputPort("fine_label_image")
        )
        return RenderedCamera(
            sensor,
            scene_graph,
            poses,
            geometry,
            multisampler.get_output_port(),
            sensor.label_image_output_port(),
        )
    sensor = add_camera_sensor(builder, scene_graph, fine, appearance.background, name, renderer)
    rendered = sensor.color_image_output_port()
    if colours is not None:
        coloring = builder.AddNamedSystem(
            f"{name}_unlit_coloring", UnlitColoring(fine.width, fine.height, colours)
        )
        builder.Connect(sensor.label_image_output_port(), coloring.get_input_port())
        rendered = coloring.get_output_port()
    color_image = area_sampled(builder, rendered, camera, whole, name)
    if supersampling_region == "target" and supersampling > 1:
        window = builder.AddNamedSystem(
            f"{name}_target_supersampler",
            TargetSupersampler(
                camera,
                geometry.target_frame,
                scene_graph.world_frame_id(),
                model.target_points_P,
                model.target_dot_radius,
                supersampling,
                colours,
            ),
        )
        builder.Connect(color_image, window.GetInputPort("color_image"))
        builder.Connect(scene_graph.get_query_output_port(), window.GetInputPort("query_object"))
        color_image = window.GetOutputPort("color_image")
    return RenderedCamera(
        sensor,
        scene_graph,
        poses,
        geometry,
        color_image,
        sensor.label_image_output_port(),
    )


def build_rendered_camera(model, camera: PinholeCamera, **options) -> Diagram:
    """A Diagram with input ``platform_pose`` and outputs ``color_image`` and ``label_image``
    (ground truth for tests only); ``options`` go to :func:`add_rendered_camera`."""
    builder = DiagramBuilder()
    rendered = add_rendered_camera(builder, model, camera, None, **options)
    builder.ExportInput(rendered.poses.GetInputPort("platform_pose"), "platform_pose")
    builder.ExportOutput(rendered.color_image, "color_image")
    builder.ExportOutput(rendered.label_image, "label_image")
    diagram = builder.Build()
    diagram.set_name("rendered_camera")
    return diagram
