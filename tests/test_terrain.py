"""Specification of lecture_lib.envs.terrain (chapter 09): features, body level, footsteps.

References are closed forms (planes), brute force over all cells within reach,
a heap-based Dijkstra written here, and rollouts of the MDP's own transitions.
"""

from __future__ import annotations

import heapq
import math

import numpy as np
import pytest

from lecture_lib.envs.terrain import (
    FEATURE_NAMES,
    STABILITY_LIMIT,
    WINDOWS,
    Quadruped,
    Terrain,
    body_grid,
    cross,
    expert_body_policy,
    feature_vocabulary,
    footstep_advice,
    footstep_cost,
    no_learning_weights,
    plan_body_path,
    plan_footsteps,
    policy_along_path,
    random_terrain,
    terrain_features,
)

SHAPE = (40, 80)
GRID = body_grid(SHAPE)


@pytest.mark.parametrize("height", [0.0, 3.0, -7.25])
def test_features_of_a_flat_terrain_are_zero_except_the_constant(height):
    terrain = Terrain(np.full(SHAPE, height))
    phi = terrain_features(terrain)
    assert phi.shape == (*SHAPE, 25) and len(FEATURE_NAMES) == 25
    assert FEATURE_NAMES[-1] == "constant"
    assert np.all(phi[..., :-1] == 0.0)
    assert np.all(phi[..., -1] == 1.0)
    vocabulary, names = feature_vocabulary(terrain)
    assert vocabulary.shape[-1] == len(names) and names[-1] == "constant"
    assert np.all(vocabulary[..., :-1] == 0.0)
    assert np.all(footstep_cost(terrain) == 0.0)


@pytest.mark.parametrize("slope", [0.25, 0.9])
def test_features_of_a_tilted_plane_match_the_closed_form(slope):
    """h = slope * x (x in cm): windows see the plane exactly away from the edges."""
    cell = 2.0
    cols = np.arange(SHAPE[1]) * cell
    terrain = Terrain(np.tile(slope * cols, (SHAPE[0], 1)), cell_size=cell)
    phi = terrain_features(terrain)
    inner = phi[10:30, 10:70]
    for w in WINDOWS:
        half = (w - 1) / 2
        values = {n: inner[..., FEATURE_NAMES.index(f"{n}_{w}")] for n in
                  ("slope_x", "slope_y", "rise", "drop", "std", "roughness")}  # fmt: skip
        step = slope * cell  # cm per cell
        np.testing.assert_allclose(values["slope_x"], slope, atol=1e-9)
        np.testing.assert_allclose(values["slope_y"], 0.0, atol=1e-9)
        np.testing.assert_allclose(values["rise"], step * half, atol=1e-9)
        np.testing.assert_allclose(values["drop"], step * half, atol=1e-9)
        # the heights over a w x w window: step * (offsets), std of uniform offsets
        np.testing.assert_allclose(values["std"], step * math.sqrt((w * w - 1) / 12), atol=1e-7)
        # roughness = sqrt(window variance - plane part), whose true value is 0: the root
        # of a cancellation between window sums of z^2 (centred |z| <= 72 cm, running sums
        # over <= 80 cells: rounding ~ 1e2 eps z^2 <= 1e-10) lifts it to ~1e-6. Compare the
        # residual variance itself, at a tolerance from that scale (no plane fit at all
        # would leave the window variance, step^2 (w^2 - 1) / 12 >= 0.16).
        z2 = (slope * np.ptp(cols) / 2) ** 2
        np.testing.assert_allclose(values["roughness"] ** 2, 0.0, atol=1e-10 * z2)
    # the true cost of a plane: (g / 0.8)^2, plus the edge term for a neighbour
    # 2 cm away and slope * 2 cm lower: max(0, e - 1.5) / 2.5
    expected = (slope / 0.8) ** 2 + max(0.0, slope * cell - 1.5) / 2.5
    np.testing.assert_allclose(footstep_cost(terrain)[10:30, 10:70], expected, atol=1e-9)


