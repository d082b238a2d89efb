"""Helpers that make one formula serve float and AutoDiffXd (DESIGN.md §3).

NumPy object arrays of ``AutoDiffXd`` support ``@`` (batched), broadcasting, ``np.sqrt`` and
trigonometry, but not ``np.linalg.inv/solve/pinv``; :func:`inv` dispatches to
``pydrake.math.inv`` there. Vector helpers act on the last axis, so that every formula also
applies to a stack of legs or limbs at once (one call instead of a Python loop).
"""

from __future__ import annotations

import numpy as np
import pydrake.math as drake_math
from pydrake.autodiffutils import AutoDiffXd


def is_float_array(a: np.ndarray) -> bool:
    """True when ``a`` holds plain floating-point numbers (the fast NumPy path applies)."""
    return np.asarray(a).dtype != object


def value_of(x) -> float:
    """The float value of a scalar (float or AutoDiffXd)."""
    return x.value() if isinstance(x, AutoDiffXd) else float(x)


def values_of(a: np.ndarray) -> np.ndarray:
    """The float values of an array (float or AutoDiffXd)."""
    a = np.asarray(a)
    if is_float_array(a):
        return a.astype(float)
    return np.vectorize(value_of, otypes=[float])(a)


def dot(a: np.ndarray, b: np.ndarray):
    """a · b along the last axis (a 0-d array, not a bare scalar, for 1-D AutoDiffXd input)."""
    return np.asarray((a * b).sum(axis=-1))


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b along the last axis (much faster than ``np.cross`` on small arrays)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape), dtype=np.result_type(a, b))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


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
    length = norm(v)
    if smallest_value(length) < 1e-300:
        raise ValueError("cannot normalize a zero vector")
    return v / length[..., None]


def inv(A: np.ndarray) -> np.ndarray:
    """Matrix inverse for float (LAPACK) and AutoDiffXd (``pydrake.math.inv``) arrays."""
    if is_float_array(A):
        return np.linalg.inv(A)
    return drake_math.inv(A)


def left_pseudo_inverse(A: np.ndarray) -> np.ndarray:
    """``(AᵀA)⁻¹Aᵀ``: the Moore–Penrose inverse of a matrix of full column rank."""
    return inv(A.T @ A) @ A.T


def singular_values(A: np.ndarray) -> np.ndarray:
    """Singular values of the float values of ``A``, largest first."""
    return np.linalg.svd(values_of(A), compute_uv=False)


def condition_number(A: np.ndarray) -> float:
    """2-norm condition number of the float values of ``A`` (inf when rank-deficient)."""
    s = singular_values(A)
    return float(s[0] / s[-1]) if s[-1] > 0 else float("inf")
