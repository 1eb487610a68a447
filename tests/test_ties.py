"""Tests for lecture_lib.ties: choices that do not depend on the last bit of a float."""

from __future__ import annotations

import numpy as np
import pytest

from lecture_lib.ties import first_minimum


def test_first_minimum_takes_the_first_of_values_tied_up_to_rounding():
    # exact minimum 0.3 at indices 1 and 3; rounding puts either ahead
    for later_is_smaller in (True, False):
        eps = 1e-16 if later_is_smaller else -1e-16
        values = np.array([0.5, 0.3, 0.7, 0.3 - eps])
        assert first_minimum(values) == 1


def test_first_minimum_is_argmin_where_the_gap_exceeds_the_tolerance():
    rng = np.random.default_rng(0)
    for _ in range(200):
        values = rng.integers(0, 50, size=12) / 7.0  # ties are exact: equal fractions
        expected = int(np.flatnonzero(values == values.min())[0])
        assert first_minimum(values) == expected
    assert first_minimum([1.0, 1.0 - 1e-6]) == 1  # a real difference decides


def test_first_minimum_tolerance_is_relative_to_the_size_of_the_least():
    assert first_minimum([1e6, 1e6 - 1e-4], rtol=1e-9) == 0  # 1e-10 relative: a tie
    assert first_minimum([1e6, 1e6 - 1e-2], rtol=1e-9) == 1
    assert first_minimum([0.2, 0.2 - 1e-10], rtol=0.0) == 1


@pytest.mark.parametrize("rtol", [0.0, 1e-9, 1e-3])
def test_first_minimum_value_is_within_tolerance_of_the_least(rtol):
    values = np.random.default_rng(1).normal(size=30)
    i = first_minimum(values, rtol=rtol)
    assert values[i] <= values.min() + rtol * max(1.0, abs(values.min()))
    assert np.all(values[:i] > values.min() + rtol * max(1.0, abs(values.min())))
