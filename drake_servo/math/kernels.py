"""Compiled float kernels (numba) of the analytic loop's hottest formulas, for one loop, of
the limb tracker's per-limb arithmetic (features.limb_tracking), for one limb, and the rendered
camera's multisample resolve (systems.rendered_camera.multisampled_pixels), for one image.

The scalar-generic NumPy formulas stay the definitions: they serve AutoDiffXd (``Linearize``),
batches of loops and every other caller. When the values are plain floats of one loop (no sample
axes), the formulas hand them to the kernel of the same name here, which computes the same
quantities with explicit loops and no temporaries: one call instead of tens of small NumPy
operations on 3-vectors, whose per-call overhead, not their arithmetic, is the loop's cost
(docs/speed.md). ``tests/test_kernels.py`` checks every kernel against its formula to 1e-12 at
random configurations of every robot, and the whole loop with and without them.

Loaded on first use (numba's import and the cached machine code cost a few tenths of a second;
the first compilation on a machine, a few seconds, is cached next to this file or in numba's
user cache). ``DRAKE_SERVO_KERNELS=0`` in the environment, or :func:`disabled`, turns them off.
"""

from __future__ import annotations

import numba
import numpy as np

_jit = numba.njit(cache=True, nogil=True, error_model="numpy")  # x/0: inf or NaN, as NumPy


@_jit
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@_jit
def _store_unit(u, lengths, i, d0, d1, d2):
    """Row i of u ← d/‖d‖, lengths[i] ← ‖d‖."""
    length = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    lengths[i] = length
    u[i, 0], u[i, 1], u[i, 2] = d0 / length, d1 / length, d2 / length


@_jit
def cylinder_limbs(p_CA, u_C, radius):
    """math.lines.cylinder_limbs (3.8)–(3.9) for legs (n, 3): the limbs (n, 2, 3) and
    each axis's distance to the optical centre (n,) (the caller checks them against R)."""
    n_legs = p_CA.shape[0]
    limbs = np.empty((n_legs, 2, 3))
    distances = np.empty(n_legs)
    for i in range(n_legs):
        a0, a1, a2 = p_CA[i, 0], p_CA[i, 1], p_CA[i, 2]
        u0, u1, u2 = u_C[i, 0], u_C[i, 1], u_C[i, 2]
        m0, m1, m2 = _cross(a0, a1, a2, u0, u1, u2)
        d = np.sqrt(m0 * m0 + m1 * m1 + m2 * m2)
        distances[i] = d
        n0, n1, n2 = m0 / d, m1 / d, m2 / d
        sin_phi = radius / d
        cos_phi = np.sqrt(d * d - radius * radius) / d
        w0, w1, w2 = _cross(u0, u1, u2, n0, n1, n2)
        limbs[i, 0, 0] = cos_phi * n0 - sin_phi * w0
        limbs[i, 0, 1] = cos_phi * n1 - sin_phi * w1
        limbs[i, 0, 2] = cos_phi * n2 - sin_phi * w2
        limbs[i, 1, 0] = -cos_phi * n0 - sin_phi * w0
        limbs[i, 1, 1] = -cos_phi * n1 - sin_phi * w1
        limbs[i, 1, 2] = -cos_phi * n2 - sin_phi * w2
    return limbs, distances


@_jit
def normalized_row_products(v, A):
    """Each row of v (m, 3) times A (3, 3), normalised: (3.7) both ways, ⁱᵐn ∝ ᶜnᵀ K⁻¹ and
    ᶜn ∝ ⁱᵐnᵀ K (math.lines.image_line_from_camera_line, camera_line_and_scale); returns the
    rows and their norms before normalising."""
    m = v.shape[0]
    out = np.empty((m, 3))
    scales = np.empty(m)
    for r in range(m):
        x0 = v[r, 0] * A[0, 0] + v[r, 1] * A[1, 0] + v[r, 2] * A[2, 0]
        x1 = v[r, 0] * A[0, 1] + v[r, 1] * A[1, 1] + v[r, 2] * A[2, 1]
        x2 = v[r, 0] * A[0, 2] + v[r, 1] * A[1, 2] + v[r, 2] * A[2, 2]
        s = np.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
        scales[r] = s
        out[r, 0], out[r, 1], out[r, 2] = x0 / s, x1 / s, x2 / s
    return out, scales


