"""Tests for lecture_lib.bc: the slide's max-margin and logistic behavioural cloning.

Every expected value is computed independently of the code under test: closed
forms on one-decision toys, the Lagrangian dual solved with SciPy, KKT
conditions, cvxpy's own modelling of the logistic objective, finite
differences, hand-built datasets.
"""

from __future__ import annotations

import math

import cvxpy as cp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import lsq_linear, minimize

from lecture_lib import bc
from lecture_lib.bc import DecisionDataset
from lecture_lib.io import save_npz_atomic


def synthetic(n, seed, *, d=5, m=(1, 6), noise=0.7):
    return bc.make_synthetic_decisions(
        n, n_features=d, n_alternatives=m, noise=noise, rng=np.random.default_rng(seed)
    )[0]


def differences_by_loop(data):
    """x_ij = phi_+ - phi_j-, built pair by pair (independent of DecisionDataset.differences)."""
    rows = []
    for chosen, alternatives in data:
        for alternative in alternatives:
            rows.append(chosen - alternative)
    return np.array(rows)


# ----------------------------------------------------------------------- max margin


@pytest.mark.parametrize("method", ["exact", "working_set", "dual_cd"])
@pytest.mark.parametrize(
    ("x", "C"),
    [
        ([1.0, 2.0], 0.1),
        ([1.0, 2.0], 0.4),
        ([1.0, 2.0], 10.0),
        ([0.0, -3.0], 1.0),
        ([2.0, 0.0], 0.5),
    ],
)
def test_single_pair_matches_closed_form(method, x, C):
    # min theta^T theta + C max(0, 1 - theta^T x): theta = t x by symmetry, and
    # g(t) = t^2 |x|^2 + C max(0, 1 - t |x|^2) is minimised at t = min(C/2, 1/|x|^2)
    x = np.array(x)
    decisions = [(x, np.zeros((1, 2)))]
    expected = min(C / 2, 1 / (x @ x)) * x
    theta = bc.fit_max_margin(decisions, C, method=method)
    np.testing.assert_allclose(theta, expected, rtol=1e-9, atol=1e-12)


def test_zero_difference_pair_costs_exactly_C():
    # an alternative identical to the chosen state can only be met with slack 1
    phi = np.array([1.0, -2.0, 3.0])
    decisions = [(phi, phi[None, :].copy())]
    for method in ("exact", "working_set", "dual_cd"):
        info = bc.fit_max_margin(decisions, 2.5, method=method)
        theta = info.theta
        np.testing.assert_allclose(theta, 0.0, atol=1e-8)
        assert info.objective == pytest.approx(2.5, rel=1e-9)


def dual_solution(X, C):
    """``(theta, D(lambda))``: the Lagrangian dual maximised with L-BFGS-B, on its own.

    ``D(lambda) = sum(lambda) - 1/4 |X^T lambda|^2`` on ``[0, C]^K``, ``theta = 1/2 X^T
    lambda``. L-BFGS-B stops once D's gain drops below its rounding (eps |D|), at a point
    that depends on rounding: the dual value is then accurate to rounding, theta only to
    ~sqrt(eps |D|) ~ 1e-7, since ``D* - D(lambda) = |theta - theta*|^2 + (a term >= 0)``.
    """

    def negative_dual(lam):
        v = X.T @ lam
        return 0.25 * v @ v - lam.sum(), 0.5 * X @ v - 1.0

    result = minimize(
        negative_dual,
        np.full(X.shape[0], C / 2),
        jac=True,
        method="L-BFGS-B",
        bounds=[(0.0, C)] * X.shape[0],
        options={"ftol": 1e-16, "gtol": 1e-12, "maxiter": 100_000, "maxfun": 100_000},
    )
    return 0.5 * X.T @ result.x, -float(result.fun)


@pytest.mark.parametrize("C", [0.05, 1.0, 20.0])
def test_exact_qp_matches_independently_solved_dual(C):
    data = synthetic(12, seed=1, d=4, m=(1, 4))
    X = differences_by_loop(data)
    expected, dual_value = dual_solution(X, C)
    theta = bc.fit_max_margin(data, C, method="exact").theta
    objective = theta @ theta + C * np.maximum(0.0, 1.0 - X @ theta).sum()
    # weak duality certifies theta: f(theta) - f* <= f(theta) - D(lambda), and f is
    # 2-strongly convex, so |theta - theta*|^2 <= that gap (1e-9 f: theta to ~1e-4 |theta|;
    # the gap is ~1e-13 f here, the rounding of the QP's point and of D)
    assert objective - dual_value <= 1e-9 * objective
    # theta itself only to the accuracy of the dual's theta (above), with 1000x to spare
    np.testing.assert_allclose(theta, expected, atol=1e-4 * np.linalg.norm(expected))


