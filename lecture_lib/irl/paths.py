"""Inverse optimal control on graphs: learning edge-cost weights from demonstrated paths.

The case-study chapters 07 (parking lot), 08 (route inference) and 09
(quadruped) learn the cost weights ``w`` of a planner from demonstrated
paths on a :class:`lecture_lib.planning.Graph`. Three learners:

* :func:`apprenticeship_paths` -- the method of Abbeel, Dolgov, Ng & Thrun
  (2008): Abbeel & Ng's apprenticeship learning with costs, ``w >= 0`` and
  prior constraints on ``w``;
* :func:`max_margin_paths` -- maximum margin planning (Ratliff, Bagnell &
  Zinkevich 2006) on a graph, by constraint generation or by the subgradient
  method;
* :func:`maxent_paths` -- maximum entropy inverse optimal control over paths
  (Ziebart, Maas, Bagnell & Dey 2008).

Sign convention
---------------
``w`` are **cost** weights: the cost of edge ``e`` is ``costs[e] =
features[e] @ w`` and a path costs ``w @ F(path)``; lower is better. The
results keep the library's field names (:class:`~lecture_lib.irl.result.IRLResult`):
``w`` the cost weights, ``reward = -costs`` the ``(E,)`` edge rewards in
the language of chapters 02--05, ``mu`` / ``expert_mu`` the learner's and
the demonstrations' mean path features ``(k,)``; ``policy`` is ``None``
(a path planner has no single policy; the planned paths are in ``paths``).

Demonstrations
--------------
A sequence of paths of one graph, each a 1-D int array of node indices with
at least two nodes, consecutive nodes joined by edges. Path ``i`` goes from
its first node (its source) to its last node (its target) and **ends at its
first arrival at the target**, as a trip does: the target appears only at the
end. Demonstrations on several graphs (chapter 07's training lots) are paths
of their :func:`lecture_lib.planning.disjoint_union`.

The MaxEnt passes, per destination (public for chapter 08)
----------------------------------------------------------
Under ``P(path) ∝ exp(-w @ F(path))`` among the paths from ``s`` to ``t``
(Ziebart et al. 2008, Eq. 1), the partition function ``Z_v = sum over paths
v -> t of exp(-cost)`` solves the linear system ``Z_t = 1``, ``Z_v =
sum_{e: v -> u} exp(-c_e) Z_u`` (edges out of ``t`` are never taken). It is
finite exactly when the series of paths converges; on a graph with cycles
that needs every cycle to be costly enough for the graph's branching.
:func:`destination_pass` solves it *scaled* so that nothing under- or
overflows: with ``d_v`` the least cost from ``v`` to ``t`` (Dijkstra; Bellman--
Ford if a cost is negative) it solves for ``Y_v = Z_v exp(d_v)``, whose
equation has weights ``exp(-(c_e + d_u - d_v)) <= 1`` (reduced costs are
``>= 0``) and whose solution is ``>= 1`` (the least-cost path alone gives 1);
``log Z_v = log Y_v - d_v``. The solver is Gauss--Seidel over the nodes in
the order "successors first": strongly connected components in reverse
topological order, and inside a component by increasing ``d``. On an acyclic
graph the first sweep is exact (a second sweep confirms it changes nothing);
on a cyclic one the sweeps increase ``Y`` monotonically to the solution and
stop when a geometric bound on the remaining error is below ``tol``
(relative). The forward pass (expected edge visits of the trips that end at
``t``, summed over their sources) solves the transposed system in the
reverse order with the same weights. A partition function that diverges (a
cycle of cost <= 0, or ``Y`` that grows without bound) is refused with a
:class:`DivergentPartitionError`. A destination's passes are independent of
the others', so :func:`paths_log_likelihood` spreads destinations over any
``concurrent.futures.Executor``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from concurrent.futures import Executor
from dataclasses import dataclass

import cvxpy as cp
import numba
import numpy as np
import scipy.optimize as opt
import scipy.sparse as sp
from scipy.sparse import csgraph

from lecture_lib._solvers import solve_cvxpy
from lecture_lib._validate import (
    check_array,
    check_bool,
    check_choice,
    check_executor,
    check_int,
    check_nonnegative,
    check_positive,
    check_tol,
)
from lecture_lib.irl.result import HistoryRecorder, IRLResult
from lecture_lib.planning import (
    Graph,
    _dijkstra_path,
    check_costs,
    check_graph,
    check_path,
    shortest_path,
)
from lecture_lib.ties import first_minimum

__all__ = [
    "ApprenticeshipPathsResult",
    "DestinationPass",
    "DivergentPartitionError",
    "MaxEntPathsResult",
    "MaxMarginPathsResult",
    "apprenticeship_paths",
    "check_demonstrations",
    "destination_pass",
    "loss_augmented_costs",
    "max_margin_paths",
    "maxent_paths",
    "path_log_probabilities",
    "path_log_probability",
    "paths_log_likelihood",
]


class DivergentPartitionError(ValueError):
    """The MaxEnt partition function over paths is infinite for these costs.

    On a graph with cycles the sum over all paths converges only when every
    cycle is costly enough for the graph's branching; raise the cost weights
    (or restrict them, e.g. ``nonnegative=True`` with features that make every
    edge cost something).
    """


# -------------------------------------------------------------- demonstrations


@dataclass(frozen=True)
class _Demo:
    nodes: np.ndarray  # (L,)
    edges: np.ndarray  # (L - 1,)
    source: int
    target: int


def check_demonstrations(graph: Graph, demonstrations: object) -> list[np.ndarray]:
    """Check demonstrated paths (module docstring) and return them as int64 arrays.

    Parameters
    ----------
    graph : Graph
    demonstrations : sequence of (L_i,) int arrays
        Each a path of ``graph`` with ``L_i >= 2`` nodes whose last node (the
        target) appears nowhere before the end.

    Returns
    -------
    list of (L_i,) int64 arrays
    """
    return [d.nodes for d in _parse_demonstrations(graph, demonstrations)]


def _parse_demonstrations(
    graph: Graph, demonstrations: object, name: str = "demonstrations"
) -> list[_Demo]:
    check_graph(graph)
    if isinstance(demonstrations, np.ndarray) and demonstrations.ndim == 1:
        if demonstrations.dtype != object:
            raise TypeError(
                f"{name}: expected a sequence of paths (arrays of nodes), got one 1-D array; "
                "wrap a single path in a list"
            )
    if isinstance(demonstrations, (str, bytes, dict, set)) or not isinstance(
        demonstrations, (Sequence, np.ndarray)
    ):
        raise TypeError(
            f"{name}: expected a sequence of paths, got {type(demonstrations).__name__}"
        )
    if len(demonstrations) == 0:
        raise ValueError(f"{name}: expected at least one path, got none")
    out = []
    for i, path in enumerate(demonstrations):
        label = f"{name}[{i}]"
        if np.ndim(path) != 1:
            raise ValueError(f"{label}: expected a 1-D array of node indices, got {path!r:.60}")
        nodes = check_path(graph, path, label)
        if nodes.size < 2:
            raise ValueError(f"{label}: expected a path of at least 2 nodes, got {nodes.size}")
        target = int(nodes[-1])
        early = np.flatnonzero(nodes[:-1] == target)
        if early.size:
            raise ValueError(
                f"{label}: reaches its target {target} at position {int(early[0])} before its "
                "end; a path ends at its first arrival at the target"
            )
        edges = graph.path_edges(nodes, label)
        out.append(_Demo(nodes, edges, int(nodes[0]), target))
    return out


def _demo_features(graph: Graph, demos: list[_Demo]) -> np.ndarray:
    return np.array([graph.features[d.edges].sum(axis=0) for d in demos])


# ------------------------------------------------------------ MaxEnt passes


@numba.njit(cache=True, nogil=True)
def _gauss_seidel_sweep(indptr, columns, weights, rhs, y, reverse):  # pragma: no cover
    """One sweep of ``y[v] = rhs[v] + sum_e weights[e] * y[columns[e]]`` over the rows.

    Rows in increasing order, or decreasing with ``reverse``. Returns the
    largest relative change of a row.
    """
    change = 0.0
    n = indptr.size - 1
    for i in range(n):
        v = n - 1 - i if reverse else i
        s = rhs[v]
        for e in range(indptr[v], indptr[v + 1]):
            s += weights[e] * y[columns[e]]
        if s > 0.0:
            c = abs(s - y[v]) / s
            if c > change:
                change = c
        y[v] = s
    return change


_OVERFLOW = 1e280


@numba.njit(cache=True, nogil=True)
def _sweep_until(indptr, columns, weights, rhs, y, tol, max_sweeps):  # pragma: no cover
    """Run the loop of :func:`_solve_sweeps` in compiled code (no per-sweep Python overhead).

    Returns ``(status, sweeps, change, contraction, top)``: status 0 converged,
    1 overflow (``top`` the largest value), 2 ``max_sweeps`` reached.
    """
    previous = -1.0
    last = np.nan  # the last two contraction ratios
    before = np.nan
    n_ratios = 0
    change = np.nan
    for sweep in range(1, max_sweeps + 1):
        change = _gauss_seidel_sweep(indptr, columns, weights, rhs, y, sweep % 2 == 0)
        top = 0.0
        for v in range(y.size):
            if not y[v] <= top:  # also catches NaN
                top = y[v]
        if not np.isfinite(top) or top > _OVERFLOW:
            return 1, sweep, change, last, top
        if change == 0.0:
            return 0, sweep, change, last, top
        if previous > 0.0:
            before = last
            last = change / previous
            n_ratios += 1
            if n_ratios >= 2:
                q = max(last, before)
                if q < 1.0 and change * q / (1.0 - q) <= tol:
                    return 0, sweep, change, q, top
        previous = change
    return 2, max_sweeps, change, last, 0.0


def _solve_sweeps(indptr, columns, weights, rhs, tol: float, max_sweeps: int, what: str):
    """Symmetric Gauss--Seidel on ``y = rhs + W y`` (``W >= 0`` in CSR), from ``y = 0``.

    Sweeps alternate between the given row order (exact in one sweep when it
    puts every row after the rows it reads, as on an acyclic graph) and its
    reverse (which carries what flows the other way). Stops when a geometric
    bound on the remaining relative error (the largest of the last two
    contraction ratios ``q``: ``change * q / (1 - q)``) is below ``tol``.
    """
    y = np.zeros(rhs.size)
    status, sweep, change, q, top = _sweep_until(
        indptr, columns, weights, rhs, y, float(tol), int(max_sweeps)
    )
    if status == 0:
        return y, sweep
    if status == 1:
        raise DivergentPartitionError(
            f"costs: the partition function of the {what} diverges (scaled value "
            f"{top:.3g} after {sweep} sweeps): cycles are too cheap for the graph's branching"
        )
    raise DivergentPartitionError(
        f"costs: the {what} did not converge in max_sweeps={max_sweeps} sweeps (relative change "
        f"{change:.3g}, contraction {q:.6f} per sweep): the partition function diverges or is "
        "at the edge of divergence"
    )


def _rows_in_order(indptr: np.ndarray, edges: np.ndarray, rows: np.ndarray, keep: np.ndarray):
    """CSR of the kept edges with its rows in the order ``rows``.

    ``edges[indptr[v]:indptr[v+1]]`` are row ``v``'s edges; returns the kept
    edge ids row after row and the new ``indptr``.
    """
    starts, lengths = indptr[rows], indptr[rows + 1] - indptr[rows]
    total = int(lengths.sum())
    offsets = np.repeat(starts - np.concatenate(([0], np.cumsum(lengths)[:-1])), lengths)
    ids = edges[offsets + np.arange(total)]
    kept = keep[ids]
    row_of = np.repeat(np.arange(rows.size), lengths)[kept]
    new_indptr = np.zeros(rows.size + 1, dtype=np.int64)
    np.cumsum(np.bincount(row_of, minlength=rows.size), out=new_indptr[1:])
    return ids[kept], new_indptr


@dataclass(frozen=True)
class DestinationPass:
    """MaxEnt quantities of one destination (:func:`destination_pass`).

    Attributes
    ----------
    target : int
    log_partition : (n,) float
        ``log Z_v``, the log of the sum of ``exp(-cost)`` over the paths from
        ``v`` that end at their first arrival at ``target`` (``0`` at the
        target, ``-inf`` where the target cannot be reached).
    distances : (n,) float
        Least cost ``d_v`` from ``v`` to the target (``inf`` if unreachable).
    edge_visits : (E,) float or None
        Expected number of times each edge is taken, summed over the trips
        given by ``sources`` and ``weights`` (``None`` without sources).
    expected_features : (k,) float or None
        ``edge_visits @ features``: the sum over those trips of ``E[F(path)]``.
    backward_sweeps, forward_sweeps : int
        Gauss--Seidel sweeps done (``forward_sweeps = 0`` without sources).
    """

    target: int
    log_partition: np.ndarray
    distances: np.ndarray
    edge_visits: np.ndarray | None
    expected_features: np.ndarray | None
    backward_sweeps: int
    forward_sweeps: int


def _potentials(graph: Graph, costs: np.ndarray, target: int) -> np.ndarray:
    reversed_graph = graph.matrix(costs, transpose=True)
    if costs.min() >= 0.0:
        return csgraph.dijkstra(reversed_graph, directed=True, indices=target)
    try:
        return csgraph.bellman_ford(reversed_graph, directed=True, indices=target)
    except csgraph.NegativeCycleError:
        raise DivergentPartitionError(
            f"costs: a cycle of negative cost reaches the target {target}; the partition "
            "function over paths diverges"
        ) from None


def destination_pass(
    graph: Graph,
    costs: object,
    target: int,
    sources: object = None,
    weights: object = None,
    *,
    tol: float = 1e-12,
    max_sweeps: int = 20_000,
) -> DestinationPass:
    """MaxEnt backward pass to ``target`` and, with ``sources``, the forward pass.

    The backward pass gives ``log Z_v`` for every node ``v``; the forward
    pass the expected edge visits of trips from ``sources`` to ``target``
    under ``P(path) ∝ exp(-sum of costs)`` (Ziebart et al. 2008, Algorithm 1,
    with paths that stop at their first arrival at the target), summed with
    ``weights``. Method, scaling and divergence test in the module docstring.
    The partition function must converge from every node that reaches the
    target (not only from the sources).

    Parameters
    ----------
    graph : Graph
    costs : (E,) float array
        Edge costs (``graph.costs(w)``); may be negative if no cycle is
        negative.
    target : int
    sources : (m,) int array, optional
        Trip starts (repeats allowed); each must reach the target and differ
        from it.
    weights : (m,) float array, optional
        Non-negative weight of each trip (default 1 each).
    tol : float
        Relative accuracy of the Gauss--Seidel solves.
    max_sweeps : int
        Cap on sweeps per solve; reaching it raises
        :class:`DivergentPartitionError`.

    Returns
    -------
    DestinationPass
    """
    c = check_array(costs, "costs", shape=(check_graph(graph).n_edges,))
    t = check_int(target, "target", minimum=0, maximum=graph.n_nodes - 1)
    tol = check_tol(tol)
    max_sweeps = check_int(max_sweeps, "max_sweeps", minimum=1)
    if sources is not None:
        src = check_array(sources, "sources", ndim=1, kind="int")
        if src.size and (src.min() < 0 or src.max() >= graph.n_nodes):
            raise ValueError(f"sources: node indices must be in [0, {graph.n_nodes})")
        if np.any(src == t):
            raise ValueError(f"sources: a source equals the target {t}")
        wts = (
            np.ones(src.size)
            if weights is None
            else check_array(weights, "weights", shape=(src.size,), minimum=0.0)
        )
    elif weights is not None:
        raise ValueError("weights: given without sources")

    n = graph.n_nodes
    d = _potentials(graph, c, t)
    relevant = np.isfinite(d)
    # Successors first: components in reverse topological order, then by distance,
    # the target first of all.
    order = np.lexsort((d, -graph.scc_labels, np.arange(n) != t))
    order = order[relevant[order]]
    m = order.size
    position = np.full(n, -1, dtype=np.int64)
    position[order] = np.arange(m)
    tails, heads = graph.tails, graph.heads
    keep = relevant[tails] & relevant[heads] & (tails != t)
    with np.errstate(invalid="ignore"):
        reduced = np.where(keep, np.maximum(c + d[heads] - d[tails], 0.0), np.inf)
    _refuse_free_cycles(graph, c, reduced, position, m, t)
    kernel = np.exp(-reduced)  # 0 on dropped edges
    # backward: y = e_target + K y, rows in `order` (the target is row 0)
    eb, indptr_b = _rows_in_order(graph.out_indptr, graph.out_edges, order, keep)
    rhs = np.zeros(m)
    rhs[0] = 1.0
    y, n_back = _solve_sweeps(
        indptr_b, position[heads[eb]], kernel[eb], rhs, tol, max_sweeps, f"backward pass to {t}"
    )
    log_partition = np.full(n, -np.inf)
    log_partition[order] = np.log(y) - d[order]

    visits = features = None
    n_fwd = 0
    if sources is not None:
        ps = position[src]
        if np.any(ps < 0):
            bad = int(src[np.flatnonzero(ps < 0)[0]])
            raise ValueError(f"sources: node {bad} cannot reach the target {t}")
        # forward: beta = b + K^T beta, predecessors first (the reverse order)
        reverse = order[::-1]
        ef, indptr_f = _rows_in_order(graph.in_indptr, graph.in_edges, reverse, keep)
        b = np.zeros(m)
        np.add.at(b, m - 1 - ps, wts / y[ps])
        beta, n_fwd = _solve_sweeps(
            indptr_f, m - 1 - position[tails[ef]], kernel[ef], b, tol, max_sweeps,
            f"forward pass to {t}",
        )  # fmt: skip
        beta = beta[::-1]  # back to the backward order's positions
        visits = np.zeros(graph.n_edges)
        visits[keep] = beta[position[tails[keep]]] * kernel[keep] * y[position[heads[keep]]]
        features = visits @ graph.features
    return DestinationPass(t, log_partition, d, visits, features, n_back, n_fwd)


def _refuse_free_cycles(graph, costs, reduced, position, m, target) -> None:
    """Raise if edges of zero reduced cost close a cycle (a cycle of zero cost).

    With costs ``>= 0`` a zero-reduced-cost edge ``v -> u`` has ``d_v = c_e +
    d_u``, so such a cycle can only use edges of (near) zero cost: only those
    are checked. With negative costs every zero-reduced-cost edge is.
    """
    free = reduced <= 1e-12 * (1.0 + np.abs(costs))
    if costs.min() >= 0.0:
        free &= costs <= 1e-12
    ids = np.flatnonzero(free)
    if not ids.size:
        return
    pt, ph = position[graph.tails[ids]], position[graph.heads[ids]]
    n_comp, _ = csgraph.connected_components(
        sp.csr_matrix((np.ones(ids.size), (pt, ph)), shape=(m, m)),
        directed=True,
        connection="strong",
    )
    if n_comp < m or np.any(pt == ph):
        raise DivergentPartitionError(
            f"costs: a cycle of zero cost reaches the target {target}; the partition function "
            "over paths diverges"
        )


def _destination_chunk(graph: Graph, costs: np.ndarray, jobs: list, tol: float, max_sweeps: int):
    """Worker: for each ``(target, sources)`` the sources' ``log Z`` and summed E[F]."""
    out = []
    for target, sources in jobs:
        p = destination_pass(graph, costs, target, sources, tol=tol, max_sweeps=max_sweeps)
        out.append((p.log_partition[sources], p.expected_features))
    return out