def test_a_narrow_trench_is_beyond_the_stability_limit():
    h = np.zeros(SHAPE)
    h[:, 40:43] = -10.0
    cost = footstep_cost(Terrain(h))
    assert np.all(cost[:, 40:43] > STABILITY_LIMIT)
    assert np.all(cost[:, :30] == 0.0) and np.all(cost[:, 55:] == 0.0)


def test_random_terrains_are_reproducible_and_the_training_kind_is_easier():
    a = random_terrain("test", shape=SHAPE, rng=4)
    b = random_terrain("test", shape=SHAPE, rng=4)
    np.testing.assert_array_equal(a.heights, b.heights)
    unstable = {
        kind: np.mean([(random_terrain(kind, rng=s).true_cost > 1).mean() for s in range(4)])
        for kind in ("train", "test")
    }
    assert unstable["train"] < 0.5 * unstable["test"]
    # the start and goal strips are flat
    assert np.all(a.heights[:, :8] == 0.0) and np.all(a.heights[:, -8:] == 0.0)


def test_body_aggregation_averages_each_footprint():
    A = GRID.aggregation.toarray()
    assert A.shape == (GRID.n_states, SHAPE[0] * SHAPE[1])
    sums = A.sum(axis=1)
    goal_column = np.arange(GRID.n_rows) * GRID.n_cols + GRID.goal_col
    others = np.setdiff1d(np.arange(GRID.n_cells), goal_column)
    np.testing.assert_allclose(sums[others], 1.0)
    assert np.all(sums[goal_column] == 0.0) and sums[GRID.goal_state] == 0.0
    # body cell (i, j): the block widened by the margin, clipped to the terrain
    i, j = 3, 5
    s = i * GRID.n_cols + j
    block, m = GRID.block, GRID.margin
    mask = np.zeros(SHAPE, dtype=bool)
    mask[
        max(0, i * block - m) : (i + 1) * block + m, max(0, j * block - m) : (j + 1) * block + m
    ] = True
    np.testing.assert_allclose(A[s].reshape(SHAPE), mask / mask.sum())


def _dijkstra(grid, cell_cost, step_cost):
    """Least cost to the goal column, tail-cell costs, 8 moves avoiding the outer rows."""
    start = grid.start
    best = {start: 0.0}
    heap = [(0.0, start)]
    while heap:
        d, s = heapq.heappop(heap)
        if d > best.get(s, np.inf):
            continue
        i, j = divmod(s, grid.n_cols)
        if j == grid.goal_col:
            return d
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                ni, nj = i + di, j + dj
                if (di, dj) == (0, 0) or not (1 <= ni < grid.n_rows - 1 and 0 <= nj < grid.n_cols):
                    continue
                t = ni * grid.n_cols + nj
                nd = d + cell_cost[s] + step_cost * math.hypot(di, dj)
                if nd < best.get(t, np.inf):
                    best[t] = nd
                    heapq.heappush(heap, (nd, t))
    raise AssertionError("goal not reached")


def test_body_path_is_a_least_cost_path_to_the_goal_column():
    terrain = random_terrain("test", shape=SHAPE, rng=2)
    reward = terrain.features @ np.random.default_rng(0).uniform(-1.0, 0.0, 25)
    path = plan_body_path(GRID, reward, step_cost=0.01)
    cost = np.maximum(-GRID.features(reward), 0.0)
    pts = np.array([divmod(int(s), GRID.n_cols) for s in path])
    steps = np.abs(np.diff(pts, axis=0))
    assert path[0] == GRID.start and pts[-1, 1] == GRID.goal_col
    assert np.all(steps.max(axis=1) == 1)
    total = cost[path[:-1]].sum() + 0.01 * np.hypot(steps[:, 0], steps[:, 1]).sum()
    assert abs(total - _dijkstra(GRID, cost, 0.01)) <= 1e-9


def test_policy_along_a_path_walks_it_in_the_mdp():
    terrain = random_terrain("train", shape=SHAPE, rng=1)
    path = plan_body_path(GRID, -(np.minimum(terrain.true_cost, 3.0) + 0.1))
    pi = policy_along_path(GRID, path)
    np.testing.assert_array_equal(pi, expert_body_policy(GRID, terrain))
    P = GRID.mdp.dense_transitions()
    s, visited = GRID.start, [GRID.start]
    for _ in range(len(path) + 3):
        s = int(np.argmax(P[pi[s], s]))
        visited.append(s)
    assert visited[: len(path) - 1] == path[:-1].tolist()
    assert visited[len(path) - 1] == GRID.goal_state  # entering the goal column
    assert all(v == GRID.goal_state for v in visited[len(path) - 1 :])