@_jit
def direction_from_limbs(n1_C, n2_C):
    """math.lines.direction_from_limbs (3.10) for legs (n, 3): u = −(n¹ × n²)/‖n¹ × n²‖ (n, 3)
    and the norms ‖n¹ × n²‖ (n,) (the caller checks them)."""
    n_legs = n1_C.shape[0]
    u = np.empty((n_legs, 3))
    lengths = np.empty(n_legs)
    for i in range(n_legs):
        c0, c1, c2 = _cross(n1_C[i, 0], n1_C[i, 1], n1_C[i, 2], n2_C[i, 0], n2_C[i, 1], n2_C[i, 2])
        _store_unit(u, lengths, i, -c0, -c1, -c2)
    return u, lengths


@_jit
def limb_servo_matrix(limbs, desired, K, K_inverse, image_lines, u_C, p_CA2, G12, M):
    """features.limbs.limb_servo_matrix for one loop: N (6·legs, dof), rows leg, limb,
    component; N = −[ⁱᵐn*]× ⁱᵐJ_c ᶜL (3.72) for image lines (``image_lines``), −[ᶜn*]× ᶜL for
    sphere normals, ᶜL of (3.51)–(3.52) (features.limbs.limb_velocity_matrix)."""
    n_legs, dof = G12.shape[0], G12.shape[2]
    N = np.empty((6 * n_legs, dof))
    L_C = np.empty((3, dof))
    rate = np.empty((3, dof))
    for i in range(n_legs):
        u0, u1, u2 = u_C[i, 0], u_C[i, 1], u_C[i, 2]
        p0, p1, p2 = p_CA2[i, 0], p_CA2[i, 1], p_CA2[i, 2]
        for j in range(2):
            f0, f1, f2 = limbs[i, j, 0], limbs[i, j, 1], limbs[i, j, 2]
            scale = 1.0
            if image_lines:  # ᶜn = Kᵀ ⁱᵐn / ‖Kᵀ ⁱᵐn‖ (3.7)
                m0 = f0 * K[0, 0] + f1 * K[1, 0] + f2 * K[2, 0]
                m1 = f0 * K[0, 1] + f1 * K[1, 1] + f2 * K[2, 1]
                m2 = f0 * K[0, 2] + f1 * K[1, 2] + f2 * K[2, 2]
                scale = np.sqrt(m0 * m0 + m1 * m1 + m2 * m2)
                n0, n1, n2 = m0 / scale, m1 / scale, m2 / scale
            else:
                n0, n1, n2 = f0, f1, f2
            w0, w1, w2 = _cross(u0, u1, u2, n0, n1, n2)
            a = p0 * w0 + p1 * w1 + p2 * w2
            along = (p0 * u0 + p1 * u1 + p2 * u2) / a
            c0, c1, c2 = u0 - w0 * along, u1 - w1 * along, u2 - w2 * along
            for k in range(dof):
                nG = n0 * G12[i, 0, k] + n1 * G12[i, 1, k] + n2 * G12[i, 2, k]
                nM = n0 * M[i, 0, k] + n1 * M[i, 1, k] + n2 * M[i, 2, k]
                L_C[0, k] = -(w0 / a) * nG - c0 * nM
                L_C[1, k] = -(w1 / a) * nG - c1 * nM
                L_C[2, k] = -(w2 / a) * nG - c2 * nM
            if image_lines:  # ⁱᵐJ_c ᶜL = ‖Kᵀ ⁱᵐn‖ (I − ⁱᵐn ⁱᵐnᵀ) K⁻ᵀ ᶜL (3.69)
                for k in range(dof):
                    q0 = K_inverse[0, 0] * L_C[0, k] + K_inverse[1, 0] * L_C[1, k]
                    q0 += K_inverse[2, 0] * L_C[2, k]
                    q1 = K_inverse[0, 1] * L_C[0, k] + K_inverse[1, 1] * L_C[1, k]
                    q1 += K_inverse[2, 1] * L_C[2, k]
                    q2 = K_inverse[0, 2] * L_C[0, k] + K_inverse[1, 2] * L_C[1, k]
                    q2 += K_inverse[2, 2] * L_C[2, k]
                    along_f = f0 * q0 + f1 * q1 + f2 * q2
                    rate[0, k] = scale * (q0 - f0 * along_f)
                    rate[1, k] = scale * (q1 - f1 * along_f)
                    rate[2, k] = scale * (q2 - f2 * along_f)
            else:
                rate[:, :] = L_C
            d0, d1, d2 = desired[i, j, 0], desired[i, j, 1], desired[i, j, 2]
            row = 6 * i + 3 * j
            for k in range(dof):  # −[d]× rate
                N[row, k] = d2 * rate[1, k] - d1 * rate[2, k]
                N[row + 1, k] = d0 * rate[2, k] - d2 * rate[0, k]
                N[row + 2, k] = d1 * rate[0, k] - d0 * rate[1, k]
    return N


