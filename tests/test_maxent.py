"""Tests for lecture_lib.irl.maxent (Ziebart et al. 2008, 2010)."""

from __future__ import annotations

import functools
import itertools
import warnings

import numpy as np
import pytest
from references import dense_feature_expectations
from scipy.optimize import linprog
from scipy.special import logsumexp

from lecture_lib.envs.random_mdp import random_mdp
from lecture_lib.irl.maxent import (
    MaxEntResult,
    demonstration_log_likelihood,
    maxent_irl,
    maxent_log_likelihood,
    noncausal_soft_value_iteration,
    path_distribution,
    soft_feature_expectations,
    soft_value_iteration,
    soft_value_iteration_linear,
    state_marginals,
)
from lecture_lib.irl.result import IRLResult
from lecture_lib.mdp import (
    TabularMDP,
    Trajectories,
    empirical_feature_expectations,
    sample_trajectories,
    value_iteration,
)


def chain(n=4, gamma=0.5, initial=None):
    """Deterministic chain: action 0 stays, action 1 moves right (the last state stays)."""
    P = np.zeros((2, n, n))
    for s in range(n):
        P[0, s, s] = 1.0
        P[1, s, min(s + 1, n - 1)] = 1.0
    if initial is None:
        initial = np.eye(n)[0]
    return TabularMDP(P, gamma, initial)


@pytest.fixture(scope="module")
def problem():
    rng = np.random.default_rng(0)
    S, A, k = 20, 3, 4
    mdp = random_mdp(S, A, 0.9, rng)
    phi = rng.random((S, k))
    expert = rng.dirichlet(np.ones(A), size=S)
    return mdp, phi, expert, rng


# ---------------------------------------------------------------- soft VI


def test_soft_value_iteration_solves_soft_bellman_equation(problem):
    mdp, _, _, rng = problem
    r = rng.normal(size=mdp.n_states)
    V, _, pi = soft_value_iteration(mdp, r)
    P = mdp.dense_transitions()
    Q_dense = r[:, None] + mdp.gamma * np.einsum("ast,t->sa", P, V)
    np.testing.assert_allclose(V, logsumexp(Q_dense, axis=1), atol=1e-9)
    np.testing.assert_allclose(pi, np.exp(Q_dense - V[:, None]), atol=1e-9)


@pytest.mark.parametrize("horizon", [None, 1, 7])
def test_log_space_and_linear_space_agree(problem, horizon):
    mdp, _, _, rng = problem
    r = rng.normal(size=mdp.n_states)
    V, Q, pi = soft_value_iteration(mdp, r, horizon)
    V_lin, Q_lin, pi_lin = soft_value_iteration_linear(mdp, r, horizon)
    np.testing.assert_allclose(V, V_lin, atol=1e-9)
    np.testing.assert_allclose(Q, Q_lin, atol=1e-9)
    np.testing.assert_allclose(pi, pi_lin, atol=1e-10)


def test_newton_and_plain_sweeps_agree(problem):
    mdp, _, _, rng = problem
    r = rng.normal(size=mdp.n_states)
    V_auto, _, _ = soft_value_iteration(mdp, r, tol=1e-11)
    V_vi, _, _ = soft_value_iteration(mdp, r, method="vi", tol=1e-11)
    np.testing.assert_allclose(V_auto, V_vi, atol=2e-11)


