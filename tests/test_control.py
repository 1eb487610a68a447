"""LQR, inverse LQR and Kalman's return-difference test (chapter 10).

Independent references: scipy's Riccati solver called here (not through the
library), closed forms (scalar LQR, the double integrator, the unstable
scalar plant whose inverse problem has one answer), a direct evaluation of
``k (j w I - A)^-1 b`` by explicit inverses and by the determinant identity,
Kalman's identity for LQR gains, dense frequency sweeps, exact polynomials with
known roots, and the example of Priess et al. (2015) with its published
``alpha* = 15.843`` (REFERENCES.md).
"""

from __future__ import annotations

import dataclasses
from fractions import Fraction

import cvxpy as cp
import numpy as np
import pytest
import scipy.linalg
import scipy.optimize
from scipy.signal import place_poles

from lecture_lib._solvers import SDP_ATTEMPTS, SolverError, solve_cvxpy
from lecture_lib.control import (
    _nonnegative_on_half_line,
    inverse_lqr,
    kalman_optimal,
    loop_transfer,
    lqr,
    random_lqr_problem,
    return_difference,
)

# Priess et al. (2015) example, from a public test bench (u = -K x); REFERENCES.md.
PRIESS_A = np.array([[0, 1, 7, 9], [4, -8, -5, -3], [8, -7, 7, -6], [10, -5, -5, -5]], float)
PRIESS_B = np.array([[2, 2, 5, -9], [-1, 1, 5, -9], [-3, 9, -3, 1], [7, -4, 1, 6]], float)
PRIESS_K = np.array(
    [
        [2.376, -1.328, 1.188, 1.847],
        [4.294, -0.8621, 3.77, 1.509],
        [-2.279, 1.366, -2.067, -1.323],
        [-2.7, -0.06092, -2.036, -0.7217],
    ]
)


def scipy_gain(A, B, Q, R):
    """The LQR gain straight from scipy's Riccati solver."""
    P = scipy.linalg.solve_continuous_are(A, B, Q, R)
    return np.linalg.solve(R, B.T @ P)


def lightly_damped_gain(A, b, rng, damping=0.05):
    """A single-input pole placement with a pair of lightly damped poles."""
    n = A.shape[0]
    w = rng.uniform(0.5, 3.0)
    pair = w * complex(-damping, np.sqrt(1 - damping**2))
    poles = [pair, pair.conjugate(), *(-rng.uniform(0.5, 3.0, size=n - 2))]
    return place_poles(A, b, poles).gain_matrix


# ------------------------------------------------------------------ lqr


@pytest.mark.parametrize("seed", range(6))
def test_lqr_matches_scipy_riccati(seed):
    rng = np.random.default_rng(seed)
    n, m = int(rng.integers(1, 6)), int(rng.integers(1, 4))
    A, B, Q, R = random_lqr_problem(n, m, q_rank=int(rng.integers(1, n + 1)), rng=rng)
    np.testing.assert_allclose(lqr(A, B, Q, R), scipy_gain(A, B, Q, R), rtol=1e-10, atol=1e-12)


def test_lqr_scalar_closed_form():
    # 2 a p - b^2 p^2 / r + q = 0  =>  k = (a + sqrt(a^2 + b^2 q / r)) / b
    for a, b, q, r in [(1.0, 2.0, 3.0, 0.5), (-2.0, 1.0, 1.0, 1.0), (0.3, -1.5, 0.0, 2.0)]:
        expected = (a + np.sqrt(a * a + b * b * q / r)) / b
        assert lqr([[a]], [[b]], [[q]], r)[0, 0] == pytest.approx(expected, rel=1e-12)


def test_lqr_double_integrator_closed_form():
    # x'' = u, Q = I, R = 1: K = [1, sqrt(3)]
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    K = lqr(A, np.array([0.0, 1.0]), np.eye(2), 1.0)
    np.testing.assert_allclose(K, [[1.0, np.sqrt(3.0)]], rtol=1e-12)