@_jit
def condition_number(A):
    """math.scalar.condition_numbers of one matrix: σ_max/σ_min (inf when σ_min = 0)."""
    s = np.linalg.svd(np.ascontiguousarray(A), full_matrices=False)[1]
    if s[-1] > 0.0:
        return s[0] / s[-1]
    return np.inf


@_jit
def least_squares_solution(A, b):
    """math.scalar.least_squares_solution of one matrix: (AᵀA)⁻¹(Aᵀb)."""
    At = np.ascontiguousarray(A.T)
    return np.linalg.solve(At @ np.ascontiguousarray(A), At @ np.ascontiguousarray(b))


@_jit
def solve(A, b):
    """math.scalar.solve of one matrix: x with A x = b."""
    return np.linalg.solve(np.ascontiguousarray(A), np.ascontiguousarray(b))


@_jit
def _gram_condition_bound(A):
    """‖AᵀA‖₁ ‖(AᵀA)⁻¹‖₁ (≥ cond₂(A)²) by explicit loops: the Gram matrix B = AᵀA, its Cholesky
    factor B = C Cᵀ and B⁻¹ = C⁻ᵀ C⁻¹ column by column; inf where the factorisation meets a
    pivot that is not positive (AᵀA singular to working precision)."""
    m, n = A.shape
    B = np.zeros((n, n))
    for r in range(m):
        for i in range(n):
            a = A[r, i]
            for j in range(i + 1):
                B[i, j] += a * A[r, j]
    C = np.zeros((n, n))
    for j in range(n):
        pivot = B[j, j]
        for k in range(j):
            pivot -= C[j, k] * C[j, k]
        if not pivot > 0.0:
            return np.inf
        C[j, j] = np.sqrt(pivot)
        for i in range(j + 1, n):
            entry = B[i, j]
            for k in range(j):
                entry -= C[i, k] * C[j, k]
            C[i, j] = entry / C[j, j]
    B_norm = 0.0
    for j in range(n):  # ‖B‖₁, B symmetric (its lower triangle stored)
        column = 0.0
        for i in range(n):
            column += abs(B[i, j] if i >= j else B[j, i])
        B_norm = max(B_norm, column)
    inverse_norm = 0.0
    y = np.empty(n)
    for j in range(n):  # column j of B⁻¹: C y = e_j, then Cᵀ x = y
        for i in range(n):
            entry = 1.0 if i == j else 0.0
            for k in range(i):
                entry -= C[i, k] * y[k]
            y[i] = entry / C[i, i]
        column = 0.0
        for i in range(n - 1, -1, -1):
            entry = y[i]
            for k in range(i + 1, n):
                entry -= C[k, i] * y[k]
            y[i] = entry / C[i, i]
            column += abs(y[i])
        inverse_norm = max(inverse_norm, column)
    return B_norm * inverse_norm


@_jit
def condition_number_exceeds(A, limit):
    """math.scalar.ill_conditioned of one matrix: σ_max/σ_min > limit. First the bound
    cond₂(A)² = cond₂(AᵀA) ≤ ‖AᵀA‖₁ ‖(AᵀA)⁻¹‖₁ (at most √n times too large in cond₂(A)): when
    it is under limit/2 (a margin for its own rounding), A is well conditioned without an SVD;
    otherwise the SVD decides."""
    bound = _gram_condition_bound(A)
    if np.isfinite(bound) and np.sqrt(bound) <= 0.5 * limit:
        return False
    return condition_number(A) > limit


