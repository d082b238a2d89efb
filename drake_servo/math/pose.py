"""Platform poses in minimal coordinates: x = (x, y, z, roll, pitch, yaw), metres and radians.

Roll-pitch-yaw is Drake's extrinsic X-Y-Z convention (``RollPitchYaw``): R = Rz(yaw) Ry(pitch)
Rx(roll). Its rates relate to the angular velocity by a matrix that is regular for
|pitch| < π/2, which covers every parallel robot's workspace.
"""

from __future__ import annotations

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.math import RigidTransform_, RollPitchYaw_, RotationMatrix_

from drake_servo.math.rotation import theta_u_from_rotation
from drake_servo.math.scalar import (
    batch_kernels_for,
    is_float_array,
    kernels_for,
    matrix_from_entries,
)

# Drake's instantiations per scalar, looked up once: a template lookup costs more than the call.
_RIGID_TRANSFORM = {T: RigidTransform_[T] for T in (float, AutoDiffXd)}
_ROLL_PITCH_YAW = {T: RollPitchYaw_[T] for T in (float, AutoDiffXd)}
_ROTATION_MATRIX = {T: RotationMatrix_[T] for T in (float, AutoDiffXd)}


def scalar_type_of(a: np.ndarray) -> type:
    """``float`` for float arrays, ``AutoDiffXd`` for object arrays."""
    return float if is_float_array(a) else AutoDiffXd


def pose_from_xyz_rpy(x) -> RigidTransform_:
    """RigidTransform_[T] of a 6-vector (x, y, z, roll, pitch, yaw); a list gives a float pose."""
    x = np.asarray(x)
    if x.dtype != object:
        x = x.astype(float)
    T = scalar_type_of(x)
    return _RIGID_TRANSFORM[T](_ROLL_PITCH_YAW[T](x[3:6]), x[0:3])


def xyz_rpy_from_pose(X) -> np.ndarray:
    """Inverse of :func:`pose_from_xyz_rpy`."""
    T = float if isinstance(X, _RIGID_TRANSFORM[float]) else AutoDiffXd
    rpy = _ROLL_PITCH_YAW[T](X.rotation()).vector()
    return np.concatenate([X.translation(), rpy])


def rpy_from_rotation_matrix(R: np.ndarray) -> np.ndarray:
    """Roll-pitch-yaw of a rotation matrix (float or AutoDiffXd), Drake's convention; of each
    matrix of a float stack (..., 3, 3)."""
    R = np.asarray(R)
    if R.ndim > 2:
        rpy = [rpy_from_rotation_matrix(matrix) for matrix in R.reshape(-1, 3, 3)]
        return np.array(rpy).reshape(*R.shape[:-2], 3)
    T = scalar_type_of(R)
    return _ROLL_PITCH_YAW[T](_ROTATION_MATRIX[T](R)).vector()


def angular_velocity_from_rpy_rate_matrix(rpy: np.ndarray) -> np.ndarray:
    """E(rpy) with ω = E(rpy) d(rpy)/dt, ω expressed in the parent frame."""
    p, y = rpy[1], rpy[2]
    cp, sp, cy, sy = np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    zero = 0.0 * p
    return np.array(
        [[cp * cy, -sy, zero], [cp * sy, cy, zero], [-sp, zero, zero + 1.0]],
        dtype=np.asarray(rpy).dtype,
    )