def test_rewards_of_magnitude_1e3_do_not_overflow(problem):
    mdp, phi, _, rng = problem
    r = 1e3 * rng.normal(size=mdp.n_states)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        V, _, pi = soft_value_iteration(mdp, r)
        V_shift, _, pi_shift = soft_value_iteration(mdp, r + 500.0)
        Vh, _, pih = soft_value_iteration(mdp, r, 10)
        L, grad = maxent_log_likelihood(mdp, 1e3 * phi, np.ones(4), np.zeros(4))
    assert np.all(np.isfinite(V)) and np.all(np.isfinite(Vh)) and np.isfinite(L)
    assert np.all(np.isfinite(grad))
    np.testing.assert_allclose(pi.sum(axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(pih.sum(axis=2), 1.0, atol=1e-12)
    # a constant shift c moves V by c / (1 - gamma) and leaves the policy unchanged; with
    # |V| ~ 7e3 soft VI certifies V only to ~1e3 ulps of |V| times gamma / (1 - gamma),
    # ~1.4e-8 (realised: 1.2e-9), so the difference 5000 is compared at 5e-5
    np.testing.assert_allclose(V_shift - V, 500.0 / (1 - mdp.gamma), rtol=1e-8)
    np.testing.assert_allclose(pi_shift, pi, atol=1e-9)
    with pytest.raises(OverflowError):
        soft_value_iteration_linear(mdp, r)


# ------------------------------------------------------- marginals by hand


def test_chain_marginals_by_hand_zero_reward():
    mdp = chain()
    _, _, pi = soft_value_iteration(mdp, np.zeros(4), 3)
    D = state_marginals(mdp, pi)
    # uniform choice between "stay" and "right": binomial spreading
    expected = np.array(
        [[1, 0, 0, 0], [1 / 2, 1 / 2, 0, 0], [1 / 4, 1 / 2, 1 / 4, 0], [1 / 8, 3 / 8, 3 / 8, 1 / 8]]
    )
    np.testing.assert_allclose(D, expected, atol=1e-15)


def test_chain_marginals_by_hand_one_step():
    # r(s) = 2 ln(s + 1), gamma = 1/2: Q_0(s, a) = r(s) + r(s') / 2, so
    # pi_0(right | s) = (s + 2) / (2 s + 3) for s < 3 (state 3 stays either way)
    mdp = chain(initial=np.full(4, 0.25))
    r = 2.0 * np.log(np.arange(1, 5))
    _, _, pi = soft_value_iteration(mdp, r, 1)
    np.testing.assert_allclose(pi[0, :3, 1], [2 / 3, 3 / 5, 4 / 7])
    D = state_marginals(mdp, pi)
    np.testing.assert_allclose(D[1], [1 / 12, 4 / 15, 9 / 35, 11 / 28], atol=1e-15)


def test_path_form_matches_soft_value_iteration_on_deterministic_graph():
    rng = np.random.default_rng(3)
    mdp = chain(5, gamma=0.5, initial=rng.dirichlet(np.ones(5)))
    r = rng.normal(size=5)
    H = 4
    paths = path_distribution(mdp, r, H, gamma=1.0)
    assert paths.probabilities.sum() == pytest.approx(1.0)
    _, _, pi = soft_value_iteration(mdp, r, H, gamma=1.0)
    product = mdp.initial[paths.states[:, 0]] * np.prod(
        pi[np.arange(H)[None, :], paths.states[:, :H], paths.actions], axis=1
    )
    np.testing.assert_allclose(product, paths.probabilities, atol=1e-12)
    D = state_marginals(mdp, pi)
    for t in range(H + 1):
        from_paths = np.bincount(paths.states[:, t], paths.probabilities, minlength=5)
        np.testing.assert_allclose(D[t], from_paths, atol=1e-12)


def test_path_distribution_rejects_stochastic_dynamics(problem):
    mdp, _, _, _ = problem
    with pytest.raises(ValueError, match="deterministic"):
        path_distribution(mdp, np.zeros(mdp.n_states), 2)


# ---------------------------------------------------------------- gradient


@pytest.mark.parametrize("horizon", [None, 6])
def test_gradient_matches_finite_differences(problem, horizon):
    mdp, phi, expert, rng = problem
    mu_e = dense_feature_expectations(mdp, expert, phi, mdp.initial)
    w = rng.normal(size=phi.shape[1])
    _, grad = maxent_log_likelihood(mdp, phi, w, mu_e, horizon, l2=0.1)
    h = 1e-5
    fd = np.array(
        [
            (
                maxent_log_likelihood(mdp, phi, w + h * e, mu_e, horizon, l2=0.1)[0]
                - maxent_log_likelihood(mdp, phi, w - h * e, mu_e, horizon, l2=0.1)[0]
            )
            / (2 * h)
            for e in np.eye(phi.shape[1])
        ]
    )
    np.testing.assert_allclose(grad, fd, atol=1e-6 * max(1.0, np.abs(fd).max()))


def test_log_likelihood_is_demonstration_log_likelihood_for_deterministic_dynamics():
    rng = np.random.default_rng(5)
    mdp = chain(6, gamma=0.8, initial=rng.dirichlet(np.ones(6)))
    phi = rng.random((6, 3))
    H = 5
    expert = rng.dirichlet(np.ones(2), size=6)
    demos = sample_trajectories(mdp, expert, 40, H, rng)
    p0 = np.bincount(demos.states[:, 0], minlength=6) / 40
    mu_e = ((0.8 ** np.arange(H + 1)) @ phi[demos.states]).mean(axis=0)

    def literal(w):
        _, _, pi = soft_value_iteration(mdp, phi @ w, H)
        return demonstration_log_likelihood(pi, demos, 0.8)

    w = rng.normal(size=3)
    L, grad = maxent_log_likelihood(mdp, phi, w, mu_e, H, initial=p0)
    # L = w @ mu_E - p0 @ V_0 (terms ~6, L ~ -1.3) against a sum of 200 log-probabilities:
    # both carry ~1e-15 relative rounding
    assert L == pytest.approx(literal(w), rel=1e-10)
    h = 1e-5
    fd = [(literal(w + h * e) - literal(w - h * e)) / (2 * h) for e in np.eye(3)]
    np.testing.assert_allclose(grad, fd, atol=1e-7)


# ------------------------------------------------------- non-causal pass


def test_noncausal_pass_normalises_the_stochastic_path_distribution():
    # Ziebart et al. (2008): Z(s_0) = sum over action and outcome sequences of
    # prod_t P(s_{t+1} | s_t, a_t) exp(sum_t r(s_t)), enumerated here
    rng = np.random.default_rng(11)
    mdp = random_mdp(4, 2, 0.9, rng)
    P = mdp.dense_transitions()
    r = rng.normal(size=4)
    H = 3
    V, _, pi = noncausal_soft_value_iteration(mdp, r, H)
    for s0 in range(4):
        total = 0.0
        for actions in itertools.product(range(2), repeat=H):
            for nexts in itertools.product(range(4), repeat=H):
                states = (s0, *nexts)
                weight = np.prod([P[actions[t], states[t], states[t + 1]] for t in range(H)])
                total += weight * np.exp(sum(r[s] for s in states))
        assert V[0, s0] == pytest.approx(np.log(total), rel=1e-12)
    np.testing.assert_allclose(pi.sum(axis=2), 1.0)


def test_noncausal_and_causal_agree_only_for_deterministic_dynamics(problem):
    mdp, _, _, rng = problem
    r = rng.normal(size=mdp.n_states)
    V_c, _, pi_c = soft_value_iteration(mdp, r, 5, gamma=1.0)
    V_n, _, pi_n = noncausal_soft_value_iteration(mdp, r, 5)
    # Jensen: log E[exp V] >= E[V], strictly on a noisy MDP
    assert np.all(V_n >= V_c - 1e-12) and np.max(V_n - V_c) > 1e-3
    assert np.max(np.abs(pi_n - pi_c)) > 1e-3
    det = chain(5, gamma=0.5)
    r5 = rng.normal(size=5)
    V_c, _, pi_c = soft_value_iteration(det, r5, 4, gamma=1.0)
    V_n, _, pi_n = noncausal_soft_value_iteration(det, r5, 4)
    np.testing.assert_allclose(V_n, V_c, atol=1e-12)
    np.testing.assert_allclose(pi_n, pi_c, atol=1e-12)


# ----------------------------------------------------------------- learner


def test_optimum_matches_expert_feature_expectations(problem):
    mdp, phi, expert, _ = problem
    mu_e = dense_feature_expectations(mdp, expert, phi, mdp.initial)
    result = maxent_irl(mdp, phi, mu_e)
    assert isinstance(result, MaxEntResult) and isinstance(result, IRLResult)
    assert result.converged
    mu_learned = dense_feature_expectations(mdp, result.policy, phi, mdp.initial)
    assert np.max(np.abs(mu_learned - mu_e)) <= 1e-5
    np.testing.assert_allclose(result.policy.sum(axis=1), 1.0)
    assert result.history["feature_gap"][-1] <= 1e-6
    assert len(result.history["feature_gap"]) == result.n_iter + 1  # start point + iterations
    assert np.all(np.diff(result.history["log_likelihood"]) >= -1e-9)


def test_converged_comes_from_the_gradient(problem):
    mdp, phi, expert, _ = problem
    mu_e = dense_feature_expectations(mdp, expert, phi, mdp.initial)
    capped = maxent_irl(mdp, phi, mu_e, max_iter=1)
    assert not capped.converged
    assert np.max(np.abs(capped.mu - capped.expert_mu)) > 1e-6
    loose = maxent_irl(mdp, phi, mu_e, max_iter=1, tol=1e3)
    assert loose.converged  # the gradient is below this (absurd) tolerance


def test_optimum_with_finite_horizon_trajectories_matches_demos():
    rng = np.random.default_rng(2)
    mdp = random_mdp(12, 3, 0.9, rng)
    phi = rng.random((12, 3))
    demos = sample_trajectories(mdp, rng.dirichlet(np.ones(3), size=12), 200, 8, rng)
    result = maxent_irl(mdp, phi, demos, horizon=8, start="demonstrations")
    assert result.converged
    # same discounting and start states on both sides, computed independently
    mu_e = ((0.9 ** np.arange(9)) @ phi[demos.states]).mean(axis=0)
    # the same 200 x 9 positive terms summed in another order: ~1e-15 relative apart
    np.testing.assert_allclose(result.expert_mu, mu_e, rtol=1e-10)
    p0 = np.bincount(demos.states[:, 0], minlength=12) / 200
    np.testing.assert_allclose(result.initial, p0)
    P = mdp.dense_transitions()
    D, mu = p0.copy(), np.zeros(3)
    for t in range(9):
        mu += 0.9**t * D @ phi
        if t < 8:
            D = np.einsum("s,sa,ast->t", D, result.time_policy[t], P)
    assert np.max(np.abs(mu - mu_e)) <= 1e-5
    np.testing.assert_allclose(
        soft_feature_expectations(mdp, result.time_policy, phi, p0), mu, atol=1e-12
    )


def test_l2_shrinks_weights(problem):
    mdp, phi, expert, _ = problem
    mu_e = dense_feature_expectations(mdp, expert, phi, mdp.initial)
    free = maxent_irl(mdp, phi, mu_e)
    shrunk = maxent_irl(mdp, phi, mu_e, l2=10.0)
    assert shrunk.converged
    assert np.linalg.norm(shrunk.w) < np.linalg.norm(free.w)
    # at the ridge optimum mu_E - mu_w = l2 w; converged means max|mu_E - mu_w - l2 w| <= tol
    # = 1e-6 (the gradient), so 2e-6 holds wherever L-BFGS stops, up to rounding
    np.testing.assert_allclose(shrunk.expert_mu - shrunk.mu, 10.0 * shrunk.w, atol=2e-6)


def test_earlier_keywords_still_work(problem):
    mdp, phi, expert, rng = problem
    mu_e = dense_feature_expectations(mdp, expert, phi, mdp.initial)
    with pytest.warns(DeprecationWarning, match="expert_mu="):
        old = maxent_irl(mdp, phi, expert_mu=mu_e)
    np.testing.assert_allclose(old.w, maxent_irl(mdp, phi, mu_e).w)
    demos = sample_trajectories(mdp, expert, 20, 5, rng)
    with pytest.warns(DeprecationWarning, match="trajectories="):
        old = maxent_irl(mdp, phi, trajectories=demos, horizon=5, l2=0.1)
    # the earlier keyword keeps its start rule, the demonstrations' start states
    today = maxent_irl(mdp, phi, demos, horizon=5, l2=0.1, start="demonstrations")
    assert old.converged
    np.testing.assert_allclose(old.w, today.w)


# ----------------------------------- irl-maxent's own 5x5 example (issue 15)


def icy_gridworld(size=5, p_slip=0.2, goal=24):
    """irl-maxent's ``IcyGridWorld(5, p_slip=0.2)`` as ``(A, S, S)``, from its definition.

    State ``s = y * size + x``; actions move (+x, -x, +y, -y); a slip (prob.
    ``p_slip``) sends the agent towards one of the 4 neighbours at random, a
    wall bounces it back; the goal is made absorbing.
    """
    S, A = size * size, 4
    moves = [(1, 0), (-1, 0), (0, 1), (0, -1)]
    P = np.zeros((A, S, S))
    for s in range(S):
        x, y = s % size, s // size
        for a, move in enumerate(moves):
            for dx, dy in moves:
                p = p_slip / A + (1 - p_slip) * ((dx, dy) == move)
                nx, ny = min(max(x + dx, 0), size - 1), min(max(y + dy, 0), size - 1)
                P[a, s, ny * size + nx] += p
    P[:, goal, :] = 0.0
    P[:, goal, goal] = 1.0
    return P


@functools.cache
def irl_maxent_example(seed):
    """200 trajectories from state 0 to the goal (gamma = 0.7), padded with the goal."""
    P = icy_gridworld()
    S, goal, gamma = 25, 24, 0.7
    mdp = TabularMDP(P, gamma, np.eye(S)[0])
    reward = np.zeros(S)
    reward[goal], reward[8] = 1.0, 0.65
    V, _, _ = value_iteration(mdp, reward)
    # the example's expert: pi(a|s) proportional to exp(V(intended next state))^5
    intended = np.argmax(P, axis=2).T  # (S, A): the most likely next state
    q = np.exp(5.0 * V[intended])
    expert = q / q.sum(axis=1, keepdims=True)
    rng = np.random.default_rng(seed)
    paths = []
    for _ in range(200):
        states, actions = [0], []
        while states[-1] != goal:
            actions.append(int(rng.choice(4, p=expert[states[-1]])))
            states.append(int(rng.choice(S, p=P[actions[-1], states[-1]])))
        paths.append((states, actions))
    T = max(len(a) for _, a in paths)
    demos = Trajectories(
        states=np.array([s + [goal] * (T + 1 - len(s)) for s, _ in paths]),
        actions=np.array([a + [0] * (T - len(a)) for _, a in paths]),
    )
    return mdp, demos


def _matchable(mdp, mu_e):
    """Is ``mu_E`` the discounted state occupancy of some policy? (LP feasibility)."""
    S, A, gamma = mdp.n_states, mdp.n_actions, mdp.gamma
    P = mdp.dense_transitions()
    flow = np.hstack([np.eye(S) - gamma * P[a].T for a in range(A)])  # x a-major
    visits = np.hstack([np.eye(S)] * A)
    res = linprog(
        np.zeros(S * A),
        A_eq=np.vstack([flow, visits]),
        b_eq=np.concatenate([mdp.initial, mu_e]),
        bounds=[(0, None)] * (S * A),
        method="highs",
    )
    return res.status == 0


def _exact_mu(demos, gamma=0.7):
    """Discounted one-hot visits of the padded trajectories, continued for ever at the goal."""
    T = demos.horizon
    mu = (gamma ** np.arange(T + 1)) @ np.eye(25)[demos.states].mean(axis=0)
    return mu + gamma ** (T + 1) / (1 - gamma) * np.eye(25)[24]


# a seed whose sampled occupancy some policy has (as in irl-maxent's own run), and one not
MATCHABLE, UNMATCHABLE = 1, 0


def test_example_seeds_are_what_the_tests_assume():
    for seed, expected in ((MATCHABLE, True), (UNMATCHABLE, False)):
        mdp, demos = irl_maxent_example(seed)
        lengths = (demos.states[:, :-1] != 24).sum(axis=1)
        assert lengths.min() < 12 and lengths.max() > 30  # short and long ones
        assert _matchable(mdp, _exact_mu(demos)) == expected


def test_irl_maxent_example_converges_once_the_tail_is_exact():
    mdp, demos = irl_maxent_example(MATCHABLE)
    features = np.eye(25)
    truncated = empirical_feature_expectations(demos, features, 0.7)
    # the truncated mu_E misses gamma^(T+1) / (1 - gamma) of mass: L is unbounded
    T = demos.horizon
    # a difference of two numbers near 1 / 0.3 = 3.3: it carries a few ulps of 3.3 (~1e-15),
    # compared at 1e-11 (3e-5 of the missing mass, 3.6e-7 here)
    assert 1 / 0.3 - truncated.sum() == pytest.approx(0.7 ** (T + 1) / 0.3, rel=0, abs=1e-11)
    # every trajectory ends in the absorbing goal: maxent_irl adds the tail exactly
    result = maxent_irl(mdp, features, demos)
    assert result.tail_corrected
    np.testing.assert_allclose(result.expert_mu, _exact_mu(demos), atol=1e-13)
    assert result.converged
    assert np.max(np.abs(result.mu - result.expert_mu)) <= 1e-6
    assert np.max(np.abs(result.w)) < 100  # no drift


def test_irl_maxent_example_truncation_is_refused():
    mdp, demos = irl_maxent_example(MATCHABLE)
    features = np.eye(25)
    # cut after 8 steps: most trajectories have not reached the goal yet
    cut = Trajectories(states=demos.states[:, :9], actions=demos.actions[:, :8])
    with pytest.raises(ValueError, match=r"^expert: .*horizon=8"):
        maxent_irl(mdp, features, cut)
    assert maxent_irl(mdp, features, cut, horizon=8, l2=1e-3).converged
    # the truncated mu_E as an array: along the constant direction c = 1 the gradient
    # is (c^T mu_E - 1/(1 - gamma)) / S for every w; below that tol can never be met
    truncated = empirical_feature_expectations(demos, features, 0.7)
    floor = 0.7 ** (demos.horizon + 1) / 0.3 / 25
    with pytest.raises(ValueError, match=r"^expert: mu_E is not the feature expectation"):
        maxent_irl(mdp, features, truncated, tol=floor / 2)


def test_unmatchable_demonstrations_are_reported_not_converged():
    mdp, demos = irl_maxent_example(UNMATCHABLE)
    features = np.eye(25)
    # no policy has this sampled occupancy (the LP above), so no maximiser exists
    with pytest.warns(RuntimeWarning, match="not converged"):
        result = maxent_irl(mdp, features, demos, max_iter=80)
    assert not result.converged
    assert np.max(np.abs(result.mu - result.expert_mu)) > 1e-3
    # a ridge makes the problem well posed: then it converges, to mu_E - mu_w = l2 w
    ridge = maxent_irl(mdp, features, demos, l2=1e-3)
    assert ridge.converged
    np.testing.assert_allclose(ridge.expert_mu - ridge.mu, 1e-3 * ridge.w, atol=2e-6)


def test_inlined_log_sum_exp_matches_scipy():
    from lecture_lib.irl.maxent import _logsumexp_rows

    rng = np.random.default_rng(4)
    # two implementations (shift by the maximum, exp, sum, log) with their own exp kernels
    # and summation orders: a few ulps apart (measured: up to 2e-16 relative)
    for scale in (1.0, 1e3, 1e300):
        Q = scale * rng.normal(size=(50, 4))
        np.testing.assert_allclose(_logsumexp_rows(Q), logsumexp(Q, axis=1), rtol=1e-12)
    Q = np.array([[0.0, -np.inf, 1.0], [-1e308, -1e308, -1e308]])
    np.testing.assert_allclose(_logsumexp_rows(Q), logsumexp(Q, axis=1), rtol=1e-12)
