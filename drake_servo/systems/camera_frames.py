"""What the rendered camera saw: frames with the measured features drawn over them, as images and
as a video (OpenCV), recorded during a run of the rendered loop.

Each frame shows the tracked limb segments (green for a measured leg, red with its LegStatus for
a leg that is not), the desired limbs taught at the goal (thin blue lines), and the target's
dots reprojected from the measured pose (green circles, red when the target is not measured).
On an omnidirectional camera (robots.camera.UnifiedCamera) a limb is the arc of its great
circle between its two measured points, and a desired limb the part of its great circle that
the camera sees: conics, drawn as polylines of their projected points.
"""

from __future__ import annotations

import dataclasses as dc
from pathlib import Path

import cv2
import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import Context, LeafSystem
from pydrake.systems.sensors import ImageRgba8U

from drake_servo.features.limb_tracking import LegStatus
from drake_servo.features.limbs import LIMBS_PER_LEG
from drake_servo.features.target_detection import project
from drake_servo.robots.camera import PinholeCamera, UnifiedCamera

# BGR colours.
MEASURED, LOST, DESIRED, TEXT = (40, 170, 40), (30, 30, 220), (220, 120, 30), (20, 20, 20)
# Points of a drawn arc of an omni camera's limb, and of a drawn whole great circle.
ARC_POINTS, CIRCLE_POINTS = 48, 360


@dc.dataclass(frozen=True)
class FrameRecording:
    """What to keep of the rendered frames of a run.

    Args:
        folder: where the chosen frames are written (PNG), or None.
        times: the times of the frames to write, s: the first frame at or after each, or the
            last frame of the run for times past it.
        video: path of a video of every frame (``.mp4``: MPEG-4; ``.avi``: Motion JPEG), or None.
    """

    folder: Path | None = None
    times: tuple[float, ...] = ()
    video: Path | None = None


def _image_line_ends(n: np.ndarray, width: int, height: int):
    """The two ends of the image line n · (u, v, 1) = 0 inside the image, or None."""
    a, b, c = n
    points = []
    if abs(b) > 1e-12:
        points += [(0.0, -c / b), (width - 1.0, -(c + a * (width - 1.0)) / b)]
    if abs(a) > 1e-12:
        points += [(-c / a, 0.0), (-(c + b * (height - 1.0)) / a, height - 1.0)]
    inside = [p for p in points if -0.5 <= p[0] <= width - 0.5 and -0.5 <= p[1] <= height - 0.5]
    if len(inside) < 2:
        return None
    first = inside[0]
    second = max(inside[1:], key=lambda p: np.hypot(p[0] - first[0], p[1] - first[1]))
    return first, second


def _point(p) -> tuple[int, int]:
    return round(float(p[0]) * 16), round(float(p[1]) * 16)  # 4 fractional bits (cv2 shift=4)


def limb_curves(camera: PinholeCamera, segments: np.ndarray) -> np.ndarray:
    """The image curves (legs, 2, points, 2) of limbs measured as two image points each
    (legs, 2, 2, 2): the segments themselves on a pinhole; on an omni camera, the arcs of their
    great circles between the two points (lifted to the sphere, interpolated along the chord and
    normalised onto the circle, projected; NaN outside the field of view)."""
    if not isinstance(camera, UnifiedCamera):
        return segments
    ends = camera.limb_features.lifted(segments)  # (legs, 2, 2, 3)
    t = np.linspace(0.0, 1.0, ARC_POINTS)[:, None]
    chords = (1.0 - t) * ends[..., :1, :] + t * ends[..., 1:, :]  # (legs, 2, points, 3)
    return camera.pixels(chords / np.linalg.norm(chords, axis=-1, keepdims=True))