@pytest.mark.parametrize("method", ["exact", "working_set"])
@pytest.mark.parametrize("C", [0.01, 0.5, 50.0])
def test_max_margin_solution_satisfies_kkt(method, C):
    # optimal iff 2 theta = sum_k lambda_k x_k with lambda_k = C where theta^T x_k < 1,
    # 0 where > 1, and some lambda_k in [0, C] on the margin
    data = synthetic(80, seed=2, d=5)
    X = differences_by_loop(data)
    theta = bc.fit_max_margin(data, C, method=method)
    residual = X @ theta - 1.0
    scale = np.linalg.norm(theta) * np.linalg.norm(X, axis=1) + 1.0
    on_margin = np.abs(residual) <= 1e-6 * scale
    violated = (residual < 0) & ~on_margin
    assert on_margin.sum() <= X.shape[1] + 2  # generic data: at most d on the margin
    target = 2.0 * theta - C * X[violated].sum(axis=0)
    if on_margin.any():
        fit = lsq_linear(X[on_margin].T, target, bounds=(0.0, C), method="bvls", tol=1e-14)
        stationarity = np.linalg.norm(X[on_margin].T @ fit.x - target)
    else:
        stationarity = np.linalg.norm(target)
    assert stationarity <= 1e-5 * (1.0 + C * np.abs(X).sum(axis=0).max())


@pytest.mark.parametrize("C", [0.01, 1.0, 100.0])
def test_working_set_matches_exact(C):
    data = synthetic(300, seed=3, d=22, m=23, noise=1.0)
    exact_info = bc.fit_max_margin(data, C, method="exact")
    exact = exact_info.theta
    info = bc.fit_max_margin(data, C, method="working_set")
    scalable = info.theta
    np.testing.assert_allclose(scalable, exact, rtol=0, atol=1e-5 * np.linalg.norm(exact))
    assert info.objective == pytest.approx(exact_info.objective, rel=1e-8)
    assert info.duality_gap <= 1e-7 * info.objective


@pytest.mark.parametrize("C", [0.01, 0.3])
def test_dual_coordinate_descent_matches_exact(C):
    # the brief's accuracy target for the scalable solver: theta within 1e-4 relative,
    # objective within 1e-6 relative. A run stopped at a relative gap tol only certifies
    # |theta - theta*| <= sqrt(tol f): at tol=1e-8 that is 25x the target at C=0.3, which
    # held by only ~12x (depending on the coordinate order); tol=1e-10 meets it by ~1000x
    data = synthetic(200, seed=4, d=22, m=23, noise=1.0)
    exact_info = bc.fit_max_margin(data, C, method="exact")
    exact = exact_info.theta
    info = bc.fit_max_margin(data, C, method="dual_cd", tol=1e-10, rng=0)
    dcd = info.theta
    np.testing.assert_allclose(dcd, exact, rtol=0, atol=1e-4 * np.linalg.norm(exact))
    assert info.objective == pytest.approx(exact_info.objective, rel=1e-6)
    # the reported gap certifies the distance to the optimum: ||theta - theta*||^2 <= gap
    assert np.linalg.norm(dcd - exact) <= info.theta_error_bound + 1e-6


def test_auto_uses_working_set_above_threshold(monkeypatch):
    data = synthetic(30, seed=5)
    monkeypatch.setattr(bc.solvers, "AUTO_EXACT_MAX_PAIRS", 10)
    assert bc.fit_max_margin(data, 1.0).method == "working_set"
    monkeypatch.setattr(bc.solvers, "AUTO_EXACT_MAX_PAIRS", 10_000)
    assert bc.fit_max_margin(data, 1.0).method == "exact"


def test_hinge_objective_by_hand():
    decisions = [
        (np.array([1.0, 0.0]), np.array([[0.0, 0.0], [1.0, 1.0]])),
        (np.array([0.0, 2.0]), np.array([[0.0, 0.0]])),
    ]
    theta = np.array([0.5, 1.0])
    # margins theta^T x: 0.5, -1, 2  ->  slacks 0.5, 2, 0
    expected = 0.25 + 1.0 + 3.0 * (0.5 + 2.0 + 0.0)
    assert bc.hinge_objective(theta, decisions, C=3.0) == pytest.approx(expected)
    np.testing.assert_allclose(bc.margin_violations(theta, decisions), [0.5, 2.0, 0.0])


def test_total_slack_shrinks_and_norm_grows_with_C():
    # comparing the optimality of theta(C1) and theta(C2) gives
    # (C2 - C1)(slack(C1) - slack(C2)) >= 0 and the reverse order for |theta|^2
    data = synthetic(150, seed=6, d=8, m=(3, 10))
    slacks, norms = [], []
    for C in [0.003, 0.03, 0.3, 3.0]:
        theta = bc.fit_max_margin(data, C)
        slacks.append(bc.margin_violations(theta, data).sum())
        norms.append(np.linalg.norm(theta))
    assert np.all(np.diff(slacks) <= 1e-6 * slacks[0])
    assert np.all(np.diff(norms) >= -1e-6)


