"""Tests for lecture_lib.irl.mwal (Syed & Schapire 2008; Syed, Bowling & Schapire 2008)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from references import brute_force_q, dense_state_action_occupancy, dense_state_occupancy
from scipy.optimize import linprog

from lecture_lib.envs.random_mdp import random_mdp
from lecture_lib.irl.mwal import (
    LPALResult,
    MWALResult,
    lpal,
    mwal,
    mwal_bound,
    occupancy_policy,
    scale_features,
)
from lecture_lib.irl.result import IRLResult
from lecture_lib.mdp import TabularMDP, occupancy, sample_trajectories


@pytest.fixture(scope="module")
def bad_expert_problem():
    rng = np.random.default_rng(0)
    S, A, k = 6, 2, 3
    mdp = random_mdp(S, A, 0.9, rng)
    phi = rng.random((S, k))
    # a deliberately bad expert: the worst policy for the uniform-weight reward
    policies = [np.array(p) for p in itertools.product(range(A), repeat=S)]
    mus = np.array([dense_state_action_occupancy(mdp, p).sum(axis=1) @ phi for p in policies])
    expert = policies[int(np.argmin(mus.sum(axis=1)))]
    mu_e = dense_state_action_occupancy(mdp, expert).sum(axis=1) @ phi
    return mdp, phi, mu_e, mus


def game_value_brute_force(mus, mu_e):
    """v* = max over mixtures lambda of deterministic policies of min_i (lambda @ mus - mu_E)_i."""
    n, k = mus.shape
    # variables (lambda (n), B); maximise B s.t. B <= (lambda @ mus - mu_e)_i
    c = np.zeros(n + 1)
    c[-1] = -1.0
    A_ub = np.hstack([-mus.T, np.ones((k, 1))])
    A_eq = np.hstack([np.ones((1, n)), np.zeros((1, 1))])
    res = linprog(
        c, A_ub=A_ub, b_ub=-mu_e, A_eq=A_eq, b_eq=[1.0], bounds=[(0, None)] * n + [(None, None)]
    )
    return -res.fun


def test_mwal_mixture_beats_expert_for_every_simplex_weight(bad_expert_problem):
    mdp, phi, mu_e, _ = bad_expert_problem
    T = 400
    result = mwal(mdp, phi, mu_e, n_iter=T)
    assert isinstance(result, MWALResult) and isinstance(result, IRLResult)
    eps = 4 / (1 - mdp.gamma) * (np.sqrt(2 * np.log(3) / T) + np.log(3) / T)
    assert result.bound == pytest.approx(eps)
    assert mwal_bound(mdp.gamma, 3, T) == pytest.approx(eps)
    mixture_mu = np.mean(
        [dense_state_action_occupancy(mdp, p).sum(axis=1) @ phi for p in result.policies], 0
    )
    np.testing.assert_allclose(mixture_mu, result.mixture_mu, atol=1e-9)
    rng = np.random.default_rng(1)
    ws = np.vstack([np.eye(phi.shape[1]), rng.dirichlet(np.ones(phi.shape[1]), size=50)])
    advantage = ws @ (mixture_mu - mu_e)
    assert np.all(advantage >= -eps)
    # stronger, and what the chapter shows: it does *better* than the bad expert
    assert np.all(advantage > 0)


def test_mwal_duality_gap_brackets_the_game_value(bad_expert_problem):
    mdp, phi, mu_e, mus = bad_expert_problem
    v_star = game_value_brute_force(mus, mu_e)
    T = 400
    result = mwal(mdp, phi, mu_e, n_iter=T)
    assert result.game_value >= v_star - result.bound
    # lower bound <= v* <= upper bound, with the upper bound from the best responses
    assert result.game_value <= v_star + 1e-9
    assert result.upper_bound >= v_star - 1e-9
    upper = min(w @ (mu - mu_e) for w, mu in zip(result.ws, result.mus, strict=True))
    assert result.upper_bound == pytest.approx(upper)
    assert result.duality_gap == pytest.approx(result.upper_bound - result.game_value)
    assert result.converged == (result.duality_gap <= 1e-3)
    np.testing.assert_allclose(result.history["duality_gap"][-1], result.duality_gap)
    assert np.all(np.diff(result.history["upper_bound"]) <= 0)
    assert result.beta == pytest.approx(1.0 / (1.0 + np.sqrt(2.0 * np.log(3) / T)))
    # the reward player's average strategy is a point of the simplex
    np.testing.assert_allclose(result.w, result.ws.mean(axis=0))
    assert result.w.sum() == pytest.approx(1.0) and np.all(result.w >= 0)


def test_mwal_converges_at_once_when_one_policy_dominates():
    # action 1 moves to the state where every feature is 1: best for every w
    P = np.zeros((2, 3, 3))
    P[0] = np.eye(3)
    P[1, :, 2] = 1.0
    mdp = TabularMDP(P, 0.9, np.array([1.0, 0.0, 0.0]))
    phi = np.array([[0.0, 0.0], [0.5, 0.2], [1.0, 1.0]])
    result = mwal(mdp, phi, np.zeros(2), n_iter=5)
    # both bounds are 9 (mu = (9, 9)), the upper one as w @ mu: a few ulps of 9 (~5e-15)
    assert result.duality_gap == pytest.approx(0.0, abs=1e-10)
    assert result.converged
    np.testing.assert_array_equal(result.policies[:, 0], 1)


def test_every_round_plays_an_optimal_best_response(bad_expert_problem):
    # the reused best responses must be optimal for each round's w (brute force)
    mdp, phi, mu_e, _ = bad_expert_problem
    result = mwal(mdp, phi, mu_e, n_iter=200)
    assert result.n_plans < 200  # most rounds reuse the previous best response
    for t in range(0, 200, 13):
        Q = brute_force_q(mdp, phi @ result.ws[t])
        chosen = Q[np.arange(mdp.n_states), result.policies[t]]
        np.testing.assert_allclose(chosen, Q.max(axis=1), atol=1e-9)


def test_mwal_first_weights_follow_multiplicative_update(bad_expert_problem):
    mdp, phi, mu_e, _ = bad_expert_problem
    result = mwal(mdp, phi, mu_e, n_iter=10)
    np.testing.assert_allclose(result.ws[0], np.full(3, 1 / 3))
    G = ((1 - mdp.gamma) * (result.mus[0] - mu_e) + 2) / 4
    expected = result.beta**G / np.sum(result.beta**G)
    np.testing.assert_allclose(result.ws[1], expected, rtol=1e-12)


def test_mwal_stationary_policy_has_mixture_feature_expectations(bad_expert_problem):
    mdp, phi, mu_e, _ = bad_expert_problem
    result = mwal(mdp, phi, mu_e, n_iter=30)
    mu = dense_state_action_occupancy(mdp, result.policy).sum(axis=1) @ phi
    np.testing.assert_allclose(mu, result.mixture_mu, atol=1e-9)
    np.testing.assert_array_equal(result.stationary_policy, result.policy)
    np.testing.assert_allclose(result.mixture, np.full(30, 1 / 30))


def test_mwal_is_deterministic_and_the_old_signature_works(bad_expert_problem):
    mdp, phi, mu_e, _ = bad_expert_problem
    today = mwal(mdp, phi, mu_e, n_iter=20)
    np.testing.assert_array_equal(today.policies, mwal(mdp, phi, mu_e, n_iter=20).policies)
    with pytest.warns(DeprecationWarning) as caught:
        old = mwal(mdp, phi, mu_e, 20, 7)
    assert any("rng" in str(w.message) for w in caught)
    np.testing.assert_array_equal(old.policies, today.policies)
    with pytest.warns(DeprecationWarning):
        named = mwal(mdp, phi, expert_mu=mu_e, n_iter=20, rng=np.random.default_rng(1))
    np.testing.assert_array_equal(named.ws, today.ws)


def test_mwal_learner_mu_follows_the_start_rule(bad_expert_problem):
    mdp, phi, _, _ = bad_expert_problem
    demos = sample_trajectories(mdp, np.zeros(6, dtype=int), 4, 150, rng=2)
    result = mwal(mdp, phi, demos, n_iter=5, start="demonstrations")
    starts = np.bincount(demos.states[:, 0], minlength=6) / 4
    np.testing.assert_allclose(result.initial, starts)
    for policy, mu in zip(result.policies, result.mus, strict=True):
        np.testing.assert_allclose(dense_state_occupancy(mdp, policy, starts) @ phi, mu, atol=1e-9)


def test_lpal_occupancy_satisfies_bellman_flow(bad_expert_problem):
    mdp, phi, mu_e, mus = bad_expert_problem
    result = lpal(mdp, phi, mu_e)
    assert isinstance(result, LPALResult) and result.converged
    x = result.occupancy
    P = mdp.dense_transitions()  # (A, S, S)
    inflow = mdp.initial + mdp.gamma * np.einsum("as,ast->t", x.T, P)
    np.testing.assert_allclose(x.sum(axis=1), inflow, atol=1e-8)
    assert result.flow_residual <= 1e-8
    assert np.all(x >= 0)
    assert x.sum() == pytest.approx(1 / (1 - mdp.gamma), rel=1e-8)
    # the policy read off x reproduces it
    np.testing.assert_allclose(occupancy(mdp, result.policy, state_action=True), x, atol=1e-8)
    np.testing.assert_allclose(dense_state_action_occupancy(mdp, result.policy), x, atol=1e-8)
    # and the LP's value is the game value over mixtures of deterministic policies
    assert result.game_value == pytest.approx(game_value_brute_force(mus, mu_e), abs=1e-7)
    assert result.game_value > 0  # it beats the bad expert


def test_lpal_dual_is_an_equilibrium_reward(bad_expert_problem):
    mdp, phi, mu_e, mus = bad_expert_problem
    result = lpal(mdp, phi, mu_e)
    w = result.w
    assert w.sum() == pytest.approx(1.0) and np.all(w >= 0)
    v_star = game_value_brute_force(mus, mu_e)
    # against the equilibrium w no policy (of all 2^6) gains more than v*
    assert np.max((mus - mu_e) @ w) == pytest.approx(v_star, abs=1e-7)
    assert result.upper_bound == pytest.approx(v_star, abs=1e-7)
    assert result.duality_gap <= 1e-7


def test_lpal_uniform_policy_where_occupancy_is_zero():
    # state 2 is unreachable from state 0 and not a start state
    P = np.zeros((2, 3, 3))
    P[:, 0, 1] = 1.0
    P[:, 1, 0] = 1.0
    P[:, 2, 2] = 1.0
    mdp = TabularMDP(P, 0.9, np.array([1.0, 0.0, 0.0]))
    phi = np.array([[1.0], [0.0], [0.5]])
    result = lpal(mdp, phi, np.array([0.0]))
    np.testing.assert_allclose(result.policy[2], [0.5, 0.5])
    np.testing.assert_allclose(result.policy.sum(axis=1), 1.0)
    np.testing.assert_allclose(
        occupancy_policy([[0.0, 0.0], [1.0, 3.0]]), [[0.5, 0.5], [0.25, 0.75]]
    )


def test_scale_features_maps_to_unit_interval_with_signs():
    phi = np.array([[0.0, 5.0], [2.0, 1.0], [4.0, 3.0]])
    scaled = scale_features(phi, signs=[1, -1])
    np.testing.assert_allclose(scaled, [[0.0, 0.0], [0.5, 1.0], [1.0, 0.5]])
    np.testing.assert_allclose(scale_features(np.ones((3, 1))), np.zeros((3, 1)))