def _chunk_job(args):
    return _destination_chunk(*args)


def _likelihood_terms(
    graph: Graph,
    costs: np.ndarray,
    demos: list[_Demo],
    executor: Executor | None,
    tol: float,
    max_sweeps: int,
    n_tasks: int,
) -> tuple[np.ndarray, np.ndarray]:
    """``log Z_i`` of every demonstration and the sum over them of ``E_i[F]``."""
    targets = sorted({d.target for d in demos})
    members = {t: [i for i, d in enumerate(demos) if d.target == t] for t in targets}
    jobs = [(t, np.array([demos[i].source for i in members[t]])) for t in targets]
    if executor is None:
        results = _destination_chunk(graph, costs, jobs, tol, max_sweeps)
    else:
        size = max(1, math.ceil(len(jobs) / n_tasks))
        chunks = [jobs[i : i + size] for i in range(0, len(jobs), size)]
        args = [(graph, costs, chunk, tol, max_sweeps) for chunk in chunks]
        results = [r for part in executor.map(_chunk_job, args) for r in part]
    log_z = np.empty(len(demos))
    expected = np.zeros(graph.n_features)
    for t, (log_z_sources, feats) in zip(targets, results, strict=True):
        log_z[members[t]] = log_z_sources
        expected += feats
    return log_z, expected


