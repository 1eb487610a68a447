"""Specification of lecture_lib.irl.policy_matching: gradient IRL over Boltzmann policies.

Gradients are checked against central finite differences of the objectives,
which are recomputed here from an independent dense Q* (brute force over all
deterministic policies), at points where the greedy policy is unique (there
Q* is linear in w, so the hard-max gradient is exact).
"""

from __future__ import annotations

import numpy as np
import pytest
from references import brute_force_q, central_difference, dense_feature_expectations

from lecture_lib.envs.gridworld import gridworld, macrocell_features
from lecture_lib.envs.random_mdp import random_mdp
from lecture_lib.irl.likelihood import boltzmann_policy, demo_log_likelihood
from lecture_lib.irl.policy_matching import (
    max_likelihood_irl,
    natural_gradient_metric,
    neg_log_likelihood_and_gradient,
    policy_matching,
    policy_matching_loss,
)
from lecture_lib.mdp import sample_trajectories, value_iteration


def dense_matching_loss(mdp, phi, w, alpha, pairs) -> float:
    """J(w) = sum_s mu_E(s) sum_a (pi_w(a|s) - pihat_E(a|s))^2, written out directly."""
    z = alpha * brute_force_q(mdp, phi @ w)
    pi = np.exp(z - z.max(axis=1, keepdims=True))
    pi /= pi.sum(axis=1, keepdims=True)
    total = 0.0
    for s in np.unique(pairs[:, 0]):
        actions = pairs[pairs[:, 0] == s, 1]
        pi_hat = np.bincount(actions, minlength=mdp.n_actions) / actions.size
        total += actions.size / len(pairs) * np.sum((pi[s] - pi_hat) ** 2)
    return total


@pytest.fixture
def problem():
    rng = np.random.default_rng(8)
    mdp = random_mdp(4, 3, 0.85, rng)
    phi = rng.normal(size=(4, 3))
    pairs = np.array([[0, 1], [1, 2], [2, 0], [3, 1], [0, 0], [2, 2], [0, 1]])
    return mdp, phi, pairs, rng


def _unique_greedy_point(mdp, phi, rng, margin=1e-3):
    for _ in range(100):
        w = rng.normal(size=phi.shape[1])
        top2 = np.sort(brute_force_q(mdp, phi @ w), axis=1)[:, -2:]
        if np.min(top2[:, 1] - top2[:, 0]) > margin:
            return w
    raise AssertionError("no point with a unique greedy policy found")


def _central_differences(f, w, h=1e-5):
    # h = 1e-5 stays on the piece of Q* (at the points drawn the greedy action leads by
    # >= 1.8e-2 and a step moves a Q-gap by <= 2 h max|dQ/dw|_1 < 3e-4) and balances
    # truncation (~h^2) against rounding (~eps |J| / h): with h = 1e-6 rounding left the
    # checks only ~160x inside their tolerance, here ~1500x
    return np.array([(f(w + h * e) - f(w - h * e)) / (2 * h) for e in np.eye(w.size)])


def test_policy_matching_gradient_matches_finite_differences(problem):
    mdp, phi, pairs, rng = problem
    alpha = 1.7
    for _ in range(3):
        w = _unique_greedy_point(mdp, phi, rng)
        loss, grad = policy_matching_loss(mdp, phi, w, alpha, pairs)
        assert loss == pytest.approx(dense_matching_loss(mdp, phi, w, alpha, pairs), abs=1e-10)
        fd = _central_differences(lambda v: dense_matching_loss(mdp, phi, v, alpha, pairs), w)
        np.testing.assert_allclose(grad, fd, rtol=1e-5, atol=1e-8)


def test_neg_log_likelihood_gradient_matches_finite_differences(problem):
    mdp, phi, pairs, rng = problem
    alpha = 0.9
    for _ in range(3):
        w = _unique_greedy_point(mdp, phi, rng)
        loss, grad = neg_log_likelihood_and_gradient(mdp, phi, w, alpha, pairs)

        def f(v):
            z = alpha * brute_force_q(mdp, phi @ v)
            log_pi = z - np.log(np.exp(z).sum(axis=1, keepdims=True))
            return -log_pi[pairs[:, 0], pairs[:, 1]].mean()

        assert loss == pytest.approx(f(w), abs=1e-10)
        np.testing.assert_allclose(grad, _central_differences(f, w), rtol=1e-5, atol=1e-8)


@pytest.fixture(scope="module")
def gridworld_demos():
    grid = gridworld(6, noise=0.3, gamma=0.9)
    phi = macrocell_features(grid, 3)  # 4 quadrant indicators
    w_true = np.array([0.0, 1.0, 0.0, 0.0])
    alpha = 10.0
    expert = boltzmann_policy(grid.mdp, phi @ w_true, alpha)
    demos = sample_trajectories(grid.mdp, expert, 60, 25, np.random.default_rng(0))
    return grid, phi, w_true, alpha, demos


