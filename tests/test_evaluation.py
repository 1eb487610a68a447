"""Tests for lecture_lib.irl.evaluation (shared IRL metrics)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from references import dense_feature_expectations, dense_value

from lecture_lib.envs.random_mdp import random_mdp
from lecture_lib.irl.evaluation import (
    expected_value_difference,
    feature_expectation_gap,
    misprediction_rate,
    mixture_feature_expectations,
)
from lecture_lib.mdp import greedy_policy, optimal_actions, value_iteration


@pytest.fixture
def tiny():
    rng = np.random.default_rng(7)
    mdp = random_mdp(4, 2, 0.8, rng)
    return mdp, rng


def test_expected_value_difference_matches_brute_force(tiny):
    mdp, rng = tiny
    true_r, learned_r = rng.normal(size=4), rng.normal(size=4)
    policies = [np.array(p) for p in itertools.product(range(2), repeat=4)]
    best_true = max(policies, key=lambda p: mdp.initial @ dense_value(mdp, p, true_r))
    # brute force: the learned reward's optimal policy maximises its value in every state
    best_learned = max(policies, key=lambda p: dense_value(mdp, p, learned_r).sum())
    expected = mdp.initial @ (
        dense_value(mdp, best_true, true_r) - dense_value(mdp, best_learned, true_r)
    )
    got = expected_value_difference(mdp, true_r, learned_r, best_true)
    assert got == pytest.approx(expected, abs=1e-9)
    assert got >= -1e-12


def test_expected_value_difference_zero_for_true_reward(tiny):
    mdp, rng = tiny
    r = rng.normal(size=4)
    _, _, pi = value_iteration(mdp, r)
    assert expected_value_difference(mdp, r, r, pi) == pytest.approx(0.0, abs=1e-9)
    assert expected_value_difference(mdp, r, 3.0 * r + 1.0, pi) == pytest.approx(0.0, abs=1e-9)


def test_misprediction_rate_counts_disagreements():
    a = np.array([0, 1, 2, 3])
    b = np.array([0, 1, 0, 0])
    assert misprediction_rate(a, b) == pytest.approx(0.5)
    assert misprediction_rate(a, b, states=np.array([0, 0, 0, 2])) == pytest.approx(0.25)
    assert misprediction_rate(a, b, weights=np.array([1.0, 1.0, 2.0, 0.0])) == pytest.approx(0.5)


def test_misprediction_rate_reduces_stochastic_policies_to_their_most_likely_actions():
    stochastic = np.array([[0.2, 0.8], [0.6, 0.4], [0.7, 0.3]])
    assert misprediction_rate(stochastic, np.array([1, 0, 0])) == 0.0
    assert misprediction_rate(stochastic, np.array([1, 0, 1])) == pytest.approx(1 / 3)


def test_misprediction_rate_splits_ties_as_a_random_tie_break_would():
    # Enumerate every way of breaking the policy's ties (uniformly): the rate
    # is the mean misprediction over those tie-breaks.
    policy = np.array([[0.5, 0.5, 0.0], [1 / 3, 1 / 3, 1 / 3], [0.0, 0.5, 0.5], [1.0, 0, 0]])
    reference = np.array([1, 2, 0, 0])
    picks = [np.flatnonzero(row == row.max()) for row in policy]
    expected = np.mean([np.mean(pick != ref) for pick, ref in zip(picks, reference, strict=True)])
    assert misprediction_rate(policy, reference) == pytest.approx(expected)
    assert expected == pytest.approx((0.5 + 2 / 3 + 1.0 + 0.0) / 4)


def test_misprediction_rate_does_not_depend_on_which_tied_action_rounding_favours():
    # Two actions tied in exact arithmetic, apart by rounding in either order:
    # the same rate both ways.
    eps = 1e-13
    up = np.array([[0.5 + eps, 0.5 - eps], [0.9, 0.1]])
    down = np.array([[0.5 - eps, 0.5 + eps], [0.9, 0.1]])
    reference = np.array([0, 0])
    assert misprediction_rate(up, reference) == misprediction_rate(down, reference) == 0.25


def test_misprediction_rate_against_optimal_actions_counts_any_optimal_choice_as_right():
    # Q ties actions 0 and 1 in state 0 (up to rounding); every policy that takes
    # one of them, or splits between them, predicts state 0 correctly.
    Q = np.array([[1.0, 1.0 + 1e-15, 0.0], [0.0, 2.0, 1.0]])
    best = optimal_actions(Q)
    np.testing.assert_array_equal(best, [[True, True, False], [False, True, False]])
    assert misprediction_rate(np.array([0, 1]), best) == 0.0
    assert misprediction_rate(np.array([1, 1]), best) == 0.0
    assert misprediction_rate(np.array([2, 1]), best) == 0.5
    soft = np.array([[0.45, 0.45, 0.1], [0.3, 0.3, 0.4]])
    assert misprediction_rate(soft, best) == pytest.approx(0.5)


def test_misprediction_rate_rejects_bad_input():
    with pytest.raises(ValueError):
        misprediction_rate(np.array([0, 1]), np.array([0, 1, 1]))
    with pytest.raises(ValueError):
        misprediction_rate(np.array([0, 1]), np.array([0, 1]), states=np.array([5]))
    with pytest.raises(ValueError):
        misprediction_rate(np.array([0, 1]), np.array([0, 1]), weights=np.array([-1.0, 1.0]))


def test_feature_expectation_gap_of_mixture_is_weighted_average(tiny):
    mdp, rng = tiny
    phi = rng.random((4, 3))
    p1, p2 = np.array([0, 1, 0, 1]), np.array([1, 1, 0, 0])
    mu_e = rng.random(3)
    expected_mu = 0.3 * dense_feature_expectations(mdp, p1, phi) + 0.7 * dense_feature_expectations(
        mdp, p2, phi
    )
    got = feature_expectation_gap(mdp, [p1, p2], phi, mu_e, weights=[0.3, 0.7])
    assert got == pytest.approx(np.linalg.norm(expected_mu - mu_e), rel=1e-10)
    mix = mixture_feature_expectations(mdp, [p1, p2], phi, [0.3, 0.7])
    np.testing.assert_allclose(mix, expected_mu, rtol=1e-10)
    single = feature_expectation_gap(mdp, p1, phi, mu_e)
    assert single == pytest.approx(
        np.linalg.norm(dense_feature_expectations(mdp, p1, phi) - mu_e), rel=1e-10
    )


def test_feature_expectation_gap_rejects_bad_input(tiny):
    mdp, rng = tiny
    phi = rng.random((4, 3))
    pi = np.zeros(4, dtype=int)
    with pytest.raises(ValueError, match="expert_mu"):
        feature_expectation_gap(mdp, pi, phi, np.zeros(2))
    with pytest.raises(ValueError, match="weights"):
        feature_expectation_gap(mdp, [pi, pi], phi, np.zeros(3), weights=[0.5, 0.6])
    with pytest.raises(ValueError, match="features"):
        feature_expectation_gap(mdp, pi, rng.random((5, 3)), np.zeros(3))


def test_misprediction_rate_accepts_mask_and_float_weights():
    a = np.array([0, 1, 2, 3])
    b = np.array([0, 1, 0, 0])
    mask = np.array([True, False, True, False])
    assert misprediction_rate(a, b, states=mask) == pytest.approx(0.5)
    d = np.array([0.5, 0.2, 0.2, 0.1])
    assert misprediction_rate(a, b, states=d) == pytest.approx(0.3)


def test_optimal_actions_marks_exact_ties_whatever_the_rounding():
    # Integer Q-values (exact in float) with planted ties, then rounding-size
    # noise: the mask is the set of exact maximisers, and greedy_policy takes
    # its lowest index.
    rng = np.random.default_rng(3)
    exact = rng.integers(0, 3, size=(50, 4)).astype(float)
    noisy = exact + rng.uniform(-1e-14, 1e-14, size=exact.shape)
    expected = exact == exact.max(axis=1, keepdims=True)
    np.testing.assert_array_equal(optimal_actions(noisy), expected)
    np.testing.assert_array_equal(greedy_policy(noisy), np.argmax(expected, axis=1))
