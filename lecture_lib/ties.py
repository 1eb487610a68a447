"""Choices among values that tie: decided by the values, not by their last bits.

Two quantities equal in exact arithmetic (the feature expectations of two
policies that differ only where the start distribution never leads, the
costs of two mirror-image routes) come out of a floating-point computation a
few ulps apart, in an order that depends on the machine: the SIMD loops
NumPy dispatches to, the BLAS kernel, the order of a sum. An ``argmin`` over
them picks whichever rounding favoured. :func:`first_minimum` picks the first
of the values within a tolerance of the least, which is the same on every
machine wherever the true values tie or differ by more than the tolerance.
(:func:`lecture_lib.mdp.optimal_actions` and
:func:`lecture_lib.mdp.greedy_policy` apply the same rule to Q-values.)
"""

from __future__ import annotations

import numpy as np

from lecture_lib._validate import check_array, check_real

__all__ = ["CHOICE_RTOL", "first_minimum"]

CHOICE_RTOL = 1e-9
"""Default tolerance of :func:`first_minimum`, relative to ``max(1, |least|)``.

Rounding separates tied values by about 1e-16 to 1e-13 of their size; a
difference below 1e-9 of it decides nothing a learner reports.
"""


def first_minimum(values: object, *, rtol: float = CHOICE_RTOL) -> int:
    """Index of the first value within ``rtol * max(1, |least|)`` of the least.

    Parameters
    ----------
    values : (n,) float
        Finite values, ``n >= 1``.
    rtol : float
        Relative tolerance, ``>= 0`` (``0``: the plain first argmin).

    Returns
    -------
    int
        The lowest index ``i`` with ``values[i] <= min + rtol * max(1, |min|)``.
    """
    v = check_array(values, "values", ndim=1)
    if v.size == 0:
        raise ValueError("values: expected at least one value, got none")
    rtol = check_real(rtol, "rtol", minimum=0.0)
    least = float(v.min())
    return int(np.flatnonzero(v <= least + rtol * max(1.0, abs(least)))[0])
