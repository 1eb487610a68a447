"""Specification of lecture_lib.irl.action_paths against Bellman--Ford, enumeration, differences."""

from __future__ import annotations

import itertools
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
from graph_cases import random_graph
from references import (
    boltzmann_choices,
    central_difference,
    dense_cost_to_go,
    simple_paths,
)

from lecture_lib.irl.action_paths import (
    action_choice,
    action_log_likelihood,
    action_log_probabilities,
    action_log_probability,
    action_most_likely_paths,
    action_paths,
)


def edge_lookup(graph):
    return {
        (int(t), int(h)): e for e, (t, h) in enumerate(zip(graph.tails, graph.heads, strict=True))
    }


def reference_log_probability(graph, costs, path):
    """Sum of log Boltzmann choices along the path, from the dense reference."""
    pi = boltzmann_choices(graph.n_nodes, graph.tails, graph.heads, costs, int(path[-1]))
    lookup = edge_lookup(graph)
    return float(sum(np.log(pi[lookup[(int(a), int(b))]]) for a, b in itertools.pairwise(path)))


@pytest.mark.parametrize("seed", range(10))
@pytest.mark.parametrize("acyclic", [True, False])
def test_choices_are_boltzmann_in_q_star(seed, acyclic):
    graph = random_graph(seed, n=8, p=0.4, acyclic=acyclic)
    w = np.random.default_rng(seed).uniform(0.1, 2.0, graph.n_features)
    costs = graph.costs(w)
    for target in (graph.n_nodes - 1, 3):
        choice = action_choice(graph, costs, target)
        expected = boltzmann_choices(graph.n_nodes, graph.tails, graph.heads, costs, target)
        np.testing.assert_allclose(np.exp(choice.log_probabilities), expected, atol=1e-12)
        np.testing.assert_allclose(
            choice.distances,
            dense_cost_to_go(graph.n_nodes, graph.tails, graph.heads, costs, target),
            rtol=1e-12,
        )


@pytest.mark.parametrize("seed", range(8))
def test_path_probabilities_sum_to_one_and_match_the_reference(seed):
    graph = random_graph(seed, n=7, p=0.5, acyclic=True)
    w = np.random.default_rng(seed).uniform(0.1, 2.0, graph.n_features)
    paths = simple_paths(graph.tails, graph.heads, 0, 6)
    got = np.array([action_log_probability(graph, w, p) for p in paths])
    expected = [reference_log_probability(graph, graph.costs(w), p) for p in paths]
    np.testing.assert_allclose(got, expected, atol=1e-12)
    assert np.exp(got).sum() == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(action_log_probabilities(graph, w, [np.array(p) for p in paths]),
                               got, atol=1e-12)  # fmt: skip


@pytest.mark.parametrize("seed", range(8))
def test_most_likely_path_beats_every_enumerated_path(seed):
    graph = random_graph(seed, n=8, p=0.45, acyclic=True)
    w = np.random.default_rng(seed).uniform(0.1, 2.0, graph.n_features)
    sources = np.array([0, 1, 2])
    best = action_most_likely_paths(graph, w, 7, sources)
    for s, path in zip(sources, best, strict=True):
        candidates = simple_paths(graph.tails, graph.heads, int(s), 7)
        scores = [reference_log_probability(graph, graph.costs(w), p) for p in candidates]
        assert path[0] == s and path[-1] == 7
        assert action_log_probability(graph, w, path) == pytest.approx(max(scores), abs=1e-12)


@pytest.mark.parametrize("seed", range(6))
def test_log_likelihood_gradient_equals_central_differences(seed):
    graph = random_graph(seed, n=8, p=0.4, acyclic=seed % 2 == 0)
    rng = np.random.default_rng(seed)
    w = rng.uniform(0.3, 2.0, graph.n_features)
    demos = [np.array(p) for p in simple_paths(graph.tails, graph.heads, 0, 7)[:4]]
    demos += [np.array(p) for p in simple_paths(graph.tails, graph.heads, 1, 5)[:2]]
    value, gradient = action_log_likelihood(graph, w, demos)
    expected = np.mean([reference_log_probability(graph, graph.costs(w), d) for d in demos])
    # a mean of 6 sums of log-probabilities, |value| up to ~10: rounding ~1e-14
    assert value == pytest.approx(expected, rel=1e-12, abs=1e-12)
    # Step 1e-5: a central difference of a function of size ~10 evaluated to a few ulps
    # carries rounding ~ eps |f| / h (2e-9 at h = 1e-6, only 500x below atol); at 1e-5
    # it and the truncation are ~1e-10. The least-cost paths behind Q* are unique by
    # >= 0.07 in cost here, so a step of 1e-5 crosses no kink.
    numeric = central_difference(lambda x: action_log_likelihood(graph, x, demos)[0], w, 1e-5)
    np.testing.assert_allclose(gradient, numeric, atol=1e-6)


