"""Coefficients of the rotation formulas as functions of θ², exact near θ = 0.

The closed forms divide small differences by powers of θ; below θ = 10⁻² each coefficient is
its Taylor series in t = θ² instead (truncation error below 10⁻²² at the switch), so that the
formulas are accurate to rounding and differentiable (AutoDiffXd) at θ = 0. Above, the closed
forms use half angles where that avoids cancellation (1 − cos θ = 2 sin²(θ/2)).
"""

from __future__ import annotations

import numpy as np

from drake_servo.math.scalar import value_of

_SERIES_BELOW_THETA_SQUARED = 1e-4


def _by_size(theta2, series, closed):
    """``series(θ²)`` below the switch, ``closed(θ²)`` above: chosen by value for a scalar
    (float or AutoDiffXd), element-wise for a float array (one angle per sample of a batch; the
    closed form then sees 1 where the series applies)."""
    if np.ndim(theta2) == 0:
        return series(theta2) if value_of(theta2) < _SERIES_BELOW_THETA_SQUARED else closed(theta2)
    small = theta2 < _SERIES_BELOW_THETA_SQUARED
    return np.where(small, series(theta2), closed(np.where(small, 1.0, theta2)))


def sinc(theta2):
    """sin θ / θ."""
    return _by_size(theta2, lambda t: 1.0 - t / 6.0 * (1.0 - t / 20.0 * (1.0 - t / 42.0)), _sinc)


def _sinc(theta2):
    theta = np.sqrt(theta2)
    return np.sin(theta) / theta


def one_minus_cos_over_theta2(theta2):
    """(1 − cos θ) / θ² = ½ sinc²(θ/2)."""
    return _by_size(
        theta2, lambda t: 0.5 - t / 24.0 * (1.0 - t / 30.0 * (1.0 - t / 56.0)), _one_minus_cos
    )


def _one_minus_cos(theta2):
    s = np.sin(0.5 * np.sqrt(theta2))
    return 2.0 * s * s / theta2


def theta_minus_sin_over_theta3(theta2):
    """(θ − sin θ) / θ³."""
    return _by_size(
        theta2,
        lambda t: 1.0 / 6.0 - t / 120.0 * (1.0 - t / 42.0 * (1.0 - t / 72.0)),
        _theta_minus_sin,
    )


def _theta_minus_sin(theta2):
    theta = np.sqrt(theta2)
    return (theta - np.sin(theta)) / (theta2 * theta)


def one_minus_half_cot_over_theta2(theta2):
    """(1 − (θ/2) cot(θ/2)) / θ² = (1 − sinc θ / sinc²(θ/2)) / θ², the [u]²× term of (2.8)."""
    return _by_size(
        theta2,
        lambda t: 1.0 / 12.0 + t / 720.0 + t * t / 30240.0 + t * t * t / 1209600.0,
        _one_minus_half_cot,
    )


def _one_minus_half_cot(theta2):
    half = 0.5 * np.sqrt(theta2)
    return (1.0 - half * np.cos(half) / np.sin(half)) / theta2
