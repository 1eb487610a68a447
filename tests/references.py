"""Independent reference computations shared by the tests (not collected by pytest).

Everything here is written from the definitions with dense NumPy and explicit
enumeration, never with the library's solvers, so a test that compares the
library with these functions checks it against something computed another way.
"""

from __future__ import annotations

import itertools

import numpy as np


def brute_force_q(mdp, reward: np.ndarray) -> np.ndarray:
    """Q*(s, a) of a state reward, from the best of all A^S deterministic policies.

    V* is the element-wise maximum of V^pi = (I - gamma P_pi)^{-1} R over every
    deterministic policy (each solved densely); then
    Q*(s, a) = R(s) + gamma sum_s' P(s' | s, a) V*(s').
    """
    P = mdp.dense_transitions()  # (A, S, S)
    A, S, _ = P.shape
    best = np.full(S, -np.inf)
    for actions in itertools.product(range(A), repeat=S):
        P_pi = P[list(actions), np.arange(S)]
        best = np.maximum(best, np.linalg.solve(np.eye(S) - mdp.gamma * P_pi, reward))
    return reward[:, None] + mdp.gamma * np.einsum("ast,t->sa", P, best)


def dense_policy(mdp, policy: np.ndarray) -> np.ndarray:
    """A deterministic ``(S,)`` or stochastic ``(S, A)`` policy as an ``(S, A)`` matrix."""
    policy = np.asarray(policy)
    if policy.ndim == 2:
        return policy.astype(np.float64)
    pi = np.zeros((mdp.n_states, mdp.n_actions))
    pi[np.arange(mdp.n_states), policy] = 1.0
    return pi


def dense_policy_transitions(mdp, policy: np.ndarray) -> np.ndarray:
    """P_pi(s, s') = sum_a pi(a | s) P(s' | s, a), densely."""
    return np.einsum("sa,ast->st", dense_policy(mdp, policy), mdp.dense_transitions())


def dense_value(mdp, policy: np.ndarray, reward: np.ndarray) -> np.ndarray:
    """V_pi = (I - gamma P_pi)^{-1} R for a state reward, by a dense solve."""
    P_pi = dense_policy_transitions(mdp, policy)
    return np.linalg.solve(np.eye(mdp.n_states) - mdp.gamma * P_pi, reward)


def dense_state_occupancy(mdp, policy: np.ndarray, initial: np.ndarray | None = None) -> np.ndarray:
    """d_pi = (I - gamma P_pi^T)^{-1} D: the discounted state occupancy, by a dense solve."""
    start = mdp.initial if initial is None else np.asarray(initial, dtype=np.float64)
    P_pi = dense_policy_transitions(mdp, policy)
    return np.linalg.solve(np.eye(mdp.n_states) - mdp.gamma * P_pi.T, start)


def dense_state_action_occupancy(mdp, policy: np.ndarray) -> np.ndarray:
    """d_pi(s, a) = d_pi(s) pi(a | s), ``(S, A)``."""
    return dense_state_occupancy(mdp, policy)[:, None] * dense_policy(mdp, policy)


def dense_feature_expectations(
    mdp, policy: np.ndarray, features: np.ndarray, initial: np.ndarray | None = None
) -> np.ndarray:
    """mu(pi) = sum_s d_pi(s) phi(s), with d_pi from a dense solve."""
    return dense_state_occupancy(mdp, policy, initial) @ features


def all_deterministic_policies(n_states: int, n_actions: int):
    """Every deterministic policy ``(S,)`` int, ``A^S`` of them (tiny MDPs only)."""
    for actions in itertools.product(range(n_actions), repeat=n_states):
        yield np.array(actions, dtype=np.int64)


def central_difference(fun, x: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Gradient of a scalar ``fun`` at ``x`` by central differences, ``(fun(x+he)-fun(x-he))/2h``.

    ``fun`` may return a scalar or an array (then the result has an extra last
    axis of length ``x.size``: the Jacobian, column ``i`` = d fun / d x_i).
    """
    x = np.asarray(x, dtype=np.float64)
    columns = []
    for i in range(x.size):
        e = np.zeros_like(x)
        e.flat[i] = h
        columns.append((np.asarray(fun(x + e)) - np.asarray(fun(x - e))) / (2.0 * h))
    return np.stack(columns, axis=-1)


def ng_russell_margins(mdp, policy: np.ndarray, reward: np.ndarray) -> np.ndarray:
    """``(S, A)`` margins ``sum_s' (P(s'|s, pi(s)) - P(s'|s, a)) V^pi(s')`` of Ng & Russell (2000).

    ``V^pi`` by a dense solve; the margin of the expert's own action is ``+inf``
    (so a row minimum is the minimum over ``a != pi(s)``).
    """
    P = mdp.dense_transitions()
    S = mdp.n_states
    V = dense_value(mdp, policy, reward)
    pv = P @ V  # (A, S): sum_s' P(s' | s, a) V(s')
    margins = (pv[policy, np.arange(S)][None, :] - pv).T
    margins[np.arange(S), policy] = np.inf
    return margins


def ng_russell_objective(mdp, policy, reward, l1: float) -> float:
    """Ng & Russell's Eq. (4) objective ``sum_s min_{a != pi(s)} margin(s, a) - l1 ||R||_1``."""
    return float(
        ng_russell_margins(mdp, policy, reward).min(axis=1).sum() - l1 * np.abs(reward).sum()
    )


