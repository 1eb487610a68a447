"""Specification of lecture_lib.irl.paths against enumeration and dense references."""

from __future__ import annotations

import itertools
from concurrent.futures import ThreadPoolExecutor

import cvxpy as cp
import numpy as np
import pytest
from graph_cases import random_graph
from references import (
    central_difference,
    dense_edge_visits,
    dense_log_partition,
    dense_path_features,
    simple_paths,
)

from lecture_lib.irl.paths import (
    DivergentPartitionError,
    apprenticeship_paths,
    destination_pass,
    loss_augmented_costs,
    max_margin_paths,
    maxent_paths,
    path_log_probability,
    paths_log_likelihood,
)
from lecture_lib.planning import Graph, path_features, shortest_path


def enumerated(graph, source, target):
    """All paths source -> target of an acyclic graph, with their features (enumeration)."""
    paths = simple_paths(graph.tails, graph.heads, source, target)
    feats = np.array([dense_path_features(graph.tails, graph.heads, graph.features, p)
                      for p in paths])  # fmt: skip
    return paths, feats


def maxent_probabilities(feats, w):
    logits = -feats @ w
    p = np.exp(logits - logits.max())
    return p / p.sum()


# ------------------------------------------------------------------ MaxEnt


@pytest.mark.parametrize("seed", range(12))
def test_path_log_probability_equals_enumeration_on_acyclic_graphs(seed):
    graph = random_graph(seed, n=7, p=0.5, acyclic=True)
    w = np.random.default_rng(seed).normal(0.0, 1.5, graph.n_features)  # any sign on a DAG
    paths, feats = enumerated(graph, 0, 6)
    probs = maxent_probabilities(feats, w)
    got = np.array([path_log_probability(graph, w, p) for p in paths])
    np.testing.assert_allclose(got, np.log(probs), rtol=0, atol=1e-10)
    assert np.exp(got).sum() == pytest.approx(1.0, abs=1e-10)


@pytest.mark.parametrize("seed", range(8))
def test_expected_edge_visits_equal_enumeration_on_acyclic_graphs(seed):
    graph = random_graph(seed, n=7, p=0.5, acyclic=True)
    w = np.random.default_rng(seed).uniform(0.0, 2.0, graph.n_features)
    paths, feats = enumerated(graph, 1, 6)
    probs = maxent_probabilities(feats, w)
    counts = np.zeros(graph.n_edges)
    for p, path in zip(probs, paths, strict=True):
        counts[graph.edge_index(path[:-1], path[1:])] += p
    result = destination_pass(graph, graph.costs(w), 6, [1, 1], [0.25, 0.75])
    np.testing.assert_allclose(result.edge_visits, counts, rtol=0, atol=1e-12)
    np.testing.assert_allclose(result.expected_features, probs @ feats, rtol=0, atol=1e-12)
    assert result.backward_sweeps <= 2 and result.forward_sweeps <= 2  # exact in one sweep


@pytest.mark.parametrize("seed", range(10))
def test_cyclic_partition_function_and_visits_equal_a_dense_solve(seed):
    graph = random_graph(seed, n=8, p=0.4)
    costs = graph.costs(np.full(graph.n_features, 3.0)) + 0.5
    graph = Graph(
        graph.n_nodes, graph.tails, graph.heads, np.c_[graph.features, np.ones(graph.n_edges)]
    )
    costs = graph.costs(np.r_[np.full(graph.n_features - 1, 3.0), 0.5])
    target, source = 7, 0
    result = destination_pass(graph, costs, target, [source])
    want = dense_log_partition(graph.n_nodes, graph.tails, graph.heads, costs, target)
    np.testing.assert_allclose(result.log_partition, want, rtol=1e-10, atol=1e-10)
    visits = dense_edge_visits(graph.n_nodes, graph.tails, graph.heads, costs, source, target)
    np.testing.assert_allclose(result.edge_visits, visits, rtol=1e-9, atol=1e-12)
    into_target = graph.heads == target
    assert result.edge_visits[into_target].sum() == pytest.approx(1.0, abs=1e-10)


