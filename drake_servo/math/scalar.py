"""Helpers that make one formula serve float and AutoDiffXd (docs/conventions.md §Scalar types).

NumPy object arrays of ``AutoDiffXd`` support ``@`` (batched), broadcasting, ``np.sqrt`` and
trigonometry, but not ``np.linalg.inv/solve/pinv``; :func:`inv` dispatches to
``pydrake.math.inv`` there. Vector helpers act on the last axis, so that every formula also
applies to a stack of legs or limbs at once (one call instead of a Python loop), and to a batch
of samples: leading sample axes before the leg axis (float only; diagrams.scenario.stacked_setup).
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from types import ModuleType

import numpy as np
import pydrake.math as drake_math
from pydrake.autodiffutils import AutoDiffXd

# The 3×3 identity, read-only (shared by the formulas instead of a new np.eye(3) per call).
IDENTITY_3 = np.eye(3)
IDENTITY_3.flags.writeable = False


_KERNELS = {"enabled": os.environ.get("DRAKE_SERVO_KERNELS", "1") != "0"}


def kernels_for(*arrays: np.ndarray, ndim: int) -> ModuleType | None:
    """The compiled float kernels (math.kernels, loaded on first use) when they apply to
    ``arrays``: every one a float64 array of ``ndim`` axes (one loop's values, no sample axes)
    and the kernels not turned off (:func:`kernels_disabled`); else None (the NumPy formula)."""
    if not _KERNELS["enabled"]:
        return None
    for a in arrays:  # identity tests: this runs tens of times per loop evaluation
        if type(a) is not np.ndarray or a.dtype.type is not np.float64 or a.ndim != ndim:
            return None
    return _kernels()


def image_kernels() -> ModuleType | None:
    """The compiled kernels for an image formula (integer images, checked by the caller), or
    None when they are turned off (:func:`kernels_disabled`: the NumPy formula)."""
    return _kernels() if _KERNELS["enabled"] else None


def batch_kernels_for(
    *arguments: tuple[np.ndarray, int],
) -> tuple[ModuleType, list[np.ndarray]] | None:
    """The compiled float kernels for a batch of loops (math.kernels' ``batch_`` kernels, each
    its one-loop kernel applied per sample) and their arguments, when they apply: ``arguments``
    are (array, axes of one loop's value) pairs, every array float64, the first with a leading
    sample axis and each other with the same one or none (a value the batch shares, broadcast
    here); else None (the NumPy formula)."""
    if not _KERNELS["enabled"]:
        return None
    first, core = arguments[0]
    if type(first) is not np.ndarray or first.ndim != core + 1:
        return None
    samples = first.shape[0]
    arrays = []
    for a, core in arguments:
        if type(a) is not np.ndarray or a.dtype.type is not np.float64:
            return None
        if a.ndim == core:
            a = np.broadcast_to(a, (samples, *a.shape))
        elif a.ndim != core + 1 or a.shape[0] != samples:
            return None
        arrays.append(a)
    return _kernels(), arrays


def _kernels() -> ModuleType:
    if "module" not in _KERNELS:
        from drake_servo.math import kernels

        _KERNELS["module"] = kernels
    return _KERNELS["module"]


@contextlib.contextmanager
def kernels_disabled() -> Iterator[None]:
    """Within the block, every formula takes its NumPy path (to compare the kernels with)."""
    enabled = _KERNELS["enabled"]
    _KERNELS["enabled"] = False
    try:
        yield
    finally:
        _KERNELS["enabled"] = enabled


def is_float_array(a: np.ndarray) -> bool:
    """True when ``a`` holds plain floating-point numbers (the fast NumPy path applies)."""
    return np.asarray(a).dtype != object


def value_of(x) -> float:
    """The float value of a scalar (float or AutoDiffXd, bare or as a 0-d array)."""
    if isinstance(x, np.ndarray):
        x = x[()]
    return x.value() if isinstance(x, AutoDiffXd) else float(x)


def values_of(a: np.ndarray) -> np.ndarray:
    """The float values of an array (float or AutoDiffXd)."""
    a = np.asarray(a)
    if is_float_array(a):
        return a.astype(float, copy=False)
    return np.vectorize(value_of, otypes=[float])(a)


def dot(a: np.ndarray, b: np.ndarray):
    """a · b along the last axis (a 0-d array, not a bare scalar, for 1-D AutoDiffXd input)."""
    return np.asarray((a * b).sum(axis=-1))


_NEXT, _AFTER_NEXT = np.array([1, 2, 0]), np.array([2, 0, 1])


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b along the last axis, broadcast (a third of the time of ``np.cross`` on small
    arrays): (a × b)_k = a_{k+1} b_{k+2} − a_{k+2} b_{k+1}."""
    return a.take(_NEXT, axis=-1) * b.take(_AFTER_NEXT, axis=-1) - a.take(
        _AFTER_NEXT, axis=-1
    ) * b.take(_NEXT, axis=-1)


def transposed(A: np.ndarray) -> np.ndarray:
    """Aᵀ of a matrix, or of each matrix of a stack (..., m, n)."""
    return np.swapaxes(A, -1, -2)


def matvec(A: np.ndarray, v: np.ndarray) -> np.ndarray:
    """A v for (stacks of) matrices (..., m, n) and vectors (..., n)."""
    if A.ndim == 2:
        return v @ A.T
    return (A @ v[..., None])[..., 0]


def aligned(A: np.ndarray, like: np.ndarray, core: int) -> np.ndarray:
    """``A`` (S..., core axes) with singleton axes after its sample axes S, so that it broadcasts
    against ``like`` (S..., stack..., last axis): a per-sample matrix against its legs or limbs."""
    samples = A.ndim - core
    if samples == 0:
        return A
    return A.reshape(A.shape[:samples] + (1,) * (like.ndim - 1 - samples) + A.shape[samples:])


def row_times(v: np.ndarray, A: np.ndarray) -> np.ndarray:
    """vᵀ A for (stacks of) row vectors v (S..., stack..., m) and a matrix A (m, n) or one per
    sample (S..., m, n)."""
    if A.ndim == 2:
        return v @ A
    return (v[..., None, :] @ aligned(A, v, 2))[..., 0, :]


def matrix_from_entries(rows) -> np.ndarray:
    """The matrix (m, n) of m rows of n scalar entries, or the stack (..., m, n) when the
    entries are arrays of one shape (one matrix per sample; told by the first entry)."""
    if np.ndim(rows[0][0]) == 0:
        return np.array(rows)
    return np.stack([np.stack(np.broadcast_arrays(*row), axis=-1) for row in rows], axis=-2)


def outer(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a bᵀ for (stacks of) vectors: shape (..., len(a), len(b))."""
    return a[..., :, None] * b[..., None, :]


def norm(v: np.ndarray):
    """Euclidean norm along the last axis; differentiable away from zero."""
    return np.asarray(np.sqrt(dot(v, v)))


def smallest_value(a) -> float:
    """The smallest float value in a scalar or array (for checks on AutoDiffXd data too)."""
    a = np.asarray(a)
    return float(a.min() if is_float_array(a) else np.min(values_of(np.atleast_1d(a))))


def normalized(v: np.ndarray) -> np.ndarray:
    """``v / ‖v‖`` along the last axis; raises on a vector of (numerically) zero length."""
    if np.ndim(v) > 1 and v.shape[-1] == 3 and (compiled := kernels_for(v, ndim=v.ndim)):
        unit, length = compiled.normalized_row_products(v.reshape(-1, 3), IDENTITY_3)
        if length.min() < 1e-300:
            raise ValueError("cannot normalize a zero vector")
        return unit.reshape(v.shape)
    length = norm(v)
    if smallest_value(length) < 1e-300:
        raise ValueError("cannot normalize a zero vector")
    return v / length[..., None]


def inv(A: np.ndarray) -> np.ndarray:
    """Matrix inverse for float (LAPACK) and AutoDiffXd (``pydrake.math.inv``) arrays."""
    if is_float_array(A):
        return np.linalg.inv(A)
    return drake_math.inv(A)


def solve(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x with A x = b, for a float matrix (LAPACK) or each matrix of a float stack (..., n, n)
    and vectors (..., n)."""
    if (compiled := kernels_for(A, ndim=2)) and kernels_for(b, ndim=1):
        return compiled.solve(A, b)
    if A.ndim == 2:
        return np.linalg.solve(A, b)
    return np.linalg.solve(A, b[..., None])[..., 0]


def left_pseudo_inverse(A: np.ndarray) -> np.ndarray:
    """``(AᵀA)⁻¹Aᵀ``: the Moore–Penrose inverse of a matrix (or of each matrix of a float
    stack) of full column rank."""
    At = transposed(A)
    return inv(At @ A) @ At


def least_squares_solution(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """A⁺ b = (AᵀA)⁻¹(Aᵀb) for a matrix of full column rank (or each matrix of a float stack
    (..., m, n) and vectors (..., m)): :func:`left_pseudo_inverse` applied to b, without
    forming A⁺ (a third of the products)."""
    if (compiled := kernels_for(A, ndim=2)) and kernels_for(b, ndim=1):
        return compiled.least_squares_solution(A, b)
    At = transposed(A)
    if is_float_array(A):
        return solve(At @ A, matvec(At, b))
    return inv(At @ A) @ (At @ b)


def singular_values(A: np.ndarray) -> np.ndarray:
    """Singular values of the float values of ``A`` (or of each matrix of a stack), largest
    first."""
    return np.linalg.svd(values_of(A), compute_uv=False)


def condition_numbers(A: np.ndarray) -> np.ndarray:
    """2-norm condition number of the float values of each matrix of a stack (..., m, n) (inf
    where rank-deficient)."""
    if compiled := kernels_for(A, ndim=2):
        return np.asarray(compiled.condition_number(A))
    s = singular_values(A)
    smallest = s[..., -1]
    if smallest.ndim == 0:
        return np.asarray(s[0] / smallest if smallest > 0 else np.inf)
    return np.divide(s[..., 0], smallest, out=np.full(smallest.shape, np.inf), where=smallest > 0)


def ill_conditioned(A: np.ndarray, limit: float) -> np.ndarray:
    """Whether the condition number of (each matrix of) ``A`` exceeds ``limit``:
    ``condition_numbers(A) > limit``, decided without an SVD where a cheap bound shows a float
    matrix well under the limit: for one matrix in math.kernels.condition_number_exceeds, for a
    stack (a batch of loops) here, the SVD only for the matrices the bound leaves undecided."""
    if compiled := kernels_for(A, ndim=2):
        return np.asarray(compiled.condition_number_exceeds(A, limit))
    if A.ndim == 3 and (batch := batch_kernels_for((A, 2))):
        return batch[0].batch_condition_number_exceeds(*batch[1], limit)
    if A.ndim > 2 and is_float_array(A):
        decided = _well_conditioned_by_bound(A, limit)
        result = np.zeros(A.shape[:-2], dtype=bool)
        if not decided.all():
            result[~decided] = condition_numbers(A[~decided]) > limit
        return result
    return condition_numbers(A) > limit


def _well_conditioned_by_bound(A: np.ndarray, limit: float) -> np.ndarray:
    """Per matrix of the float stack ``A``: whether cond₂(A)² = cond₂(AᵀA) ≤ ‖AᵀA‖₁ ‖(AᵀA)⁻¹‖₁
    (at most √n times too large in cond₂(A)) is under (limit/2)², a margin for its own rounding
    (the bound of math.kernels.condition_number_exceeds); False where AᵀA is singular."""
    B = transposed(A) @ A
    try:
        B_inverse = np.linalg.inv(B)
    except np.linalg.LinAlgError:  # one matrix singular to working precision: the SVD decides
        return np.zeros(A.shape[:-2], dtype=bool)

    def one_norm(M: np.ndarray) -> np.ndarray:
        return np.abs(M).sum(axis=-2).max(axis=-1)

    with np.errstate(over="ignore", invalid="ignore"):
        bound = one_norm(B) * one_norm(B_inverse)
    return np.isfinite(bound) & (np.sqrt(bound) <= 0.5 * limit)


def condition_number(A: np.ndarray) -> float:
    """2-norm condition number of the float values of ``A`` (inf when rank-deficient)."""
    return float(condition_numbers(A))