def permuted(data, rng):
    """The same decisions, shuffled, with every decision's alternatives shuffled."""
    pairs = list(data)
    order = rng.permutation(len(pairs))
    return [(pairs[i][0], pairs[i][1][rng.permutation(len(pairs[i][1]))]) for i in order]


@pytest.mark.parametrize("method", ["exact", "working_set"])
def test_max_margin_invariant_to_order_of_decisions_and_alternatives(method):
    data = synthetic(60, seed=7, d=6)
    theta = bc.fit_max_margin(data, 0.7, method=method)
    shuffled = bc.fit_max_margin(permuted(data, np.random.default_rng(0)), 0.7, method=method)
    np.testing.assert_allclose(shuffled, theta, atol=1e-6 * np.linalg.norm(theta))


# ------------------------------------------------------------------------- logistic


def cvxpy_logistic(data, C):
    theta = cp.Variable(data.n_features)
    terms = [
        chosen @ theta - cp.log_sum_exp(cp.hstack([chosen @ theta, alternatives @ theta]))
        for chosen, alternatives in data
    ]
    problem = cp.Problem(cp.Maximize(cp.sum(cp.hstack(terms)) - C * cp.norm(theta, 2)))
    problem.solve(solver=cp.CLARABEL)
    assert problem.status == cp.OPTIMAL
    return theta.value, problem.value


def logistic_gradient_and_hessian(data, C, theta):
    """Gradient and Hessian of the logistic objective at theta != 0, decision by decision."""
    norm = np.linalg.norm(theta)
    gradient = -C * theta / norm
    hessian = -C * (np.eye(theta.size) - np.outer(theta, theta) / norm**2) / norm
    for chosen, alternatives in data:
        candidates = np.vstack([chosen, alternatives])
        values = candidates @ theta
        p = np.exp(values - values.max())
        p /= p.sum()
        mean = p @ candidates
        gradient += chosen - mean
        hessian -= (candidates * p[:, None]).T @ candidates - np.outer(mean, mean)
    return gradient, hessian


def newton_polish_logistic(data, C, theta, steps=6):
    """Newton's method on the logistic objective from theta: ``(theta, gradient norm there)``.

    Clarabel stops at a relative gap of 1e-8, which leaves its theta accurate to only
    ~1e-6 relative here (|theta - theta*|^2 <= 2 gap / lambda_min allows 2e-4); from
    there a few Newton steps reach the optimum to rounding (the objective is smooth and
    strongly concave away from 0).
    """
    theta = np.array(theta, dtype=float)
    for _ in range(steps):
        gradient, hessian = logistic_gradient_and_hessian(data, C, theta)
        theta = theta - np.linalg.solve(hessian, gradient)
    return theta, np.linalg.norm(logistic_gradient_and_hessian(data, C, theta)[0])


@pytest.mark.parametrize("C", [0.1, 2.0, 20.0])
def test_logistic_matches_cvxpy(C):
    data = synthetic(50, seed=8, d=5)
    modelled, expected_value = cvxpy_logistic(data, C)
    # cvxpy's point is the optimum only to its solver's tolerance: polish it, then compare
    expected, gradient_norm = newton_polish_logistic(data, C, modelled)
    assert gradient_norm <= 1e-10 * data.n_decisions  # rounding level (~1e-13 here)
    # the same optimum as cvxpy's own modelling, within its solver's tolerance (above)
    np.testing.assert_allclose(modelled, expected, atol=1e-2 * np.linalg.norm(expected))
    info = bc.fit_logistic(data, C)
    theta = info.theta
    # L-BFGS to a gradient norm <= 2e-8 here, Hessian eigenvalues >= 1.6: theta within ~1e-8
    np.testing.assert_allclose(theta, expected, atol=1e-5 * np.linalg.norm(expected))
    # the objective cvxpy reports, evaluated by hand at our theta, is no worse
    assert info.objective >= expected_value - 1e-7 * abs(expected_value)


def loglik_by_loop(theta, data):
    """The log-likelihood decision by decision (real or complex theta: np.log takes both)."""
    total = 0.0
    for chosen, alternatives in data:
        values = np.concatenate([[chosen @ theta], alternatives @ theta])
        total += values[0] - np.log(np.exp(values).sum())
    return total


def test_log_likelihood_matches_per_decision_formula():
    data = synthetic(40, seed=9, d=4)
    theta = np.random.default_rng(1).normal(size=4)
    assert bc.log_likelihood(theta, data) == pytest.approx(loglik_by_loop(theta, data), rel=1e-12)
    C = 0.7
    expected = loglik_by_loop(theta, data) - C * np.linalg.norm(theta)
    assert bc.logistic_objective(theta, data, C) == pytest.approx(expected, rel=1e-12)