def test_path_probabilities_are_large_when_revisits_are_allowed():
    # two-node cycle 0 <-> 1, exit 1 -> 2: P(0 1 2) = (1 - a) with a = exp(-c01 - c10)
    graph = Graph(3, [0, 1, 1], [1, 0, 2], [[1.0], [1.0], [0.5]])
    w = np.array([2.0])
    a = np.exp(-4.0)
    assert path_log_probability(graph, w, [0, 1, 2]) == pytest.approx(np.log(1 - a), abs=1e-12)
    assert path_log_probability(graph, w, [0, 1, 0, 1, 2]) == pytest.approx(
        np.log(a * (1 - a)), abs=1e-12
    )


def spectral_radius(graph, costs, target):
    K = np.zeros((graph.n_nodes, graph.n_nodes))
    keep = graph.tails != target
    K[graph.tails[keep], graph.heads[keep]] = np.exp(-costs[keep])
    return np.abs(np.linalg.eigvals(K)).max()


@pytest.mark.parametrize("scale", [0.05, 0.2, 0.5])
def test_divergent_partition_function_is_refused(scale):
    graph = random_graph(4, n=8, p=0.6)
    costs = graph.costs(np.full(graph.n_features, scale))
    assert spectral_radius(graph, costs, 7) > 1.0  # independent: the series diverges
    with pytest.raises(DivergentPartitionError, match=r"^costs\b"):
        destination_pass(graph, costs, 7)


def test_zero_cost_cycle_and_negative_cycle_are_refused():
    graph = Graph(3, [0, 1, 1], [1, 0, 2], [[0.0], [0.0], [1.0]])
    with pytest.raises(DivergentPartitionError, match=r"^costs\b.*zero cost"):
        destination_pass(graph, graph.costs([1.0]), 2)
    graph = Graph(3, [0, 1, 1], [1, 0, 2], [[1.0], [1.0], [1.0]])
    with pytest.raises(DivergentPartitionError, match=r"^costs\b.*negative"):
        destination_pass(graph, np.array([-1.0, -1.0, 1.0]), 2)


def sample_demonstrations(graph, w, pairs, n, rng):
    demos = []
    for source, target in pairs:
        paths, feats = enumerated(graph, source, target)
        probs = maxent_probabilities(feats, w)
        demos += [np.array(paths[i]) for i in rng.choice(len(paths), size=n, p=probs)]
    return demos


@pytest.mark.parametrize("seed", range(4))
def test_maxent_optimum_matches_the_demonstrated_features(seed):
    graph = random_graph(seed, n=8, p=0.5, acyclic=True)
    rng = np.random.default_rng(seed)
    w_true = rng.uniform(0.5, 2.0, graph.n_features)
    demos = sample_demonstrations(graph, w_true, [(0, 7), (1, 7), (0, 5)], 15, rng)
    result = maxent_paths(graph, demos)
    assert result.converged
    expert = np.mean([dense_path_features(graph.tails, graph.heads, graph.features, d)
                      for d in demos], axis=0)  # fmt: skip
    # the model's expected features, recomputed by enumeration at the learned w
    model = np.mean(
        [maxent_probabilities(enumerated(graph, d[0], d[-1])[1], result.w)
         @ enumerated(graph, d[0], d[-1])[1] for d in demos], axis=0,
    )  # fmt: skip
    np.testing.assert_allclose(model, expert, rtol=0, atol=1e-4)
    np.testing.assert_allclose(result.mu, model, rtol=0, atol=1e-8)
    np.testing.assert_allclose(result.expert_mu, expert, atol=1e-12)
    np.testing.assert_allclose(result.reward, -graph.features @ result.w)


def test_maxent_on_a_cyclic_graph_matches_features():
    base = random_graph(5, n=8, p=0.3)
    graph = Graph(base.n_nodes, base.tails, base.heads, np.c_[base.features, np.ones(base.n_edges)])
    rng = np.random.default_rng(0)
    w_true = np.array([1.0, 0.5, 1.5, 1.0])
    costs = graph.costs(w_true)
    # sample by walking the MaxEnt policy pi(e | v) = exp(-c_e) Z_u / Z_v
    logz = destination_pass(graph, costs, 7).log_partition
    demos = []
    for source in [0, 0, 1, 2, 3] * 6:
        path = [source]
        while path[-1] != 7:
            v = path[-1]
            out = np.flatnonzero(graph.tails == v)
            p = np.exp(-costs[out] + logz[graph.heads[out]] - logz[v])
            path.append(int(graph.heads[out[rng.choice(out.size, p=p / p.sum())]]))
        demos.append(np.array(path))
    result = maxent_paths(graph, demos, l2=1e-3)
    assert result.converged
    expected = np.mean([dense_edge_visits(graph.n_nodes, graph.tails, graph.heads,
                                          result.costs, d[0], 7) @ graph.features
                        for d in demos], axis=0)  # fmt: skip
    # stationarity of mean(w @ F + log Z) + l2/2 |w|^2: E[F] = mean F(y_i) + l2 w
    np.testing.assert_allclose(expected, result.expert_mu + 1e-3 * result.w, atol=1e-4)


