"""Feature extraction: from the camera's image lines to the features the laws use."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem_

from drake_servo.features.limbs import (
    LIMBS_PER_LEG,
    leg_directions_from_limbs,
    limb_noise_rotations,
)
from drake_servo.systems import template_system


@template_system("LimbFeatureExtraction_", __name__)
def LimbFeatureExtraction_(T):
    class Impl(LeafSystem_[T]):
        """Turns the analytic camera's image limbs into the limb-law features.

        MEASURES the limb features with the ESTIMATED camera (features.limbs: a pinhole's image
        limbs ⁱᵐnᵢʲ renormalised to unit length, a unified camera's great-circle normals ᶜnᵢʲ
        from its limbs' ends lifted with K̂ and ξ̂); ESTIMATES the leg directions ᶜuᵢ in the
        camera frame from each leg's two limbs ((3.7) with K̂, then (3.10) with the sign of
        docs/conventions.md §Limb signs). Image noise enters here.

        Inputs ``image_limbs`` (the camera's, systems.camera.AnalyticCamera) and ``target_pose``
        (12), each NaN (not measured) when unconnected: a rendered camera's leg laws measure no
        target, its pose law no leg. Outputs ``limbs`` (legs × 2 × 3), ``leg_directions_C``
        (legs × 3) and ``target_pose_C`` (the measured target pose, [p_CP; R_CP row-major]).

        Sampled camera: with ``sampled`` (or noise) the features of each frame (``frame_rate_hz``)
        are held until the next, and delivered ``latency_frames`` frames late. Noise: with
        ``noise_deg`` > 0 each limb's camera-frame normal ᶜnᵢʲ (3.7, with K̂) is rotated by a
        random angle of that amplitude (features.limbs.limb_noise_rotations; the thesis's 0.2° is
        about 2 px at the end of a 600 px segment, §4.3.3; the rotated vector and the draw are the
        project's choices, docs/conventions.md §Camera), drawn from ``seed`` and the frame index.
        Otherwise the block is continuous (and the loop can be linearized by Drake).

        Args:
            leg_count: number of observed legs.
            limb_features: the limb features of the ESTIMATED camera (its ``limb_features``,
                features.limbs), with K̂ (samples, 3, 3) for a batch of independent loops (float
                only, stacked_setup), every port then holding all samples, sample-major.
            noise_deg: amplitude of the limb noise, degrees (the thesis's simulations used 0.2).
            frame_rate_hz: the camera's frame rate.
            seed: the noise's seed (one per sample for a batch).
            sampled: hold the features between frames even without noise.
            latency_frames: delay of the features, in frames (sampled camera).
        """

        def _construct(
            self,
            leg_count,
            limb_features,
            noise_deg=0.0,
            frame_rate_hz=30.0,
            seed=0,
            sampled=False,
            latency_frames=0,
            converter=None,
        ):
            LeafSystem_[T].__init__(self, converter)
            self.leg_count = leg_count
            self.limb_features = limb_features
            self.samples = np.shape(limb_features.K)[:-2]
            count = int(np.prod(self.samples))
            self.noise_deg = float(noise_deg)
            self.frame_rate_hz = float(frame_rate_hz)
            self.seed = np.asarray(seed, dtype=int)
            self.sampled = bool(sampled) or self.noise_deg > 0.0
            self.latency_frames = int(latency_frames)
            self._frame_size = count * (3 * LIMBS_PER_LEG * leg_count + 12)
            self._image_limbs = self.DeclareVectorInputPort(
                "image_limbs", count * limb_features.values_per_limb * LIMBS_PER_LEG * leg_count
            )
            self._target = self.DeclareVectorInputPort("target_pose", count * 12)
            ticket = {self._image_limbs.ticket()}
            target_ticket = {self._target.ticket()}
            if self.sampled:
                # Frames k, k−1, …, k−latency: the features of each, held until the next frame.
                self._held = self.DeclareDiscreteState(self._frame_size * (self.latency_frames + 1))
                self.DeclarePeriodicDiscreteUpdateEvent(
                    1.0 / self.frame_rate_hz, 0.0, self._sample_frame
                )
                self.DeclareInitializationDiscreteUpdateEvent(self._sample_frame)
                ticket = target_ticket = {self.discrete_state_ticket(self._held)}
            self._limbs_out = self.DeclareVectorOutputPort(
                "limbs",
                count * 3 * LIMBS_PER_LEG * leg_count,
                self._calc_limbs,
                prerequisites_of_calc=ticket,
            )
            self.DeclareVectorOutputPort(
                "leg_directions_C",
                count * 3 * leg_count,
                self._calc_directions,
                prerequisites_of_calc=ticket,
            )

            self.DeclareVectorOutputPort(
                "target_pose_C",
                count * 12,
                self._calc_target_pose,
                prerequisites_of_calc=target_ticket,
            )

        def _construct_copy(self, other, converter=None):
            Impl._construct(
                self,
                other.leg_count,
                other.limb_features,
                other.noise_deg,
                other.frame_rate_hz,
                other.seed,
                other.sampled,
                other.latency_frames,
                converter=converter,
            )

        def _measured_limbs(self, context) -> np.ndarray:
            """The limb features of the image limbs input; NaN when it is not connected (no
            leg measured: a rendered camera's pose law)."""
            shape = (*self.samples, self.leg_count, LIMBS_PER_LEG)
            if not self._image_limbs.HasValue(context):
                return np.full((*shape, 3), np.nan)
            image = self._image_limbs.Eval(context)
            per_limb = self.limb_features.values_per_limb
            return self.limb_features.measured(
                image.reshape(*shape, *((3,) if per_limb == 3 else (2, 2)))
            )

        def _sample_frame(self, context, discrete_state):
            n = self._measured_limbs(context)
            if self.noise_deg > 0.0:
                frame = round(context.get_time() * self.frame_rate_hz)
                R = np.stack(
                    [
                        limb_noise_rotations(
                            int(seed),
                            frame,
                            self.leg_count * LIMBS_PER_LEG,
                            np.deg2rad(self.noise_deg),
                        )
                        for seed in self.seed.reshape(-1)
                    ]
                ).reshape((*n.shape, 3))
                features = self.limb_features
                n_C = (R @ features.camera_normals(n)[..., None])[..., 0]
                n = features.from_camera_normals(n_C)
            newest = np.concatenate([n.reshape(-1), self._target_pose(context)])
            held = context.get_discrete_state(self._held).CopyToVector()
            if context.get_time() == 0.0:  # initialisation: as if the robot had been still
                held = np.tile(newest, self.latency_frames + 1)
            shifted = np.concatenate([newest, held[: self._frame_size * self.latency_frames]])
            discrete_state.get_mutable_vector(self._held).SetFromVector(shifted)

        def _delivered_frame(self, context) -> np.ndarray:
            held = context.get_discrete_state(self._held).CopyToVector()
            return held[self._frame_size * self.latency_frames :]

        def _limbs(self, context) -> np.ndarray:
            if self.sampled:
                frame = self._delivered_frame(context)[: self._limb_values]
                return frame.reshape(*self.samples, self.leg_count, LIMBS_PER_LEG, 3)
            return self._measured_limbs(context)

        @property
        def _limb_values(self) -> int:
            return self._frame_size - 12 * int(np.prod(self.samples))

        def _target_pose(self, context):
            """The target's pose input; NaN when it is not connected (the target not measured:
            a rendered camera's leg laws)."""
            if self._target.HasValue(context):
                return self._target.Eval(context)
            return np.full(self._target.size(), np.nan)

        def _calc_target_pose(self, context, output):
            if self.sampled:
                output.SetFromVector(self._delivered_frame(context)[self._limb_values :])
            else:
                output.SetFromVector(self._target_pose(context))

        def _calc_limbs(self, context, output):
            output.SetFromVector(self._limbs(context).reshape(-1))

        def _calc_directions(self, context, output):
            limbs = self._limbs_out.Eval(context).reshape(
                *self.samples, self.leg_count, LIMBS_PER_LEG, 3
            )
            u = leg_directions_from_limbs(limbs, self.limb_features)
            output.SetFromVector(u.reshape(-1))

    return Impl


LimbFeatureExtraction = LimbFeatureExtraction_[None]