def test_log_likelihood_gradient_matches_finite_differences():
    # complex-step differences, dL/dtheta_k = Im L(theta + i h e_k) / h: no subtraction,
    # so exact to rounding (~1e-14 here); a central difference with h = 1e-6 would carry
    # eps |L| / h ~ 2e-8 of cancellation, within ~100x of a 1e-6 tolerance
    data = synthetic(40, seed=10, d=4)
    theta = np.random.default_rng(2).normal(size=4)
    h = 1e-20
    numeric = [loglik_by_loop(theta + 1j * h * e, data).imag / h for e in np.eye(4)]
    np.testing.assert_allclose(bc.log_likelihood_gradient(theta, data), numeric, rtol=1e-10)


def test_log_likelihood_is_stable_for_huge_scores():
    decisions = [(np.array([1000.0]), np.array([[999.0], [0.0]]))]
    # log(e^1000 / (e^1000 + e^999 + e^0)) = -log(1 + e^-1 + e^-1000)
    expected = -math.log1p(math.exp(-1.0))
    # 1000 - (1000 + log(1 + e^-1)): the result keeps the rounding of a number near 1000
    # (spacing 1.1e-13, 3.6e-13 relative to the answer); an unshifted log-sum-exp gives -inf
    tolerance = 1e3 * np.spacing(1000.0)
    assert bc.log_likelihood(np.array([1.0]), decisions) == pytest.approx(expected, abs=tolerance)


def gradient_at_zero_by_hand(data):
    # at theta = 0 every candidate has probability 1/(m_i + 1)
    return sum(c - (c + a.sum(axis=0)) / (len(a) + 1) for c, a in data)


def test_logistic_is_exactly_zero_iff_gradient_norm_at_zero_below_C():
    data = synthetic(40, seed=11, d=5, noise=0.5)
    threshold = np.linalg.norm(gradient_at_zero_by_hand(data))
    above = bc.fit_logistic(data, 1.001 * threshold)
    assert np.all(above == 0.0)
    below = bc.fit_logistic(data, 0.99 * threshold)
    assert np.linalg.norm(below) > 0
    # away from 0 the optimum is stationary: grad L(theta) = C theta / |theta|
    gradient = bc.log_likelihood_gradient(below, data)
    np.testing.assert_allclose(
        gradient, 0.99 * threshold * below / np.linalg.norm(below), atol=1e-5 * threshold
    )


# At C = 0.99 or 0.999 x threshold the optimum is within 1e-2 or 1e-3 of the kink at 0,
# where L-BFGS-B can stall a little above the tolerance (which of the fits does depends on
# rounding) and fit_logistic says so; the norms are still ordered, by a wide margin.
@pytest.mark.filterwarnings("ignore:fit_logistic. not converged:RuntimeWarning")
def test_logistic_norm_decreases_to_zero_as_C_approaches_threshold():
    data = synthetic(40, seed=12, d=5, noise=0.5)
    threshold = np.linalg.norm(gradient_at_zero_by_hand(data))
    norms = [np.linalg.norm(bc.fit_logistic(data, f * threshold)) for f in (0.5, 0.9, 0.99, 0.999)]
    assert np.all(np.diff(norms) < 0)
    assert norms[-1] < 0.05 * norms[0]


def test_logistic_invariant_to_order_of_decisions_and_alternatives():
    data = synthetic(60, seed=13, d=6)
    theta = bc.fit_logistic(data, 0.5)
    shuffled = bc.fit_logistic(permuted(data, np.random.default_rng(1)), 0.5)
    np.testing.assert_allclose(shuffled, theta, atol=1e-6 * np.linalg.norm(theta))


def test_logistic_recovers_the_choice_model_that_generated_the_data():
    dataset, theta_true = bc.make_synthetic_decisions(
        4000, n_features=4, n_alternatives=5, noise=1.0, rng=np.random.default_rng(14)
    )
    theta = bc.fit_logistic(dataset, 1e-3)
    # Gumbel noise of scale 1 makes the chooser exactly the slide's softmax model
    np.testing.assert_allclose(theta, theta_true, atol=0.08)


# ---------------------------------------------------------- prediction and ties


def test_predict_picks_the_best_scoring_candidate():
    decisions = [
        (np.array([2.0]), np.array([[1.0], [3.0], [0.0]])),  # alternative 1 wins
        (np.array([5.0]), np.array([[1.0], [3.0]])),  # chosen wins
    ]
    np.testing.assert_array_equal(bc.predict(np.array([1.0]), decisions), [2, 0])
    assert bc.top1_agreement(np.array([1.0]), decisions) == 0.5
    # with the sign flipped the smallest feature wins
    np.testing.assert_array_equal(bc.predict(np.array([-1.0]), decisions), [3, 1])


