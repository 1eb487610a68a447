"""Specification of lecture_lib.mdp: values, occupancy, feature expectations, sampling.

Expected values come from independent dense computations (numpy.linalg.solve,
brute-force enumeration of deterministic policies, explicit matrix powers),
never from the module's own earlier output.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from references import (
    dense_optimal_values,
    dense_policy,
    dense_policy_transitions,
    dense_value,
)

from lecture_lib.envs.random_mdp import random_mdp
from lecture_lib.mdp import (
    PROB_ATOL,
    TIE_RTOL,
    TabularMDP,
    Trajectories,
    as_stochastic_policy,
    bellman_q,
    empirical_feature_expectations,
    expected_return,
    feature_expectations,
    greedy_policy,
    occupancy,
    policy_evaluation,
    policy_transition_matrix,
    sample_trajectories,
    state_action_occupancy,
    value_iteration,
)

# dense references: tests/references.py


def random_instance(seed: int, S: int = 7, A: int = 3, gamma: float = 0.9, branching=None):
    rng = np.random.default_rng(seed)
    mdp = random_mdp(S, A, gamma, rng, branching=branching)
    return mdp, rng


def random_stochastic_policy(rng, S, A):
    return rng.dirichlet(np.ones(A), size=S)


seeds = st.integers(min_value=0, max_value=2**32 - 1)

# ------------------------------------------------------------------ the MDP


def test_dense_and_sparse_inputs_give_the_same_mdp():
    rng = np.random.default_rng(0)
    T = rng.dirichlet(np.ones(5), size=(3, 5))  # (A, S, S)
    init = np.full(5, 0.2)
    dense = TabularMDP(T, 0.8, init)
    sparse = TabularMDP([sp.csr_matrix(T[a]) for a in range(3)], 0.8, init)
    np.testing.assert_array_equal(dense.dense_transitions(), T)
    np.testing.assert_array_equal(sparse.dense_transitions(), T)
    assert (dense.n_states, dense.n_actions, dense.gamma) == (5, 3, 0.8)
    np.testing.assert_array_equal(dense.P_stack.toarray(), T.reshape(15, 5))
    np.testing.assert_array_equal(dense.transition_matrix(2).toarray(), T[2])


def test_mdp_attributes_are_read_only():
    mdp, _ = random_instance(1)
    with pytest.raises(AttributeError):
        mdp.gamma = 0.5
    with pytest.raises(ValueError):
        mdp.initial[0] = 1.0
    with pytest.raises(ValueError):
        mdp.P[0].data[0] = 1.0


def test_policy_transition_matrix_matches_dense_mixture():
    mdp, rng = random_instance(2)
    T = mdp.dense_transitions()
    pi = random_stochastic_policy(rng, mdp.n_states, mdp.n_actions)
    # entries are sums of A = 3 products in [0, 1], each side rounded by at most ~3 eps
    np.testing.assert_allclose(
        policy_transition_matrix(mdp, pi).toarray(), dense_policy_transitions(mdp, pi), atol=1e-12
    )
    det = rng.integers(0, mdp.n_actions, mdp.n_states)
    np.testing.assert_array_equal(
        policy_transition_matrix(mdp, det).toarray(), T[det, np.arange(mdp.n_states)]
    )


# ------------------------------------------------------- policy evaluation


@settings(max_examples=40, deadline=None)
@given(seed=seeds, gamma=st.floats(0.0, 0.99), stochastic=st.booleans(), sa=st.booleans())
def test_policy_evaluation_matches_dense_solve(seed, gamma, stochastic, sa):
    mdp, rng = random_instance(seed, gamma=gamma)
    S, A = mdp.n_states, mdp.n_actions
    R = rng.normal(size=(S, A) if sa else S)
    pi = random_stochastic_policy(rng, S, A) if stochastic else rng.integers(0, A, S)
    pi_sa = dense_policy(mdp, pi)
    r_pi = (pi_sa * R).sum(axis=1) if sa else R
    expected = dense_value(mdp, pi_sa, r_pi)
    np.testing.assert_allclose(policy_evaluation(mdp, pi, R), expected, rtol=1e-10, atol=1e-10)


def test_policy_evaluation_of_a_chain_in_closed_form():
    # two states: 0 -> 1 -> 1 (absorbing); reward 1 in state 1: V(1) = 1/(1-g), V(0) = g/(1-g)
    T = np.array([[[0.0, 1.0], [0.0, 1.0]]])
    mdp = TabularMDP(T, 0.75, [1.0, 0.0])
    V = policy_evaluation(mdp, np.array([0, 0]), np.array([0.0, 1.0]))
    np.testing.assert_allclose(V, [0.75 / 0.25, 1 / 0.25])


# --------------------------------------------------------------- occupancy


@settings(max_examples=40, deadline=None)
@given(seed=seeds, gamma=st.floats(0.0, 0.995), stochastic=st.booleans())
def test_occupancy_sums_to_horizon_and_matches_dense_solve(seed, gamma, stochastic):
    mdp, rng = random_instance(seed, gamma=gamma, branching=3)
    S, A = mdp.n_states, mdp.n_actions
    pi = random_stochastic_policy(rng, S, A) if stochastic else rng.integers(0, A, S)
    pi_sa = dense_policy(mdp, pi)
    P_pi = dense_policy_transitions(mdp, pi)
    expected = np.linalg.solve(np.eye(S) - gamma * P_pi.T, mdp.initial)
    d = occupancy(mdp, pi)
    np.testing.assert_allclose(d.sum(), 1.0 / (1.0 - gamma), rtol=1e-10)
    np.testing.assert_allclose(d, expected, rtol=1e-9, atol=1e-12)
    d_sa = state_action_occupancy(mdp, pi)
    np.testing.assert_allclose(d_sa, expected[:, None] * pi_sa, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(occupancy(mdp, pi, state_action=True), d_sa)


def test_occupancy_equals_truncated_series_of_visitation_probabilities():
    mdp, rng = random_instance(3, gamma=0.8)
    pi = rng.integers(0, mdp.n_actions, mdp.n_states)
    P_pi = mdp.dense_transitions()[pi, np.arange(mdp.n_states)]
    p_t, series = mdp.initial.copy(), np.zeros(mdp.n_states)
    for t in range(400):  # 0.8**400 ~ 1e-39
        series += 0.8**t * p_t
        p_t = p_t @ P_pi
    np.testing.assert_allclose(occupancy(mdp, pi), series, rtol=1e-10)


@settings(max_examples=30, deadline=None)
@given(seed=seeds, gamma=st.floats(0.0, 0.99), stochastic=st.booleans())
def test_value_of_start_distribution_equals_occupancy_dot_reward(seed, gamma, stochastic):
    # the lecture's "Basic principle": E[sum_t gamma^t R(s_t)] = sum_s R(s) d(s)
    mdp, rng = random_instance(seed, gamma=gamma)
    S, A = mdp.n_states, mdp.n_actions
    R = rng.normal(size=S)
    pi = random_stochastic_policy(rng, S, A) if stochastic else rng.integers(0, A, S)
    V = policy_evaluation(mdp, pi, R)
    d = occupancy(mdp, pi)
    np.testing.assert_allclose(mdp.initial @ V, d @ R, rtol=1e-9, atol=1e-10)
    np.testing.assert_allclose(expected_return(mdp, pi, R), d @ R, rtol=1e-9, atol=1e-10)
    # state-action rewards: initial @ V = sum_{s,a} d(s, a) R(s, a)
    R_sa = rng.normal(size=(S, A))
    np.testing.assert_allclose(
        mdp.initial @ policy_evaluation(mdp, pi, R_sa),
        (state_action_occupancy(mdp, pi) * R_sa).sum(),
        rtol=1e-9,
        atol=1e-10,
    )


def test_feature_expectations_are_linear_in_features_and_give_values():
    mdp, rng = random_instance(4, gamma=0.95)
    pi = rng.integers(0, mdp.n_actions, mdp.n_states)
    phi = rng.normal(size=(mdp.n_states, 4))
    w = rng.normal(size=4)
    mu = feature_expectations(mdp, pi, phi)
    assert mu.shape == (4,)
    # w^T mu(pi) = E[sum_t gamma^t w^T phi(s_t)]: the lecture's feature-based value
    np.testing.assert_allclose(w @ mu, mdp.initial @ policy_evaluation(mdp, pi, phi @ w), rtol=1e-9)


# ---------------------------------------------------------- value iteration


def test_value_iteration_matches_brute_force_over_all_deterministic_policies():
    for seed in range(5):
        mdp, rng = random_instance(seed, S=4, A=3, gamma=0.9)
        R = rng.normal(size=4)
        best = np.full(4, -np.inf)
        for policy in itertools.product(range(3), repeat=4):
            best = np.maximum(
                best, dense_value(mdp, np.array(policy), R)
            )  # V* = max_pi V_pi pointwise
        V, Q, policy = value_iteration(mdp, R)
        np.testing.assert_allclose(V, best, atol=1e-10)
        np.testing.assert_allclose(V, Q.max(axis=1))
        np.testing.assert_allclose(policy_evaluation(mdp, policy, R), best, atol=1e-8)


@settings(max_examples=30, deadline=None)
@given(
    seed=seeds,
    gamma=st.floats(0.0, 0.99),
    tol=st.sampled_from([1e-4, 1e-7, 1e-10]),
    method=st.sampled_from(["auto", "vi"]),
    sa=st.booleans(),
)
def test_value_iteration_is_within_tol_of_dense_policy_iteration(seed, gamma, tol, method, sa):
    mdp, rng = random_instance(seed, S=9, A=3, gamma=gamma)
    R = rng.normal(size=(9, 3) if sa else 9)
    V_star = dense_optimal_values(mdp, R)
    V, Q, policy = value_iteration(mdp, R, tol=tol, method=method)
    # ||V - V*|| < tol is exact arithmetic, and plain VI nearly attains it (the error along
    # the constant vector shrinks by exactly gamma per sweep). Rounding adds a few ulps of
    # |V| per sweep, accumulated over ~1 / (1 - gamma) sweeps, to VI's iterate, to its
    # stopping residual and to the dense reference (measured: up to 0.3 eps |V| / (1 - gamma)):
    # the check allows 1000 times eps |V| / (1 - gamma) on top of tol
    slack = 1e3 * np.finfo(float).eps * max(1.0, np.abs(V_star).max()) / (1.0 - gamma)
    assert np.max(np.abs(V - V_star)) <= tol + slack
    R_sa = R if sa else R[:, None]
    Q_star = R_sa + gamma * np.einsum("ast,t->sa", mdp.dense_transitions(), V_star)
    assert np.max(np.abs(Q - Q_star)) <= tol + slack
    assert policy.dtype.kind == "i" and policy.shape == (9,)
    np.testing.assert_array_equal(policy, greedy_policy(Q))


def test_value_iteration_with_zero_discount_is_the_immediate_reward():
    mdp, rng = random_instance(5, gamma=0.0)
    R = rng.normal(size=(mdp.n_states, mdp.n_actions))
    V, Q, policy = value_iteration(mdp, R)
    np.testing.assert_array_equal(Q, R)
    np.testing.assert_array_equal(V, R.max(axis=1))
    np.testing.assert_array_equal(policy, R.argmax(axis=1))


def test_greedy_policy_breaks_ties_toward_lowest_action():
    # actions 1 and 2 are identical copies of each other and better than action 0
    stay, swap = np.eye(2), np.array([[0.0, 1.0], [1.0, 0.0]])
    mdp = TabularMDP(np.stack([stay, swap, swap]), 0.9, [0.5, 0.5])
    policy = value_iteration(mdp, np.array([0.0, 1.0]))[2]
    np.testing.assert_array_equal(policy, [1, 0])
    assert greedy_policy(np.array([[1.0, 1.0 + 1e-15, 0.0]])).tolist() == [0]
    assert greedy_policy(np.array([[1.0, 1.0 + 1e-6, 0.0]])).tolist() == [1]


@settings(max_examples=25, deadline=None)
@given(seed=seeds, shift=st.floats(-50, 50), scale=st.floats(0.01, 100))
def test_greedy_policy_is_invariant_to_reward_shift_and_positive_scaling(seed, shift, scale):
    mdp, rng = random_instance(seed, S=8, A=4, gamma=0.9)
    R = rng.normal(size=8)
    _, Q, policy = value_iteration(mdp, R)
    top = np.sort(Q, axis=1)
    gap = np.min(top[:, -1] - top[:, -2])
    # Q' = a Q + b / (1 - gamma) is solved to tol 1e-10 (on Q and on Q*) and greedy ties
    # actions within TIE_RTOL max|Q'|: a gap a * gap that does not beat that by 1000x is
    # a near-tie either action may win on some machine -- skip, not informative
    for a, b in ((1.0, 0.0), (1.0, shift), (scale, 0.0), (scale, shift)):
        q_max = a * np.abs(Q).max() + abs(b) / (1.0 - 0.9)
        if a * gap < 1e3 * (2e-10 + TIE_RTOL * max(1.0, q_max)):
            return
    for transformed in (R + shift, scale * R, scale * R + shift):
        np.testing.assert_array_equal(value_iteration(mdp, transformed)[2], policy)


def test_value_iteration_reaches_tol_on_a_slow_chain():
    # a 200-state chain with gamma = 0.99: plain VI needs thousands of sweeps
    S = 200
    T = np.zeros((2, S, S))
    T[0, np.arange(S), np.minimum(np.arange(S) + 1, S - 1)] = 1.0  # right
    T[1, np.arange(S), np.maximum(np.arange(S) - 1, 0)] = 1.0  # left
    mdp = TabularMDP(T, 0.99, np.full(S, 1 / S))
    R = np.zeros(S)
    R[-1] = 1.0
    # closed form: always move right, V(s) = gamma^(S-1-s) / (1 - gamma)
    expected = 0.99 ** (S - 1 - np.arange(S)) / 0.01
    # Plain VI ends just inside tol here (the error shrinks by exactly gamma per sweep, so
    # its bound is attained); rounding of values ~100 over ~1 / (1 - gamma) sweeps is
    # ~1e-12: the check allows 1000 times eps |V| / (1 - gamma), 0.2 % of this tol
    tol = 1e-6
    slack = 1e3 * np.finfo(float).eps * expected.max() / 0.01
    for method in ("auto", "vi"):
        V, _, policy = value_iteration(mdp, R, tol=tol, method=method)
        assert np.max(np.abs(V - expected)) <= tol + slack
        assert np.all(policy[:-1] == 0)


def test_value_iteration_warns_when_tol_is_below_float_resolution():
    mdp, rng = random_instance(6, gamma=0.999)
    R = 1e3 * rng.normal(size=mdp.n_states)
    with pytest.warns(RuntimeWarning, match="float64 resolution"):
        V, _, _ = value_iteration(mdp, R, tol=1e-12)
    V_star = dense_optimal_values(mdp, R)
    assert np.max(np.abs(V - V_star)) < 1e-6


def test_bellman_q_is_the_one_step_backup():
    mdp, rng = random_instance(7)
    R, V = rng.normal(size=mdp.n_states), rng.normal(size=mdp.n_states)
    expected = R[:, None] + mdp.gamma * np.einsum("ast,t->sa", mdp.dense_transitions(), V)
    # |Q| < 3 from sums of S = 7 products: each side rounds by ~7 eps |Q| ~ 5e-15
    np.testing.assert_allclose(bellman_q(mdp, R, V), expected, atol=1e-12)


# ----------------------------------------------------------------- sampling


def test_sampled_transitions_follow_the_transition_probabilities():
    mdp, rng = random_instance(8, S=5, A=2, gamma=0.9)
    pi = np.array([0, 1, 0, 1, 1])
    traj = sample_trajectories(mdp, pi, 4000, 5, rng)
    assert traj.states.shape == (4000, 6) and traj.actions.shape == (4000, 5)
    np.testing.assert_array_equal(traj.actions, pi[traj.states[:, :-1]])
    counts = np.zeros((5, 5))
    np.add.at(counts, (traj.states[:, :-1].ravel(), traj.states[:, 1:].ravel()), 1)
    P_pi = mdp.dense_transitions()[pi, np.arange(5)]
    n_s = counts.sum(axis=1, keepdims=True)
    # binomial standard errors, 5 sigma
    sigma = np.sqrt(P_pi * (1 - P_pi) / np.maximum(n_s, 1))
    assert np.all(np.abs(counts / n_s - P_pi) <= 5 * sigma + 1e-12)


def test_stochastic_policy_actions_follow_the_policy():
    mdp, rng = random_instance(9, S=4, A=3)
    pi = rng.dirichlet(np.ones(3), size=4)
    traj = sample_trajectories(mdp, pi, 5000, 4, rng)
    s, a = traj.pairs()
    counts = np.zeros((4, 3))
    np.add.at(counts, (s, a), 1)
    n_s = counts.sum(axis=1, keepdims=True)
    sigma = np.sqrt(pi * (1 - pi) / n_s)
    assert np.all(np.abs(counts / n_s - pi) <= 5 * sigma)


def test_sampling_never_uses_zero_probability_transitions_and_start_states():
    mdp, rng = random_instance(10, S=30, A=2, branching=2)
    init = np.zeros(30)
    init[[3, 7]] = 0.5
    pi = np.zeros(30, dtype=int)
    traj = sample_trajectories(mdp, pi, 500, 20, rng, initial=init)
    assert set(np.unique(traj.states[:, 0])) <= {3, 7}
    T = mdp.dense_transitions()
    assert np.all(T[0, traj.states[:, :-1], traj.states[:, 1:]] > 0)
    assert np.all(sample_trajectories(mdp, pi, 10, 3, rng, initial=5).states[:, 0] == 5)


def test_sampling_is_reproducible_from_the_seed():
    mdp, _ = random_instance(11)
    pi = np.zeros(mdp.n_states, dtype=int)
    a = sample_trajectories(mdp, pi, 50, 10, np.random.default_rng(123))
    b = sample_trajectories(mdp, pi, 50, 10, np.random.default_rng(123))
    np.testing.assert_array_equal(a.states, b.states)


def test_trajectories_pairs_flatten_visited_state_action_pairs():
    traj = Trajectories(states=np.array([[0, 1, 2], [3, 4, 5]]), actions=np.array([[1, 0], [0, 1]]))
    s, a = traj.pairs()
    assert s.tolist() == [0, 1, 3, 4] and a.tolist() == [1, 0, 0, 1]
    assert traj.n_trajectories == 2 and traj.horizon == 2
    with pytest.raises(ValueError, match="states/actions"):
        Trajectories(states=np.zeros((2, 3), int), actions=np.zeros((2, 3), int))


def test_empirical_feature_expectations_by_hand():
    phi = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    states = np.array([[0, 1, 2], [2, 2, 2]])
    g = 0.5
    expected = ((phi[0] + g * phi[1] + g**2 * phi[2]) + (1 + g + g**2) * phi[2]) / 2
    np.testing.assert_allclose(empirical_feature_expectations(states, phi, g), expected)
    traj = Trajectories(states=states, actions=np.zeros((2, 2), int))
    np.testing.assert_allclose(empirical_feature_expectations(traj, phi, g), expected)
    ragged = [np.array([0, 1, 2]), np.array([2, 2, 2])]
    np.testing.assert_allclose(empirical_feature_expectations(ragged, phi, g), expected)


@pytest.mark.parametrize("stochastic", [False, True])
def test_monte_carlo_feature_expectations_converge_to_exact_ones(stochastic):
    mdp, rng = random_instance(12, S=12, A=3, gamma=0.9, branching=4)
    S, A = 12, 3
    pi = random_stochastic_policy(rng, S, A) if stochastic else rng.integers(0, A, S)
    phi = rng.random((S, 3))
    horizon = 200  # truncation bias <= 0.9**201 / 0.1 ~ 6e-9
    n = 4000
    traj = sample_trajectories(mdp, pi, n, horizon, rng)
    per_traj = np.stack(
        [empirical_feature_expectations(traj.states[i : i + 1], phi, 0.9) for i in range(200)]
    )
    sd = per_traj.std(axis=0, ddof=1)  # spread of sum_t gamma^t phi(s_t) over trajectories
    estimate = empirical_feature_expectations(traj, phi, 0.9)
    exact = feature_expectations(mdp, pi, phi)
    # CLT: the mean of n i.i.d. returns is within 5 standard errors (with a margin on sd)
    assert np.all(np.abs(estimate - exact) <= 5 * 1.3 * sd / np.sqrt(n) + 1e-7)


# ---------------------------------------------------------------- bad input


def good_parts():
    T = np.full((2, 3, 3), 1 / 3)
    return T, 0.9, np.full(3, 1 / 3)


def test_transitions_rows_must_sum_to_one():
    T, g, init = good_parts()
    T[1, 2, 0] += 10 * PROB_ATOL
    with pytest.raises(ValueError, match=r"transitions\[1\]: row 2"):
        TabularMDP(T, g, init)
    T, g, init = good_parts()
    T[0, 0, 0] += 0.1 * PROB_ATOL  # within tolerance
    TabularMDP(T, g, init)


def test_negative_probabilities_are_rejected():
    T, g, init = good_parts()
    T[0, 1] = [-0.5, 1.0, 0.5]
    with pytest.raises(ValueError, match=r"transitions\[0\].*>= 0"):
        TabularMDP(T, g, init)
    with pytest.raises(ValueError, match="initial"):
        TabularMDP(good_parts()[0], g, np.array([1.5, -0.5, 0.0]))


@pytest.mark.parametrize("gamma", [1.0, -0.1, 1.5, float("nan")])
def test_gamma_outside_unit_interval_is_rejected(gamma):
    T, _, init = good_parts()
    with pytest.raises(ValueError, match="gamma"):
        TabularMDP(T, gamma, init)


def test_wrong_types_raise_type_error():
    T, g, init = good_parts()
    with pytest.raises(TypeError, match="gamma"):
        TabularMDP(T, "0.9", init)
    with pytest.raises(TypeError, match="gamma"):
        TabularMDP(T, True, init)
    with pytest.raises(TypeError, match="transitions"):
        TabularMDP("abc", g, init)
    with pytest.raises(TypeError, match="transitions"):
        TabularMDP(sp.csr_matrix(T[0]), g, init)
    mdp = TabularMDP(T, g, init)
    with pytest.raises(TypeError, match="mdp"):
        value_iteration(T, np.zeros(3))
    with pytest.raises(TypeError, match="policy"):
        policy_evaluation(mdp, np.array([0.0, 1.0, 0.0]), np.zeros(3))
    with pytest.raises(TypeError, match="rng"):
        sample_trajectories(mdp, np.zeros(3, int), 2, 2, rng=0.5)
    with pytest.raises(TypeError, match="n"):
        sample_trajectories(mdp, np.zeros(3, int), 2.0, 2, np.random.default_rng(0))


def test_shape_mismatches_raise_value_error():
    T, g, init = good_parts()
    with pytest.raises(ValueError, match="transitions"):
        TabularMDP(T[0], g, init)
    with pytest.raises(ValueError, match="transitions"):
        TabularMDP(np.full((2, 3, 4), 0.25), g, init)
    with pytest.raises(ValueError, match="initial"):
        TabularMDP(T, g, np.full(4, 0.25))
    with pytest.raises(ValueError, match=r"transitions\[1\]"):
        TabularMDP([sp.identity(3, format="csr"), sp.identity(4, format="csr")], g, init)
    mdp = TabularMDP(T, g, init)
    with pytest.raises(ValueError, match="reward"):
        value_iteration(mdp, np.zeros(4))
    with pytest.raises(ValueError, match="policy"):
        occupancy(mdp, np.zeros(4, int))
    with pytest.raises(ValueError, match="features"):
        feature_expectations(mdp, np.zeros(3, int), np.zeros((4, 2)))


def test_out_of_range_actions_and_bad_stochastic_policies_are_rejected():
    mdp = TabularMDP(*good_parts())
    with pytest.raises(ValueError, match="policy"):
        policy_evaluation(mdp, np.array([0, 2, 0]), np.zeros(3))
    with pytest.raises(ValueError, match="policy"):
        policy_evaluation(mdp, np.array([0, -1, 0]), np.zeros(3))
    with pytest.raises(ValueError, match="policy"):
        occupancy(mdp, np.array([[0.5, 0.6], [1, 0], [0, 1]]))
    with pytest.raises(ValueError, match="policy"):
        occupancy(mdp, np.array([[1.5, -0.5], [1, 0], [0, 1]]))


def test_nan_rewards_are_rejected():
    mdp = TabularMDP(*good_parts())
    with pytest.raises(ValueError, match="reward"):
        value_iteration(mdp, np.array([0.0, np.nan, 1.0]))
    with pytest.raises(ValueError, match="reward"):
        policy_evaluation(mdp, np.zeros(3, int), np.array([0.0, np.inf, 1.0]))
    with pytest.raises(ValueError, match="tol"):
        value_iteration(mdp, np.zeros(3), tol=0.0)


def test_as_stochastic_policy_one_hot():
    mdp = TabularMDP(*good_parts())
    np.testing.assert_array_equal(
        as_stochastic_policy(mdp, np.array([1, 0, 1])), [[0, 1], [1, 0], [0, 1]]
    )