def test_log_likelihood_gradient_equals_finite_differences():
    graph = random_graph(2, n=7, p=0.5, acyclic=True)
    demos = [shortest_path(graph, graph.features[:, i], 0, 6) for i in range(3)]
    w = np.array([0.3, 1.1, 0.7])
    value, gradient = paths_log_likelihood(graph, w, demos)
    # step 1e-5, not the default 1e-6: the rounding of a central difference, ~ eps |f| / h,
    # was 2e-10 there (1/1000 of the tolerance); at 1e-5 it and the truncation are ~1e-11
    numeric = central_difference(lambda x: paths_log_likelihood(graph, x, demos)[0], w, 1e-5)
    np.testing.assert_allclose(gradient, numeric, rtol=1e-6, atol=1e-8)
    assert value == pytest.approx(np.mean([path_log_probability(graph, w, d) for d in demos]))


def test_an_executor_gives_the_serial_result():
    graph = random_graph(3, n=9, p=0.4, acyclic=True)
    demos = [shortest_path(graph, graph.features[:, i], s, t)
             for i in range(3) for s, t in [(0, 8), (1, 7), (2, 6)]]  # fmt: skip
    serial = paths_log_likelihood(graph, [1.0, 0.5, 2.0], demos)
    with ThreadPoolExecutor(2) as pool:
        parallel = paths_log_likelihood(graph, [1.0, 0.5, 2.0], demos, executor=pool, n_tasks=2)
    assert parallel[0] == pytest.approx(serial[0], abs=1e-13)
    np.testing.assert_allclose(parallel[1], serial[1], atol=1e-13)


# -------------------------------------------------------- max margin planning


def hamming(demo, path):
    """Demonstrated edges the path misses (both simple), counted from edge sets."""
    on = set(itertools.pairwise(demo))
    return len(on - set(itertools.pairwise(path)))


def reference_qp(graph, demos, C, prior=None):
    """The full QP over every enumerated simple path of every demonstration (cvxpy)."""
    w, xi = cp.Variable(graph.n_features), cp.Variable(len(demos))
    constraints = [w >= 0, xi >= 0]
    if prior is not None:
        constraints.append(np.asarray(prior) @ w >= 0)
    for i, demo in enumerate(demos):
        fi = dense_path_features(graph.tails, graph.heads, graph.features, demo)
        for path in simple_paths(graph.tails, graph.heads, int(demo[0]), int(demo[-1])):
            f = dense_path_features(graph.tails, graph.heads, graph.features, path)
            constraints.append(w @ (f - fi) >= hamming(list(demo), path) - xi[i])
    problem = cp.Problem(cp.Minimize(0.5 * cp.sum_squares(w) + C * cp.sum(xi)), constraints)
    problem.solve(solver=cp.CLARABEL)
    return problem.value, w.value


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("C", [0.1, 10.0])
def test_max_margin_equals_the_qp_over_all_enumerated_paths(seed, C):
    graph = random_graph(seed, n=6, p=0.4)
    rng = np.random.default_rng(seed)
    demos = [shortest_path(graph, graph.costs(rng.uniform(0, 1, 3)), 0, 5) for _ in range(2)]
    demos.append(shortest_path(graph, graph.costs(rng.uniform(0, 1, 3)), 1, 4))
    result = max_margin_paths(graph, demos, C=C, loss="hamming", tol=1e-7)
    assert result.converged
    value, _ = reference_qp(graph, demos, C)
    assert result.objective == pytest.approx(value, rel=1e-5, abs=1e-6)
    for i, demo in enumerate(demos):
        fi = path_features(graph, demo)
        for path in simple_paths(graph.tails, graph.heads, int(demo[0]), int(demo[-1])):
            margin = result.w @ (path_features(graph, path) - fi)
            assert margin >= hamming(list(demo), path) - result.xi[i] - 1e-6