def test_tie_counts_as_disagreement_without_positions():
    decisions = [(np.array([1.0, 2.0]), np.array([[0.0, 0.0], [1.0, 2.0], [1.0, 2.0]]))]
    theta = np.array([0.3, 0.1])
    # chosen ties with alternatives 1 and 2: the first tied alternative is predicted
    np.testing.assert_array_equal(bc.predict(theta, decisions), [2])
    assert bc.top1_agreement(theta, decisions) == 0.0


@pytest.mark.parametrize(("position", "expected"), [(0, 0), (1, 0), (2, 2), (3, 2)])
def test_tie_follows_first_best_in_candidate_order(position, expected):
    # candidates in environment order: the 3 alternatives with the chosen inserted at
    # `position`; the policy keeps the first best, so the chosen wins iff it comes
    # before alternative 1 (the first alternative tying with it)
    data = DecisionDataset(
        chosen=np.array([[1.0, 2.0]]),
        alternatives=np.array([[0.0, 0.0], [1.0, 2.0], [1.0, 2.0]]),
        offsets=np.array([0, 3]),
        chosen_position=np.array([position]),
    )
    np.testing.assert_array_equal(bc.predict(np.array([0.3, 0.1]), data), [expected])


def test_noise_free_chooser_is_reproduced_by_its_own_weights():
    # the generator picks the first best candidate; with chosen_position the tie rule
    # matches, so the generating theta agrees on every decision, even with ties
    dataset, theta_true = bc.make_synthetic_decisions(
        500, n_features=3, n_alternatives=(1, 30), noise=0.0, rng=np.random.default_rng(15)
    )
    theta_true = np.round(theta_true * 4) / 4  # coarse weights on integer features: many ties
    dataset, _ = bc.make_synthetic_decisions(
        500,
        n_features=3,
        n_alternatives=(1, 30),
        noise=0.0,
        theta_true=theta_true,
        rng=np.random.default_rng(16),
    )
    s_plus, s_minus = bc.scores(theta_true, dataset)
    assert np.any(s_minus == np.repeat(s_plus, dataset.n_alternatives))  # ties do occur
    assert bc.top1_agreement(theta_true, dataset) == 1.0


# --------------------------------------------------------------------- dataset


def small_dataset(**kwargs):
    return DecisionDataset(
        chosen=np.array([[1.0, 0.0], [0.0, 1.0], [2.0, 2.0]]),
        alternatives=np.array([[0.0, 0.0], [1.0, 1.0], [3.0, 0.0], [0.5, 0.5], [1.0, 2.0]]),
        offsets=np.array([0, 2, 3, 5]),
        **kwargs,
    )


def test_dataset_views_and_iteration():
    data = small_dataset()
    assert (len(data), data.n_decisions, data.n_features, data.n_pairs) == (3, 3, 2, 5)
    np.testing.assert_array_equal(data.n_alternatives, [2, 1, 2])
    chosen, alternatives = data[2]
    np.testing.assert_array_equal(chosen, [2.0, 2.0])
    np.testing.assert_array_equal(alternatives, [[0.5, 0.5], [1.0, 2.0]])
    np.testing.assert_array_equal(data[-1][1], alternatives)
    assert [len(a) for _, a in data] == [2, 1, 2]
    np.testing.assert_array_equal(data.differences(), differences_by_loop(data))
    with pytest.raises(IndexError):
        data[3]
    with pytest.raises(ValueError, match="read-only"):
        data.chosen[0, 0] = 5.0


def test_from_pairs_builds_the_same_dataset():
    data = small_dataset()
    rebuilt = DecisionDataset.from_pairs(list(data))
    for name in ("chosen", "alternatives", "offsets"):
        np.testing.assert_array_equal(getattr(rebuilt, name), getattr(data, name))
    assert rebuilt.offsets.dtype == np.int64


def test_integer_features_are_accepted_as_float64():
    data = DecisionDataset(
        chosen=np.array([[1, 2]]), alternatives=np.array([[0, 1]]), offsets=np.array([0, 1])
    )
    assert data.chosen.dtype == np.float64 and data.alternatives.dtype == np.float64