def test_policy_matching_decreases_the_loss_below_that_of_the_true_reward(gridworld_demos):
    grid, phi, w_true, alpha, demos = gridworld_demos
    res = policy_matching(grid.mdp, phi, demos, alpha=alpha, method="gd")
    assert res.converged
    assert np.all(np.diff(res.loss) <= 0)  # Armijo: every accepted step decreases J
    true_loss, _ = policy_matching_loss(grid.mdp, phi, w_true, alpha, demos)
    assert res.loss[-1] <= true_loss + 1e-4
    # the recovered reward ranks the quadrants like the true one (up to a constant)
    assert np.argmax(res.w) == 1


def test_max_likelihood_beats_the_true_reward_on_its_own_data(gridworld_demos):
    grid, phi, w_true, alpha, demos = gridworld_demos
    for method in ("natural", "gd", "lbfgs"):
        res = max_likelihood_irl(grid.mdp, phi, demos, alpha=alpha, method=method)
        # L-BFGS-B, a smooth method, may stall on a kink of Q*: then it says so
        assert res.converged if method != "lbfgs" else res.converged == (res.stationarity <= 1e-6)
        learned = demo_log_likelihood(grid.mdp, res.reward, alpha, demos)
        assert learned >= demo_log_likelihood(grid.mdp, phi @ w_true, alpha, demos) - 1e-6
        assert np.argmax(res.w) == 1
        np.testing.assert_allclose(res.policy.sum(axis=1), 1.0)


def test_l2_penalty_shrinks_the_weights(gridworld_demos):
    grid, phi, _, alpha, demos = gridworld_demos
    free = max_likelihood_irl(grid.mdp, phi, demos, alpha=alpha)
    shrunk = max_likelihood_irl(grid.mdp, phi, demos, alpha=alpha, l2=1.0)
    assert np.linalg.norm(shrunk.w) < np.linalg.norm(free.w)


def dense_boltzmann(mdp, phi, w, alpha):
    """pi_w (S, A) from a brute-force Q*."""
    z = alpha * brute_force_q(mdp, phi @ w)
    pi = np.exp(z - z.max(axis=1, keepdims=True))
    return pi / pi.sum(axis=1, keepdims=True)


def test_policy_matching_metric_is_the_pull_back_of_the_policy_distance(problem):
    mdp, phi, pairs, rng = problem
    alpha = 1.4
    w = _unique_greedy_point(mdp, phi, rng)
    # d pi / dw by central differences of the brute-force Boltzmann policy
    jac = central_difference(lambda v: dense_boltzmann(mdp, phi, v, alpha), w)  # (S, A, k)
    mu = np.bincount(pairs[:, 0], minlength=4) / len(pairs)
    expected = 2 * np.einsum("s,sak,saj->kj", mu, jac, jac)
    got = natural_gradient_metric(mdp, phi, w, alpha, pairs)
    np.testing.assert_allclose(got, expected, rtol=1e-5, atol=1e-9)


def test_fisher_metric_is_the_hessian_of_the_likelihood_on_a_piece(problem):
    mdp, phi, pairs, rng = problem
    alpha = 0.8
    w = _unique_greedy_point(mdp, phi, rng)
    hessian = central_difference(
        lambda v: neg_log_likelihood_and_gradient(mdp, phi, v, alpha, pairs)[1], w, h=1e-5
    )
    got = natural_gradient_metric(mdp, phi, w, alpha, pairs, loss="likelihood")
    np.testing.assert_allclose(got, hessian, rtol=1e-4, atol=1e-7)


@pytest.mark.parametrize("fit", [policy_matching, max_likelihood_irl])
def test_natural_gradient_is_invariant_to_a_linear_reparameterisation(problem, fit):
    # R = phi w = (phi T)(T^-1 w): the natural gradient takes the same steps in
    # policy space whatever the (invertible) parameterisation; plain gradient does not
    mdp, phi, pairs, rng = problem
    T = rng.normal(size=(3, 3)) + 3 * np.eye(3)
    kwargs = dict(alpha=1.2, max_iter=4, tol=1e-12)
    a = fit(mdp, phi, pairs, method="natural", **kwargs)
    b = fit(mdp, phi @ T, pairs, method="natural", **kwargs)
    np.testing.assert_allclose(b.reward, a.reward, atol=1e-8)
    np.testing.assert_allclose(b.history["loss"], a.history["loss"], atol=1e-10)
    a = fit(mdp, phi, pairs, method="gd", **kwargs)
    b = fit(mdp, phi @ T, pairs, method="gd", **kwargs)
    assert np.abs(b.reward - a.reward).max() > 1e-3


def test_natural_gradient_needs_fewer_iterations_for_the_same_optimum(gridworld_demos):
    grid, phi, _, alpha, demos = gridworld_demos
    runs = {
        m: policy_matching(grid.mdp, phi, demos, alpha=alpha, method=m, l2=0.01, max_iter=2000)
        for m in ("natural", "gd", "lbfgs")
    }
    assert all(r.converged for r in runs.values())
    losses = [r.loss[-1] for r in runs.values()]
    assert max(losses) - min(losses) < 1e-8
    assert runs["natural"].n_iter < runs["gd"].n_iter