def test_lqr_gain_satisfies_the_optimality_conditions():
    # The cost-to-go of u = -K x is x' P x with P from the closed loop's Lyapunov
    # equation; K is optimal iff it stabilises and B' P = R K (stationarity).
    A, B, Q, R = random_lqr_problem(5, 2, q_rank=2, rng=3)
    K = lqr(A, B, Q, R)
    closed = A - B @ K
    assert np.linalg.eigvals(closed).real.max() < 0
    P = scipy.linalg.solve_continuous_lyapunov(closed.T, -(Q + K.T @ R @ K))
    np.testing.assert_allclose(B.T @ P, R @ K, atol=1e-8 * np.abs(R @ K).max())


def test_lqr_reports_unstabilisable_and_unobservable_problems():
    with pytest.raises(ValueError, match=r"^B\b.*stabilisable"):
        lqr(np.diag([1.0, -1.0]), [[0.0], [1.0]], np.eye(2), 1.0)
    with pytest.raises(ValueError, match=r"^Q\b.*imaginary axis"):
        lqr([[0.0]], [[1.0]], [[0.0]], 1.0)


# ------------------------------------------------------------------ return difference


@pytest.mark.parametrize("seed", range(4))
def test_return_difference_matches_direct_evaluation(seed):
    rng = np.random.default_rng(10 + seed)
    n = int(rng.integers(1, 6))
    A, b, k = rng.normal(size=(n, n)), rng.normal(size=n), rng.normal(size=n)
    omega = np.concatenate([[0.0, -2.0], np.logspace(-2, 2, 25)])
    inverse = np.array([k @ np.linalg.inv(1j * w * np.eye(n) - A) @ b for w in omega])
    np.testing.assert_allclose(loop_transfer(A, b, k, omega), inverse, rtol=1e-9, atol=1e-12)
    # 1 + k (sI - A)^-1 b = det(sI - A + b k) / det(sI - A)
    ratio = [
        np.linalg.det(1j * w * np.eye(n) - A + np.outer(b, k))
        / np.linalg.det(1j * w * np.eye(n) - A)
        for w in omega
    ]
    np.testing.assert_allclose(return_difference(A, b, k, omega), np.abs(ratio), rtol=1e-8)


def test_return_difference_shapes_and_poles_on_the_axis():
    A = np.array([[0.0, 1.0], [-1.0, 0.0]])  # eigenvalues +-j
    b, k = np.array([0.0, 1.0]), np.array([1.0, 1.0])
    assert isinstance(return_difference(A, b, k, 0.5), float)
    assert isinstance(loop_transfer(A, b, k, 0.5), complex)
    assert return_difference(A, b, k, np.ones((2, 3))).shape == (2, 3)
    values = return_difference(A, b, k, [0.5, 1.0, 2.0])
    assert np.isinf(values[1]) and np.isfinite(values[[0, 2]]).all()


@pytest.mark.parametrize("seed", range(4))
def test_kalman_identity_for_lqr_gains(seed):
    # |1 + L(jw)|^2 = 1 + |c (jw I - A)^-1 b|^2 / r for the LQR gain of Q = c' c
    rng = np.random.default_rng(20 + seed)
    n = int(rng.integers(2, 6))
    A, b, c = rng.normal(size=(n, n)), rng.normal(size=(n, 1)), rng.normal(size=(1, n))
    r = float(rng.uniform(0.2, 5.0))
    K = scipy_gain(A, b, c.T @ c, np.array([[r]]))
    omega = np.logspace(-2, 2, 40)
    output = np.array([(c @ np.linalg.solve(1j * w * np.eye(n) - A, b))[0, 0] for w in omega])
    np.testing.assert_allclose(
        return_difference(A, b, K, omega) ** 2, 1 + np.abs(output) ** 2 / r, rtol=1e-8
    )


# ------------------------------------------------------------------ Kalman's exact test


