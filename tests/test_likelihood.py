"""Specification of lecture_lib.irl.likelihood: the Boltzmann expert and its likelihood.

Expected values come from independent dense computations: Q* by brute-force
enumeration of every deterministic policy (numpy.linalg.solve), the likelihood
as a literal product of probabilities, gradients by central finite differences.
"""

from __future__ import annotations

import numpy as np
import pytest
from references import brute_force_q

from lecture_lib.envs.random_mdp import random_mdp
from lecture_lib.irl.expert import expert_pairs
from lecture_lib.irl.likelihood import (
    as_state_action_pairs,
    boltzmann_from_q,
    boltzmann_policy,
    demo_log_likelihood,
    log_boltzmann_from_q,
    log_likelihood_from_q,
    log_likelihood_gradient,
    q_star_gradient,
    state_action_counts,
)
from lecture_lib.mdp import sample_trajectories


@pytest.fixture
def tiny():
    rng = np.random.default_rng(3)
    mdp = random_mdp(3, 2, 0.8, rng)
    return mdp, rng.normal(size=3)


def test_boltzmann_rows_sum_to_one_and_are_positive():
    rng = np.random.default_rng(0)
    mdp = random_mdp(12, 4, 0.9, rng, branching=3)
    for alpha in (1e-3, 1.0, 30.0, 1e6):
        pi = boltzmann_policy(mdp, rng.normal(size=12), alpha)
        assert pi.shape == (12, 4)
        assert np.all(np.isfinite(pi)) and np.all(pi >= 0)
        np.testing.assert_allclose(pi.sum(axis=1), 1.0, atol=1e-12)


def test_boltzmann_tends_to_greedy_policy_as_alpha_grows(tiny):
    mdp, reward = tiny
    Q = brute_force_q(mdp, reward)
    greedy = Q.argmax(axis=1)
    gap = np.sort(Q, axis=1)[:, -1] - np.sort(Q, axis=1)[:, -2]
    assert gap.min() > 1e-6  # the greedy action is unique in this instance
    probs = [boltzmann_policy(mdp, reward, a)[np.arange(3), greedy] for a in (0.1, 1, 10, 100)]
    assert np.all(np.diff(np.array(probs), axis=0) > 0)  # monotone in alpha
    alpha = 40.0 / gap.min()  # exp(-40) ~ 4e-18 mass left on other actions
    np.testing.assert_allclose(boltzmann_policy(mdp, reward, alpha)[np.arange(3), greedy], 1.0)


def test_boltzmann_alpha_to_zero_is_uniform(tiny):
    mdp, reward = tiny
    np.testing.assert_allclose(boltzmann_policy(mdp, reward, 1e-12), 0.5, atol=1e-10)


def test_log_likelihood_equals_direct_product(tiny):
    mdp, reward = tiny
    alpha = 0.7
    pairs = np.array([[0, 1], [2, 0], [1, 1], [0, 1], [2, 1]])
    Q = brute_force_q(mdp, reward)
    product = 1.0
    for s, a in pairs:
        product *= np.exp(alpha * Q[s, a]) / np.exp(alpha * Q[s]).sum()
    assert demo_log_likelihood(mdp, reward, alpha, pairs) == pytest.approx(np.log(product), 1e-9)


def test_log_likelihood_is_zero_without_demonstrations(tiny):
    mdp, reward = tiny
    assert demo_log_likelihood(mdp, reward, 1.0, np.zeros((0, 2), dtype=int)) == 0.0


def test_demonstration_forms_agree():
    rng = np.random.default_rng(1)
    mdp = random_mdp(5, 3, 0.9, rng)
    traj = sample_trajectories(mdp, np.array([0, 1, 2, 0, 1]), 3, 4, rng)
    as_list = [(traj.states[i], traj.actions[i]) for i in range(3)]
    as_list_no_final = [(traj.states[i, :-1], traj.actions[i]) for i in range(3)]
    expected = np.stack([traj.states[:, :-1].ravel(), traj.actions.ravel()], axis=1)
    for form in (traj, as_list, as_list_no_final, expected, expected.tolist()):
        np.testing.assert_array_equal(as_state_action_pairs(mdp, form), expected)
    counts = state_action_counts(mdp, traj)
    assert counts.sum() == 12 and counts.shape == (5, 3)
    for s, a in expected:  # N(s, a) counted directly
        assert counts[s, a] == np.sum((expected[:, 0] == s) & (expected[:, 1] == a))