def ng_russell_lp_optimum(mdp, policy, l1: float, r_max: float, zero_reward_states=()) -> float:
    """Optimal value of Ng & Russell's Eq. (4), modelled and solved independently of lecture_lib.

    The margins are linear maps of ``R`` built column by column from
    :func:`ng_russell_margins` (dense solves, no advantage matrix); ``R`` is
    split as ``R+ - R-`` (so ``||R||_1 = sum(R+ + R-)`` at the optimum), the
    minimum over actions is an epigraph variable, and the problem is solved by
    cvxpy with the interior-point solver Clarabel (the library uses HiGHS's
    simplex through scipy), to gap and feasibility 1e-11: at Clarabel's default
    1e-8 the optimum of these LPs (values up to ~25) came out 4e-8 off, too close
    to the tests' 1e-6.
    """
    import cvxpy as cp

    S, A = mdp.n_states, mdp.n_actions
    columns = np.stack(
        [np.nan_to_num(ng_russell_margins(mdp, policy, e), posinf=0.0) for e in np.eye(S)],
        axis=-1,
    )  # (S, A, S): margin(s, a) = columns[s, a] @ R
    plus, minus, t = cp.Variable(S, nonneg=True), cp.Variable(S, nonneg=True), cp.Variable(S)
    R = plus - minus
    constraints = [plus <= r_max, minus <= r_max]
    for s in range(S):
        for a in range(A):
            if a != policy[s]:
                constraints += [columns[s, a] @ R >= 0, t[s] <= columns[s, a] @ R]
    for s in zero_reward_states:
        constraints += [plus[s] == 0, minus[s] == 0]
    problem = cp.Problem(cp.Maximize(cp.sum(t) - l1 * cp.sum(plus + minus)), constraints)
    problem.solve(solver=cp.CLARABEL, tol_gap_abs=1e-11, tol_gap_rel=1e-11, tol_feas=1e-11)
    assert problem.status == cp.OPTIMAL, problem.status
    return float(problem.value)


def dense_optimal_values(mdp, reward: np.ndarray) -> np.ndarray:
    """V* by dense Howard policy iteration (numpy.linalg.solve), run to an exact fixed point.

    ``reward`` is ``(S,)`` or ``(S, A)``; a policy changes only where another action is
    better by more than ``1e-12 * max(1, max|Q|)``, so the loop cannot cycle on ties:
    actions tied in exact arithmetic (symmetric states) come out of the dense solve a
    few ulps of ``|Q|`` apart (about 1e-16 relative), in either order.
    """
    T = mdp.dense_transitions()
    A, S, _ = T.shape
    R_sa = reward[:, None] * np.ones(A) if reward.ndim == 1 else reward
    policy = np.zeros(S, dtype=int)
    for _ in range(1000):
        P_pi = T[policy, np.arange(S)]
        V = np.linalg.solve(np.eye(S) - mdp.gamma * P_pi, R_sa[np.arange(S), policy])
        Q = R_sa + mdp.gamma * np.einsum("ast,t->sa", T, V)
        slack = 1e-12 * max(1.0, float(np.abs(Q).max()))
        improved = np.where(
            Q.max(axis=1) > Q[np.arange(S), policy] + slack, Q.argmax(axis=1), policy
        )
        if np.array_equal(improved, policy):
            return V
        policy = improved
    raise AssertionError("dense policy iteration did not converge")