def _projected_gradient(x: np.ndarray, g: np.ndarray) -> np.ndarray:
    """The gradient with the components that point out of ``x >= 0`` at a bound removed.

    Its max-norm is the optimality measure of a minimisation under ``x >= 0``
    (zero exactly at a stationary point of the bound-constrained problem).
    """
    return np.where((x > 0) | (g < 0), g, 0.0)


def path_log_probability(graph: Graph, w: object, path: object) -> float:
    """``log P(path)`` under ``P(path) ∝ exp(-w @ F(path))`` among the paths with its ends.

    The competing paths go from ``path[0]`` to ``path[-1]`` and end at their
    first arrival there (Ziebart et al. 2008, Eq. 1); so must ``path``.

    Parameters
    ----------
    graph : Graph
    w : (k,) float array
        Cost weights.
    path : (L,) int array, ``L >= 2``

    Returns
    -------
    float
        ``-w @ F(path) - log Z(path[0] -> path[-1])``.

    Raises
    ------
    DivergentPartitionError
        If the partition function is infinite for these costs.
    """
    costs = check_graph(graph).costs(w)
    (demo,) = _parse_demonstrations(graph, [path], "path")
    p = destination_pass(graph, costs, demo.target)
    return float(-costs[demo.edges].sum() - p.log_partition[demo.source])