def test_as_state_action_pairs_is_the_expert_grammar():
    rng = np.random.default_rng(2)
    mdp = random_mdp(4, 2, 0.9, rng)
    traj = sample_trajectories(mdp, np.array([0, 1, 1, 0]), 2, 3, rng)
    np.testing.assert_array_equal(as_state_action_pairs(mdp, traj), expert_pairs(mdp, traj))


def test_the_earlier_argument_order_still_works():
    mdp = random_mdp(5, 3, 0.9, np.random.default_rng(0))
    pairs = np.array([[0, 1], [4, 2], [0, 1]])
    with pytest.warns(DeprecationWarning, match="as_state_action_pairs"):
        np.testing.assert_array_equal(as_state_action_pairs(pairs, mdp), pairs)
    with pytest.warns(DeprecationWarning, match="state_action_counts"):
        old = state_action_counts(pairs, mdp)
    np.testing.assert_array_equal(old, state_action_counts(mdp, pairs))


def test_boltzmann_from_q_softmaxes_each_row():
    Q = np.array([[0.0, 1.0, 2.0], [5.0, 5.0, 5.0]])
    expected = np.exp(2 * Q) / np.exp(2 * Q).sum(axis=1, keepdims=True)
    np.testing.assert_allclose(boltzmann_from_q(Q, 2.0), expected)
    np.testing.assert_allclose(log_boltzmann_from_q(Q, 2.0), np.log(expected))
    counts = np.array([[1, 0, 2], [0, 3, 0]])
    assert log_likelihood_from_q(Q, 2.0, counts) == pytest.approx(np.sum(counts * np.log(expected)))
    # huge values: the row maximum is subtracted before exp
    assert np.all(np.isfinite(boltzmann_from_q(1e6 * Q, 1.0)))


def _unique_greedy_point(mdp, phi, rng, margin=1e-3):
    """A random w whose greedy policy is unique by at least ``margin`` in every state."""
    for _ in range(100):
        w = rng.normal(size=phi.shape[1])
        Q = brute_force_q(mdp, phi @ w)
        top2 = np.sort(Q, axis=1)[:, -2:]
        if np.min(top2[:, 1] - top2[:, 0]) > margin:
            return w
    raise AssertionError("no point with a unique greedy policy found")


def test_q_star_gradient_matches_finite_differences():
    rng = np.random.default_rng(5)
    mdp = random_mdp(4, 3, 0.85, rng)
    phi = rng.normal(size=(4, 3))
    # Q* is linear in w on the piece around w (the greedy action leads by >= 6e-3 at the
    # points drawn; a step h moves a Q-gap by <= 2 h max|dQ/dw|_1 < 4e-4), so the difference
    # has no truncation error, only rounding ~eps |Q| / h: ~2e-10 at h = 1e-5 (1e-9 at 1e-6)
    h = 1e-5
    for _ in range(3):
        w = _unique_greedy_point(mdp, phi, rng)
        Q, G, _ = q_star_gradient(mdp, phi, w)
        np.testing.assert_allclose(Q, brute_force_q(mdp, phi @ w), atol=1e-9)
        for i in range(3):
            e = np.zeros(3)
            e[i] = h
            fd = (brute_force_q(mdp, phi @ (w + e)) - brute_force_q(mdp, phi @ (w - e))) / (2 * h)
            np.testing.assert_allclose(G[:, :, i], fd, atol=1e-6)


def test_log_likelihood_gradient_matches_finite_differences():
    rng = np.random.default_rng(7)
    mdp = random_mdp(4, 3, 0.85, rng)
    phi = rng.normal(size=(4, 2))
    pairs = np.array([[0, 1], [1, 2], [2, 0], [3, 1], [0, 0], [2, 2]])
    alpha, h = 1.3, 1e-6
    for _ in range(3):
        w = _unique_greedy_point(mdp, phi, rng)
        value, grad = log_likelihood_gradient(mdp, phi, w, alpha, pairs)
        assert value == pytest.approx(demo_log_likelihood(mdp, phi @ w, alpha, pairs), abs=1e-9)
        fd = [
            (
                demo_log_likelihood(mdp, phi @ (w + h * e), alpha, pairs)
                - demo_log_likelihood(mdp, phi @ (w - h * e), alpha, pairs)
            )
            / (2 * h)
            for e in np.eye(2)
        ]
        np.testing.assert_allclose(grad, fd, rtol=1e-5, atol=1e-6)