def poly(*roots_and_scale):
    """Exact polynomial (lowest degree first) with the given roots (Fractions)."""
    *roots, scale = roots_and_scale
    p = [Fraction(scale)]
    for root in roots:
        p = [
            a - Fraction(root) * b
            for a, b in zip([Fraction(0), *p], [*p, Fraction(0)], strict=True)
        ]
    while p and p[-1] == 0:
        p.pop()
    return p


@pytest.mark.parametrize(
    ("f", "expected"),
    [
        (poly(1, 1, 1), True),  # (x - 1)^2 touches 0
        (poly(1, 1, 2, 1), False),  # (x - 1)^2 (x - 2) changes sign at 2
        (poly(-1, -2, 1), True),  # roots at negative x only
        (poly(0, 1, 1, 1), True),  # x (x - 1)^2
        (poly(0, -1), False),  # -x
        (poly(1, 1, 1, 1), False),  # (x - 1)^3
        (poly(1, 1, 3, 3, -5, 2), True),
        (poly(Fraction(1, 3), Fraction(1, 3), Fraction(7, 5), Fraction(7, 5), 1), True),
        ([], True),
        ([Fraction(-1)], False),
        ([Fraction(0), Fraction(0), Fraction(1)], True),  # x^2
    ],
)
def test_polynomial_nonnegativity_on_known_roots(f, expected):
    assert _nonnegative_on_half_line(f) is expected


def test_polynomial_nonnegativity_sees_what_no_grid_sees():
    tiny = Fraction(1, 10**30)
    square = poly(1, 1, 1)  # (x - 1)^2
    assert _nonnegative_on_half_line([square[0] + tiny, *square[1:]]) is True
    assert _nonnegative_on_half_line([square[0] - tiny, *square[1:]]) is False


@pytest.mark.parametrize("seed", range(40))
def test_polynomial_nonnegativity_matches_numerical_roots(seed):
    rng = np.random.default_rng(seed)
    coefficients = [int(c) for c in rng.integers(-6, 7, size=int(rng.integers(1, 6)))]
    coefficients[-1] = coefficients[-1] or 1
    f = [Fraction(c) for c in coefficients]
    # brute force: evaluate between the (numerical) roots, at 0 and beyond the largest
    roots = np.roots(coefficients[::-1]) if len(coefficients) > 1 else np.array([])
    real = np.sort([r.real for r in roots if abs(r.imag) < 1e-9 and r.real > 0])
    points = [0.0, *(real[:-1] + real[1:]) / 2, (real[-1] + 1) if real.size else 1.0]
    points += [r / 2 for r in real[:1]]
    expected = all(np.polyval(coefficients[::-1], x) >= -1e-12 for x in points)
    assert _nonnegative_on_half_line(f) is expected


def test_kalman_exact_on_the_unstable_scalar_plant():
    # a = 1, b = 1: |1 + L|^2 = (w^2 + (k - 1)^2) / (w^2 + 1) >= 1  iff  k >= 2
    assert kalman_optimal([[1.0]], [1.0], [2.0]) is True  # |1 + L| = 1 at every w
    assert kalman_optimal([[1.0]], [1.0], [2.0 + 2.0**-40]) is True
    assert kalman_optimal([[1.0]], [1.0], [2.0 - 2.0**-40]) is False
    assert kalman_optimal([[1.0]], [1.0], [1.5]) is False


def test_kalman_accepts_zero_gain_of_a_stable_plant():
    assert kalman_optimal(-np.eye(3), np.ones(3), np.zeros(3)) is True


@pytest.mark.parametrize("seed", range(12))
def test_kalman_against_a_dense_frequency_sweep(seed):
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(2, 6))
    A, b = rng.normal(size=(n, n)), rng.normal(size=(n, 1))
    if seed % 2:
        k = lightly_damped_gain(A, b, rng)
    else:
        k = place_poles(A, b, -rng.uniform(0.3, 4.0, size=n)).gain_matrix
    omega = np.concatenate([[0.0], np.logspace(-3, 3, 6001)])
    values = return_difference(A, b, k, omega)
    i = int(np.argmin(values))
    lo, hi = omega[max(i - 1, 0)], omega[min(i + 1, omega.size - 1)]
    refined = scipy.optimize.minimize_scalar(
        lambda w: return_difference(A, b, k, w), bounds=(lo, hi), method="bounded"
    )
    smallest = min(values.min(), refined.fun)
    if smallest < 1 - 1e-6:
        assert kalman_optimal(A, b, k) is False
    elif smallest > 1 + 1e-3:  # and beyond the sweep |1 + L| -> 1 from above or below
        large = return_difference(A, b, k, 1e6)
        assert kalman_optimal(A, b, k) is (large >= 1)