def path_log_probabilities(
    graph: Graph,
    w: object,
    paths: object,
    *,
    executor: Executor | None = None,
    n_tasks: int = 16,
) -> np.ndarray:
    """:func:`path_log_probability` of many paths, one backward pass per distinct destination.

    Parameters
    ----------
    graph : Graph
    w : (k,) float array
        Cost weights.
    paths : sequence of (L_i,) int arrays, ``L_i >= 2``
    executor : concurrent.futures.Executor, optional
        Spreads the destinations over workers; default serial.
    n_tasks : int
        Number of tasks for ``executor``.

    Returns
    -------
    (n,) float
        ``log P(paths[i])``.
    """
    costs = check_graph(graph).costs(w)
    demos = _parse_demonstrations(graph, paths, "paths")
    executor = check_executor(executor)
    n_tasks = check_int(n_tasks, "n_tasks", minimum=1)
    targets = sorted({d.target for d in demos})
    jobs = [(t, np.zeros(0, dtype=np.int64)) for t in targets]
    if executor is None:
        results = _log_partition_chunk(graph, costs, jobs)
    else:
        size = max(1, math.ceil(len(jobs) / n_tasks))
        args = [(graph, costs, jobs[i : i + size]) for i in range(0, len(jobs), size)]
        results = [r for part in executor.map(_log_partition_job, args) for r in part]
    log_z = dict(zip(targets, results, strict=True))
    return np.array([-costs[d.edges].sum() - log_z[d.target][d.source] for d in demos])


def _log_partition_chunk(graph: Graph, costs: np.ndarray, jobs: list) -> list[np.ndarray]:
    return [destination_pass(graph, costs, t).log_partition for t, _ in jobs]


def _log_partition_job(args):
    return _log_partition_chunk(*args)


def paths_log_likelihood(
    graph: Graph,
    w: object,
    demonstrations: object,
    *,
    executor: Executor | None = None,
    n_tasks: int = 16,
) -> tuple[float, np.ndarray]:
    """Mean log-likelihood of demonstrated paths and its gradient in ``w``.

    ``L(w) = (1/n) sum_i log P(y_i) = -(1/n) sum_i [w @ F(y_i) + log Z_i(w)]``
    and ``grad L = (1/n) sum_i (E_i[F] - F(y_i))`` (Ziebart et al. 2008, Eq. 6),
    one backward and one forward pass per distinct destination
    (:func:`destination_pass`), batched over the trips that share it.

    Parameters
    ----------
    graph : Graph
    w : (k,) float array
        Cost weights.
    demonstrations : sequence of paths
    executor : concurrent.futures.Executor, optional
        Spreads the destinations over workers (a process pool, a thread pool,
        or a dask ``Client.get_executor()``); default: serial.
    n_tasks : int
        Number of tasks the destinations are split into for ``executor``.

    Returns
    -------
    value : float
    gradient : (k,) float
    """
    costs = check_graph(graph).costs(w)
    demos = _parse_demonstrations(graph, demonstrations)
    executor = check_executor(executor)
    n_tasks = check_int(n_tasks, "n_tasks", minimum=1)
    log_z, expected = _likelihood_terms(graph, costs, demos, executor, 1e-12, 20_000, n_tasks)
    feats = _demo_features(graph, demos)
    value = float(np.mean(-feats @ np.asarray(w, dtype=float) - log_z))
    return value, expected / len(demos) - feats.mean(axis=0)


# ------------------------------------------------------------------ results


@dataclass(frozen=True, kw_only=True)
class MaxEntPathsResult(IRLResult):
    """Result of :func:`maxent_paths` (the :class:`IRLResult` fields, then these).

    ``w`` cost weights; ``reward = -costs``; ``mu`` the model's mean expected
    path features, ``expert_mu`` the demonstrations' mean; ``policy`` None.

    Attributes
    ----------
    costs : (E,) float
    log_likelihood : float
        Mean log-probability of the demonstrations at ``w``.
    log_probabilities : (n,) float
        ``log P(y_i)`` of each demonstration.
    gradient_norm : float
        Max-norm of the (projected) gradient of the objective at ``w``.
    """

    costs: np.ndarray
    log_likelihood: float
    log_probabilities: np.ndarray
    gradient_norm: float