def test_an_optimum_on_a_kink_of_q_star_is_certified_by_a_subgradient():
    # the chapter's 5x5 example: with l2 = 0.01 the likelihood's optimum lies on a
    # kink (two actions tie in one state), where no gradient vanishes
    grid = gridworld(5, noise=0.3, gamma=0.9)
    reward = np.zeros(25)
    reward[[grid.state(0, 4), grid.state(4, 0), grid.state(2, 2), grid.state(1, 2)]] = (
        1.0, 0.5, -1.0, -0.5,
    )  # fmt: skip
    expert = boltzmann_policy(grid.mdp, reward, 5.0)
    demos = sample_trajectories(grid.mdp, expert, 10, 20, np.random.default_rng(5))
    phi = np.eye(25)
    res = max_likelihood_irl(grid.mdp, phi, demos, alpha=5.0, l2=0.01)
    assert res.converged and res.stationarity <= 1e-6
    assert res.grad_norm[-1] > 1e-5  # the gradient of either piece is not small
    Q = value_iteration(grid.mdp, res.reward)[1]
    top = np.sort(Q, axis=1)
    assert np.min(top[:, -1] - top[:, -2] + (top[:, -1] - top[:, -2] == 0)) < 1e-8  # a tie
    # a local minimum: no random nearby point is lower
    rng = np.random.default_rng(0)

    def penalised(w):
        return neg_log_likelihood_and_gradient(grid.mdp, phi, w, 5.0, demos)[0] + 0.005 * w @ w

    best = penalised(res.w)
    for _ in range(20):
        d = rng.normal(size=25)
        assert penalised(res.w + 1e-4 * d / np.linalg.norm(d)) >= best - 1e-12
    # L-BFGS-B stops here with scipy's "success" while its gradient is not small:
    # converged comes from the subgradient, not from the optimiser's message
    lbfgs = max_likelihood_irl(grid.mdp, phi, demos, alpha=5.0, l2=0.01, method="lbfgs")
    assert lbfgs.converged == (lbfgs.stationarity <= 1e-6)


def test_start_point_is_not_called_converged():
    mdp = random_mdp(4, 3, 0.85, np.random.default_rng(8))
    phi = np.eye(4)
    pairs = np.array([[0, 1], [1, 2], [2, 0]])
    w0 = _unique_greedy_point(mdp, phi, np.random.default_rng(1))  # not on a kink
    for fit in (policy_matching, max_likelihood_irl):
        res = fit(mdp, phi, pairs, alpha=1.0, max_iter=0, w0=w0)
        assert res.n_iter == 0 and not res.converged
        assert res.stationarity == pytest.approx(res.grad_norm[0]) and res.grad_norm[0] > 1e-6


def test_result_follows_the_learner_convention(gridworld_demos):
    grid, phi, _, alpha, demos = gridworld_demos
    res = policy_matching(grid.mdp, phi, demos, alpha=alpha, max_iter=5)
    assert {"loss", "gradient_norm", "w_norm", "seconds"} <= set(res.history)
    assert res.n_iter == res.history["loss"].size - 1 == res.n_iterations
    np.testing.assert_array_equal(res.loss, res.history["loss"])
    np.testing.assert_allclose(res.history["w_norm"][-1], np.linalg.norm(res.w))
    np.testing.assert_allclose(res.reward, phi @ res.w)
    np.testing.assert_allclose(res.mu, dense_feature_expectations(grid.mdp, res.policy, phi))
    # the expert's discounted feature counts, summed directly
    expected = np.zeros(phi.shape[1])
    for row in demos.states:
        expected += sum(0.9**t * phi[s] for t, s in enumerate(row)) / demos.n_trajectories
    np.testing.assert_allclose(res.expert_mu, expected)
    pairs = np.stack([demos.states[:, :-1].ravel(), demos.actions.ravel()], axis=1)
    assert policy_matching(grid.mdp, phi, pairs, alpha=alpha, max_iter=1).expert_mu is None


def test_earlier_calling_convention_still_works(problem):
    mdp, phi, pairs, _ = problem
    new = policy_matching(mdp, phi, pairs, alpha=1.0, method="gd", max_iter=5)
    with pytest.warns(DeprecationWarning, match="by position"):
        old = policy_matching(mdp, phi, pairs, 1.0, method="gd", max_iter=5)
    np.testing.assert_array_equal(old.w, new.w)
    with pytest.warns(DeprecationWarning, match="demonstrations="):
        named = max_likelihood_irl(mdp=mdp, features=phi, demonstrations=pairs, alpha=1.0)
    np.testing.assert_array_equal(named.w, max_likelihood_irl(mdp, phi, pairs, alpha=1.0).w)
