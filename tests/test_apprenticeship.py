"""Tests for lecture_lib.irl.apprenticeship (Abbeel & Ng 2004)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from references import brute_force_q, dense_feature_expectations, dense_state_occupancy

from lecture_lib.envs.random_mdp import random_mdp
from lecture_lib.irl.apprenticeship import (
    ApprenticeshipResult,
    apprenticeship,
    closest_mixture,
    max_margin_step,
    mimic_expert_policy,
    projection_step,
)
from lecture_lib.irl.result import IRLResult
from lecture_lib.mdp import Trajectories, sample_trajectories, value_iteration

TOL = 1e-3


def random_problem(seed, stochastic_expert=False, S=25, A=3, k=4):
    rng = np.random.default_rng(seed)
    mdp = random_mdp(S, A, 0.9, rng)
    phi = rng.random((S, k))
    w_star = rng.normal(size=k)
    if stochastic_expert:
        expert = rng.dirichlet(np.ones(A), size=S)
    else:
        _, _, expert = value_iteration(mdp, phi @ w_star)
    return mdp, phi, w_star, expert, dense_feature_expectations(mdp, expert, phi)


@pytest.mark.parametrize("method", ["projection", "max_margin"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_reaches_tol_and_mixture_performs_like_expert(method, seed):
    mdp, phi, w_star, _, mu_e = random_problem(seed)
    result = apprenticeship(mdp, phi, mu_e, method=method, tol=TOL, max_iter=200, rng=seed)
    assert isinstance(result, IRLResult)
    assert result.converged
    assert result.t[-1] <= TOL
    # recompute every mu independently and the mixture's point from lambda
    mus = np.array([dense_feature_expectations(mdp, p, phi) for p in result.policies])
    np.testing.assert_allclose(mus, result.mus, atol=1e-9)
    mixture_mu = result.mixture @ mus
    assert np.linalg.norm(mixture_mu - mu_e) <= TOL + 1e-9
    # Cauchy-Schwarz: |w*^T mu_mix - w*^T mu_E| <= tol ||w*||
    assert abs(w_star @ mixture_mu - w_star @ mu_e) <= TOL * np.linalg.norm(w_star) + 1e-9


@pytest.mark.parametrize("method", ["projection", "max_margin"])
def test_reaches_tol_for_a_stochastic_expert(method):
    # mu_E is then no vertex: a genuine mixture is needed
    mdp, phi, w_star, _, mu_e = random_problem(5, stochastic_expert=True, k=3)
    result = apprenticeship(mdp, phi, mu_e, method=method, tol=TOL, max_iter=300, rng=0)
    assert result.converged
    mixture_mu = result.mixture @ np.array(
        [dense_feature_expectations(mdp, p, phi) for p in result.policies]
    )
    assert np.linalg.norm(mixture_mu - mu_e) <= TOL + 1e-9
    assert abs(w_star @ mixture_mu - w_star @ mu_e) <= TOL * np.linalg.norm(w_star) + 1e-9


def test_stationary_policy_has_the_mixture_feature_expectations():
    mdp, phi, _, _, mu_e = random_problem(6, stochastic_expert=True, k=3)
    result = apprenticeship(mdp, phi, mu_e, tol=1e-6, max_iter=12, rng=3)
    assert np.count_nonzero(result.mixture > 1e-9) >= 2  # a genuine mixture
    np.testing.assert_allclose(result.policy.sum(axis=1), 1.0)
    np.testing.assert_allclose(
        dense_feature_expectations(mdp, result.policy, phi), result.mixture @ result.mus, atol=1e-9
    )
    np.testing.assert_allclose(result.mu, result.mixture_mu)
    np.testing.assert_allclose(result.reward, phi @ result.w)


def test_not_converged_when_the_cap_stops_it():
    mdp, phi, _, _, mu_e = random_problem(4, stochastic_expert=True, k=3)
    result = apprenticeship(mdp, phi, mu_e, tol=1e-9, max_iter=3, rng=0)
    assert not result.converged
    assert result.n_iter == 3 and result.t[-1] > 1e-9
    assert result.n_policies == 3 and result.n_rl_steps == 2  # the last iteration plans nothing
    assert set(result.history) >= {"t", "seconds"}
    np.testing.assert_allclose(result.history["t"], result.t)


def _segment_distance(p, q, x):
    d = q - p
    s = np.clip((x - p) @ d / (d @ d), 0.0, 1.0) if d @ d > 0 else 0.0
    return np.linalg.norm(p + s * d - x)


@pytest.mark.parametrize("seed", range(5))
def test_mixture_qp_point_is_closest_in_hull(seed):
    rng = np.random.default_rng(seed)
    points = rng.normal(size=(8, 3))
    target = rng.normal(size=3) * 2.0
    lam = closest_mixture(points, target)
    assert np.all(lam >= 0)
    assert lam.sum() == pytest.approx(1.0, abs=1e-12)
    dist = np.linalg.norm(lam @ points - target)
    for p in points:
        assert dist <= np.linalg.norm(p - target) + 1e-8
    for p, q in itertools.combinations(points, 2):
        assert dist <= _segment_distance(p, q, target) + 1e-8


@pytest.mark.parametrize("seed", range(4))
def test_hull_distance_in_the_plane_is_the_nearest_segment(seed):
    # in 2-D, from outside the hull the nearest point lies on a segment between two points
    rng = np.random.default_rng(seed)
    points = rng.normal(size=(7, 2))
    target = np.array([6.0, 5.0]) + rng.normal(size=2)
    exact = min(_segment_distance(p, q, target) for p, q in itertools.combinations(points, 2))
    lam = closest_mixture(points, target)
    assert np.linalg.norm(lam @ points - target) == pytest.approx(exact, rel=1e-7)
    t, w = max_margin_step(target, points)
    assert t == pytest.approx(exact, rel=1e-6)
    assert np.linalg.norm(w) == pytest.approx(1.0)
    assert np.min((target - points) @ w) == pytest.approx(t, rel=1e-9)


def test_max_margin_step_is_zero_inside_the_hull():
    points = np.array([[0.0, 0.0], [2.0, 0.0], [0.0, 2.0]])
    t, w = max_margin_step([0.5, 0.5], points)
    assert t == pytest.approx(0.0, abs=1e-7)
    assert np.all(np.isfinite(w))


def test_projection_step_is_the_orthogonal_projection():
    mu_e = np.array([1.0, 2.0, 0.5])
    prev = np.array([0.0, 0.0, 0.0])
    new = np.array([2.0, 2.0, 0.0])
    bar = projection_step(mu_e, prev, new)
    # unclipped here: mu_E - bar is orthogonal to the line, and bar lies on it
    np.testing.assert_allclose((mu_e - bar) @ (new - prev), 0.0, atol=1e-12)
    np.testing.assert_allclose(bar, [1.5, 1.5, 0.0])
    # beyond the segment's end the step is clipped to the end point
    np.testing.assert_allclose(projection_step([5.0, 5.0, 0.0], prev, new), new)
    np.testing.assert_allclose(projection_step(mu_e, prev, prev), prev)


def test_iterates_are_optimal_for_their_weights():
    # tiny MDP: optimality checked against Q* of every deterministic policy
    rng = np.random.default_rng(7)
    mdp = random_mdp(6, 2, 0.9, rng)
    phi = rng.random((6, 3))
    mu_e = dense_feature_expectations(mdp, rng.dirichlet(np.ones(2), size=6), phi)
    result = apprenticeship(mdp, phi, mu_e, tol=1e-9, max_iter=6, rng=2)
    assert np.all(np.diff(result.t) <= 1e-12)  # the projection distance never grows
    for i in range(1, result.n_policies):
        Q = brute_force_q(mdp, phi @ result.ws[i - 1])
        chosen = Q[np.arange(mdp.n_states), result.policies[i]]
        np.testing.assert_allclose(chosen, Q.max(axis=1), atol=1e-9)
    # t^(i) is the distance of mu_bar^(i-1) to mu_E
    np.testing.assert_allclose(np.linalg.norm(mu_e - result.mu_bars, axis=1), result.t)
    # the slide's pick: the closest single policy and the reward it is optimal for
    assert result.best == int(np.argmin(np.linalg.norm(result.mus - mu_e, axis=1)))
    if result.best > 0:
        np.testing.assert_array_equal(result.best_w, result.ws[result.best - 1])
        np.testing.assert_array_equal(result.best_policy, result.policies[result.best])


def test_trajectories_and_the_start_rule():
    mdp, phi, _, expert, _ = random_problem(8, S=12)
    demos = sample_trajectories(mdp, expert, 5, 60, rng=1)
    mu_hat = ((0.9 ** np.arange(61)) @ phi[demos.states]).mean(axis=0)
    paper = apprenticeship(mdp, phi, demos, tol=1e-9, max_iter=4, rng=0)
    # the same 5 x 61 positive terms summed in another order (matmul here, tensordot in
    # the library, each BLAS-dependent): ~1e-15 relative apart
    np.testing.assert_allclose(paper.expert_mu, mu_hat, rtol=1e-10)
    np.testing.assert_allclose(paper.initial, mdp.initial)
    ours = apprenticeship(mdp, phi, demos, tol=1e-9, max_iter=4, rng=0, start="demonstrations")
    starts = np.bincount(demos.states[:, 0], minlength=12) / 5
    np.testing.assert_allclose(ours.initial, starts)
    # the learner's mu now starts where the demonstrations started
    for policy, mu in zip(ours.policies, ours.mus, strict=True):
        np.testing.assert_allclose(dense_state_occupancy(mdp, policy, starts) @ phi, mu, atol=1e-9)
    with pytest.raises(ValueError, match=r"^start"):
        apprenticeship(mdp, phi, mu_hat, start="demonstrations")


def test_same_seed_same_result_and_generator_accepted():
    mdp, phi, _, _, mu_e = random_problem(9)
    a = apprenticeship(mdp, phi, mu_e, max_iter=4, rng=5)
    b = apprenticeship(mdp, phi, mu_e, max_iter=4, rng=np.random.default_rng(5))
    np.testing.assert_array_equal(a.policies, b.policies)
    np.testing.assert_array_equal(a.ws, b.ws)


def test_earlier_signature_still_works():
    mdp, phi, _, _, mu_e = random_problem(1)
    today = apprenticeship(mdp, phi, mu_e, method="max_margin", tol=1e-2, max_iter=5, rng=3)
    with pytest.warns(DeprecationWarning, match="by position") as caught:
        old = apprenticeship(mdp, phi, mu_e, "max_margin", 1e-2, 5, 3)
    assert "tol=" in str(caught[0].message)
    np.testing.assert_array_equal(old.policies, today.policies)
    with pytest.warns(DeprecationWarning) as caught:
        renamed = apprenticeship(mdp, phi, expert_mu=mu_e, method="max_margin", eps=1e-2, rng=3)
    assert {"eps=", "expert_mu="} <= {
        m for w in caught for m in ("eps=", "expert_mu=") if m in str(w.message)
    }
    np.testing.assert_allclose(renamed.t[: today.n_iter], today.t, rtol=1e-6)
    assert isinstance(old, ApprenticeshipResult)
    for name in ("policies", "mus", "ws", "t", "mixture", "best", "mixture_mu", "distance"):
        assert hasattr(old, name)


def test_mimic_expert_takes_most_frequent_action():
    mdp = random_mdp(4, 3, 0.9, np.random.default_rng(0))
    traj = Trajectories(
        states=np.array([[0, 1, 1, 2], [0, 0, 1, 2]]), actions=np.array([[2, 1, 1], [2, 0, 0]])
    )
    pi = mimic_expert_policy(mdp, traj, default=1)
    # state 0: actions 2, 2, 0 -> 2; state 1: 1, 1, 0 -> 1; unvisited 2, 3 -> default
    np.testing.assert_array_equal(pi, [2, 1, 1, 1])
    with pytest.warns(DeprecationWarning, match="order"):
        np.testing.assert_array_equal(mimic_expert_policy(traj, mdp, 1), pi)
    random_fill = mimic_expert_policy(mdp, traj, rng=4)
    np.testing.assert_array_equal(random_fill[:2], [2, 1])
    np.testing.assert_array_equal(random_fill, mimic_expert_policy(mdp, traj, rng=4))


def test_result_arrays_are_read_only():
    mdp, phi, _, _, mu_e = random_problem(2)
    result = apprenticeship(mdp, phi, mu_e, max_iter=3, rng=0)
    for name in ("policies", "mus", "ws", "t", "mixture", "w", "policy"):
        with pytest.raises(ValueError, match="read-only"):
            getattr(result, name)[0] = 0