def desired_curves(
    camera: PinholeCamera, desired_limbs: np.ndarray, width: int, height: int
) -> list[np.ndarray]:
    """The image curves (points, 2) of the desired limbs in an image of ``width`` × ``height``:
    a pinhole's image lines ⁱᵐn* between the image's borders; an omni camera's great circles
    ᶜn* where it sees them."""
    if not isinstance(camera, UnifiedCamera):
        ends = (_image_line_ends(n, width, height) for n in desired_limbs)
        return [np.array(e) for e in ends if e is not None]
    normals = camera.limb_features.camera_normals(desired_limbs).reshape(-1, 3)
    helper = np.where(np.abs(normals[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    first = np.cross(normals, helper)
    first /= np.linalg.norm(first, axis=-1, keepdims=True)
    second = np.cross(normals, first)
    angles = np.linspace(0.0, 2.0 * np.pi, CIRCLE_POINTS)[:, None, None]
    circles = np.cos(angles) * first + np.sin(angles) * second  # (points, limbs, 3)
    return list(np.swapaxes(camera.pixels(circles), 0, 1))


def _draw_curve(image: np.ndarray, points: np.ndarray, colour, thickness: int) -> None:
    """A polyline through the finite points of ``points`` (points, 2), broken where they are
    NaN (outside the field of view)."""
    finite = np.all(np.isfinite(points), axis=-1)
    breaks = np.flatnonzero(np.diff(finite.astype(np.int8))) + 1
    for run, seen in zip(np.split(points, breaks), np.split(finite, breaks), strict=True):
        if seen[0] and len(run) >= 2:
            polyline = np.round(run * 16).astype(np.int32)  # 4 fractional bits (cv2 shift=4)
            cv2.polylines(image, [polyline], False, colour, thickness, cv2.LINE_AA, 4)


def draw_features(
    image_rgba: np.ndarray,
    limbs: np.ndarray,
    status: np.ndarray,
    desired: list[np.ndarray],
    target_pixels: np.ndarray | None,
    target_measured: bool,
    time_s: float,
) -> np.ndarray:
    """A BGR image: the frame with the features drawn over it (module docstring).

    Args:
        image_rgba: the rendered frame (height × width × 4).
        limbs: the tracked limbs' image curves (legs × 2 × points × 2, px; :func:`limb_curves`).
        status: a LegStatus per leg.
        desired: the desired limbs' image curves (each points × 2; :func:`desired_curves`).
        target_pixels: the reprojected dots (dots × 2, px), or None to draw none.
        target_measured: whether the target's pose was measured in this frame.
        time_s: the frame's time, written in a corner.
    """
    image = cv2.cvtColor(np.ascontiguousarray(image_rgba[:, :, :3]), cv2.COLOR_RGB2BGR)
    for curve in desired:
        _draw_curve(image, curve, DESIRED, 1)
    for i, (leg_curves, leg_status) in enumerate(zip(limbs, status, strict=True)):
        colour = MEASURED if leg_status == LegStatus.VALID else LOST
        for curve in leg_curves:
            _draw_curve(image, curve, colour, 2)
        points = leg_curves.reshape(-1, 2)
        points = points[np.all(np.isfinite(points), axis=-1)]
        if not len(points):
            continue
        middle = points.mean(axis=0)
        label = (
            str(i + 1) if leg_status == LegStatus.VALID else f"{i + 1} {LegStatus(leg_status).name}"
        )
        cv2.putText(
            image,
            label,
            (int(middle[0]) + 8, int(middle[1])),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.5,
            colour,
            1,
            cv2.LINE_AA,
        )
    if target_pixels is not None:
        colour = MEASURED if target_measured else LOST
        for p in target_pixels:
            cv2.circle(image, _point(p), 6 * 16, colour, 1, cv2.LINE_AA, 4)
    cv2.putText(
        image, f"t = {time_s:.2f} s", (12, 24), cv2.FONT_HERSHEY_SIMPLEX, 0.6, TEXT, 1, cv2.LINE_AA
    )
    return image


class CameraFrameRecorder(LeafSystem):
    """Records the rendered frames of a run with the measured features drawn over them.

    A periodic publish event at each frame time t_k draws the image of frame k − 1 with the
    features measured in it: the extractors update their state at the start of the step after
    t_k, so at t_k they hold what they measured in frame k − 1 (whose image this system kept).
    :meth:`close` ends the video. Inputs: ``color_image``, ``limb_segments`` (two image points
    per limb: LimbExtractor's segments, OmniLimbExtractor's ``image_limbs``) and ``leg_status``,
    ``target_pose_C`` and ``target_validity`` (TargetPoseEstimator).

    Args:
        recording: what to keep.
        period: the frame period, s.
        desired_limbs: the desired limb features (legs × 2 × 3: ⁱᵐnᵢʲ* on a pinhole, ᶜnᵢʲ* on
            an omni camera), drawn in every frame.
        camera: the camera the extraction believes in, to draw the limbs and reproject the dots.
        target_points_P: the dots (dots × 3) in the target frame.
        draw_target: whether to draw the dots (the pose law's feature).
    """

    def __init__(
        self,
        recording: FrameRecording,
        period: float,
        desired_limbs: np.ndarray,
        camera: PinholeCamera,
        target_points_P: np.ndarray,
        draw_target: bool,
    ) -> None:
        super().__init__()
        self.recording = recording
        self.period = period
        self.desired_limbs = np.asarray(desired_limbs, dtype=float)
        self.camera = camera
        self._desired_curves: list[np.ndarray] | None = None  # drawn in the first frame's size
        self.target_points_P = np.asarray(target_points_P, dtype=float)
        self.draw_target = draw_target
        n = len(self.desired_limbs)
        self._image = self.DeclareAbstractInputPort(
            "color_image", AbstractValue.Make(ImageRgba8U())
        )
        self._segments = self.DeclareVectorInputPort("limb_segments", 4 * LIMBS_PER_LEG * n)
        self._status = self.DeclareVectorInputPort("leg_status", n)
        self._target = self.DeclareVectorInputPort("target_pose_C", 12)
        self._target_validity = self.DeclareVectorInputPort("target_validity", 1)
        self.DeclarePeriodicPublishEvent(period, 0.0, self._record)
        self._pending: tuple[float, np.ndarray] | None = None
        self._last: tuple[float, np.ndarray] | None = None
        self._writer: cv2.VideoWriter | None = None
        self._times_left = sorted(recording.times)
        self.written: list[Path] = []
        self.frames = 0

    def _record(self, context: Context) -> None:
        image = np.array(self._image.Eval(context).data, copy=True)
        if self._pending is not None:
            self._write(context, *self._pending)
        self._pending = (context.get_time(), image)

    def _write(self, context: Context, time_s: float, image: np.ndarray) -> None:
        n = len(self.desired_limbs)
        pose = self._target.Eval(context)
        pixels = None
        if self.draw_target:
            R_CP, p_CP = pose[3:].reshape(3, 3), pose[:3]
            camera = self.camera
            pixels = project(camera.K, R_CP, p_CP, self.target_points_P, camera.xi)[0]
        segments = self._segments.Eval(context).reshape(n, LIMBS_PER_LEG, 2, 2)
        if self._desired_curves is None:
            height, width = image.shape[:2]
            limbs = self.desired_limbs.reshape(-1, 3)
            self._desired_curves = desired_curves(self.camera, limbs, width, height)
        frame = draw_features(
            image,
            limb_curves(self.camera, segments),
            self._status.Eval(context).astype(int),
            self._desired_curves,
            pixels,
            bool(self._target_validity.Eval(context)[0] > 0.5),
            time_s,
        )
        self.frames += 1
        self._last = (time_s, frame)
        if self.recording.video is not None:
            if self._writer is None:
                self._writer = _video_writer(self.recording.video, 1.0 / self.period, frame)
            self._writer.write(frame)
        while self._times_left and time_s >= self._times_left[0] - 1e-9:
            self._times_left.pop(0)
            self._save(time_s, frame)

    def _save(self, time_s: float, frame: np.ndarray) -> None:
        if self.recording.folder is None:
            return
        path = Path(self.recording.folder) / f"camera_frame_{time_s:07.3f}s.png"
        cv2.imwrite(str(path), frame)
        if path not in self.written:
            self.written.append(path)

    def close(self) -> None:
        """Write the last drawn frame for the times past it, and finish the video file."""
        if self._times_left and self._last is not None:
            self._times_left.clear()
            self._save(*self._last)
        if self._writer is not None:
            self._writer.release()
            self._writer = None


def _video_writer(path: Path, fps: float, frame: np.ndarray) -> cv2.VideoWriter:
    codec = "MJPG" if Path(path).suffix.lower() == ".avi" else "mp4v"
    height, width = frame.shape[:2]
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*codec), fps, (width, height))
    if not writer.isOpened():
        raise OSError(f"OpenCV cannot write the video {path} with the {codec} codec")
    return writer