@pytest.mark.parametrize("seed", range(4))
def test_kalman_accepts_every_lqr_gain(seed):
    rng = np.random.default_rng(200 + seed)
    n = int(rng.integers(2, 6))
    A, b, Q, R = random_lqr_problem(n, 1, q_rank=int(rng.integers(1, n + 1)), rng=rng)
    assert kalman_optimal(A, b, scipy_gain(A, b, Q, R)) is True


def test_kalman_requires_a_stable_closed_loop():
    with pytest.raises(ValueError, match=r"^k\b.*stable"):
        kalman_optimal([[1.0]], [1.0], [0.5])


# ------------------------------------------------------------------ inverse LQR


@pytest.mark.parametrize("method", ["boyd", "priess"])
@pytest.mark.parametrize("seed", range(5))
def test_inverse_lqr_recovers_weights_that_give_k_back(method, seed):
    rng = np.random.default_rng(300 + seed)
    n, m = int(rng.integers(1, 5)), int(rng.integers(1, 3))
    A, B, Q0, R0 = random_lqr_problem(n, m, rng=rng)
    K = scipy_gain(A, B, Q0, R0)
    result = inverse_lqr(A, B, K, method=method)
    assert result.feasible and result.status in ("optimal", "optimal_inaccurate")
    Q, R, P = result.Q, result.R, result.P
    assert np.linalg.eigvalsh(Q).min() >= -1e-12 * np.abs(Q).max()
    assert np.linalg.eigvalsh(R).min() > 0
    np.testing.assert_allclose(scipy_gain(A, B, Q, R), K, rtol=1e-6, atol=1e-6 * np.abs(K).max())
    closed = A - B @ K
    scale = np.abs(K.T @ R @ K).max() + np.abs(Q).max()
    np.testing.assert_allclose(closed.T @ P + P @ closed + K.T @ R @ K + Q, 0, atol=1e-7 * scale)
    np.testing.assert_allclose(B.T @ P, R @ K, atol=1e-7 * np.abs(R @ K).max())
    if method == "boyd":  # detectability certificate
        assert np.linalg.eigvalsh(result.P1).min() > 0
        assert np.linalg.eigvalsh(A.T @ result.P1 + result.P1 @ A - Q).max() < 0
    else:  # Priess's normalisation
        assert result.alpha >= 1
        # I <= W <= alpha I as the SDP solver meets it: Clarabel's feasibility tolerance,
        # 1e-8, is relative to the size of its iterate (~alpha, up to ~300 here)
        slack = 1e-5 * result.alpha
        for W in (Q, R):
            eigenvalues = np.linalg.eigvalsh(W)
            assert eigenvalues.min() >= 1 - slack and eigenvalues.max() <= result.alpha + slack


def test_inverse_lqr_scalar_plant_has_one_answer_up_to_scale():
    # a = b = r = 1, q = 1.25 gives k = 1 + sqrt(1 + q) = 2.5; every answer has q / r = 1.25
    for method in ("boyd", "priess"):
        result = inverse_lqr([[1.0]], [[1.0]], [[2.5]], method=method)
        assert result.feasible
        assert result.Q[0, 0] / result.R[0, 0] == pytest.approx(1.25, rel=1e-6)


def test_inverse_lqr_needs_detectability_where_kalman_does_not():
    # k = 2 on a = 1 is the LQR gain of q = 0 only: the unstable mode is unobserved
    assert kalman_optimal([[1.0]], [1.0], [2.0]) is True
    result = inverse_lqr([[1.0]], [[1.0]], [[2.0]])
    assert not result.feasible and result.status == "infeasible" and result.Q is None