@dataclass(frozen=True, kw_only=True)
class MaxMarginPathsResult(IRLResult):
    """Result of :func:`max_margin_paths` (the :class:`IRLResult` fields, then these).

    Attributes
    ----------
    costs : (E,) float
        ``features @ w``.
    xi : (n,) float
        Slack of each demonstration.
    objective : float
        ``0.5 ||w||^2 + C sum_i xi_i``.
    paths : tuple of (L,) int arrays
        For each demonstration, the least-cost path between its ends under
        ``costs`` (no loss).
    constraints : tuple of tuples of paths
        For each demonstration, the competing paths found (the working set of
        constraint generation; the distinct loss-augmented paths met by the
        subgradient method).
    """

    costs: np.ndarray
    xi: np.ndarray
    objective: float
    paths: tuple
    constraints: tuple


@dataclass(frozen=True, kw_only=True)
class ApprenticeshipPathsResult(IRLResult):
    """Result of :func:`apprenticeship_paths` (the :class:`IRLResult` fields, then these).

    ``w`` are the cost weights of the iterate whose planned features exceed
    the demonstrations' least (``best``); ``mu`` its mean planned features.

    Attributes
    ----------
    costs : (E,) float
    ws : (J, k) float
        The cost weights used at each planning iteration (``ws[0] = w0``).
    mus : (J, k) float
        Mean planned path features at each iteration.
    mixture : (J,) float
        The final QP's ``lambda``: the mixture of iterates closest to
        dominating the demonstrations.
    best : int
        Index of the returned iterate.
    paths : tuple of (L,) int arrays
        The planned paths of iterate ``best``, one per demonstration.
    """

    costs: np.ndarray
    ws: np.ndarray
    mus: np.ndarray
    mixture: np.ndarray
    best: int
    paths: tuple


# -------------------------------------------------------------- MaxEnt learner


def _feasible_start(graph, demos, feats_mean, nonnegative):
    """``w = 0`` on an acyclic graph; else ``s * 1`` with ``s`` doubled until ``Z`` converges."""
    k = graph.n_features
    if graph.is_acyclic:
        return np.zeros(k)
    scale = 1.0 / max(float(np.mean(graph.features[graph.features > 0])), 1e-12)
    for _ in range(60):
        w = np.full(k, scale)
        try:
            for t in {d.target for d in demos}:
                destination_pass(graph, graph.features @ w, t)
            return w
        except DivergentPartitionError:
            scale *= 2.0
    raise DivergentPartitionError(
        "w0: found no cost weights with a finite partition function (an edge with all "
        "features zero on a cycle makes it infinite for every w); pass w0"
    )


def maxent_paths(
    graph: Graph,
    demonstrations: object,
    *,
    l2: float = 0.0,
    w0: object = None,
    nonnegative: bool = False,
    tol: float = 1e-6,
    max_iter: int = 500,
    executor: Executor | None = None,
    progress: bool = False,
) -> MaxEntPathsResult:
    """Maximum entropy inverse optimal control over paths (Ziebart et al. 2008).

    Maximises the mean log-likelihood of the demonstrated paths under
    ``P(path) ∝ exp(-w @ F(path))`` among the paths with the same source and
    target (ending at their first arrival at the target), minus ``l2/2
    ||w||^2``. The objective is concave; its gradient is ``mean_i (E_i[F] -
    F(y_i)) - l2 w``, so at the optimum (``l2 = 0``) the model's expected
    path features equal the demonstrations' mean. L-BFGS-B (scipy) does the
    steps; :func:`destination_pass` the passes.

    Parameters
    ----------
    graph : Graph
    demonstrations : sequence of paths
    l2 : float
        Ridge weight ``>= 0`` (``0``: plain maximum likelihood, which exists
        only if the demonstrations' mean features are inside the convex hull
        of the paths' features).
    w0 : (k,) float array, optional
        Start; default ``0`` on an acyclic graph, else the smallest ``s * 1``
        (``s`` doubling) with a finite partition function.
    nonnegative : bool
        Constrain ``w >= 0`` (costs stay non-negative).
    tol : float
        Converged when the max-norm of the (projected) gradient is ``<= tol *
        max(1, ||mean F(y_i)||_inf)``.
    max_iter : int
        Cap on L-BFGS-B iterations.
    executor : concurrent.futures.Executor, optional
        Spreads the per-destination passes (:func:`paths_log_likelihood`).
    progress : bool
        Show a tqdm bar of iterations.

    Returns
    -------
    MaxEntPathsResult
    """
    start_time = time.perf_counter()
    demos = _parse_demonstrations(graph, demonstrations)
    l2 = check_nonnegative(l2, "l2")
    nonnegative = check_bool(nonnegative, "nonnegative")
    tol = check_tol(tol)
    max_iter = check_int(max_iter, "max_iter", minimum=1)
    executor = check_executor(executor)
    progress = check_bool(progress, "progress")
    k = graph.n_features
    feats = _demo_features(graph, demos)
    expert_mu = feats.mean(axis=0)
    if w0 is None:
        w = _feasible_start(graph, demos, expert_mu, nonnegative)
    else:
        w = check_array(w0, "w0", shape=(k,), minimum=0.0 if nonnegative else None)
    scale = max(1.0, float(np.abs(expert_mu).max()))
    n = len(demos)
    cache: dict = {}

    def evaluate(x: np.ndarray):
        key = x.tobytes()
        if key not in cache:
            costs = graph.features @ x
            try:
                log_z, expected = _likelihood_terms(
                    graph, costs, demos, executor, 1e-12, 20_000, 16
                )
            except DivergentPartitionError:
                cache.clear()
                cache[key] = (np.inf, np.zeros(k), None, None)
                return cache[key]
            f = float(np.mean(feats @ x + log_z) + 0.5 * l2 * x @ x)
            g = expert_mu - expected / n + l2 * x
            cache.clear()
            cache[key] = (f, g, log_z, expected / n)
        return cache[key]

    def projected(x, g):
        return _projected_gradient(x, g) if nonnegative else g

    f0, g0, _, _ = evaluate(w)
    if not np.isfinite(f0):
        raise DivergentPartitionError("w0: the partition function diverges at the start point")
    history = HistoryRecorder()
    history.record(objective=f0, gradient_norm=float(np.abs(projected(w, g0)).max()))
    bar = _progress_bar(progress, max_iter, "maxent_paths")

    def callback(x):
        f, g, _, _ = evaluate(x)
        history.record(objective=f, gradient_norm=float(np.abs(projected(x, g)).max()))
        if bar is not None:
            bar.update(1)
        if history.as_dict()["gradient_norm"][-1] <= tol * scale:
            raise StopIteration

    def fun(x):
        f, g, _, _ = evaluate(x)
        return (1e300, g) if not np.isfinite(f) else (f, g)

    w = _lbfgs(fun, w, nonnegative=nonnegative, max_iter=max_iter, callback=callback, bar=bar)
    _, g, log_z, mu = evaluate(w)
    gnorm = float(np.abs(projected(w, g)).max())
    costs = graph.features @ w
    log_p = -feats @ w - log_z
    return MaxEntPathsResult(
        w=w,
        reward=-costs,
        policy=None,
        mu=mu,
        expert_mu=expert_mu,
        converged=gnorm <= tol * scale,
        n_iter=len(history) - 1,
        history=history.as_dict(),
        method="maxent_paths",
        seconds=time.perf_counter() - start_time,
        costs=costs,
        log_likelihood=float(log_p.mean()),
        log_probabilities=log_p,
        gradient_norm=gnorm,
    )