def test_subset_and_concatenate():
    data = small_dataset(chosen_position=np.array([0, 1, 2]), extras={"tag": np.array([7, 8, 9])})
    part = data.subset([2, 0])
    np.testing.assert_array_equal(part.chosen, [[2.0, 2.0], [1.0, 0.0]])
    np.testing.assert_array_equal(part.offsets, [0, 2, 4])
    np.testing.assert_array_equal(part.alternatives, data.alternatives[[3, 4, 0, 1]])
    np.testing.assert_array_equal(part.chosen_position, [2, 0])
    np.testing.assert_array_equal(part.extras["tag"], [9, 7])
    mask = data.subset(np.array([False, True, False]))
    np.testing.assert_array_equal(mask.alternatives, [[3.0, 0.0]])
    both = DecisionDataset.concatenate([data, part])
    assert both.n_decisions == 5
    np.testing.assert_array_equal(both.offsets, [0, 2, 3, 5, 7, 9])
    for i, j in [(3, 2), (4, 0)]:
        np.testing.assert_array_equal(both[i][1], data[j][1])
    np.testing.assert_array_equal(both.extras["tag"], [7, 8, 9, 9, 7])
    with pytest.raises(ValueError, match="chosen_position"):
        DecisionDataset.concatenate([data, small_dataset(extras={"tag": np.zeros(3)})])
    other = small_dataset(chosen_position=np.array([0, 0, 0]), extras={"step": np.arange(3)})
    with pytest.raises(ValueError, match="extras"):
        DecisionDataset.concatenate([data, other])
    assert dict(DecisionDataset.concatenate([data, other], extras="common").extras) == {}
    assert dict(DecisionDataset.concatenate([data, data], extras="none").extras) == {}
    kept = DecisionDataset.concatenate([data, data], extras="common")
    np.testing.assert_array_equal(kept.extras["tag"], [7, 8, 9, 7, 8, 9])
    with pytest.raises(ValueError, match="features"):
        DecisionDataset.concatenate([small_dataset(), synthetic(2, seed=0, d=3)])


def test_save_load_round_trip(tmp_path):
    data = small_dataset(
        chosen_position=np.array([0, 1, 0]), extras={"boards": np.zeros((3, 4, 4), dtype=bool)}
    )
    path = tmp_path / "sub" / "decisions.npz"
    data.save(path)
    loaded = DecisionDataset.load(path)
    for name in ("chosen", "alternatives", "offsets", "chosen_position"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(data, name))
    assert loaded.extras["boards"].dtype == bool and loaded.extras["boards"].shape == (3, 4, 4)
    plain = small_dataset()
    plain.save(tmp_path / "plain.npz")
    assert DecisionDataset.load(tmp_path / "plain.npz").chosen_position is None


@pytest.mark.parametrize(
    ("arrays", "message"),
    [
        ({"chosen": np.zeros((2, 2)), "alternatives": np.zeros((2, 2))}, "missing"),
        (
            {
                "chosen": np.zeros((2, 2), np.float32),
                "alternatives": np.zeros((2, 2)),
                "offsets": np.array([0, 1, 2]),
            },
            "float64",
        ),
        (
            {"chosen": np.zeros((2, 2)), "alternatives": np.zeros((2, 2)), "offsets": [0.0, 2.0]},
            "int64",
        ),
        (
            {
                "chosen": np.zeros((2, 2)),
                "alternatives": np.zeros((2, 2)),
                "offsets": np.array([0, 2]),
            },
            "shape",
        ),
        (
            {"chosen": np.zeros(4), "alternatives": np.zeros((2, 2)), "offsets": np.array([0, 2])},
            "2-D",
        ),
        (
            {
                "chosen": np.zeros((2, 2)),
                "alternatives": np.zeros((2, 2)),
                "offsets": np.array([0, 1, 2]),
                "mystery": np.zeros(1),
            },
            "unexpected",
        ),
    ],
)
def test_load_rejects_malformed_files(tmp_path, arrays, message):
    path = tmp_path / "bad.npz"
    save_npz_atomic(path, arrays)
    with pytest.raises(ValueError, match=message):
        DecisionDataset.load(path)


def test_load_rejects_non_archives(tmp_path):
    path = tmp_path / "garbage.npz"
    path.write_bytes(b"not a zip file")
    with pytest.raises(ValueError, match="garbage"):
        DecisionDataset.load(path)
    with pytest.raises(ValueError, match="no such file"):
        DecisionDataset.load(tmp_path / "missing.npz")


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"offsets": np.array([1, 2, 3, 5])}, "offsets"),
        ({"offsets": np.array([0, 3, 2, 5])}, "offsets"),
        ({"offsets": np.array([0, 2, 2, 5])}, "decision.*1"),
        ({"offsets": np.array([0, 2, 5])}, "offsets"),
        ({"alternatives": np.zeros((5, 3))}, "alternatives"),
        ({"chosen": np.array([[np.nan, 0.0], [0.0, 1.0], [2.0, 2.0]])}, "chosen.*NaN"),
        ({"chosen_position": np.array([0, 2, 0])}, "chosen_position"),
        ({"extras": {"tag": np.zeros(2)}}, "extras"),
    ],
)
def test_dataset_validation_names_the_field(fields, message):
    base = {
        "chosen": np.array([[1.0, 0.0], [0.0, 1.0], [2.0, 2.0]]),
        "alternatives": np.array([[0.0, 0.0], [1.0, 1.0], [3.0, 0.0], [0.5, 0.5], [1.0, 2.0]]),
        "offsets": np.array([0, 2, 3, 5]),
    }
    base.update(fields)
    with pytest.raises(ValueError, match=message):
        DecisionDataset(**base)