def sample_action_paths(graph, costs, source, target, n, rng):
    """Walks from the reference Boltzmann choices (independent of the library)."""
    pi = boltzmann_choices(graph.n_nodes, graph.tails, graph.heads, costs, target)
    out = []
    for _ in range(n):
        v, path = source, [source]
        while v != target:
            edges = np.flatnonzero((graph.tails == v) & (pi > 0))
            e = rng.choice(edges, p=pi[edges] / pi[edges].sum())
            v = int(graph.heads[e])
            path.append(v)
        out.append(np.array(path))
    return out


def test_maximum_likelihood_fits_at_least_as_well_as_the_true_weights():
    graph = random_graph(3, n=9, p=0.45, acyclic=True)
    rng = np.random.default_rng(0)
    w_true = rng.uniform(0.5, 2.0, graph.n_features)
    demos = sample_action_paths(graph, graph.costs(w_true), 0, 8, 300, rng)
    demos += sample_action_paths(graph, graph.costs(w_true), 2, 7, 300, rng)
    result = action_paths(graph, demos, tol=1e-7)
    assert result.converged
    assert result.log_likelihood >= action_log_likelihood(graph, w_true, demos)[0] - 1e-9
    # a local maximum over w >= 0: small feasible moves do not improve it
    f = result.log_likelihood
    for direction in np.eye(graph.n_features):
        for step in (1e-3, -1e-3):
            x = np.maximum(result.w + step * direction, 0.0)
            assert action_log_likelihood(graph, x, demos)[0] <= f + 1e-9
    np.testing.assert_allclose(
        np.exp(result.log_probabilities).prod() ** (1 / len(demos)),
        np.exp(result.log_likelihood),
        rtol=1e-9,
    )
    assert np.all(result.w >= 0) and result.history["objective"].size == result.n_iter + 1


def test_an_executor_gives_the_serial_answer():
    graph = random_graph(5, n=8, p=0.45)
    w = np.full(graph.n_features, 1.0)
    demos = [
        np.array(p) for t in (5, 6, 7) for p in simple_paths(graph.tails, graph.heads, 0, t)[:3]
    ]
    serial = action_log_likelihood(graph, w, demos)
    with ThreadPoolExecutor(2) as pool:
        pooled = action_log_likelihood(graph, w, demos, executor=pool, n_tasks=3)
        fit = action_paths(graph, demos, executor=pool, max_iter=5)
    assert pooled[0] == pytest.approx(serial[0], abs=1e-13)
    np.testing.assert_allclose(pooled[1], serial[1], atol=1e-13)
    assert fit.n_iter <= 5


def test_ridge_shrinks_the_weights():
    graph = random_graph(7, n=8, p=0.45, acyclic=True)
    demos = [np.array(p) for p in simple_paths(graph.tails, graph.heads, 0, 7)[:5]]
    free = action_paths(graph, demos, l2=1e-4, tol=1e-6)
    ridge = action_paths(graph, demos, l2=1.0, tol=1e-6)
    assert np.linalg.norm(ridge.w) < np.linalg.norm(free.w)
    # at the ridge optimum the projected gradient of the penalised objective vanishes
    _value, gradient = action_log_likelihood(graph, ridge.w, demos)
    g = -gradient + 1.0 * ridge.w
    assert np.all(np.abs(np.where((ridge.w > 0) | (g < 0), g, 0.0)) <= 1e-5 * 10)


def test_min_norm_point_of_a_convex_hull_by_hand():
    from lecture_lib.irl.action_paths import _min_norm_combination

    # the segment between (1, 0) and (0, 1): its closest point to 0 is the midpoint
    np.testing.assert_allclose(
        _min_norm_combination(np.array([[1.0, 0.0], [0.0, 1.0]])), [0.5, 0.5], atol=1e-9
    )
    # a kink: gradients (2, 1) and (-2, 1) on either side; the hull's closest point is (0, 1)
    np.testing.assert_allclose(
        _min_norm_combination(np.array([[2.0, 1.0], [-2.0, 1.0]])), [0.0, 1.0], atol=1e-9
    )
    np.testing.assert_allclose(_min_norm_combination(np.array([[3.0, 4.0]])), [3.0, 4.0])


def test_stationarity_is_the_gradient_at_a_smooth_optimum():
    graph = random_graph(4, n=8, p=0.45, acyclic=True)
    demos = [np.array(p) for p in simple_paths(graph.tails, graph.heads, 0, 7)[:6]]
    result = action_paths(graph, demos, l2=0.1, tol=1e-6, rng=0)
    assert result.converged and not result.stalled
    if result.gradient_norm <= 1e-6 * max(1.0, np.abs(result.expert_mu).max()):
        assert result.stationarity == result.gradient_norm
    assert result.stationarity <= result.gradient_norm + 1e-12