def _lbfgs(fun, w, *, nonnegative: bool, max_iter: int, callback, bar) -> np.ndarray:
    """L-BFGS-B from ``w`` (bounds ``w >= 0`` if ``nonnegative``); returns the last iterate.

    scipy's own stopping tests are off (``gtol = ftol = 0``): the learner's
    ``callback`` decides, ending the run at an iterate by raising
    ``StopIteration`` (scipy >= 1.11), from the learner's optimality measure.
    """
    try:
        result = opt.minimize(
            fun,
            w,
            jac=True,
            method="L-BFGS-B",
            bounds=[(0.0, None)] * w.size if nonnegative else None,
            callback=callback,
            options={"maxiter": max_iter, "gtol": 0.0, "ftol": 0.0, "maxcor": 20},
        )
    finally:
        if bar is not None:
            bar.close()
    return np.asarray(result.x, dtype=float)


def _progress_bar(progress: bool, total: int, desc: str):
    if not progress:
        return None
    from tqdm.auto import tqdm

    return tqdm(total=total, desc=desc)


# -------------------------------------------------------- max margin planning


def _loss_vector(graph: Graph, loss: object) -> np.ndarray:
    if isinstance(loss, str):
        check_choice(loss, "loss", ("hamming",))
        return np.ones(graph.n_edges)
    return check_array(loss, "loss", shape=(graph.n_edges,), minimum=0.0)


def loss_augmented_costs(
    graph: Graph, costs: object, demonstration: object, loss: object = "hamming"
) -> np.ndarray:
    """Edge costs whose least-cost path is the most violated margin constraint.

    The margin of a path ``y`` against a demonstration ``y_i`` is the loss
    ``L_i(y) = sum_{e in y_i} a_e (n_e(y_i) - n_e(y))``, with ``n_e`` the
    number of times a path takes edge ``e`` and ``a_e >= 0`` the loss of
    missing a demonstrated edge (``loss="hamming"``: ``a_e = 1``, so for simple
    paths ``L_i`` counts the demonstrated edges ``y`` misses; an ``(E,)``
    array: e.g. edge lengths, the demonstrated distance not covered). It is
    ``0`` at ``y = y_i``, and linear in the edge counts, so

    ``max_y [L_i(y) - w @ F(y)] = const - min_y sum_{e in y} (costs[e] + a_e 1[e in y_i])``:

    loss-augmented planning **adds** ``a_e`` to the demonstrated edges rather
    than subtracting a loss from the others. With ``costs >= 0`` the
    augmented costs are ``>= 0`` too, so it is an ordinary shortest-path
    problem with no negative cycle (Dijkstra applies), unlike the usual
    ``costs - loss`` of Ratliff et al. (2006) with a loss on every edge not
    demonstrated.

    Parameters
    ----------
    graph : Graph
    costs : (E,) float array, ``>= 0``
    demonstration : (L,) int array, a path
    loss : "hamming" or (E,) float array ``>= 0``

    Returns
    -------
    (E,) float
    """
    c = check_costs(graph, costs)
    (demo,) = _parse_demonstrations(graph, [demonstration], "demonstration")
    a = _loss_vector(graph, loss)
    out = c.copy()
    on = np.unique(demo.edges)
    out[on] += a[on]
    return out


def _check_prior(prior: object, k: int) -> np.ndarray:
    if prior is None:
        return np.zeros((0, k))
    return check_array(prior, "prior", ndim=2, shape=(None, k))


def _margin_data(graph, demos, a):
    """Per demonstration: its features, its loss vector ``a_i`` and ``a_i @ n(y_i)``."""
    out = []
    for d in demos:
        ai = np.zeros(graph.n_edges)
        on = np.unique(d.edges)
        ai[on] = a[on]
        counts = np.bincount(d.edges, minlength=graph.n_edges)
        out.append((graph.features[d.edges].sum(axis=0), ai, float(ai @ counts)))
    return out


def _competitor(graph, w, demo, data):
    """Find the most violated path for one demonstration: (path, features, loss, hinge)."""
    feats_i, ai, ai_demo = data
    costs = graph.features @ w
    path = _planned(graph, costs + ai, demo)
    edges = graph.edge_index(path[:-1], path[1:])
    feats = graph.features[edges].sum(axis=0)
    loss = ai_demo - float(ai[edges].sum())
    hinge = loss - float(w @ (feats - feats_i))
    return path, feats, loss, hinge


def _margin_qp(k, n, C, prior, rows):
    """``min 0.5||w||^2 + C sum xi`` s.t. rows ``(i, dF, L)``: ``w @ dF >= L - xi_i``."""
    w = cp.Variable(k)
    xi = cp.Variable(n)
    constraints = [w >= 0, xi >= 0]
    if prior.shape[0]:
        constraints.append(prior @ w >= 0)
    if rows:
        D = np.array([r[1] for r in rows])
        L = np.array([r[2] for r in rows])
        E = np.zeros((len(rows), n))
        E[np.arange(len(rows)), [r[0] for r in rows]] = 1.0
        constraints.append(D @ w + E @ xi >= L)
    problem = cp.Problem(cp.Minimize(0.5 * cp.sum_squares(w) + C * cp.sum(xi)), constraints)
    solve_cvxpy(problem, "max_margin_paths")
    w_value = np.maximum(np.asarray(w.value, dtype=float), 0.0)
    xi_value = np.maximum(np.asarray(xi.value, dtype=float), 0.0)
    return w_value, xi_value


