r"""Finite Markov decision processes: planning, evaluation, occupancy and sampling.

Chapter 02 (*The inverse RL problem*) and every later IRL chapter build on this
module. It implements the objects on the lecture's "Basic principle" and
"Feature based reward function" slides:

* the value of a policy, :math:`V^\pi = (I - \gamma P_\pi)^{-1} r_\pi`
  (:func:`policy_evaluation`);
* the Bellman optimality equation, :math:`V^*(s) = R(s) + \gamma \max_a
  \sum_{s'} P(s'|s,a) V^*(s')` (:func:`value_iteration`);
* the discounted state visitation (occupancy) :math:`d_\pi(s) = \sum_t
  \gamma^t P(s_t = s \mid \pi)`, so that :math:`E[\sum_t \gamma^t R(s_t)
  \mid \pi] = \sum_s R(s) d_\pi(s)` (:func:`occupancy`);
* feature expectations :math:`\mu(\pi) = E[\sum_t \gamma^t \phi(s_t) \mid
  \pi] = \sum_s d_\pi(s) \phi(s)` (:func:`feature_expectations`) and their
  Monte-Carlo estimate from sample trajectories
  (:func:`sample_trajectories`, :func:`empirical_feature_expectations`),
  as in Abbeel & Ng (2004), Sec. 2 and Ng & Russell (2000), Sec. 5.

Conventions (used by every function here)
-----------------------------------------
* ``transitions[a, s, s2] = P(s2 | s, a)``: shape ``(A, S, S)``. Stored sparse:
  one CSR ``(S, S)`` matrix per action (:attr:`TabularMDP.P`) and one stacked CSR
  ``(A*S, S)`` matrix whose row ``a*S + s`` is ``P(. | s, a)``
  (:attr:`TabularMDP.P_stack`), so all Q-values come from one mat-vec:
  ``Q = R + gamma * (P_stack @ V).reshape(A, S).T``.
* A reward is ``(S,)`` (the lecture's state reward ``R(s)``) or ``(S, A)``
  (``R(s, a)``). Rewards are collected on leaving a state:
  ``V(s) = E[sum_t gamma^t R(s_t)]`` with ``s_0 = s``.
* A policy is ``(S,)`` int (deterministic, action index per state) or ``(S, A)``
  float with rows summing to 1 (stochastic, ``policy[s, a] = pi(a | s)``).
* ``Q`` has shape ``(S, A)``; the greedy policy breaks ties (equal up to
  rounding, :data:`TIE_RTOL`) toward the lowest action index.
* Probabilities are checked to tolerance :data:`PROB_ATOL` (= 1e-8): each row
  of ``transitions``, ``initial`` and every stochastic policy row must sum to 1
  within it and no entry may be negative.
"""

from __future__ import annotations

import numbers
import warnings
from collections.abc import Sequence

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from lecture_lib._validate import (
    PROB_ATOL,
    check_array,
    check_bool,
    check_choice,
    check_distribution,
    check_features,
    check_gamma,
    check_int,
    check_policy,
    check_rng,
    check_tol,
)
from lecture_lib.trajectories import Trajectories

__all__ = [
    "PROB_ATOL",
    "TIE_RTOL",
    "PolicySolver",
    "TabularMDP",
    "Trajectories",
    "as_stochastic_policy",
    "bellman_q",
    "check_mdp",
    "empirical_feature_expectations",
    "expected_return",
    "feature_expectations",
    "greedy_policy",
    "occupancy",
    "optimal_actions",
    "planning_tol",
    "policy_evaluation",
    "policy_iteration",
    "policy_reward",
    "policy_transition_matrix",
    "sample_trajectories",
    "state_action_occupancy",
    "value_iteration",
]

# --------------------------------------------------------------------------- MDP


def _float_array(value: object, name: str) -> np.ndarray:
    return check_array(value, name, finite=False)