def ng_russell_strictly_feasible(mdp, policy, features=None, margin: float = 1e-3) -> bool:
    """Whether some ``R = features @ w`` beats every other action by ``margin`` (cvxpy, Clarabel).

    Only actions whose successor distribution differs from the expert's are
    constrained (the others tie with it under every reward). The margins are
    built from :func:`ng_russell_margins` column by column; feasibility is a
    plain cvxpy feasibility problem, solved by the interior-point solver.
    """
    import cvxpy as cp

    S, A = mdp.n_states, mdp.n_actions
    basis = np.eye(S) if features is None else np.asarray(features, dtype=np.float64)
    P = mdp.dense_transitions()
    P_pi = P[policy, np.arange(S)]
    columns = np.stack(
        [np.nan_to_num(ng_russell_margins(mdp, policy, b), posinf=0.0) for b in basis.T], axis=-1
    )  # (S, A, k)
    w = cp.Variable(basis.shape[1])
    constraints = [
        columns[s, a] @ w >= margin
        for s in range(S)
        for a in range(A)
        if np.abs(P[a, s] - P_pi[s]).max() > 1e-12
    ]
    problem = cp.Problem(cp.Minimize(0), constraints)
    problem.solve(solver=cp.CLARABEL)
    assert problem.status in (cp.OPTIMAL, cp.INFEASIBLE), problem.status
    return problem.status == cp.OPTIMAL


# ------------------------------------------------------------------ graphs


def simple_paths(tails, heads, source: int, target: int) -> list[list[int]]:
    """Every simple path (no repeated node) from ``source`` to ``target``, by depth-first search.

    Each path is a list of nodes and stops at its first arrival at ``target``.
    """
    out_edges: dict[int, list[int]] = {}
    for t, h in zip(np.asarray(tails).tolist(), np.asarray(heads).tolist(), strict=True):
        out_edges.setdefault(t, []).append(h)
    found: list[list[int]] = []

    def extend(path: list[int]) -> None:
        v = path[-1]
        if v == target:
            found.append(list(path))
            return
        for u in out_edges.get(v, []):
            if u not in path:
                path.append(u)
                extend(path)
                path.pop()

    extend([source])
    return found


def dense_path_features(tails, heads, features, path) -> np.ndarray:
    """``sum`` of the features of the edges along ``path``, looked up one edge at a time."""
    lookup = {(int(t), int(h)): e for e, (t, h) in enumerate(zip(tails, heads, strict=True))}
    return sum(
        (
            np.asarray(features[lookup[(int(a), int(b))]], float)
            for a, b in itertools.pairwise(path)
        ),
        start=np.zeros(np.asarray(features).shape[1]),
    )


def dense_log_partition(n_nodes: int, tails, heads, costs, target: int) -> np.ndarray:
    """``log Z_v`` to ``target`` (paths stop at their first arrival) by a dense linear solve.

    ``Z = e_target + K Z`` with ``K[v, u] = exp(-cost(v -> u))`` for ``v != target``;
    ``-inf`` where ``Z_v = 0``. Valid where the series converges (spectral
    radius of ``K`` below 1).
    """
    K = np.zeros((n_nodes, n_nodes))
    for t, h, c in zip(tails, heads, costs, strict=True):
        if t != target:
            K[t, h] += np.exp(-c)
    b = np.zeros(n_nodes)
    b[target] = 1.0
    Z = np.linalg.solve(np.eye(n_nodes) - K, b)
    with np.errstate(divide="ignore"):
        return np.where(Z > 0, np.log(np.maximum(Z, 1e-300)), -np.inf)


def dense_edge_visits(n_nodes: int, tails, heads, costs, source: int, target: int) -> np.ndarray:
    """Expected visits of each edge by a MaxEnt path ``source -> target``, dense linear algebra.

    ``E[n_e] = A_v exp(-c_e) Z_u / Z_source`` for ``e = v -> u``, ``v != target``, with
    ``Z = (I - K)^{-1} e_target`` and ``A = (I - K^T)^{-1} e_source``.
    """
    K = np.zeros((n_nodes, n_nodes))
    for t, h, c in zip(tails, heads, costs, strict=True):
        if t != target:
            K[t, h] += np.exp(-c)
    e_t, e_s = np.eye(n_nodes)[target], np.eye(n_nodes)[source]
    Z = np.linalg.solve(np.eye(n_nodes) - K, e_t)
    A = np.linalg.solve(np.eye(n_nodes) - K.T, e_s)
    return np.array(
        [
            0.0 if t == target else A[t] * np.exp(-c) * Z[h] / Z[source]
            for t, h, c in zip(tails, heads, costs, strict=True)
        ]
    )