def _planned(graph: Graph, costs: np.ndarray, demo: _Demo) -> np.ndarray:
    """Least-cost path between a demonstration's ends; the costs are the learner's own.

    The demonstration is itself a candidate, so no better path costs more than
    it: Dijkstra's search is cut off there (exact, and much less of a large
    graph, such as a union of lots, is expanded).
    """
    bound = float(costs[demo.edges].sum())
    path = _dijkstra_path(graph, costs, demo.source, demo.target, bound * (1 + 1e-9) + 1e-12)
    if path is None:  # pragma: no cover - a demonstration proves the target reachable
        raise RuntimeError("the target of a demonstration is unreachable")
    return path


def _same_path(a: np.ndarray, b: np.ndarray) -> bool:
    return a.size == b.size and bool(np.all(a == b))


def max_margin_paths(
    graph: Graph,
    demonstrations: object,
    *,
    C: float = 1.0,
    loss: object = "hamming",
    prior: object = None,
    method: str = "constraint_generation",
    tol: float = 1e-6,
    max_iter: int = 200,
    progress: bool = False,
) -> MaxMarginPathsResult:
    """Maximum margin planning on a graph (Ratliff, Bagnell & Zinkevich 2006).

    Solves, over cost weights ``w`` and one slack per demonstration,

    ``min 0.5 ||w||^2 + C sum_i xi_i``
    ``s.t. w @ F(y) >= w @ F(y_i) + L_i(y) - xi_i`` for every path ``y`` from
    ``y_i``'s source to its target, ``xi >= 0``, ``w >= 0`` and ``prior @ w >= 0``,

    with the loss ``L_i`` of :func:`loss_augmented_costs`. **Why no negative
    cycles**: ``w >= 0`` and non-negative features keep the costs ``features
    @ w >= 0``, and the loss is written so that loss-augmented planning adds
    ``a_e >= 0`` to the demonstrated edges (it never subtracts), so the most
    violated constraint is a shortest path with non-negative costs, solved
    exactly by Dijkstra. For the same reason a path that revisits a node is
    never more violated than its loop-free shortcut, so the constraints over
    all paths and over simple paths give the same solution.

    Parameters
    ----------
    graph : Graph
    demonstrations : sequence of paths
    C : float
        Price of slack, ``> 0``.
    loss : "hamming" or (E,) float array
        Loss ``a_e`` of missing demonstrated edge ``e`` (see
        :func:`loss_augmented_costs`).
    prior : (m, k) float array, optional
        Prior constraints ``prior @ w >= 0`` (e.g. a row ``+1`` on "reverse
        length" and ``-1`` on "forward length": reversing costs at least as
        much as driving forward).
    method : "constraint_generation" or "subgradient"
        Constraint generation (chapter 03's algorithm: solve the QP over the
        paths found so far, add each demonstration's most violated path,
        stop when none is violated by more than ``tol``) or the projected
        subgradient method on ``0.5||w||^2 + C sum_i max_y [L_i(y) - w @ (F(y)
        - F(y_i))]`` with steps ``1/t`` (the objective is 1-strongly convex),
        stopping when the best value is within ``tol`` (relative) of a lower
        bound from strong convexity.
    tol : float
    max_iter : int
    progress : bool

    Returns
    -------
    MaxMarginPathsResult
    """
    start_time = time.perf_counter()
    demos = _parse_demonstrations(graph, demonstrations)
    C = check_positive(C, "C")
    a = _loss_vector(graph, loss)
    prior_matrix = _check_prior(prior, graph.n_features)
    method = check_choice(method, "method", ("constraint_generation", "subgradient"))
    tol = check_tol(tol)
    max_iter = check_int(max_iter, "max_iter", minimum=1)
    progress = check_bool(progress, "progress")
    k, n = graph.n_features, len(demos)
    data = _margin_data(graph, demos, a)
    found: list[list[tuple[np.ndarray, np.ndarray, float]]] = [[] for _ in demos]
    history = HistoryRecorder()
    bar = _progress_bar(progress, max_iter, "max_margin_paths")
    converged = False
    w, xi = np.zeros(k), np.zeros(n)
    try:
        if method == "constraint_generation":
            for _ in range(max_iter):
                rows = [
                    (i, feats - data[i][0], margin)
                    for i in range(n)
                    for _, feats, margin in found[i]
                ]
                w, xi = _margin_qp(k, n, C, prior_matrix, rows)
                lower = 0.5 * w @ w + C * xi.sum()
                worst, added, hinges = -np.inf, 0, np.zeros(n)
                for i, demo in enumerate(demos):
                    path, feats, margin, hinge = _competitor(graph, w, demo, data[i])
                    hinges[i] = max(hinge, 0.0)
                    worst = max(worst, hinge - xi[i])
                    if hinge - xi[i] > tol and not any(_same_path(p, path) for p, _, _ in found[i]):
                        found[i].append((path, feats, margin))
                        added += 1
                upper = 0.5 * w @ w + C * hinges.sum()
                history.record(
                    objective=lower,
                    max_violation=worst,
                    n_added=added,
                    lower_bound=lower,
                    upper_bound=upper,
                )
                if bar is not None:
                    bar.update(1)
                if worst <= tol:
                    converged = True
                    break
                if added == 0:
                    break  # the most violated paths are in the QP already: solver accuracy
            objective = 0.5 * w @ w + C * xi.sum()
        else:
            w, xi, objective, converged = _mmp_subgradient(
                graph, demos, data, found, C, prior_matrix, tol, max_iter, history, bar
            )
    finally:
        if bar is not None:
            bar.close()
    costs = graph.features @ w
    planned = tuple(shortest_path(graph, costs, d.source, d.target) for d in demos)
    mu = np.mean([graph.features[graph.edge_index(p[:-1], p[1:])].sum(axis=0) for p in planned], 0)
    return MaxMarginPathsResult(
        w=w,
        reward=-costs,
        policy=None,
        mu=mu,
        expert_mu=np.mean([d[0] for d in data], axis=0),
        converged=converged,
        n_iter=len(history),
        history=history.as_dict(),
        method=method,
        seconds=time.perf_counter() - start_time,
        costs=costs,
        xi=xi,
        objective=float(objective),
        paths=planned,
        constraints=tuple(tuple(p for p, _, _ in f) for f in found),
    )


def _project(w: np.ndarray, prior: np.ndarray) -> np.ndarray:
    """Euclidean projection onto ``{w >= 0, prior @ w >= 0}``."""
    if not prior.shape[0]:
        return np.maximum(w, 0.0)
    v = cp.Variable(w.size)
    problem = cp.Problem(cp.Minimize(cp.sum_squares(v - w)), [v >= 0, prior @ v >= 0])
    solve_cvxpy(problem, "max_margin_paths")
    return np.maximum(np.asarray(v.value, dtype=float), 0.0)