def _readonly(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array


def _check_distribution(p: np.ndarray, name: str) -> None:
    check_distribution(p, name)


def _transitions_to_csr(transitions: object) -> list[sp.csr_matrix]:
    is_sequence_of_sparse = isinstance(transitions, Sequence) and not isinstance(
        transitions, (str, bytes)
    )
    if is_sequence_of_sparse and len(transitions) > 0 and any(sp.issparse(m) for m in transitions):
        if not all(sp.issparse(m) for m in transitions):
            raise TypeError("transitions: a sequence must hold only scipy.sparse matrices")
        mats = []
        for a, m in enumerate(transitions):
            if m.ndim != 2:
                raise ValueError(f"transitions[{a}]: expected a 2-D (S, S) matrix")
            dtype = m.dtype
            if dtype.kind == "b" or not (
                np.issubdtype(dtype, np.integer) or np.issubdtype(dtype, np.floating)
            ):
                raise TypeError(f"transitions[{a}]: expected a numeric matrix, got dtype {dtype}")
            csr = sp.csr_matrix(m, dtype=np.float64, copy=True)
            csr.sum_duplicates()
            csr.sort_indices()
            mats.append(csr)
        return mats
    if sp.issparse(transitions):
        raise TypeError(
            "transitions: a single sparse matrix is ambiguous; pass a list of A sparse "
            "(S, S) matrices or a dense (A, S, S) array"
        )
    dense = _float_array(transitions, "transitions")
    if dense.ndim != 3:
        raise ValueError(f"transitions: expected shape (A, S, S), got {dense.shape}")
    return [sp.csr_matrix(dense[a]) for a in range(dense.shape[0])]


class TabularMDP:
    """A finite, discounted MDP without reward: the "input" of the lecture's problem setup.

    Parameters
    ----------
    transitions
        ``(A, S, S)`` array, or a sequence of ``A`` scipy.sparse ``(S, S)``
        matrices, with ``transitions[a, s, s2] = P(s2 | s, a)``. Entries must be
        ``>= 0`` and rows sum to 1 within :data:`PROB_ATOL`.
    gamma
        Discount factor, ``0 <= gamma < 1``.
    initial
        ``(S,)`` start-state distribution (sums to 1).

    The object is immutable: attributes are read-only properties and the
    arrays/matrices they return must not be modified (NumPy arrays are flagged
    read-only; sparse matrices are shared, treat them as read-only).
    """

    __slots__ = ("_P", "_P_stack", "_gamma", "_initial", "_n_actions", "_n_states")

    def __init__(self, transitions: object, gamma: float, initial: object) -> None:
        mats = _transitions_to_csr(transitions)
        if len(mats) == 0:
            raise ValueError("transitions: need at least one action (A >= 1)")
        n_states = mats[0].shape[0]
        if n_states == 0:
            raise ValueError("transitions: need at least one state (S >= 1)")
        for a, m in enumerate(mats):
            if m.shape != (n_states, n_states):
                raise ValueError(
                    f"transitions[{a}]: expected shape ({n_states}, {n_states}), got {m.shape}"
                )
            if not np.all(np.isfinite(m.data)):
                raise ValueError(f"transitions[{a}]: contains NaN or infinite entries")
            if m.data.size and m.data.min() < 0:
                raise ValueError(
                    f"transitions[{a}]: probabilities must be >= 0, found {m.data.min()!r}"
                )
            row_sums = np.asarray(m.sum(axis=1)).ravel()
            bad = np.abs(row_sums - 1.0) > PROB_ATOL
            if np.any(bad):
                s = int(np.flatnonzero(bad)[0])
                raise ValueError(
                    f"transitions[{a}]: row {s} (P(. | s={s}, a={a})) sums to "
                    f"{row_sums[s]!r}, expected 1 (tolerance {PROB_ATOL:g})"
                )
            m.eliminate_zeros()
        gamma = check_gamma(gamma)
        initial = _float_array(initial, "initial")
        if initial.shape != (n_states,):
            raise ValueError(f"initial: expected shape ({n_states},), got {initial.shape}")
        _check_distribution(initial, "initial")
        stack = sp.vstack(mats, format="csr")
        stack.sort_indices()
        for m in [*mats, stack]:
            for arr in (m.data, m.indices, m.indptr):
                arr.flags.writeable = False
        self._P = tuple(mats)
        self._P_stack = stack
        self._gamma = gamma
        self._initial = _readonly(initial)
        self._n_states = int(n_states)
        self._n_actions = len(mats)

    # read-only attributes -------------------------------------------------
    @property
    def n_states(self) -> int:
        """Number of states ``S``."""
        return self._n_states

    @property
    def n_actions(self) -> int:
        """Number of actions ``A``."""
        return self._n_actions

    @property
    def gamma(self) -> float:
        """Discount factor."""
        return self._gamma

    @property
    def initial(self) -> np.ndarray:
        """``(S,)`` start distribution (read-only)."""
        return self._initial

    @property
    def P(self) -> tuple[sp.csr_matrix, ...]:
        """Tuple of ``A`` CSR ``(S, S)`` matrices, ``P[a][s, s2] = P(s2 | s, a)``."""
        return self._P

    @property
    def P_stack(self) -> sp.csr_matrix:
        """CSR ``(A*S, S)``: row ``a*S + s`` is ``P(. | s, a)``."""
        return self._P_stack

    @property
    def nnz(self) -> int:
        """Number of stored nonzero transition probabilities (all actions)."""
        return int(self._P_stack.nnz)

    def transition_matrix(self, a: int) -> sp.csr_matrix:
        """CSR ``(S, S)`` matrix of action ``a``."""
        return self._P[check_int(a, "a", 0, self._n_actions - 1)]

    def dense_transitions(self) -> np.ndarray:
        """Dense ``(A, S, S)`` copy of the transition tensor (for tests and tiny MDPs)."""
        return np.stack([m.toarray() for m in self._P])

    def with_initial(self, initial: object) -> TabularMDP:
        """Return the same dynamics and ``gamma`` with another start distribution."""
        return TabularMDP(list(self._P), self._gamma, initial)

    def with_gamma(self, gamma: float) -> TabularMDP:
        """Return the same dynamics and start distribution with another discount factor."""
        return TabularMDP(list(self._P), gamma, self._initial)

    def __repr__(self) -> str:
        """Sizes, discount and number of nonzeros."""
        return (
            f"TabularMDP(n_states={self._n_states}, n_actions={self._n_actions}, "
            f"gamma={self._gamma}, nnz={self.nnz})"
        )


def check_mdp(mdp: object) -> TabularMDP:
    """Validate that ``mdp`` is a :class:`TabularMDP` (``TypeError`` otherwise)."""
    if not isinstance(mdp, TabularMDP):
        raise TypeError(f"mdp: expected a TabularMDP, got {type(mdp).__name__}")
    return mdp


# ------------------------------------------------------------ rewards, policies


def _check_reward(mdp: TabularMDP, reward: object, name: str = "reward") -> np.ndarray:
    r = _float_array(reward, name)
    S, A = mdp.n_states, mdp.n_actions
    if r.shape not in ((S,), (S, A)):
        raise ValueError(f"{name}: expected shape ({S},) or ({S}, {A}), got {r.shape}")
    if not np.all(np.isfinite(r)):
        raise ValueError(f"{name}: contains NaN or infinite entries")
    return r


def _check_policy(mdp: TabularMDP, policy: object, name: str = "policy") -> np.ndarray:
    """Return a validated int64 ``(S,)`` or float64 ``(S, A)`` copy of ``policy``."""
    return check_policy(policy, mdp.n_states, mdp.n_actions, name)


def as_stochastic_policy(mdp: TabularMDP, policy: object) -> np.ndarray:
    """``(S, A)`` matrix ``pi(a | s)`` of a deterministic ``(S,)`` or stochastic policy."""
    mdp = check_mdp(mdp)
    pi = _check_policy(mdp, policy)
    if pi.ndim == 2:
        return pi
    out = np.zeros((mdp.n_states, mdp.n_actions))
    out[np.arange(mdp.n_states), pi] = 1.0
    return out


def _policy_matrix(mdp: TabularMDP, pi: np.ndarray) -> sp.csr_matrix:
    S = mdp.n_states
    if pi.ndim == 1:
        return mdp.P_stack[pi * S + np.arange(S)]
    weights = sp.hstack([sp.diags(pi[:, a]) for a in range(mdp.n_actions)], format="csr")
    return (weights @ mdp.P_stack).tocsr()


def policy_transition_matrix(mdp: TabularMDP, policy: object) -> sp.csr_matrix:
    """CSR ``(S, S)`` matrix ``P_pi[s, s2] = sum_a pi(a | s) P(s2 | s, a)``."""
    mdp = check_mdp(mdp)
    return _policy_matrix(mdp, _check_policy(mdp, policy))


def _policy_reward(mdp: TabularMDP, pi: np.ndarray, r: np.ndarray) -> np.ndarray:
    if r.ndim == 1:
        return r.copy()
    if pi.ndim == 1:
        return r[np.arange(mdp.n_states), pi]
    return np.einsum("sa,sa->s", pi, r)


def policy_reward(mdp: TabularMDP, policy: object, reward: object) -> np.ndarray:
    """``(S,)`` vector ``r_pi(s) = sum_a pi(a | s) R(s, a)`` (``R(s)`` for a state reward)."""
    mdp = check_mdp(mdp)
    return _policy_reward(mdp, _check_policy(mdp, policy), _check_reward(mdp, reward))


# ---------------------------------------------------------------- Bellman ops


def _backup(mdp: TabularMDP, r: np.ndarray, V: np.ndarray) -> np.ndarray:
    """Return the ``(A, S)`` array ``R(s, a) + gamma * sum_s2 P(s2|s,a) V(s2)``."""
    q = (mdp.P_stack @ V).reshape(mdp.n_actions, mdp.n_states)
    q *= mdp.gamma
    q += r if r.ndim == 1 else r.T
    return q


def bellman_q(mdp: TabularMDP, reward: object, V: object) -> np.ndarray:
    """``(S, A)`` Q-values ``Q(s,a) = R(s[,a]) + gamma * sum_s2 P(s2|s,a) V(s2)``."""
    mdp = check_mdp(mdp)
    r = _check_reward(mdp, reward)
    v = check_array(V, "V", shape=(mdp.n_states,))
    return _backup(mdp, r, v).T.copy()


TIE_RTOL = 1e-12
"""Q-values within ``TIE_RTOL * max(1, max|Q|)`` of the best count as tied (float rounding)."""


def _tie_threshold(best: np.ndarray) -> np.ndarray:
    """Values at or above this count as tied with ``best`` (the states' best Q-values)."""
    return best - TIE_RTOL * max(1.0, float(np.max(np.abs(best))))


def _tolerant_argmax(q_as: np.ndarray) -> np.ndarray:
    """Lowest action index whose value is within the tie tolerance of the max; ``q_as`` (A, S)."""
    threshold = _tie_threshold(q_as.max(axis=0))
    n_actions = q_as.shape[0]
    out = np.full(q_as.shape[1], n_actions - 1, dtype=np.int64)
    for a in range(n_actions - 2, -1, -1):  # contiguous passes; lower index overwrites
        out[q_as[a] >= threshold] = a
    return out


def optimal_actions(Q: object) -> np.ndarray:
    """``(S, A)`` bool mask of the best actions of each row of ``Q``, ties included.

    Where two actions tie in exact arithmetic, which of them comes out ahead
    in floating point depends on the order of a sum, the SIMD kernels and the
    BLAS build. The mask does not: every action within ``TIE_RTOL * max(1,
    max|Q|)`` of its row's best is marked, the same tolerance by which
    :func:`greedy_policy` breaks ties, so ``optimal_actions(Q)[s,
    greedy_policy(Q)[s]]`` holds in every state. Compare a policy with an
    optimal one through this set (e.g.
    :func:`lecture_lib.irl.evaluation.misprediction_rate`), not through the
    index ``greedy_policy`` happened to pick.

    Parameters
    ----------
    Q : (S, A)
        Q-values, finite.

    Returns
    -------
    (S, A) bool
        ``True`` for the best actions of each state (at least one per row).
    """
    q = _check_q(Q)
    return q >= _tie_threshold(q.max(axis=1, keepdims=True))


def _check_q(Q: object) -> np.ndarray:
    q = _float_array(Q, "Q")
    if q.ndim != 2 or q.shape[1] == 0:
        raise ValueError(f"Q: expected shape (S, A) with A >= 1, got {q.shape}")
    if not np.all(np.isfinite(q)):
        raise ValueError("Q: contains NaN or infinite entries")
    return q


def greedy_policy(Q: object) -> np.ndarray:
    """``(S,)`` int policy ``argmax_a Q(s, a)``, ties to the lowest action index.

    Actions whose Q-values differ from the best by at most ``TIE_RTOL *
    max(1, max|Q|)`` (1e-12 relative: rounding noise) count as tied, so
    symmetric problems get the same, lowest-index choice wherever the exact
    values tie.
    """
    return _tolerant_argmax(_check_q(Q).T)


def _solve(A: sp.spmatrix, b: np.ndarray) -> np.ndarray:
    """Exact sparse solve (SuperLU); ``b`` may be (n,) or (n, k)."""
    lu = spla.splu(sp.csc_matrix(A))
    return lu.solve(np.asarray(b, dtype=np.float64))


def _evaluate(mdp: TabularMDP, pi: np.ndarray, r_pi: np.ndarray) -> np.ndarray:
    S = mdp.n_states
    system = sp.identity(S, format="csr") - mdp.gamma * _policy_matrix(mdp, pi)
    return _solve(system, r_pi)


def policy_evaluation(mdp: TabularMDP, policy: object, reward: object) -> np.ndarray:
    """Exact value ``V_pi`` of a policy: sparse solve of ``(I - gamma P_pi) V = r_pi``.

    ``policy`` is ``(S,)`` int or ``(S, A)`` stochastic; ``reward`` is ``(S,)`` or
    ``(S, A)``. Returns ``V`` of shape ``(S,)`` with ``V(s) = E[sum_t gamma^t
    R(s_t[, a_t]) | s_0 = s, pi]``.
    """
    mdp = check_mdp(mdp)
    r = _check_reward(mdp, reward)
    pi = _check_policy(mdp, policy)
    return _evaluate(mdp, pi, _policy_reward(mdp, pi, r))


def expected_return(mdp: TabularMDP, policy: object, reward: object) -> float:
    """``E[sum_t gamma^t R(s_t) | pi, s_0 ~ initial] = initial @ V_pi``."""
    mdp = check_mdp(mdp)
    return float(mdp.initial @ policy_evaluation(mdp, policy, reward))


def value_iteration(
    mdp: TabularMDP,
    reward: object,
    tol: float = 1e-10,
    *,
    method: str = "auto",
    max_iter: int = 1_000_000,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Optimal values, Q-values and a greedy policy for a reward (Bellman optimality).

    ``Q(s, a) = R(s) + gamma * sum_s2 P(s2 | s, a) V(s2)`` for a state reward
    ``(S,)``, or ``R(s, a) + ...`` for an ``(S, A)`` reward.

    Returns ``(V, Q, policy)``: ``V (S,)``, ``Q (S, A)``, ``policy (S,)`` int,
    with ``V = Q.max(axis=1)`` and ``policy = greedy_policy(Q)`` (ties, up to
    rounding, to the lowest action index).

    Accuracy guarantee
        Iterates ``V_{k+1} = T V_k`` (Bellman optimality operator, a
        ``gamma``-contraction in the sup-norm) and stops at the first ``k`` with
        ``||V_{k+1} - V_k||_inf < tol * (1 - gamma) / gamma``. The classic bound
        ``||V_{k+1} - V*|| <= gamma / (1 - gamma) * ||V_{k+1} - V_k||`` then
        gives ``||V - V*||_inf < tol``; also ``||Q - Q*||_inf < tol`` (``Q`` is
        ``R + gamma P V_k``). This holds whatever produced ``V_k``, in exact
        arithmetic: in float64 each sweep also rounds by a few ulps of
        ``||V||``, so the bound holds up to ``O(eps ||V|| / (1 - gamma))``, and
        when ``tol (1 - gamma) / gamma`` is within a few hundred ulps of
        ``||V||`` rounding decides which sweep stops (compare against ``tol``
        plus that slack, not ``tol`` alone).

        If ``tol`` is below what float64 can certify (the residual cannot drop
        under a few ulps of ``||V||``, about ``1e-16 * ||R|| / (1 - gamma)``),
        the loop stops at that floor and a ``RuntimeWarning`` states the
        bound actually certified.

    Speed (``method="auto"``, the default)
        Plain value-iteration sweeps, each one sparse mat-vec with the stacked
        ``(A*S, S)`` matrix. When the greedy policy has not changed for a while
        it is evaluated exactly (sparse LU solve of ``(I - gamma P_pi) V =
        r_pi``, a Howard policy-iteration step) and the sweeps continue from
        ``V_pi``. The stopping rule certifies whatever iterate it is given, so
        such jumps save sweeps but never cost accuracy; once ``pi`` is optimal
        the next residual is at rounding level and the loop stops. On the
        128x128 gridworld (gamma = 0.99) this takes about 500 sweeps and 2
        solves instead of about 2,750 sweeps. ``method="vi"`` gives plain value
        iteration.
    """
    mdp = check_mdp(mdp)
    r = _check_reward(mdp, reward)
    tol = check_tol(tol)
    method = check_choice(method, "method", ("auto", "vi"))
    max_iter = check_int(max_iter, "max_iter", 1)

    V, q, stats = _value_iteration(mdp, r, float(tol), method, int(max_iter))
    if stats["floor_hit"]:
        warnings.warn(
            f"value_iteration: tol={tol:g} is below the float64 resolution for this "
            f"problem; stopped with ||V - V*||_inf <= {stats['bound']:.3g}",
            RuntimeWarning,
            stacklevel=2,
        )
    return V, q.T.copy(), _tolerant_argmax(q)


def _value_iteration(
    mdp: TabularMDP, r: np.ndarray, tol: float, method: str, max_iter: int
) -> tuple[np.ndarray, np.ndarray, dict]:
    """Core of :func:`value_iteration`; returns ``(V, q (A, S), stats)``.

    ``stats``: ``sweeps`` (Bellman backups), ``evaluations`` (exact policy
    solves), ``bound`` (certified ``||V - V*||_inf``), ``floor_hit``.
    """
    S, gamma = mdp.n_states, mdp.gamma
    stats = {"sweeps": 0, "evaluations": 0, "bound": 0.0, "floor_hit": False}
    if gamma == 0.0:
        q = _backup(mdp, r, np.zeros(S))
        stats["sweeps"] = 1
        return q.max(axis=0), q, stats

    threshold = tol * (1.0 - gamma) / gamma
    eps = np.finfo(np.float64).eps
    V = (r if r.ndim == 1 else r.max(axis=1)).astype(np.float64, copy=True)  # = T(0)
    prev_policy = None
    last_eval_policy = None
    stable = 0
    patience = 5  # sweeps with an unchanged greedy policy before an exact evaluation
    best_residual, since_best = np.inf, 0
    # ||V_k|| <= ||R|| / (1 - gamma) from V_0 = T(0): the rounding floor below can only matter
    # once the residual is under this bound (saves a pass over V per sweep before that).
    v_bound = max(1.0, float(np.max(np.abs(r))) / (1.0 - gamma))
    floor_watch = 8.0 * eps * v_bound * 1e3
    for sweep in range(1, max_iter + 1):
        q = _backup(mdp, r, V)
        V_next = q.max(axis=0)
        residual = float(np.max(np.abs(V_next - V)))
        stats["sweeps"] = sweep
        stats["bound"] = residual * gamma / (1.0 - gamma)
        if residual < threshold:
            return V_next, q, stats
        # Rounding makes residuals below a few ulps of ||V|| unattainable: if tol asks for
        # less, stop once the residual stagnates at that floor.
        if residual < floor_watch:
            floor = 8.0 * eps * max(1.0, float(np.max(np.abs(V_next))))
            if residual < best_residual * 0.999:
                best_residual, since_best = residual, 0
            else:
                since_best += 1
            if threshold < floor and (
                residual <= floor or (since_best > 50 and residual < 1e3 * floor)
            ):
                stats["floor_hit"] = True
                return V_next, q, stats
        V = V_next
        if method == "auto":
            policy = _tolerant_argmax(q)
            stable = stable + 1 if np.array_equal(policy, prev_policy) else 0
            prev_policy = policy
            if stable >= patience and not np.array_equal(policy, last_eval_policy):
                # Howard step: V_pi <= V*, and the stopping rule certifies any iterate.
                greedy = np.argmax(q, axis=0)
                V = _evaluate(mdp, greedy, _policy_reward(mdp, greedy, r))
                last_eval_policy = policy
                stats["evaluations"] += 1
                stable = 0
    raise RuntimeError(
        f"value_iteration: no convergence to tol={tol:g} within max_iter={max_iter} sweeps"
    )


def planning_tol(reward: object, gamma: float, relative: float = 1e-10) -> float:
    """Return the value-iteration tolerance a learner needs to plan for ``reward`` exactly.

    ``relative * max(1, max|R| / (1 - gamma))``: an absolute error on ``V*``
    that is ``relative`` times the largest possible value, so the greedy policy
    is exact up to ties closer than that, for rewards of any scale. Every
    learner's inner planning step uses this one rule.

    Parameters
    ----------
    reward : (S,) or (S, A)
        The reward to plan for.
    gamma : float
        Discount factor in ``[0, 1)``.
    relative : float
        Relative accuracy (``> 0``).

    Returns
    -------
    float
        The tolerance to pass to :func:`value_iteration`.
    """
    r = check_array(reward, "reward")
    gamma = check_gamma(gamma)
    relative = check_tol(relative, "relative")
    scale = float(np.max(np.abs(r))) / (1.0 - gamma) if r.size else 0.0
    return relative * max(1.0, scale)


# ----------------------------------------------------------- policy iteration

_DENSE_MAX_STATES = 150  # below this a dense LU (LAPACK) beats SuperLU's overhead
_getrf, _getrs = sla.get_lapack_funcs(("getrf", "getrs"), (np.zeros(1),))


class _LowRank:
    """``(I - gamma P_pi)^-1`` as a base LU plus a Woodbury correction.

    ``P_pi`` differs from the base policy's ``P_pi0`` in the rows ``states``:
    ``M_pi = M_0 + E_C D`` with ``D = -gamma (P_pi[C] - P_pi0[C])`` (``k x S``),
    so ``M_pi^-1 b = y - Z K^-1 D y`` with ``y = M_0^-1 b``, ``Z = M_0^-1 E_C``
    and ``K = I_k + D Z`` (Woodbury identity).

    Numerical safety: every correction is taken relative to the base LU (never
    chained), and ``K`` is well conditioned. ``||M||_inf <= 1 + gamma`` and
    ``||M^-1||_inf <= 1 / (1 - gamma)`` for any policy, ``||D||_inf <= 2 gamma``,
    and ``K^-1 = I - D M_pi^-1 E_C``, so ``cond_inf(K) <= ((1 + gamma) / (1 -
    gamma))^2`` (361 at ``gamma = 0.9``): the inverse of the ``k x k`` matrix
    loses at most a few digits.
    """

    __slots__ = ("D", "K", "Z", "base")

    def __init__(self, base, D=None, Z=None) -> None:
        self.base, self.D, self.Z = base, D, Z
        self.K = None if D is None else np.linalg.inv(np.eye(Z.shape[1]) + D @ Z)

    def solve(self, b: np.ndarray) -> np.ndarray:
        y = self.base(b)
        if self.D is None:
            return y
        return y - self.Z @ (self.K @ (self.D @ y))


class PolicySolver:
    """Exact policy evaluation ``(I - gamma P_pi) V = r`` for many deterministic policies.

    :func:`policy_iteration` solves one such system per iteration; a learner
    that plans again and again for nearby rewards (PolicyWalk, chapter 05)
    passes one ``PolicySolver`` to every call, so factorisations are reused.

    Small MDPs (``S <= 150``) keep a dense LAPACK LU. Larger ones factorise
    ``I - gamma P_pi0`` once with SuperLU and reach a policy that differs from
    ``pi0`` in at most ``max_rank`` states by a Woodbury low-rank correction
    (:class:`_LowRank`); only beyond that they refactorise. The last
    ``cache_size`` policies are cached, so a chain that moves back and forth
    between a few optimal policies reuses them.

    Parameters
    ----------
    mdp : TabularMDP
        The MDP.
    cache_size : int
        Number of factorised policies kept.
    max_rank : int
        Largest number of changed states handled by a low-rank update.

    Attributes
    ----------
    n_factorisations : int
        Full LU factorisations done so far.
    n_evaluations : int
        Linear solves done so far.
    """

    def __init__(self, mdp: TabularMDP, cache_size: int = 32, max_rank: int = 12) -> None:
        self.mdp = check_mdp(mdp)
        self.dense = mdp.n_states <= _DENSE_MAX_STATES
        if self.dense:
            self._P = mdp.dense_transitions()  # (A, S, S)
            self._stack = self._P.reshape(-1, mdp.n_states)  # row a*S + s
        else:
            self._stack = mdp.P_stack
        self._cache: dict[bytes, object] = {}
        self._cache_size = check_int(cache_size, "cache_size", 1)
        self._max_rank = check_int(max_rank, "max_rank", 0)
        self._base = None  # (solve, policy, {state: column of M_0^-1})
        self.n_factorisations = 0
        self.n_evaluations = 0

    def backup(self, r: np.ndarray, V: np.ndarray) -> np.ndarray:
        """Return the ``(A, S)`` array ``R(s[, a]) + gamma sum_s' P(s'|s, a) V(s')``."""
        q = (self._stack @ V).reshape(self.mdp.n_actions, self.mdp.n_states)
        q *= self.mdp.gamma
        q += r if r.ndim == 1 else r.T
        return q

    def _sparse_factor(self, policy: np.ndarray) -> _LowRank:
        S, gamma = self.mdp.n_states, self.mdp.gamma
        if self._base is not None:
            base_solve, base_policy, columns = self._base
            changed = np.flatnonzero(policy != base_policy)
            if changed.size <= self._max_rank:
                if changed.size == 0:
                    return _LowRank(base_solve)
                if len(columns) > 4 * self._max_rank:  # bound the memory: S floats each
                    for s in set(columns) - set(changed.tolist()):
                        del columns[s]
                for s in changed:
                    if s not in columns:
                        e = np.zeros(S)
                        e[s] = 1.0
                        columns[s] = base_solve(e)
                Z = np.stack([columns[s] for s in changed], axis=1)
                stack = self.mdp.P_stack
                D = -gamma * (
                    stack[policy[changed] * S + changed] - stack[base_policy[changed] * S + changed]
                )
                return _LowRank(base_solve, D.toarray(), Z)
        self.n_factorisations += 1
        P_pi = self.mdp.P_stack[policy * S + np.arange(S)]
        base_solve = spla.splu(sp.csc_matrix(sp.identity(S) - gamma * P_pi)).solve
        self._base = (base_solve, policy.copy(), {})
        return _LowRank(base_solve)

    def factor(self, policy: np.ndarray):
        """Factorise ``I - gamma P_pi`` for an ``(S,)`` int policy (cached)."""
        key = policy.tobytes()
        found = self._cache.pop(key, None)
        if found is None:
            if self.dense:
                S, gamma = self.mdp.n_states, self.mdp.gamma
                self.n_factorisations += 1
                lu, piv, info = _getrf(np.eye(S) - gamma * self._P[policy, np.arange(S)])
                if info != 0:  # pragma: no cover - I - gamma P is never singular for gamma < 1
                    raise np.linalg.LinAlgError(f"I - gamma P_pi is singular (getrf info={info})")
                found = (lu, piv)
            else:
                found = self._sparse_factor(policy)
            if len(self._cache) >= self._cache_size:
                self._cache.pop(next(iter(self._cache)))
        self._cache[key] = found  # most recently used last
        return found

    def solve(self, factor, r_pi: np.ndarray) -> np.ndarray:
        """``V`` with ``(I - gamma P_pi) V = r_pi`` for a factor of :meth:`factor`."""
        self.n_evaluations += 1
        if self.dense:
            return _getrs(factor[0], factor[1], r_pi)[0]
        return factor.solve(r_pi)

    def optimal(
        self, reward: np.ndarray, policy: np.ndarray, max_iter: int = 10_000
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Policy iteration from ``policy`` without re-checking the arguments.

        The inner loop of a sampler that plans thousands of times for rewards
        it built itself (PolicyWalk, chapter 05): :func:`policy_iteration`
        checks its arguments on every call, which on a 25-state MDP costs more
        than the solve. ``reward`` must be a finite float ``(S,)`` or ``(S, A)``
        array and ``policy`` an ``(S,)`` int64 policy of this solver's MDP.

        Returns
        -------
        V : (S,)
            Optimal values.
        q : (A, S)
            Q-values, action-major (the transpose of :func:`policy_iteration`'s).
        policy : (S,) int
            The optimal policy found.
        """
        return _policy_iteration(self, reward, policy, None, max_iter)


def _policy_iteration(
    solver: PolicySolver,
    r: np.ndarray,
    policy: np.ndarray,
    free: np.ndarray | None,
    max_iter: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Howard's policy iteration from ``policy``; returns ``(V, q (A, S), policy)``.

    Only the states in the boolean mask ``free`` (all if ``None``) may change
    action. An action is replaced only when another is better by more than
    rounding noise (``1e-10`` relative), so ties never make it cycle.
    """
    S = r.shape[0]
    states = np.arange(S)
    for _ in range(max_iter):
        factor = solver.factor(policy)
        r_pi = r if r.ndim == 1 else r[states, policy]
        V = solver.solve(factor, r_pi)
        q = solver.backup(r, V)
        best = q.max(axis=0)
        tol = 1e-10 * max(1.0, float(np.abs(best).max()))
        improve = best > q[policy, states] + tol
        if free is not None:
            improve &= free
        if not improve.any():
            return V, q, policy
        policy = policy.copy()
        policy[improve] = np.argmax(q[:, improve], axis=0)
    raise RuntimeError(f"policy_iteration: no convergence within max_iter={max_iter} evaluations")


def policy_iteration(
    mdp: TabularMDP,
    reward: object,
    *,
    policy: object | None = None,
    fixed: object | None = None,
    max_iter: int = 10_000,
    solver: PolicySolver | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Optimal values, Q-values and policy by Howard's policy iteration (warm-startable).

    Each iteration solves ``(I - gamma P_pi) V = r_pi`` exactly and switches
    every state to a strictly better action (better by more than ``1e-10``
    relative, so rounding ties never cycle); it stops when none exists, so
    ``V = V*`` up to the linear solve's rounding. Policy iteration ends in at
    most as many iterations as there are policies, in practice a handful.

    Parameters
    ----------
    mdp : TabularMDP
        The MDP.
    reward : (S,) or (S, A)
        State or state-action reward.
    policy : (S,) int, optional
        The warm start (default: action 0 everywhere). A learner that plans for
        a slightly changed reward starts from its previous optimal policy.
    fixed : (S,) bool, optional
        States whose action must stay as in ``policy`` (the optimum is then over
        the policies that agree with ``policy`` there; chapter 03 uses it for
        the best policy that deviates from the expert's in one state).
    max_iter : int
        Cap on the number of evaluations.
    solver : PolicySolver, optional
        Reuse the factorisations of earlier calls on the same MDP.

    Returns
    -------
    V : (S,)
        Optimal values (under the ``fixed`` constraint).
    Q : (S, A)
        ``R(s[, a]) + gamma sum_s' P(s'|s, a) V(s')``.
    policy : (S,) int
        The optimal policy found.
    """
    mdp = check_mdp(mdp)
    r = _check_reward(mdp, reward)
    S = mdp.n_states
    if policy is None:
        start = np.zeros(S, dtype=np.int64)
    else:
        start = _check_policy(mdp, policy)
        if start.ndim != 1:
            raise ValueError(f"policy: expected a deterministic ({S},) int policy")
    free = None
    if fixed is not None:
        mask = np.asarray(fixed)
        if mask.dtype != bool:
            raise TypeError(f"fixed: expected a ({S},) bool mask, got dtype {mask.dtype}")
        if mask.shape != (S,):
            raise ValueError(f"fixed: expected a ({S},) bool mask, got shape {mask.shape}")
        free = ~mask
    max_iter = check_int(max_iter, "max_iter", 1)
    if solver is None:
        solver = PolicySolver(mdp)
    elif not isinstance(solver, PolicySolver) or solver.mdp is not mdp:
        raise ValueError("solver: expected a PolicySolver built for this mdp")
    V, q, pi = _policy_iteration(solver, r, start, free, max_iter)
    return V, q.T.copy(), pi


# ------------------------------------------------------------------ occupancy


def occupancy(mdp: TabularMDP, policy: object, state_action: bool = False) -> np.ndarray:
    """Discounted state visitation ``d(s) = sum_t gamma^t P(s_t = s | pi, s_0 ~ initial)``.

    Solves ``(I - gamma P_pi^T) d = initial`` (sparse LU). ``d`` sums to
    ``1 / (1 - gamma)`` and ``initial @ V_pi = d @ r_pi`` (lecture: "Basic
    principle" slide). With ``state_action=True`` returns the ``(S, A)``
    state-action occupancy ``d(s, a) = d(s) pi(a | s)``.
    """
    mdp = check_mdp(mdp)
    pi = _check_policy(mdp, policy)
    state_action = check_bool(state_action, "state_action")
    S = mdp.n_states
    system = sp.identity(S, format="csr") - mdp.gamma * _policy_matrix(mdp, pi).T
    d = _solve(system, mdp.initial)
    if not state_action:
        return d
    if pi.ndim == 1:
        out = np.zeros((S, mdp.n_actions))
        out[np.arange(S), pi] = d
        return out
    return d[:, None] * pi


def state_action_occupancy(mdp: TabularMDP, policy: object) -> np.ndarray:
    """``(S, A)`` discounted state-action visitation ``d(s, a) = d(s) pi(a | s)``."""
    return occupancy(mdp, policy, state_action=True)


def _check_features(features: object, n_states: int | None) -> np.ndarray:
    """``(S, k)`` features, or a ``(S,)`` vector kept 1-D (its "expectation" is a value)."""
    phi = check_array(features, "features", ndim=(1, 2))
    if phi.ndim == 2:
        return check_features(phi, n_states)
    if n_states is not None and phi.shape[0] != n_states:
        raise ValueError(f"features: expected {n_states} rows (one per state), got {phi.shape}")
    return phi


def feature_expectations(mdp: TabularMDP, policy: object, features: object) -> np.ndarray:
    """``mu(pi) = E[sum_t gamma^t phi(s_t) | pi] = sum_s d(s) phi(s)``, shape ``(k,)``.

    ``features`` is ``(S, k)`` (a ``(S,)`` vector gives a 0-d result, the value
    of that reward). Abbeel & Ng (2004), Eq. (3); lecture "Feature based
    reward function" slide.
    """
    mdp = check_mdp(mdp)
    phi = _check_features(features, mdp.n_states)
    return occupancy(mdp, policy) @ phi


# ------------------------------------------------------------------- sampling


def _row_cdf_offsets(matrix: sp.csr_matrix) -> np.ndarray:
    """Per-row CDF of a CSR matrix shifted by the row index (globally increasing).

    Entry ``k`` of row ``i`` becomes ``i + sum_{j <= k in row i} p_j / sum(row i)``,
    so ``searchsorted(cdf, i + u, 'right')`` with ``u ~ U[0, 1)`` samples
    column ``indices[k]`` of row ``i`` with probability ``p_k`` (resolution
    about ``n_rows * 1e-16``). Zero entries are never selected.
    """
    n_rows = matrix.shape[0]
    data = matrix.data
    row_of = np.repeat(np.arange(n_rows), np.diff(matrix.indptr))
    cum = np.cumsum(data)
    start = np.concatenate(([0.0], cum))[matrix.indptr[:-1]]
    within = cum - start[row_of]
    totals = within[matrix.indptr[1:] - 1]
    return row_of + within / totals[row_of]


def sample_trajectories(
    mdp: TabularMDP,
    policy: object,
    n: int,
    horizon: int,
    rng: np.random.Generator | int | None = None,
    *,
    initial: object | None = None,
) -> Trajectories:
    """Sample ``n`` trajectories ``s_0, a_0, ..., s_horizon`` of a policy (vectorised).

    ``s_0 ~ mdp.initial`` (or ``initial``: a ``(S,)`` distribution, or an int start
    state), ``a_t ~ pi(. | s_t)``, ``s_{t+1} ~ P(. | s_t, a_t)``. All ``n``
    trajectories advance together: per step one ``rng.random(n)`` draw for the
    next states (inverse CDF on the rows of ``P_stack``) and, for a stochastic
    policy, one more for the actions. ``rng`` is ``None``, an int seed or a
    ``numpy.random.Generator`` (SPEC 7; see :func:`lecture_lib._validate.check_rng`).
    Returns :class:`Trajectories`.
    """
    mdp = check_mdp(mdp)
    pi = _check_policy(mdp, policy)
    n = check_int(n, "n", 1)
    horizon = check_int(horizon, "horizon", 0)
    rng = check_rng(rng)
    S = mdp.n_states
    if initial is None:
        start_dist = mdp.initial
    elif isinstance(initial, numbers.Number) or np.shape(initial) == ():
        # a start state: an int (floats are refused, never truncated)
        start_dist = np.zeros(S)
        start_dist[check_int(initial, "initial", 0, S - 1)] = 1.0
    else:
        start_dist = _float_array(initial, "initial")
        if start_dist.shape != (S,):
            raise ValueError(f"initial: expected shape ({S},), got {start_dist.shape}")
        _check_distribution(start_dist, "initial")

    start_cdf = np.cumsum(start_dist)
    start_cdf /= start_cdf[-1]
    states = np.empty((n, horizon + 1), dtype=np.int64)
    actions = np.empty((n, horizon), dtype=np.int64)
    states[:, 0] = np.minimum(np.searchsorted(start_cdf, rng.random(n), side="right"), S - 1)

    stack = mdp.P_stack
    cdf = _row_cdf_offsets(stack)
    if pi.ndim == 2:
        A = mdp.n_actions
        pi_cdf = np.cumsum(pi, axis=1)
        pi_cdf /= pi_cdf[:, -1:]
        pi_cdf_flat = (np.arange(S)[:, None] + pi_cdf).ravel()
    for t in range(horizon):
        s = states[:, t]
        if pi.ndim == 1:
            a = pi[s]
        else:
            k = np.searchsorted(pi_cdf_flat, s + rng.random(n), side="right")
            a = np.minimum(k - s * A, A - 1)
        actions[:, t] = a
        rows = a * S + s
        k = np.searchsorted(cdf, rows + rng.random(n), side="right")
        k = np.minimum(k, stack.indptr[rows + 1] - 1)  # guard the rounding at u -> 1
        states[:, t + 1] = stack.indices[k]
    return Trajectories(states=states, actions=actions)


def _states_of(trajectories: object) -> np.ndarray | list[np.ndarray]:
    if isinstance(trajectories, Trajectories):
        return trajectories.states
    if isinstance(trajectories, np.ndarray):
        states = check_array(trajectories, "trajectories", kind="int", ndim=2)
        if states.size == 0:
            raise ValueError(f"trajectories: no states (shape {states.shape})")
        return states
    if isinstance(trajectories, Sequence) and not isinstance(trajectories, (str, bytes)):
        if len(trajectories) == 0:
            raise ValueError("trajectories: empty sequence")
        out = [
            check_array(item, f"trajectories[{i}]", kind="int", ndim=1)
            for i, item in enumerate(trajectories)
        ]
        for i, states in enumerate(out):
            if states.size == 0:
                raise ValueError(f"trajectories[{i}]: no states")
        return out
    raise TypeError(
        "trajectories: expected Trajectories, a 2-D int array of states or a sequence of "
        f"1-D state arrays, got {type(trajectories).__name__}"
    )


def empirical_feature_expectations(
    trajectories: object, features: object, gamma: float
) -> np.ndarray:
    """Monte-Carlo feature expectations ``(1/m) sum_i sum_t gamma^t phi(s_t^(i))``, ``(k,)``.

    ``trajectories``: :class:`Trajectories` (all ``horizon + 1`` states
    ``s_0 .. s_H`` are used), a 2-D int array of states ``(m, T)``, or a
    sequence of 1-D state arrays (possibly of different lengths). The
    lecture's "feature expectations can be readily estimated from sample
    trajectories" (Abbeel & Ng 2004, Sec. 3).

    Truncation bias: a trajectory with states ``s_0 .. s_H`` misses the tail
    ``sum_{t > H} gamma^t phi(s_t)``, at most ``gamma^(H+1) max|phi| / (1 -
    gamma)`` per feature; choose ``H`` with ``gamma^(H+1) / (1 - gamma)`` small.
    """
    gamma = check_gamma(gamma)
    phi = _check_features(features, None)
    states = _states_of(trajectories)
    n_states = phi.shape[0]
    if isinstance(states, np.ndarray):
        if states.size and (states.min() < 0 or states.max() >= n_states):
            raise ValueError(f"trajectories: states must be in [0, {n_states})")
        discounts = gamma ** np.arange(states.shape[1])
        # sum_t gamma^t phi(s_t), averaged over trajectories
        return np.tensordot(discounts, phi[states], axes=([0], [1])).mean(axis=0)
    total = np.zeros(phi.shape[1:])
    for i, s in enumerate(states):
        if s.size and (s.min() < 0 or s.max() >= n_states):
            raise ValueError(f"trajectories[{i}]: states must be in [0, {n_states})")
        total += (gamma ** np.arange(s.size)) @ phi[s]
    return total / len(states)