def test_max_margin_with_a_prior_equals_the_reference_qp():
    graph = random_graph(7, n=6, p=0.5)
    demos = [shortest_path(graph, graph.costs([0.2, 1.0, 0.5]), 0, 5)]
    prior = [[1.0, -1.0, 0.0]]  # w0 >= w1
    result = max_margin_paths(graph, demos, C=5.0, prior=prior, tol=1e-7)
    value, _ = reference_qp(graph, demos, 5.0, prior)
    assert result.objective == pytest.approx(value, rel=1e-5, abs=1e-6)
    assert result.w[0] >= result.w[1] - 1e-7


@pytest.mark.parametrize("seed", range(3))
def test_subgradient_reaches_the_qp_optimum(seed):
    graph = random_graph(seed, n=6, p=0.4)
    demos = [shortest_path(graph, graph.costs([1.0, 0.3, 0.6]), 0, 5)]
    result = max_margin_paths(graph, demos, C=1.0, method="subgradient", max_iter=3000, tol=1e-3)
    value, _ = reference_qp(graph, demos, 1.0)
    assert result.objective == pytest.approx(value, rel=2e-3, abs=1e-4)
    assert result.history["lower_bound"][-1] <= value + 1e-8


@pytest.mark.parametrize("seed", range(6))
def test_loss_augmented_path_is_the_most_violated_enumerated_path(seed):
    graph = random_graph(seed, n=7, p=0.4)
    rng = np.random.default_rng(seed)
    w = rng.uniform(0, 1, 3)
    demo = shortest_path(graph, graph.costs(rng.uniform(0, 1, 3)), 0, 6)
    lengths = rng.uniform(0.5, 2.0, graph.n_edges)
    for loss, a in [("hamming", np.ones(graph.n_edges)), (lengths, lengths)]:
        path = shortest_path(graph, loss_augmented_costs(graph, graph.costs(w), demo, loss), 0, 6)

        def violation(p, a=a):
            on = graph.edge_index(demo[:-1], demo[1:])
            off = set(on.tolist()) - set(
                graph.edge_index(np.array(p[:-1]), np.array(p[1:])).tolist()
            )
            return a[list(off)].sum() - w @ (path_features(graph, p) - path_features(graph, demo))

        best = max(violation(p) for p in simple_paths(graph.tails, graph.heads, 0, 6))
        assert violation(list(path)) == pytest.approx(best, abs=1e-12)


# ------------------------------------------------------------- apprenticeship


@pytest.mark.parametrize("seed", range(4))
def test_apprenticeship_mixture_dominates_the_demonstrations(seed):
    graph = random_graph(seed, n=8, p=0.4)
    rng = np.random.default_rng(seed)
    demos = [shortest_path(graph, graph.costs(rng.uniform(0.2, 1, 3)), s, 7) for s in (0, 1, 2)]
    result = apprenticeship_paths(graph, demos, tol=1e-6)
    assert result.converged and result.n_iter <= 20
    expert = np.mean([path_features(graph, d) for d in demos], axis=0)
    assert np.all(result.mixture @ result.mus <= expert + 1e-5)
    # the returned paths are least-cost under the returned weights (brute force)
    for d, p in zip(demos, result.paths, strict=True):
        costs = graph.costs(result.w)
        best = min(sum(costs[graph.edge_index(np.array(q[:-1]), np.array(q[1:]))])
                   for q in simple_paths(graph.tails, graph.heads, int(d[0]), 7))  # fmt: skip
        assert costs[graph.edge_index(p[:-1], p[1:])].sum() == pytest.approx(best, abs=1e-12)


def test_demonstrations_must_be_paths_that_stop_at_the_target():
    graph = Graph(3, [0, 1, 1, 2], [1, 0, 2, 1], np.ones((4, 1)))
    with pytest.raises(ValueError, match=r"^demonstrations\[0\].*first arrival"):
        maxent_paths(graph, [[0, 1, 2, 1, 2]])
    with pytest.raises(ValueError, match=r"^demonstrations\[1\].*not joined"):
        max_margin_paths(graph, [[0, 1], [0, 2]])
    with pytest.raises(TypeError, match=r"^demonstrations\b"):
        max_margin_paths(graph, np.array([0, 1, 2]))
