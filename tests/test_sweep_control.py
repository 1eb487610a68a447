"""Bad input to every public callable of ``lecture_lib.control`` (brief item 6).

Each case must raise the given error with a message that starts with the
argument's name; NumPy scalars and integer or float32 arrays are accepted.
"""

from __future__ import annotations

import numpy as np
import pytest

from lecture_lib.control import (
    InverseLQRResult,
    inverse_lqr,
    kalman_optimal,
    loop_transfer,
    lqr,
    random_lqr_problem,
    return_difference,
)

COVERS = [
    InverseLQRResult,
    inverse_lqr,
    kalman_optimal,
    loop_transfer,
    lqr,
    random_lqr_problem,
    return_difference,
]

A2 = np.array([[0.0, 1.0], [-2.0, -3.0]])  # stable
B2 = np.array([[0.0], [1.0]])
K2 = np.array([[1.0, 1.0]])
b2, k2 = B2[:, 0], K2[0]
NAN2 = np.array([[np.nan, 1.0], [0.0, 1.0]])


def make_result(**changes):
    """An InverseLQRResult with valid fields, some replaced."""
    fields = dict(feasible=False, Q=None, R=None, P=None, P1=None, alpha=None)
    fields.update(status="infeasible", method="boyd", residual=np.nan, gain_error=np.nan)
    fields.update(message="", seconds=0.0)
    fields.update(changes)
    return InverseLQRResult(**fields)


INF2 = np.array([[np.inf, 1.0], [0.0, 1.0]])