def test_footholds_are_the_best_cells_within_reach_of_their_targets():
    terrain = random_terrain("test", shape=SHAPE, rng=3)
    reward = terrain.features @ np.random.default_rng(1).normal(size=25)
    robot = Quadruped()
    path = plan_body_path(GRID, reward)
    plan = plan_footsteps(terrain, GRID, path, reward, robot=robot)
    rows, cols = np.mgrid[0 : SHAPE[0], 0 : SHAPE[1]]
    for k in range(len(plan)):
        target = plan.targets[k]
        near = np.hypot(rows - np.rint(target[0]), cols - np.rint(target[1])) <= robot.reach
        assert reward[tuple(plan.footholds[k])] == pytest.approx(reward[near].max())
    assert set(plan.feet[:4].tolist()) == {0, 1, 2, 3}  # a crawl gait: each foot in turn


def test_a_crossing_falls_exactly_where_a_foothold_is_unstable_and_adds_up_its_time():
    robot = Quadruped()
    for seed in range(3):
        terrain = random_terrain("test", shape=SHAPE, rng=10 + seed)
        crossing = cross(terrain, GRID, terrain.features @ no_learning_weights(), robot=robot)
        plan = crossing.footsteps
        truth = terrain.true_cost[plan.footholds[:, 0], plan.footholds[:, 1]]
        bad = np.flatnonzero(truth > STABILITY_LIMIT)
        assert crossing.fell == bool(bad.size)
        assert crossing.fall_step == (int(bad[0]) if bad.size else -1)
        last = len(plan) if not crossing.fell else crossing.fall_step + 1
        h = terrain.heights
        feet = {f: h[tuple(plan.start_feet[f])] for f in range(4)}
        seconds = 0.0
        for k in range(last):
            new = h[tuple(plan.footholds[k])]
            seconds += robot.step_time + robot.climb_time * abs(new - feet[plan.feet[k]])
            feet[plan.feet[k]] = new
        assert crossing.time == pytest.approx(seconds)


def test_no_learning_walks_straight_onto_the_nominal_targets():
    terrain = random_terrain("test", shape=SHAPE, rng=5)
    crossing = cross(terrain, GRID, terrain.features @ no_learning_weights())
    rows = {divmod(int(s), GRID.n_cols)[0] for s in crossing.path}
    assert rows == {divmod(GRID.start, GRID.n_cols)[0]}  # the straight line
    plan = crossing.footsteps
    # The targets of a straight walk lie exactly between four cells (x.5, x.5): on the
    # flat reward those four tie in reward and in distance, so "the nominal target" is any
    # cell nearest the target (which of the four comes first is a tie rule, not checked).
    distance = np.hypot(*(plan.footholds - plan.targets).T)
    nearest = np.hypot(*(np.rint(plan.targets) - plan.targets).T)
    assert np.all(distance <= nearest + 1e-9)


def test_footstep_advice_corrects_to_the_truly_best_candidate():
    terrain = random_terrain("train", shape=SHAPE, rng=0)
    plan = cross(terrain, GRID, terrain.features @ no_learning_weights()).footsteps
    data, cells = footstep_advice(terrain, plan, terrain.features, n_corrections=7, tolerance=0.05)
    truth = terrain.true_cost.ravel()
    flat = terrain.features.reshape(-1, 25)
    assert data.n_decisions == len(cells) <= 7
    for j, (expert, alternatives) in enumerate(cells):
        candidates = plan.candidates[int(data.extras["footstep"][j])]
        assert truth[expert] == truth[candidates].min()
        assert np.all(truth[alternatives] > truth[expert] + 0.05)
        chosen, alt = data[j]
        np.testing.assert_array_equal(chosen, flat[expert])
        np.testing.assert_array_equal(alt, flat[alternatives])