# ------------------------------------------------------------------- bad input

FITS = [bc.fit_max_margin, bc.fit_logistic]


@pytest.mark.parametrize("fit", FITS)
@pytest.mark.parametrize(
    ("decisions", "message"),
    [
        ([], "decisions.*empty"),
        ([(np.zeros(2), np.zeros((1, 2))), (np.zeros(3), np.zeros((1, 3)))], r"decisions\[1\]"),
        ([(np.zeros(2), np.zeros((1, 3)))], r"decisions\[0\]"),
        ([(np.zeros(2), np.zeros((0, 2)))], "no alternatives"),
        ([(np.array([np.nan, 0.0]), np.zeros((1, 2)))], "NaN"),
        ([(np.zeros(2), np.array([[0.0, np.inf]]))], "NaN/inf"),
    ],
)
def test_bad_decisions_raise_value_error(fit, decisions, message):
    with pytest.raises(ValueError, match=message):
        fit(decisions, 1.0)


@pytest.mark.parametrize("fit", FITS)
@pytest.mark.parametrize("C", [0.0, -1.0, float("nan"), float("inf")])
def test_bad_C_raises_value_error(fit, C):
    with pytest.raises(ValueError, match="C"):
        fit(small_dataset(), C)


def test_bad_theta_and_method_raise():
    with pytest.raises(ValueError, match="theta"):
        bc.predict(np.zeros(3), small_dataset())
    with pytest.raises(ValueError, match="theta"):
        bc.top1_agreement(np.array([np.nan, 0.0]), small_dataset())
    with pytest.raises(ValueError, match="method"):
        bc.fit_max_margin(small_dataset(), 1.0, method="sgd")
    with pytest.raises(TypeError, match="decisions"):
        bc.fit_logistic(np.zeros((3, 2)), 1.0)


# ---------------------------------------------------------------- properties


@settings(max_examples=15, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    C=st.floats(1e-2, 1e2),
    m=st.integers(1, 8),
)
def test_working_set_equals_exact_on_random_instances(seed, C, m):
    data = synthetic(25, seed=seed, d=4, m=(1, m))
    info = bc.fit_max_margin(data, C, method="exact")
    exact = info.theta
    scalable_info = bc.fit_max_margin(data, C, method="working_set")
    scalable = scalable_info.theta
    assert scalable_info.objective <= info.objective * (1 + 1e-8) + 1e-10
    np.testing.assert_allclose(scalable, exact, atol=1e-5 * (1 + np.linalg.norm(exact)))


# ------------------------------------------------------------ with the Tetris engine


def test_agreement_matches_the_clone_playing_in_the_game_engine():
    # the dataset's tie rule (chosen_position, first best) must reproduce what the clone's
    # greedy policy does in the game: same afterstate as the demonstrator's
    tetris = pytest.importorskip("lecture_lib.tetris")
    data = tetris.demonstrations(
        tetris.bcts_policy(), n_decisions=300, rng=3, max_pieces=150, keep_states=True
    )
    theta = bc.fit_max_margin(data, 1.0)
    # coarse weights create exact ties between different afterstates
    for weights in (theta, np.round(theta)):
        boards = data.extras["boards"]
        pieces = [tetris.PIECES[p] for p in data.extras["pieces"]]
        engine = tetris.greedy_choices(tetris.linear_policy(weights), boards, pieces)
        same = []
        for board, piece, e, c in zip(boards, pieces, engine, data.extras["choice"], strict=True):
            options = tetris.placements(board, piece)
            same.append(np.array_equal(options.boards[e], options.boards[c]))
        assert bc.top1_agreement(weights, data) == np.mean(same)


# ----------------------------------------------------------------- results and fallbacks


def test_fit_result_is_theta_for_numpy_and_carries_the_certificate():
    data = synthetic(60, seed=21, d=5)
    fit = bc.fit_max_margin(data, 1.0, method="exact")
    assert isinstance(fit, bc.FitResult) and fit.converged and fit.method == "exact"
    as_array = np.asarray(fit)
    np.testing.assert_array_equal(as_array, fit.theta)
    as_array[0] += 1.0  # a writable copy: the result is untouched
    assert fit.theta[0] == pytest.approx(as_array[0] - 1.0)
    np.testing.assert_allclose(fit, fit.theta)
    np.testing.assert_array_equal(2.0 * fit - fit, fit.theta)  # operators act on theta
    assert fit[0] == fit.theta[0] and len(fit) == 5 and fit @ fit == fit.theta @ fit.theta
    assert np.linalg.norm(fit) == pytest.approx(np.linalg.norm(fit.theta))
    assert bc.top1_agreement(fit, data) == bc.top1_agreement(fit.theta, data)
    # the objective and gap are the slide's, recomputed from theta independently
    X = data.differences()
    assert fit.objective == pytest.approx(
        fit.theta @ fit.theta + np.maximum(0, 1 - X @ fit.theta).sum(), rel=1e-12
    )
    assert 0 <= fit.duality_gap <= 1e-8 * fit.objective
    lengths = {len(v) for v in fit.history.values()}
    assert len(lengths) == 1 and {"objective", "duality_gap", "seconds"} <= set(fit.history)
    with pytest.raises(AttributeError):
        fit.theta = np.zeros(5)  # frozen


