"""What a camera sees of a leg's limbs, as the limb servo uses it (thesis §3.3.3 and §3.6): one
class per camera model, each turning camera-frame limb normals ᶜnᵢʲ (math.lines.cylinder_limbs)
into the camera's limb features and back, and giving the features' rate from ᶜṅ = ᶜL τ.

- :class:`ImageLineLimbs`, a pinhole's: the image lines ⁱᵐnᵢʲ (3.7), the thesis's.
- :class:`SphereLimbs`, a central omnidirectional camera's (math.unified): the normals ᶜnᵢʲ of the
  limbs' great circles on the unit sphere.

The camera models (robots.camera) hand them out as ``limb_features``.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np

from drake_servo.math.lines import (
    camera_line_and_scale,
    camera_line_from_image_line,
    image_line_from_camera_line,
    image_line_jacobian,
    intrinsic_matrix_inverse,
    limb_ends,
)
from drake_servo.math.scalar import cross, normalized, row_times, transposed
from drake_servo.math.unified import lifted_to_sphere, unified_normalized


@dc.dataclass(frozen=True)
class ImageLineLimbs:
    """The limb features of a pinhole camera of intrinsics K (one, or one per sample (S, 3, 3)):
    the image lines ⁱᵐnᵢʲ (3.7), as the thesis's leg-limb servo uses them (§3.6).

    The camera's image of a limb (:meth:`image`) is its line ⁱᵐn; :meth:`measured` makes it the
    feature, :meth:`camera_normals` the camera-frame normal ᶜn (3.7), and
    :meth:`camera_normals_and_rate` turns ᶜṅ = ᶜL τ into the feature's rate ⁱᵐṅ = ⁱᵐJ_c ᶜL τ
    (3.69).
    """

    K: np.ndarray

    values_per_limb = 3

    def image(self, n_C: np.ndarray, legs_C, radius) -> np.ndarray:
        """The image lines (..., legs, 2, 3) of limbs of camera-frame normals n_C (3.7)."""
        return image_line_from_camera_line(n_C, self.K)

    def measured(self, image: np.ndarray) -> np.ndarray:
        """The features (..., legs, 2, 3) of the image's limbs: the lines, renormalised."""
        return normalized(image)

    def camera_normals(self, features: np.ndarray) -> np.ndarray:
        """ᶜn (..., 3) of features (..., 3), (3.7)."""
        return camera_line_from_image_line(features, self.K)

    def from_camera_normals(self, n_C: np.ndarray) -> np.ndarray:
        """The features of camera-frame normals (..., 3), (3.7)."""
        return image_line_from_camera_line(n_C, self.K)

    def camera_normals_and_rate(self, features: np.ndarray):
        """(ᶜn, a function taking ᶜL (..., 3, dof) to the features' rate matrix ⁱᵐJ_c ᶜL)."""
        n_C, scale = camera_line_and_scale(features, self.K)
        jacobian = image_line_jacobian(features, self.K, scale)
        return n_C, lambda L_C: jacobian @ L_C


@dc.dataclass(frozen=True)
class SphereLimbs:
    """The limb features of a central omnidirectional camera (math.unified; intrinsics K, one or
    one per sample, and ξ): the unit normals ᶜnᵢʲ of the limbs' great circles, the planes through
    the sphere's centre tangent to the leg, with the sign of docs/conventions.md §Limb signs.

    The camera's image of a limb (:meth:`image`, the analytic stand-in of the edge points of its
    conic) is the pixels of its two ends, the limb's points at the leg's ends A1 and A2
    (A + R ᶜn: the tangent plane touches the cylinder there); :meth:`measured` lifts them to the
    sphere with this camera's K and ξ and takes the plane through them and the centre (ours:
    with the true K and ξ it is the limb's plane exactly; with estimated ones the plane through
    the two mis-lifted ends stands for the plane a tracker would fit to the whole lifted edge).
    ᶜn moves as ᶜṅ = ᶜL τ (3.51–3.52) itself.
    """

    K: np.ndarray
    xi: float

    values_per_limb = 4

    def image(self, n_C: np.ndarray, legs_C, radius) -> np.ndarray:
        """(..., legs, 2, 2, 2): per limb the pixels of its ends at A1 and at A2."""
        ends = limb_ends(legs_C.p_FA1, legs_C.p_FA2, n_C, radius)
        m = unified_normalized(ends, self.xi)
        return row_times(m, transposed(np.asarray(self.K)))[..., :2]

    def measured(self, image: np.ndarray) -> np.ndarray:
        """ᶜn (..., legs, 2, 3) of the limbs whose ends' pixels are ``image``: n¹ ∥ s(A1) × s(A2)
        and n² ∥ s(A2) × s(A1) for the ends lifted to the sphere (the order of §Limb signs)."""
        s = self.lifted(image)
        plane = cross(s[..., 0, :], s[..., 1, :])
        sign = np.array([1.0, -1.0])[:, None]
        return normalized(plane * sign)

    def lifted(self, pixels: np.ndarray) -> np.ndarray:
        """The sphere points (..., 3) of pixels (..., 2): K⁻¹, then the unified lifting."""
        homogeneous = np.concatenate([pixels, np.ones_like(pixels[..., :1])], axis=-1)
        m = row_times(homogeneous, transposed(intrinsic_matrix_inverse(self.K)))
        return lifted_to_sphere(m, self.xi)

    def camera_normals(self, features: np.ndarray) -> np.ndarray:
        """ᶜn: the features themselves."""
        return features

    def from_camera_normals(self, n_C: np.ndarray) -> np.ndarray:
        """The features of camera-frame normals: the normals themselves."""
        return n_C

    def camera_normals_and_rate(self, features: np.ndarray):
        """(ᶜn, the identity on ᶜL): the features move as ᶜṅ = ᶜL τ."""
        return features, lambda L_C: L_C


LimbFeatures = ImageLineLimbs | SphereLimbs