def _mmp_subgradient(graph, demos, data, found, C, prior, tol, max_iter, history, bar):
    k, n = graph.n_features, len(demos)
    w = np.zeros(k)
    best = (np.inf, w, np.zeros(n))
    lower = -np.inf
    converged = False
    for t in range(1, max_iter + 1):
        g = w.copy()
        hinges = np.zeros(n)
        for i, demo in enumerate(demos):
            path, feats, margin, hinge = _competitor(graph, w, demo, data[i])
            hinges[i] = max(hinge, 0.0)
            if hinge > 0:
                g -= C * (feats - data[i][0])
                if not any(_same_path(p, path) for p, _, _ in found[i]):
                    found[i].append((path, feats, margin))
        f = float(0.5 * w @ w + C * hinges.sum())
        if f < best[0]:
            best = (f, w.copy(), hinges.copy())
        # 1-strong convexity: f* >= f(w) + min_{v feasible} [g @ (v - w) + 0.5 ||v - w||^2],
        # attained at v = projection of w - g.
        v = _project(w - g, prior)
        lower = max(lower, f + float(g @ (v - w)) + 0.5 * float((v - w) @ (v - w)))
        gap = best[0] - lower
        history.record(
            objective=f, max_violation=float(hinges.max()), n_added=0,
            lower_bound=lower, upper_bound=best[0],
        )  # fmt: skip
        if bar is not None:
            bar.update(1)
        if gap <= tol * max(1.0, abs(best[0])):
            converged = True
            break
        w = _project(w - g / t, prior)
    return best[1], best[2], best[0], converged


# ------------------------------------------- apprenticeship (Abbeel et al. 2008)


def _plan_all(graph, w, demos):
    costs = graph.features @ w
    paths = tuple(_planned(graph, costs, d) for d in demos)
    feats = np.array([graph.features[graph.edge_index(p[:-1], p[1:])].sum(axis=0) for p in paths])
    return paths, feats.mean(axis=0)


def apprenticeship_paths(
    graph: Graph,
    demonstrations: object,
    *,
    prior: object = None,
    w0: object = None,
    tol: float = 1e-6,
    max_iter: int = 50,
    progress: bool = False,
) -> ApprenticeshipPathsResult:
    """Apprenticeship learning of cost weights with ``w >= 0`` and prior constraints.

    The update of Abbeel, Dolgov, Ng & Thrun (2008) as summarised in this
    book's references [V2, unconfirmed]: with ``mu_j`` the mean planned path
    features under the cost weights of iteration ``j`` and ``mu_E`` the
    demonstrations' mean, solve

    ``min ||w||^2  s.t.  w >= 0,  prior @ w >= 0,  w >= sum_j lambda_j mu_j - mu_E,
    lambda >= 0,  sum_j lambda_j = 1``

    (Abbeel & Ng's (2004) projection, for costs: ``w`` is the excess of the
    best mixture of planned feature counts over the demonstrations', on the
    features where it exceeds them), plan every demonstration's trip with
    costs ``features @ w`` and repeat. Every demonstration is itself a
    candidate for its trip, so the new plans cost at most ``w @ mu_E`` and
    ``||w||`` shrinks; ``converged`` when the best mixture exceeds the
    demonstrations' features by at most ``tol * max(1, ||mu_E||_inf)`` on
    every feature: a mixture of the plans is then (almost) no costlier than
    the demonstrations for every ``w >= 0``.

    Parameters
    ----------
    graph : Graph
    demonstrations : sequence of paths
    prior : (m, k) float array, optional
        Prior constraints ``prior @ w >= 0``.
    w0 : (k,) float array ``>= 0``, optional
        Cost weights of the first plans (default: all ones).
    tol : float
    max_iter : int
        Cap on planning iterations.
    progress : bool

    Returns
    -------
    ApprenticeshipPathsResult
    """
    start_time = time.perf_counter()
    demos = _parse_demonstrations(graph, demonstrations)
    k = graph.n_features
    prior_matrix = _check_prior(prior, k)
    w = np.ones(k) if w0 is None else check_array(w0, "w0", shape=(k,), minimum=0.0)
    tol = check_tol(tol)
    max_iter = check_int(max_iter, "max_iter", minimum=1)
    progress = check_bool(progress, "progress")
    expert_mu = _demo_features(graph, demos).mean(axis=0)
    scale = max(1.0, float(np.abs(expert_mu).max()))
    ws, mus, all_paths = [], [], []
    history = HistoryRecorder()
    bar = _progress_bar(progress, max_iter, "apprenticeship_paths")
    converged = False
    mixture = np.ones(1)
    try:
        for _ in range(max_iter):
            paths, mu = _plan_all(graph, w, demos)
            ws.append(w)
            mus.append(mu)
            all_paths.append(paths)
            M = np.array(mus)
            v = cp.Variable(k)
            lam = cp.Variable(len(mus))
            constraints = [v >= 0, lam >= 0, cp.sum(lam) == 1, v >= M.T @ lam - expert_mu]
            if prior_matrix.shape[0]:
                constraints.append(prior_matrix @ v >= 0)
            problem = cp.Problem(cp.Minimize(cp.sum_squares(v)), constraints)
            solve_cvxpy(problem, "apprenticeship_paths")
            w = np.maximum(np.asarray(v.value, dtype=float), 0.0)
            mixture = np.maximum(np.asarray(lam.value, dtype=float), 0.0)
            mixture /= mixture.sum()
            # the optimality measure, from the mixture itself: how far its features
            # exceed the demonstrations' on the worst feature
            excess = float(np.maximum(mixture @ M - expert_mu, 0.0).max())
            history.record(excess=excess, objective=float(w @ w))
            if bar is not None:
                bar.update(1)
            if excess <= tol * scale:
                converged = True
                break
    finally:
        if bar is not None:
            bar.close()
    M = np.array(mus)
    best = first_minimum(np.linalg.norm(np.maximum(M - expert_mu, 0.0), axis=1))
    w_best = ws[best]
    costs = graph.features @ w_best
    return ApprenticeshipPathsResult(
        w=w_best,
        reward=-costs,
        policy=None,
        mu=M[best],
        expert_mu=expert_mu,
        converged=converged,
        n_iter=len(history),
        history=history.as_dict(),
        method="apprenticeship_paths",
        seconds=time.perf_counter() - start_time,
        costs=costs,
        ws=np.array(ws),
        mus=M,
        mixture=mixture,
        best=best,
        paths=all_paths[best],
    )