@_jit
def rotation_from_rpy(rpy):
    """math.pose.rotation_from_rpy of one roll-pitch-yaw vector: Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, cp, cy = np.cos(rpy[0]), np.cos(rpy[1]), np.cos(rpy[2])
    sr, sp, sy = np.sin(rpy[0]), np.sin(rpy[1]), np.sin(rpy[2])
    R = np.empty((3, 3))
    R[0, 0], R[0, 1], R[0, 2] = cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr
    R[1, 0], R[1, 1], R[1, 2] = sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr
    R[2, 0], R[2, 1], R[2, 2] = -sp, cp * sr, cp * cr
    return R


@_jit
def coordinate_rates_6(x, V):
    """math.pose.coordinate_rates for 6 DOF: [v; E(rpy)⁻¹ ω] (rpy_rate_from_angular_velocity)."""
    p, y = x[4], x[5]
    cp, sp, cy, sy = np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    roll_rate = (cy * V[3] + sy * V[4]) / cp
    rates = np.empty(6)
    rates[0], rates[1], rates[2] = V[0], V[1], V[2]
    rates[3] = roll_rate
    rates[4] = -sy * V[3] + cy * V[4]
    rates[5] = V[5] + sp * roll_rate
    return rates


@_jit
def rigid_nacelle_point_velocity_matrix(p_FA2, p_FR):
    """robots.legs.rigid_nacelle_point_velocity_matrix for legs (n, 3) and the twist's point R,
    one (1, 3) or one per leg (n, 3): [I, −[A2i − R]×] (n, 3, 6)."""
    n_legs = p_FA2.shape[0]
    G12 = np.zeros((n_legs, 3, 6))
    for i in range(n_legs):
        r = p_FR[i] if p_FR.shape[0] > 1 else p_FR[0]
        d0, d1, d2 = p_FA2[i, 0] - r[0], p_FA2[i, 1] - r[1], p_FA2[i, 2] - r[2]
        G12[i, 0, 0] = G12[i, 1, 1] = G12[i, 2, 2] = 1.0
        G12[i, 0, 4], G12[i, 0, 5] = d2, -d1
        G12[i, 1, 3], G12[i, 1, 5] = -d2, d0
        G12[i, 2, 3], G12[i, 2, 4] = d1, -d0
    return G12


@_jit
def actuated_joint_rate_rows(u, G1, G12):
    """robots.legs.actuated_joint_rate_row for legs (n, 3): −(uᵀ G^1_2)/(uᵀ G_1) (n, dof)."""
    n_legs, dof = G12.shape[0], G12.shape[2]
    rows = np.empty((n_legs, dof))
    for i in range(n_legs):
        along = u[i, 0] * G1[i, 0] + u[i, 1] * G1[i, 1] + u[i, 2] * G1[i, 2]
        for k in range(dof):
            rows[i, k] = -(u[i, 0] * G12[i, 0, k] + u[i, 1] * G12[i, 1, k] + u[i, 2] * G12[i, 2, k])
            rows[i, k] /= along
    return rows


@_jit
def direction_interaction(u, length, G1, G12):
    """robots.legs.direction_interaction for legs (n, 3): M_i = (1/L)(I − G_1 uᵀ/(uᵀG_1)) G^1_2
    (3.41), (n, 3, dof)."""
    n_legs, dof = G12.shape[0], G12.shape[2]
    M = np.empty((n_legs, 3, dof))
    for i in range(n_legs):
        along = u[i, 0] * G1[i, 0] + u[i, 1] * G1[i, 1] + u[i, 2] * G1[i, 2]
        for k in range(dof):
            uG = u[i, 0] * G12[i, 0, k] + u[i, 1] * G12[i, 1, k] + u[i, 2] * G12[i, 2, k]
            for r in range(3):
                M[i, r, k] = (G12[i, r, k] - G1[i, r] * uG / along) / length[i]
    return M


@_jit
def pinhole_sees(p_C, K, width, height, margin):
    """robots.camera.PinholeCamera.sees for points (n, 3): in front of the camera and inside the
    image (n,)."""
    seen = np.empty(p_C.shape[0], dtype=np.bool_)
    for r in range(p_C.shape[0]):
        x, y, z = p_C[r, 0], p_C[r, 1], p_C[r, 2]
        if not z > 0.0:
            seen[r] = False
            continue
        w = K[2, 0] * x + K[2, 1] * y + K[2, 2] * z
        u = (K[0, 0] * x + K[0, 1] * y + K[0, 2] * z) / w
        v = (K[1, 0] * x + K[1, 1] * y + K[1, 2] * z) / w
        seen[r] = margin <= u <= width - margin and margin <= v <= height - margin
    return seen


@_jit
def points_in_frame(p_B, R_FB, p_FB):
    """robots.model._in_frame for points (n, 3): R_FB p + p_FB."""
    p_F = np.empty_like(p_B)
    for i in range(p_B.shape[0]):
        for r in range(3):
            p_F[i, r] = p_FB[r] + (
                R_FB[r, 0] * p_B[i, 0] + R_FB[r, 1] * p_B[i, 1] + R_FB[r, 2] * p_B[i, 2]
            )
    return p_F


@_jit
def directions_between(p_FA1, p_FA2):
    """robots.legs.LegGeometry.between for legs (n, 3): the unit directions from A1i to A2i
    (n, 3) and the lengths (n,)."""
    n_legs = p_FA1.shape[0]
    u = np.empty((n_legs, 3))
    lengths = np.empty(n_legs)
    for i in range(n_legs):
        d0, d1, d2 = p_FA2[i, 0] - p_FA1[i, 0], p_FA2[i, 1] - p_FA1[i, 1], p_FA2[i, 2] - p_FA1[i, 2]
        _store_unit(u, lengths, i, d0, d1, d2)
    return u, lengths


@_jit
def rigid_attachment_points(platform_points, x):
    """robots.nacelles.RigidNacelle.attachment_points at one pose x (6,): A2i = p + R a_i,
    R = rotation_from_rpy(x[3:6]) (n, 3)."""
    R = rotation_from_rpy(x[3:6])
    return points_in_frame(platform_points, R, x[:3])


# Batches of loops (math.scalar.batch_kernels_for): each one-loop kernel above applied per sample,
# every argument with a leading sample axis (shared values broadcast by the caller).


@_jit
def batch_limb_servo_matrix(limbs, desired, K, K_inverse, image_lines, u_C, p_CA2, G12, M):
    """:func:`limb_servo_matrix` of each loop: N (samples, 6·legs, dof)."""
    N = np.empty((limbs.shape[0], 6 * limbs.shape[1], G12.shape[3]))
    for s in range(limbs.shape[0]):
        N[s] = limb_servo_matrix(
            limbs[s], desired[s], K[s], K_inverse[s], image_lines, u_C[s], p_CA2[s], G12[s], M[s]
        )
    return N


@_jit
def batch_condition_number_exceeds(A, limit):
    """:func:`condition_number_exceeds` of each matrix (samples, m, n): (samples,)."""
    exceeds = np.empty(A.shape[0], dtype=np.bool_)
    for s in range(A.shape[0]):
        exceeds[s] = condition_number_exceeds(A[s], limit)
    return exceeds


@_jit
def batch_rotation_from_rpy(rpy):
    """:func:`rotation_from_rpy` of each roll-pitch-yaw vector (samples, 3): (samples, 3, 3)."""
    R = np.empty((rpy.shape[0], 3, 3))
    for s in range(rpy.shape[0]):
        R[s] = rotation_from_rpy(rpy[s])
    return R


@_jit
def batch_rigid_nacelle_point_velocity_matrix(p_FA2, p_FR):
    """:func:`rigid_nacelle_point_velocity_matrix` of each loop: (samples, n, 3, 6)."""
    G12 = np.empty((p_FA2.shape[0], p_FA2.shape[1], 3, 6))
    for s in range(p_FA2.shape[0]):
        G12[s] = rigid_nacelle_point_velocity_matrix(p_FA2[s], p_FR[s])
    return G12


@_jit
def batch_actuated_joint_rate_rows(u, G1, G12):
    """:func:`actuated_joint_rate_rows` of each loop: (samples, n, dof)."""
    rows = np.empty((u.shape[0], u.shape[1], G12.shape[3]))
    for s in range(u.shape[0]):
        rows[s] = actuated_joint_rate_rows(u[s], G1[s], G12[s])
    return rows


@_jit
def batch_direction_interaction(u, length, G1, G12):
    """:func:`direction_interaction` of each loop: (samples, n, 3, dof)."""
    M = np.empty((u.shape[0], u.shape[1], 3, G12.shape[3]))
    for s in range(u.shape[0]):
        M[s] = direction_interaction(u[s], length[s], G1[s], G12[s])
    return M


@_jit
def batch_points_in_frame(p_B, R_FB, p_FB):
    """:func:`points_in_frame` of each loop: (samples, n, 3)."""
    p_F = np.empty(p_B.shape)
    for s in range(p_B.shape[0]):
        p_F[s] = points_in_frame(p_B[s], R_FB[s], p_FB[s])
    return p_F


@_jit
def batch_rigid_attachment_points(platform_points, x):
    """:func:`rigid_attachment_points` of each loop: (samples, n, 3)."""
    points = np.empty(platform_points.shape)
    for s in range(x.shape[0]):
        points[s] = rigid_attachment_points(platform_points[s], x[s])
    return points


# The limb tracker's (features.limb_tracking) --------------------------------------------------


@_jit
def edge_offsets(values, polarity, search, min_step, max_tangential_gradient, max_rival):
    """The arithmetic of features.limb_tracking.edge_points after its sampling: from the three
    profiles (sites, 3, 2·search + 3) across each site, the edge's offset along ν (sites,) and
    whether it is found (sites,)."""
    sites, samples = values.shape[0], values.shape[2]
    count = samples - 2
    offsets = np.empty(sites)
    found = np.empty(sites, dtype=np.bool_)
    D = np.empty(count)
    for i in range(sites):
        for s in range(count):
            high = (values[i, 0, s + 2] + 2.0 * values[i, 1, s + 2] + values[i, 2, s + 2]) / 4.0
            low = (values[i, 0, s] + 2.0 * values[i, 1, s] + values[i, 2, s]) / 4.0
            D[s] = polarity * (high - low) / 2.0
        peak_index = np.argmax(D)
        inner = 0 < peak_index < count - 1
        k = min(max(peak_index, 1), count - 2)
        peak, before, after = D[k], D[k - 1], D[k + 1]
        tangential = np.abs(values[i, 2, k + 1] - values[i, 0, k + 1]) / 2.0
        rival = -np.inf
        for s in range(count):
            if abs(s - k) > 2 and D[s] > rival:
                rival = D[s]
        found[i] = (
            inner
            and peak >= min_step / 2.0
            and tangential <= max_tangential_gradient * peak
            and rival <= max_rival * peak
        )
        curvature = before - 2.0 * peak + after
        delta = 0.5 * (before - after) / min(curvature, -1e-9) if curvature < 0.0 else 0.0
        offsets[i] = k - search + min(max(delta, -0.5), 0.5)
    return offsets, found


@_jit
def clear_of(points, silhouettes, margin):
    """features.limb_tracking._clear_of: points (N, 2) farther than ``margin`` beyond every
    silhouette (K, 4, 3), (N,) booleans."""
    clear = np.ones(points.shape[0], dtype=np.bool_)
    for n in range(points.shape[0]):
        for k in range(silhouettes.shape[0]):
            beyond = -np.inf
            for m in range(silhouettes.shape[1]):
                e = silhouettes[k, m]
                beyond = max(beyond, points[n, 0] * e[0] + points[n, 1] * e[1] + e[2])
            if not beyond > margin:
                clear[n] = False
                break
    return clear


@_jit
def _weighted_line(points, weights):
    total = weights.sum()
    c0 = (weights * points[:, 0]).sum() / total
    c1 = (weights * points[:, 1]).sum() / total
    sxx = syy = sxy = 0.0
    for n in range(points.shape[0]):
        q0, q1 = points[n, 0] - c0, points[n, 1] - c1
        sxx += weights[n] * q0 * q0
        syy += weights[n] * q1 * q1
        sxy += weights[n] * q0 * q1
    angle = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)
    return c0, c1, -np.sin(angle), np.cos(angle)


@_jit
def robust_line(points, iterations):
    """features.limb_tracking._robust_line for points (m ≥ 2, 2) ordered along a line: (a point
    of the line (2,), its unit normal (2,), the residuals (m,), the inliers (m,))."""
    m = points.shape[0]
    first = np.unique(np.linspace(0, m // 3, 6).astype(np.int64))
    last = np.unique(np.linspace(m - 1 - m // 3, m - 1, 4).astype(np.int64))
    best_count, best_a, best_n0, best_n1 = -1, 0, 0.0, 0.0
    for a in first:
        for b in last:
            d0, d1 = points[b, 0] - points[a, 0], points[b, 1] - points[a, 1]
            length = max(np.sqrt(d1 * d1 + d0 * d0), 1e-12)
            n0, n1 = -d1 / length, d0 / length
            count = 0
            for n in range(m):
                residual = (points[n, 0] - points[a, 0]) * n0 + (points[n, 1] - points[a, 1]) * n1
                count += np.abs(residual) < 1.0
            if count > best_count:
                best_count, best_a, best_n0, best_n1 = count, a, n0, n1
    r = (points[:, 0] - points[best_a, 0]) * best_n0 + (points[:, 1] - points[best_a, 1]) * best_n1
    c = 0.0
    weights = np.empty(m)
    centre, normal = np.empty(2), np.empty(2)
    for iteration in range(iterations):
        if iteration < 2:
            c = 4.685 * max(1.4826 * np.median(np.abs(r - np.median(r))), 0.05)
        for n in range(m):
            weights[n] = (1.0 - (r[n] / c) ** 2) ** 2 if np.abs(r[n]) < c else 0.0
        centre[0], centre[1], normal[0], normal[1] = _weighted_line(points, weights)
        r = (points[:, 0] - centre[0]) * normal[0] + (points[:, 1] - centre[1]) * normal[1]
    return centre, normal, r, weights > 0.0


# The rendered camera's (systems.rendered_camera) -------------------------------------------------


@_jit
def _mixed_row(labels, fine_labels, r, mixed):
    """mixed[c] ← whether a subsample of pixel (r, c) sees another label than its centre."""
    w = labels.shape[1]
    s = fine_labels.shape[0] // labels.shape[0]
    centre = labels[r]
    if s == 2:  # a pair of int16 subsample labels as one 32-bit word (the caller checks types)
        pattern = centre.view(np.uint16)
        upper = fine_labels[2 * r].view(np.uint32)
        lower = fine_labels[2 * r + 1].view(np.uint32)
        for c in range(w):
            both = np.uint32(pattern[c]) * np.uint32(0x10001)
            mixed[c] = (upper[c] != both) | (lower[c] != both)
        return
    mixed[:] = False
    for i in range(s):
        row = fine_labels[s * r + i]
        for j in range(s):
            for c in range(w):
                mixed[c] |= row[s * c + j] != centre[c]


@_jit
def multisampled_pixels(colour, labels, fine_labels, fallback, offsets):
    """systems.rendered_camera.multisampled_pixels: the (h, w, 4) image resolved from the colour
    and labels at the pixel centres (h, w, 4), (h, w), the subsamples' labels (s·h, s·w), the
    colours of the labels (LABEL_COUNT, 4) and each subsample's neighbour offsets (s², n, 2)."""
    h, w = labels.shape
    s = fine_labels.shape[0] // h
    count = s * s
    out = colour.copy()
    total = np.empty(4, dtype=np.int64)
    mixed = np.empty(w, dtype=np.bool_)
    for r in range(h):
        _mixed_row(labels, fine_labels, r, mixed)
        for c in range(w):
            if not mixed[c]:
                continue
            total[:] = 0
            for k in range(count):
                wanted = fine_labels[s * r + k // s, s * c + k % s]
                source_r, source_c = -1, -1
                for m in range(offsets.shape[1]):
                    rr, cc = r + offsets[k, m, 0], c + offsets[k, m, 1]
                    if 0 <= rr < h and 0 <= cc < w and labels[rr, cc] == wanted:
                        source_r, source_c = rr, cc
                        break
                for channel in range(4):
                    if source_r >= 0:
                        total[channel] += colour[source_r, source_c, channel]
                    else:
                        total[channel] += fallback[wanted, channel]
            for channel in range(4):
                out[r, c, channel] = (total[channel] + count // 2) // count
    return out