CASES = [
    # lqr
    pytest.param(
        lambda: lqr(np.ones((2, 3)), B2, np.eye(2), 1.0), ValueError, "A", id="lqr-A-nonsquare"
    ),
    pytest.param(lambda: lqr(np.ones(2), B2, np.eye(2), 1.0), ValueError, "A", id="lqr-A-1d"),
    pytest.param(
        lambda: lqr(np.zeros((0, 0)), B2, np.eye(2), 1.0), ValueError, "A", id="lqr-A-empty"
    ),
    pytest.param(lambda: lqr(NAN2, B2, np.eye(2), 1.0), ValueError, "A", id="lqr-A-nan"),
    pytest.param(lambda: lqr(INF2, B2, np.eye(2), 1.0), ValueError, "A", id="lqr-A-inf"),
    pytest.param(lambda: lqr("A", B2, np.eye(2), 1.0), TypeError, "A", id="lqr-A-str"),
    pytest.param(lambda: lqr(A2 > 0, B2, np.eye(2), 1.0), TypeError, "A", id="lqr-A-bool"),
    pytest.param(
        lambda: lqr(A2, np.ones((3, 1)), np.eye(2), 1.0), ValueError, "B", id="lqr-B-rows"
    ),
    pytest.param(
        lambda: lqr(A2, np.ones((2, 0)), np.eye(2), 1.0), ValueError, "B", id="lqr-B-empty"
    ),
    pytest.param(
        lambda: lqr(A2, np.ones((2, 1, 1)), np.eye(2), 1.0), ValueError, "B", id="lqr-B-3d"
    ),
    pytest.param(
        lambda: lqr(A2, [[np.nan], [1.0]], np.eye(2), 1.0), ValueError, "B", id="lqr-B-nan"
    ),
    pytest.param(lambda: lqr(A2, B2, np.eye(3), 1.0), ValueError, "Q", id="lqr-Q-shape"),
    pytest.param(
        lambda: lqr(A2, B2, [[1.0, 1.0], [0.0, 1.0]], 1.0), ValueError, "Q", id="lqr-Q-asym"
    ),
    pytest.param(
        lambda: lqr(A2, B2, np.diag([1.0, -1.0]), 1.0), ValueError, "Q", id="lqr-Q-indefinite"
    ),
    pytest.param(lambda: lqr(A2, B2, NAN2, 1.0), ValueError, "Q", id="lqr-Q-nan"),
    pytest.param(lambda: lqr(A2, B2, 1.0, 1.0), ValueError, "Q", id="lqr-Q-scalar-n2"),
    pytest.param(lambda: lqr(A2, B2, np.eye(2), 0.0), ValueError, "R", id="lqr-R-zero"),
    pytest.param(lambda: lqr(A2, B2, np.eye(2), -1.0), ValueError, "R", id="lqr-R-negative"),
    pytest.param(lambda: lqr(A2, B2, np.eye(2), np.eye(2)), ValueError, "R", id="lqr-R-shape"),
    pytest.param(lambda: lqr(A2, B2, np.eye(2), np.nan), ValueError, "R", id="lqr-R-nan"),
    pytest.param(lambda: lqr(A2, B2, np.eye(2), None), TypeError, "R", id="lqr-R-none"),
    pytest.param(
        lambda: lqr(A2, np.ones((2, 2)), np.eye(2), 1.0), ValueError, "R", id="lqr-R-scalar-m2"
    ),
    pytest.param(
        lambda: lqr(np.diag([1.0, -1.0]), B2, np.eye(2), 1.0),
        ValueError,
        "B",
        id="lqr-unstabilisable",
    ),
    pytest.param(
        lambda: lqr([[0.0]], [[1.0]], [[0.0]], 1.0), ValueError, "Q", id="lqr-Q-unobservable"
    ),
    # inverse_lqr
    pytest.param(
        lambda: inverse_lqr(np.ones((2, 3)), B2, K2), ValueError, "A", id="inv-A-nonsquare"
    ),
    pytest.param(lambda: inverse_lqr(NAN2, B2, K2), ValueError, "A", id="inv-A-nan"),
    pytest.param(lambda: inverse_lqr(A2, np.ones((3, 1)), K2), ValueError, "B", id="inv-B-rows"),
    pytest.param(
        lambda: inverse_lqr(A2, B2, np.ones((2, 1))), ValueError, "K", id="inv-K-transposed"
    ),
    pytest.param(lambda: inverse_lqr(A2, B2, np.ones((1, 3))), ValueError, "K", id="inv-K-columns"),
    pytest.param(lambda: inverse_lqr(A2, B2, [[np.nan, 1.0]]), ValueError, "K", id="inv-K-nan"),
    pytest.param(lambda: inverse_lqr(A2, B2, "K"), TypeError, "K", id="inv-K-str"),
    pytest.param(lambda: inverse_lqr(A2, B2, [[-5.0, 0.0]]), ValueError, "K", id="inv-K-unstable"),
    pytest.param(
        lambda: inverse_lqr(A2, B2, K2, method="kalman"), ValueError, "method", id="inv-method"
    ),
    pytest.param(
        lambda: inverse_lqr(A2, B2, K2, method=None), ValueError, "method", id="inv-method-none"
    ),
    pytest.param(lambda: inverse_lqr(A2, B2, K2, tol=0.0), ValueError, "tol", id="inv-tol-zero"),
    pytest.param(lambda: inverse_lqr(A2, B2, K2, tol=np.nan), ValueError, "tol", id="inv-tol-nan"),
    pytest.param(lambda: inverse_lqr(A2, B2, K2, tol="1e-6"), TypeError, "tol", id="inv-tol-str"),
    # return_difference and loop_transfer
    pytest.param(
        lambda: return_difference(np.ones((2, 3)), b2, k2, 1.0),
        ValueError,
        "A",
        id="rd-A-nonsquare",
    ),
    pytest.param(
        lambda: return_difference(A2, np.ones((2, 2)), k2, 1.0), ValueError, "b", id="rd-b-2inputs"
    ),
    pytest.param(
        lambda: return_difference(A2, np.ones(3), k2, 1.0), ValueError, "b", id="rd-b-length"
    ),
    pytest.param(
        lambda: return_difference(A2, b2, np.ones(3), 1.0), ValueError, "k", id="rd-k-length"
    ),
    pytest.param(
        lambda: return_difference(A2, b2, np.ones((2, 2)), 1.0), ValueError, "k", id="rd-k-2rows"
    ),
    pytest.param(
        lambda: return_difference(A2, b2, [np.inf, 1.0], 1.0), ValueError, "k", id="rd-k-inf"
    ),
    pytest.param(
        lambda: return_difference(A2, b2, k2, np.nan), ValueError, "omega", id="rd-omega-nan"
    ),
    pytest.param(
        lambda: return_difference(A2, b2, k2, [1.0, np.inf]), ValueError, "omega", id="rd-omega-inf"
    ),
    pytest.param(lambda: return_difference(A2, b2, k2, "1"), TypeError, "omega", id="rd-omega-str"),
    pytest.param(
        lambda: return_difference(A2, b2, k2, None), TypeError, "omega", id="rd-omega-none"
    ),
    pytest.param(lambda: loop_transfer(NAN2, b2, k2, 1.0), ValueError, "A", id="lt-A-nan"),
    pytest.param(lambda: loop_transfer(A2, [0.0, np.nan], k2, 1.0), ValueError, "b", id="lt-b-nan"),
    pytest.param(
        lambda: loop_transfer(A2, b2, k2, [[1.0], [np.nan]]), ValueError, "omega", id="lt-omega"
    ),
    # kalman_optimal
    pytest.param(
        lambda: kalman_optimal(np.ones((2, 3)), b2, k2), ValueError, "A", id="kal-A-nonsquare"
    ),
    pytest.param(
        lambda: kalman_optimal(A2, np.ones((2, 2)), k2), ValueError, "b", id="kal-b-2inputs"
    ),
    pytest.param(lambda: kalman_optimal(A2, b2, np.ones(3)), ValueError, "k", id="kal-k-length"),
    pytest.param(lambda: kalman_optimal(A2, b2, [np.nan, 0.0]), ValueError, "k", id="kal-k-nan"),
    pytest.param(lambda: kalman_optimal(A2, b2, [-5.0, 0.0]), ValueError, "k", id="kal-k-unstable"),
    pytest.param(lambda: kalman_optimal(A2, b2, "k"), TypeError, "k", id="kal-k-str"),
    # InverseLQRResult
    pytest.param(lambda: make_result(method="kalman"), ValueError, "method", id="res-method"),
    pytest.param(lambda: make_result(status="done"), ValueError, "status", id="res-status"),
    pytest.param(lambda: make_result(feasible=1), TypeError, "feasible", id="res-feasible-int"),
    pytest.param(lambda: make_result(Q=np.ones(3)), ValueError, "Q", id="res-Q-1d"),
    pytest.param(lambda: make_result(P=[[np.nan]]), ValueError, "P", id="res-P-nan"),
    # random_lqr_problem
    pytest.param(lambda: random_lqr_problem(0, 1), ValueError, "n", id="rand-n-zero"),
    pytest.param(lambda: random_lqr_problem(2.5, 1), TypeError, "n", id="rand-n-float"),
    pytest.param(lambda: random_lqr_problem(True, 1), TypeError, "n", id="rand-n-bool"),
    pytest.param(lambda: random_lqr_problem(2, 0), ValueError, "m", id="rand-m-zero"),
    pytest.param(
        lambda: random_lqr_problem(2, 1, q_rank=0), ValueError, "q_rank", id="rand-rank-zero"
    ),
    pytest.param(
        lambda: random_lqr_problem(2, 1, q_rank=3), ValueError, "q_rank", id="rand-rank-big"
    ),
    pytest.param(
        lambda: random_lqr_problem(2, 1, q_rank=1.0), TypeError, "q_rank", id="rand-rank-float"
    ),
    pytest.param(
        lambda: random_lqr_problem(2, 1, rng=-1), ValueError, "rng", id="rand-rng-negative"
    ),
    pytest.param(lambda: random_lqr_problem(2, 1, rng="seed"), TypeError, "rng", id="rand-rng-str"),
]