def test_priess_example_alpha():
    result = inverse_lqr(PRIESS_A, PRIESS_B, PRIESS_K, method="priess")
    assert result.feasible
    assert result.alpha == pytest.approx(15.843, abs=5e-4)  # REFERENCES.md
    np.testing.assert_allclose(
        scipy_gain(PRIESS_A, PRIESS_B, result.Q, result.R), PRIESS_K, atol=1e-8
    )
    eigenvalues = np.sort_complex(np.linalg.eigvals(PRIESS_A - PRIESS_B @ PRIESS_K))
    np.testing.assert_allclose(
        eigenvalues, np.sort_complex([-37.10, -19.57, -9.60 + 1.34j, -9.60 - 1.34j]), atol=6e-3
    )


@pytest.mark.parametrize("seed", range(10))
def test_kalman_and_the_lmi_agree_on_single_input_systems(seed):
    rng = np.random.default_rng(400 + seed)
    n = int(rng.integers(2, 5))
    A, b, Q, R = random_lqr_problem(n, 1, rng=rng)
    gains = {
        "lqr": scipy_gain(A, b, Q, R),
        "lightly damped": lightly_damped_gain(A, b, rng),
        "placed": place_poles(A, b, -rng.uniform(0.3, 4.0, size=n)).gain_matrix,
    }
    for kind, K in gains.items():
        kalman = kalman_optimal(A, b, K)
        result = inverse_lqr(A, b, K)
        assert result.feasible is kalman, (kind, result.status, result.message)
        if kind == "lqr":
            assert kalman
        if kind == "lightly damped":
            assert not kalman and result.status == "infeasible"


@pytest.mark.parametrize("method", ["boyd", "priess"])
def test_infeasible_gain_returns_a_status_not_an_exception(method):
    A, b, _, _ = random_lqr_problem(3, 1, rng=7)
    K = lightly_damped_gain(A, b, np.random.default_rng(7))
    result = inverse_lqr(A, b, K, method=method)
    assert not result.feasible and result.status == "infeasible"
    assert result.Q is None and result.R is None and result.P is None
    assert np.isnan(result.gain_error) and "infeasible" in result.message


def test_inverse_lqr_rejects_a_gain_that_does_not_stabilise():
    with pytest.raises(ValueError, match=r"^K\b.*stable"):
        inverse_lqr([[1.0]], [[1.0]], [[0.5]])


def test_inverse_lqr_result_is_frozen_and_independent_of_earlier_solves():
    A, B, Q, R = random_lqr_problem(3, 2, rng=11)
    K = scipy_gain(A, B, Q, R)
    first = inverse_lqr(A, B, K)
    other = random_lqr_problem(3, 2, rng=12)
    inverse_lqr(other[0], other[1], scipy_gain(*other))  # the same cached problem, other data
    again = inverse_lqr(A, B, K)
    np.testing.assert_array_equal(first.Q, again.Q)
    with pytest.raises(dataclasses.FrozenInstanceError):
        first.feasible = False
    with pytest.raises(ValueError):
        first.Q[0, 0] = 1.0


# ------------------------------------------------------------------ the solver policy's certificate


def test_solve_cvxpy_retries_a_point_the_certificate_rejects():
    x = cp.Variable(2)
    problem = cp.Problem(cp.Minimize(cp.sum(x)), [x >= 1, x <= 3])
    calls = []

    def reject() -> bool:
        calls.append(x.value.copy())
        return False

    with pytest.raises(SolverError, match="rejected by the caller's check"):
        solve_cvxpy(problem, "test", attempts=SDP_ATTEMPTS, accept=reject)
    assert len(calls) == len(SDP_ATTEMPTS)
    assert solve_cvxpy(problem, "test", attempts=SDP_ATTEMPTS, accept=lambda: True) == "optimal"
    np.testing.assert_allclose(x.value, [1, 1], atol=1e-6)