def test_exact_qp_that_fails_falls_back_to_the_certified_working_set(monkeypatch):
    from lecture_lib._solvers import SolverError

    data = synthetic(80, seed=22, d=6)
    reference = bc.fit_max_margin(data, 1.0, method="exact")
    original = bc.solvers._solve_margin_qp

    def failing_full_qp(X, C, linear=None):
        if linear is None:  # the full QP, as the exact method poses it
            raise SolverError("fit_max_margin: CLARABEL: optimal_inaccurate")
        return original(X, C, linear)

    monkeypatch.setattr(bc.solvers, "_solve_margin_qp", failing_full_qp)
    fit = bc.fit_max_margin(data, 1.0, method="exact")
    assert fit.method == "working_set" and "fell back" in fit.message
    assert fit.converged and fit.duality_gap <= 1e-8 * fit.objective
    np.testing.assert_allclose(fit.theta, reference.theta, atol=1e-6)


def test_inaccurate_restricted_qp_is_judged_by_the_duality_gap(monkeypatch):
    # every solver attempt stopped after 2 iterations: no crash, and converged says
    # exactly whether the certificate holds
    data = synthetic(60, seed=23, d=5)
    monkeypatch.setattr(bc.solvers, "_TIGHT_CLARABEL", {"max_iter": 2})
    monkeypatch.setattr("lecture_lib._solvers.QP_ATTEMPTS", (("CLARABEL", {"max_iter": 2}),))
    with pytest.warns(RuntimeWarning, match="not converged"):
        fit = bc.fit_max_margin(data, 1.0, method="working_set", max_iter=1)
    assert fit.converged == (fit.duality_gap <= 1e-8 * fit.objective)
    assert not fit.converged


def test_dual_cd_out_of_passes_says_so_instead_of_raising():
    data = synthetic(100, seed=24, d=6)
    with pytest.warns(RuntimeWarning, match="not converged"):
        fit = bc.fit_max_margin(data, 10.0, method="dual_cd", max_iter=2, rng=0)
    assert not fit.converged and fit.n_iter <= 2
    assert fit.duality_gap > 1e-8 * fit.objective


def test_logistic_converged_comes_from_the_gradient_norm():
    data = synthetic(50, seed=25, d=5)
    fit = bc.fit_logistic(data, 1.0)
    grad = bc.log_likelihood_gradient(fit.theta, data) - fit.theta / np.linalg.norm(fit.theta)
    assert fit.gradient_norm == pytest.approx(np.linalg.norm(grad), rel=1e-6, abs=1e-12)
    scale = max(1.0, abs(bc.log_likelihood(np.zeros(5), data)))
    assert fit.converged == (fit.gradient_norm <= 1e-7 * scale)  # the definition (tol=1e-7)
    # L-BFGS-B stops once a step gains less than ftol |L| (~7e-14 here), at a gradient norm
    # of ~sqrt(2 lambda_max ftol |L|) ~ 2e-8 scale; where exactly depends on rounding (8e-7
    # here, 3e-7 with other BLAS/SIMD kernels), only ~10x below the default tolerance. So
    # assert convergence only well clear of that floor (1e-4 scale: > 1000x).
    assert fit.gradient_norm <= 1e-4 * scale
    assert bc.fit_logistic(data, 1.0, tol=1e-4).converged
    assert set(fit.history) == {"objective", "gradient_norm", "seconds"}
    assert np.all(np.diff(fit.history["objective"]) >= -1e-9)  # L-BFGS ascends
    with pytest.warns(RuntimeWarning, match="not converged"):
        short = bc.fit_logistic(data, 1.0, max_iter=1)
    assert not short.converged
    with pytest.raises(ValueError, match=r"^tol"):
        bc.fit_logistic(data, 1.0, tol=float("inf"))


def test_old_keyword_names_still_work_with_a_warning():
    data = synthetic(40, seed=26, d=4)
    with pytest.warns(DeprecationWarning, match="gtol"):
        old = bc.fit_logistic(data, 1.0, gtol=1e-7)
    np.testing.assert_allclose(old, bc.fit_logistic(data, 1.0, tol=1e-7))
    with pytest.warns(DeprecationWarning) as caught:
        bc.fit_max_margin(data, 0.1, method="dual_cd", max_epochs=100_000, seed=0)
    messages = " ".join(str(w.message) for w in caught)
    assert "max_epochs" in messages and "seed=" in messages