def rotation_from_rpy(rpy: np.ndarray) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll) (Drake's ``RollPitchYaw``) of (a stack of) roll-pitch-yaw
    vectors (..., 3): shape (..., 3, 3)."""
    rpy = np.asarray(rpy)
    if compiled := kernels_for(rpy, ndim=1):
        return compiled.rotation_from_rpy(rpy)
    if batch := batch_kernels_for((rpy, 1)):
        return batch[0].batch_rotation_from_rpy(*batch[1])
    cr, cp, cy = np.cos(rpy[..., 0]), np.cos(rpy[..., 1]), np.cos(rpy[..., 2])
    sr, sp, sy = np.sin(rpy[..., 0]), np.sin(rpy[..., 1]), np.sin(rpy[..., 2])
    return matrix_from_entries(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def rpy_rate_from_angular_velocity(rpy: np.ndarray, w: np.ndarray) -> np.ndarray:
    """d(rpy)/dt = E(rpy)⁻¹ w for the angular velocity ``w`` expressed in the parent frame (the
    inverse of :func:`angular_velocity_from_rpy_rate_matrix` in closed form; stacks (..., 3))."""
    p, y = rpy[..., 1], rpy[..., 2]
    cp, sp, cy, sy = np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    roll_rate = (cy * w[..., 0] + sy * w[..., 1]) / cp
    return np.stack(
        [roll_rate, -sy * w[..., 0] + cy * w[..., 1], w[..., 2] + sp * roll_rate], axis=-1
    )


def pose_error(X_actual, X_desired) -> tuple[float, float]:
    """(‖p − p*‖ in m, rotation angle of R*ᵀR in rad) between two float poses."""
    translation = float(np.linalg.norm(X_actual.translation() - X_desired.translation()))
    R_err = X_desired.rotation().inverse().multiply(X_actual.rotation()).matrix()
    rotation = float(np.linalg.norm(theta_u_from_rotation(R_err)))
    return translation, rotation


# Reduced coordinates of robots with fewer than 6 DOF (docs/conventions.md §Reduced coordinates) --
# dof 6: x = (x, y, z, roll, pitch, yaw), twist V = [v; ω];
# dof 4: x = (x, y, z, θ), θ about the base z axis, V = [v; ω_z] (Par4, H4, I4R, I4L);
# dof 3: x = (x, y, z), V = v (Orthoglide).
COORDINATE_NAMES = {
    6: ("x", "y", "z", "roll", "pitch", "yaw"),
    4: ("x", "y", "z", "theta"),
    3: ("x", "y", "z"),
}


def pose_from_coordinates(x, dof: int) -> RigidTransform_:
    """RigidTransform_[T] of E in B from the robot's minimal coordinates."""
    x = np.asarray(x)
    if x.dtype != object:
        x = x.astype(float)
    if dof == 6:
        return pose_from_xyz_rpy(x)
    T = scalar_type_of(x)
    if dof == 4:
        return _RIGID_TRANSFORM[T](_ROTATION_MATRIX[T].MakeZRotation(x[3]), x[:3])
    if dof == 3:
        return _RIGID_TRANSFORM[T](x[:3])
    raise ValueError(f"unsupported number of degrees of freedom: {dof}")


def rotation_of_coordinates(x: np.ndarray, dof: int) -> np.ndarray:
    """The rotation of :func:`pose_from_coordinates` as matrices, for a stack (..., dof) of
    6- or 4-DOF coordinates: (..., 3, 3)."""
    x = np.asarray(x)
    if dof == 6:
        return rotation_from_rpy(x[..., 3:6])
    yaw = x[..., 3]
    return rotation_from_rpy(np.stack([0.0 * yaw, 0.0 * yaw, yaw], axis=-1))


def coordinates_from_pose(X, dof: int) -> np.ndarray:
    """Inverse of :func:`pose_from_coordinates` (the pose must be of the robot's kind)."""
    x = xyz_rpy_from_pose(X)
    return {6: x, 4: np.r_[x[:3], x[5]], 3: x[:3]}[dof]


def coordinate_rates(x: np.ndarray, V_E_B: np.ndarray, dof: int) -> np.ndarray:
    """ẋ from the reduced twist of E (at E, expressed in B): 6 dof uses d(rpy)/dt = E(rpy)⁻¹ω.
    Stacks (..., dof) too."""
    if dof == 6 and (compiled := kernels_for(x, V_E_B, ndim=1)):
        return compiled.coordinate_rates_6(x, V_E_B)
    if dof == 6:
        rates = rpy_rate_from_angular_velocity(x[..., 3:6], V_E_B[..., 3:])
        return np.concatenate([V_E_B[..., :3], rates], axis=-1)
    return V_E_B


def twist_from_coordinate_rates_matrix(x: np.ndarray, dof: int) -> np.ndarray:
    """W(x) with V_E_B = W(x) ẋ: the identity but for E(rpy) in the rotation block (6 dof)."""
    W = np.eye(dof, dtype=np.asarray(x).dtype)
    if dof == 6:
        W[3:, 3:] = angular_velocity_from_rpy_rate_matrix(x[3:6])
    return W
