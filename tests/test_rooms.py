"""Specification of lecture_lib.envs.rooms (chapter 09's multi-room gridworld).

References: room averages by explicit loops over the cells, optimal values by
dense Howard policy iteration (references.dense_optimal_values), returns by dense solves
(references.dense_value), neighbours enumerated by hand, the unified QP on the rooms'
own advice with every room policy enumerated (references.dense_hierarchical_qp).
"""

from __future__ import annotations

import numpy as np
import pytest
from references import dense_hierarchical_qp, dense_optimal_values, dense_value

from lecture_lib.envs.rooms import (
    N_FEATURES,
    flat_demonstrations,
    policy_suboptimality,
    room_advice,
    room_world,
)
from lecture_lib.irl.hierarchical import hierarchical_max_margin
from lecture_lib.mdp import optimal_actions

WORLD = room_world(3, 3, rng=2)


def _q(mdp, reward):
    """Q* from the dense optimal values: R(s) + gamma sum_s' P(s' | s, a) V*(s')."""
    v = dense_optimal_values(mdp, reward)
    return reward[:, None] + mdp.gamma * np.einsum("ast,t->sa", mdp.dense_transitions(), v)


def _optimal_policy(mdp, reward):
    """An optimal policy from the dense Q*, ties to the lowest action index.

    On the grid many moves tie in exact arithmetic (two shortest routes round a block);
    which of them np.argmax would pick is decided by the rounding of the dense solve. The
    learner's planner (value_iteration, lecture_lib.mdp.greedy_policy) sends such ties to
    the lowest index, and so does this reference: the first of the tied-best actions.
    """
    return np.argmax(optimal_actions(_q(mdp, reward)), axis=1)


def test_cells_have_the_constant_and_one_type_and_rooms_average_their_cells():
    phi = WORLD.features
    assert phi.shape == (WORLD.n**2, N_FEATURES)
    others = np.arange(WORLD.n**2) != WORLD.goal
    assert np.all(phi[others, 0] == 1.0) and np.all(phi[others, 1:].sum(axis=1) == 1.0)
    assert np.all(phi[WORLD.goal] == 0.0)
    n, size = WORLD.n, WORLD.room_size
    for room in range(WORLD.n_rooms**2):
        ri, rj = divmod(room, WORLD.n_rooms)
        cells = [(ri * size + a) * n + (rj * size + b) for a in range(size) for b in range(size)]
        expected = 0.0 if room == WORLD.goal_room else phi[cells].mean(axis=0)
        np.testing.assert_allclose(WORLD.room_features[room], expected, atol=1e-12)
    assert np.all(WORLD.w_true < 0.0)


def test_flat_demonstrations_take_optimal_actions_to_the_goal():
    q = _q(WORLD.mdp, WORLD.true_reward)
    demos = flat_demonstrations(WORLD, np.array([0, 5, 40]))
    for states, actions in zip(demos.states, demos.actions, strict=True):
        assert states[-1] == WORLD.goal
        for s, a in zip(states[:-1], actions, strict=True):
            if s != WORLD.goal:
                assert q[s, a] >= q[s].max() - 1e-9


def test_room_advice_is_optimal_at_the_room_level_and_greedy_at_the_cell_level():
    high, low = room_advice(WORLD, np.array([0, 7]), decisions_per_path=4, rng=0)
    room_reward = np.asarray(WORLD.aggregation @ WORLD.true_reward)
    for mdp, features, policy in high:
        np.testing.assert_allclose(features, WORLD.room_features)
        q = _q(mdp, room_reward)
        assert np.all(q[np.arange(mdp.n_states), policy] >= q.max(axis=1) - 1e-9)
    w = WORLD.w_true
    assert low.n_decisions > 0
    for j in range(low.n_decisions):
        chosen, alternatives = low[j]
        assert np.all(chosen @ w > alternatives @ w)


@pytest.mark.parametrize("seed", [0, 1])
def test_suboptimality_is_the_relative_return_gap_by_dense_solves(seed):
    world = room_world(2, 3, rng=seed)
    r = world.true_reward
    initial = np.full(world.n**2, 1.0 / world.n**2)
    best = initial @ dense_value(world.mdp, _optimal_policy(world.mdp, r), r)
    assert policy_suboptimality(world, world.w_true) == pytest.approx(0.0, abs=1e-9)
    w = np.zeros(N_FEATURES)
    w[0] = -1.0  # shortest paths: 26 cells have tied best moves, of different true return
    pi = _optimal_policy(world.mdp, world.features @ w)
    learned = initial @ dense_value(world.mdp, pi, r)
    assert policy_suboptimality(world, w) == pytest.approx((best - learned) / abs(best), abs=1e-6)


@pytest.mark.parametrize("seed", [0, 3])
def test_learner_on_room_advice_equals_the_fully_enumerated_qp(seed):
    # The chapter's pipeline on a world small enough to enumerate every room policy
    # (2 x 2 rooms: 4^4 policies, with wall moves that stay and an absorbing goal room).
    world = room_world(2, 2, rng=seed)
    starts = np.array([0, 5, 10])
    high, low = room_advice(world, starts, decisions_per_path=3, rng=seed)
    assert len(high) == 3 and low.n_decisions > 0
    pairs = [low[j] for j in range(low.n_decisions)]
    result = hierarchical_max_margin(high, low, C_high=10.0, C_low=10.0, tol=1e-8)
    w, eta, xi, objective = dense_hierarchical_qp(high, pairs, 10.0, 10.0)
    assert result.converged
    np.testing.assert_allclose(result.w, w, atol=1e-5)
    assert abs(result.objective - objective) <= 1e-5 * max(1.0, abs(objective))
    np.testing.assert_allclose(result.eta, eta, atol=1e-4)
    np.testing.assert_allclose(result.xi, xi, atol=1e-4)


def test_suboptimality_counts_a_policy_that_never_reaches_the_goal():
    # A learned reward with one positive cell type: its optimal policy stays on such a
    # cell forever, and the loss is that policy's true return by a dense solve (> 1 is
    # possible: staying forever costs more than the expert's whole path).
    world = room_world(2, 3, rng=0)
    kinds = np.argmax(world.features[:, 1:], axis=1) + 1
    w = -np.random.default_rng(0).uniform(0.0, 0.1, size=N_FEATURES)  # no tied paths
    w[0] = -1.0
    w[kinds[0]] = 2.0  # the type of cell 0 now has reward +1
    pi = _optimal_policy(world.mdp, world.features @ w)
    assert pi[0] not in _moves_off(world, 0)  # cell 0: stays (a move into a wall)
    r = world.true_reward
    initial = np.full(world.n**2, 1.0 / world.n**2)
    best = initial @ dense_value(world.mdp, _optimal_policy(world.mdp, r), r)
    learned = initial @ dense_value(world.mdp, pi, r)
    assert dense_value(world.mdp, pi, r)[0] == pytest.approx(r[0] / (1 - world.mdp.gamma))
    assert policy_suboptimality(world, w) == pytest.approx((best - learned) / abs(best), abs=1e-6)


def _moves_off(world, cell):
    """Actions that leave ``cell`` (up, down, left, right; a move off the grid stays)."""
    i, j = divmod(cell, world.n)
    steps = [(-1, 0), (1, 0), (0, -1), (0, 1)]
    n = world.n
    return [a for a, (di, dj) in enumerate(steps) if 0 <= i + di < n and 0 <= j + dj < n]