def dense_cost_to_go(n_nodes: int, tails, heads, costs, target: int) -> np.ndarray:
    """Least cost from every node to ``target`` by Bellman--Ford (``inf`` if unreachable).

    Pure Python, one edge at a time, ``n_nodes`` rounds: no Dijkstra, no heap.
    """
    d = [np.inf] * n_nodes
    d[target] = 0.0
    edges = list(zip(np.asarray(tails).tolist(), np.asarray(heads).tolist(),
                     np.asarray(costs, float).tolist(), strict=True))  # fmt: skip
    for _ in range(n_nodes):
        for t, h, c in edges:
            if t != target and d[h] + c < d[t]:
                d[t] = d[h] + c
    return np.array(d)


def boltzmann_choices(n_nodes: int, tails, heads, costs, target: int) -> np.ndarray:
    """``pi(e | tail) ∝ exp(Q*(tail, e))``, ``Q* = -(c_e + d_head)``, one node at a time.

    ``d`` from :func:`dense_cost_to_go`; 0 on edges out of the target or into
    nodes that cannot reach it.
    """
    d = dense_cost_to_go(n_nodes, tails, heads, costs, target)
    tails, heads, costs = (np.asarray(x) for x in (tails, heads, costs))
    out = np.zeros(tails.size)
    for v in range(n_nodes):
        if v == target:
            continue
        mine = [e for e in range(tails.size) if tails[e] == v and np.isfinite(d[heads[e]])]
        if not mine:
            continue
        q = np.array([-(costs[e] + d[heads[e]]) for e in mine])
        p = np.exp(q - q.max())
        out[mine] = p / p.sum()
    return out


# ------------------------------------------------------- hierarchies (chapter 09)


def dense_reachable_states(mdp, policy: np.ndarray) -> np.ndarray:
    """``(S,)`` bool: states with positive discounted occupancy under ``policy`` (dense solve)."""
    return dense_state_occupancy(mdp, policy) > 1e-12


def dense_behaves_like(mdp, policy: np.ndarray, expert: np.ndarray) -> np.ndarray:
    """``(S,)`` bool: ``policy``'s dense transition row equals ``expert``'s in each state."""
    P = mdp.dense_transitions()
    S = np.arange(mdp.n_states)
    return np.all(P[policy, S] == P[expert, S], axis=1)


def dense_hierarchical_qp(high_level, low_level, C_high: float, C_low: float):
    """Kolter, Abbeel & Ng's Eq. 3 with every constraint written out, solved by cvxpy.

    ``high_level``: ``(mdp, features, expert_policy)`` triples of tiny MDPs; every
    deterministic policy that differs from the expert on a state the expert
    reaches with an action whose transition row differs from the expert's gets
    the constraint ``w @ (mu_E - mu(pi)) >= 1 - eta_i`` (mu from dense solves).
    ``low_level``: ``(chosen (k,), alternatives (m, k))`` pairs, one slack per
    decision. Returns ``(w, eta, xi, objective)``.
    """
    import cvxpy as cp

    k = (np.asarray(high_level[0][1]) if high_level else np.asarray(low_level[0][0])).shape[-1]
    w = cp.Variable(k)
    eta = cp.Variable(len(high_level)) if high_level else None
    xi = cp.Variable(len(low_level)) if low_level else None
    objective = 0.5 * cp.sum_squares(w)
    constraints = []
    for i, (mdp, phi, expert) in enumerate(high_level):
        phi = np.asarray(phi, dtype=np.float64)
        expert = np.asarray(expert)
        reach = dense_reachable_states(mdp, expert)
        mu_e = dense_feature_expectations(mdp, expert, phi)
        for pi in all_deterministic_policies(mdp.n_states, mdp.n_actions):
            if np.all(dense_behaves_like(mdp, pi, expert)[reach]):
                continue
            mu = dense_feature_expectations(mdp, pi, phi)
            constraints.append((mu_e - mu) @ w >= 1 - eta[i])
    if eta is not None:
        objective = objective + C_high * cp.sum(eta)
        constraints.append(eta >= 0)
    for j, (chosen, alternatives) in enumerate(low_level):
        for a in np.atleast_2d(alternatives):
            constraints.append((np.asarray(chosen) - a) @ w >= 1 - xi[j])
    if xi is not None:
        objective = objective + C_low * cp.sum(xi)
        constraints.append(xi >= 0)
    problem = cp.Problem(cp.Minimize(objective), constraints)
    problem.solve(solver="CLARABEL", tol_gap_abs=1e-11, tol_gap_rel=1e-11, tol_feas=1e-11)
    assert problem.status == "optimal", problem.status
    eta_v = np.zeros(0) if eta is None else np.maximum(eta.value, 0.0)
    xi_v = np.zeros(0) if xi is None else np.maximum(xi.value, 0.0)
    return np.asarray(w.value), eta_v, xi_v, float(problem.value)