@pytest.mark.parametrize(("call", "error", "name"), CASES)
def test_bad_input_names_the_argument(call, error, name):
    with pytest.raises(error, match=rf"^{name}\b"):
        call()


def test_numpy_scalars_and_other_dtypes_are_accepted():
    A = A2.astype(np.float32)
    K = lqr(A, B2.astype(np.int64), np.eye(2, dtype=np.float32), np.float32(1))
    assert K.shape == (1, 2) and K.dtype == np.float64
    assert lqr([[0, 1], [-2, -3]], [0, 1], np.eye(2, dtype=np.int64), np.int64(2)).shape == (1, 2)
    assert isinstance(return_difference(A, b2.astype(np.float32), k2, np.float32(1.5)), float)
    assert return_difference(A2, b2, k2, np.arange(3, dtype=np.int64)).shape == (3,)
    assert isinstance(kalman_optimal(A2.astype(np.int64), [0, 1], np.array([1, 1], np.int64)), bool)
    result = inverse_lqr(A, B2.astype(np.float32), K, method="boyd", tol=np.float32(1e-6))
    assert result.feasible
    A3, B3, Q3, R3 = random_lqr_problem(
        np.int64(3), np.int64(2), q_rank=np.int64(1), rng=np.int64(5)
    )
    # Q3 = C' C with C (1, 3): rank 1 up to rounding. Its rounded entries and the SVD put
    # the two "zero" singular values at up to a few eps * ||Q3||, the same order as
    # matrix_rank's default cut (3 eps * ||Q3||), so the cut is set from the problem:
    # 1e-9 * ||Q3|| is 1e6 times that rounding, and a rank-2 Q3 (q_rank=2) has its second
    # singular value at 1.5e-3 to 0.4 times ||Q3|| (seeds 0-7).
    assert A3.shape == (3, 3) and B3.shape == (3, 2)
    assert np.linalg.matrix_rank(Q3, tol=1e-9 * np.linalg.norm(Q3, 2)) == 1
    assert R3.shape == (2, 2)
    accepted = make_result(feasible=np.bool_(True), status="optimal", Q=np.eye(2, dtype=np.float32))
    assert accepted.feasible is True and accepted.Q.dtype == np.float64
