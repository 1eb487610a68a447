"""Apprenticeship learning via inverse RL: feature expectation matching (chapter 04).

Abbeel & Ng (2004), Sec. 3; the lecture's "Feature expectation matching"
slides. With a reward linear in features, ``R(s) = w^T phi(s)``, the value of a
policy is ``w^T mu(pi)`` with ``mu(pi) = E[sum_t gamma^t phi(s_t) | pi]``. If
``||mu(pi) - mu_E||_2 <= eps`` then ``|w^T mu(pi) - w^T mu_E| <= eps ||w||_2``
for *every* ``w`` (Cauchy-Schwarz), so matching feature expectations is enough
to do as well as the expert on the unknown true reward.

The algorithm (both variants of the paper)::

    pick pi^(0) (random deterministic policy), mu^(0) = mu(pi^(0)), i = 1
    loop
        max-margin:  t^(i) = max_{||w||_2 <= 1} min_{j < i} w^T (mu_E - mu^(j)),
                     w^(i) the maximiser (an SOCP, solved with cvxpy)
        projection:  mu_bar^(i-1) = orthogonal projection of mu_E onto the line
                     through mu_bar^(i-2) and mu^(i-1)  (mu_bar^(0) = mu^(0)),
                     w^(i) = mu_E - mu_bar^(i-1),  t^(i) = ||w^(i)||_2
        if t^(i) <= tol: stop
        pi^(i) = optimal policy for R = (w^(i))^T phi    (exact value iteration)
        mu^(i) = mu(pi^(i))                              (exact occupancy solve)
        i = i + 1

The max-margin ``t^(i)`` is the distance from ``mu_E`` to the convex hull of
``mu^(0..i-1)`` (duality), and its closest point is ``mu_E - t^(i) w^(i)``; the
projection ``t^(i)`` is the distance of one point of that hull, so an upper
bound on it. ``max_iter`` iterations make at most ``max_iter - 1`` RL steps
(the last iteration only computes ``t``).

What is returned: every policy found, their feature expectations, and the
mixture ``lambda`` (``lambda >= 0``, ``sum lambda = 1``) whose ``sum_i lambda_i
mu^(i)`` is the point of the hull closest to ``mu_E`` -- the paper's QP. A
mixture is run by drawing policy ``i`` with probability ``lambda_i`` once, at
the start; :attr:`ApprenticeshipResult.policy` is the stationary stochastic
policy with the same state-action occupancy (hence the same ``mu``; Syed,
Bowling & Schapire 2008, Thm. 1). The slide's practical alternative, "pick the
best one of this set and pick the corresponding reward function", is
:attr:`ApprenticeshipResult.best`: *the single policy whose mu is closest to
mu_E in the 2-norm* (the paper leaves the pick to a designer; closeness in
feature expectations is the criterion the algorithm itself optimises), with
:attr:`ApprenticeshipResult.best_w`, the reward it is optimal for.

Where the learner's ``mu`` starts: ``mdp.initial`` (``start="mdp"``, the
paper's rule) or the demonstrations' start states (``start="demonstrations"``,
this book's variance reduction); see :mod:`lecture_lib.irl.expert`.

:func:`mimic_expert_policy` is the paper's "mimic the expert" baseline.
"""

from __future__ import annotations

import functools
import warnings
from dataclasses import dataclass, fields

import cvxpy as cp
import numpy as np
from tqdm.auto import tqdm

from lecture_lib._compat import legacy_arguments
from lecture_lib._solvers import solve_cvxpy
from lecture_lib._validate import (
    as_trajectories,
    check_array,
    check_bool,
    check_choice,
    check_features,
    check_int,
    check_rng,
    check_tol,
)
from lecture_lib.irl.expert import START_RULES, expert_feature_expectations, start_distribution
from lecture_lib.irl.mwal import occupancy_policy
from lecture_lib.irl.result import HistoryRecorder, IRLResult, _frozen
from lecture_lib.mdp import (
    TabularMDP,
    Trajectories,
    check_mdp,
    occupancy,
    planning_tol,
    value_iteration,
)
from lecture_lib.ties import first_minimum

__all__ = [
    "METHODS",
    "ApprenticeshipResult",
    "apprenticeship",
    "closest_mixture",
    "max_margin_step",
    "mimic_expert_policy",
    "projection_step",
]

METHODS = ("projection", "max_margin")


@dataclass(frozen=True, kw_only=True)
class ApprenticeshipResult(IRLResult):
    """Output of :func:`apprenticeship` (base fields in :class:`~lecture_lib.irl.result.IRLResult`).

    Base fields, as this learner fills them: ``w`` (k,) is the last iteration's
    ``w^(n_iter)`` (max-margin: the unit-norm reward under which the expert
    beats every policy found by ``t``; projection: ``mu_E - mu_bar``, of norm
    ``t``); ``reward = features @ w``; ``policy`` (S, A) the stationary policy
    with the mixture's occupancy; ``mu = mixture_mu``; ``converged`` is
    ``t <= tol`` (the feature-expectation gap of the paper's stopping rule);
    ``n_iter`` the number of iterations (``len(t)``); ``history["t"]``.

    Attributes
    ----------
    policies : (n, S) int64
        ``pi^(0..n-1)``; ``policies[0]`` is the initial random policy and
        ``policies[i]`` (``i >= 1``) is optimal for the reward ``ws[i-1] @ phi``.
    mus : (n, k)
        ``mus[i] = mu(pi^(i))`` (exact, from the learner's start distribution).
    ws : (m, k)
        ``w^(1..m)``, one per iteration (``m = n`` when the last ``w`` needed no
        new policy, which is the case when converged or at ``max_iter``).
    t : (m,)
        ``t^(1..m)``: the margin (max-margin) or the distance ``||mu_E -
        mu_bar||`` (projection) at each iteration.
    mu_bars : (m, k)
        The point ``mu_E - w`` (projection) or ``mu_E - t w`` (max-margin)
        whose distance to ``mu_E`` is ``t``: a point of the hull of ``mus``.
    mixture : (n,)
        Weights ``lambda`` of the hull point closest to ``mu_E`` (QP).
    mixture_mu : (k,)
        ``lambda @ mus``.
    distance : float
        ``||mixture_mu - mu_E||_2`` (``<= t[-1]``).
    best : int
        Index of the single policy whose ``mu`` is closest to ``mu_E``.
    initial : (S,)
        The start distribution of the learner's ``mu`` (the start rule).
    """

    policies: np.ndarray
    mus: np.ndarray
    ws: np.ndarray
    t: np.ndarray
    mu_bars: np.ndarray
    mixture: np.ndarray
    mixture_mu: np.ndarray
    distance: float
    best: int
    initial: np.ndarray

    def __post_init__(self) -> None:
        """Check the base fields, then store the extra arrays read-only too."""
        super().__post_init__()
        for item in fields(self):
            value = getattr(self, item.name)
            if isinstance(value, np.ndarray) and value.flags.writeable:
                object.__setattr__(self, item.name, _frozen(value))

    @property
    def n_policies(self) -> int:
        """Number of policies found, ``pi^(0)`` included."""
        return int(self.policies.shape[0])

    @property
    def best_policy(self) -> np.ndarray:
        """``(S,)`` int: ``policies[best]``."""
        return self.policies[self.best]

    @property
    def best_mu(self) -> np.ndarray:
        """``(k,)``: ``mus[best]``."""
        return self.mus[self.best]

    @property
    def best_w(self) -> np.ndarray | None:
        """``(k,)``: the reward weights :attr:`best_policy` is optimal for.

        The slide's "pick the corresponding reward function"; ``None`` when the
        best policy is the random ``pi^(0)``.
        """
        return None if self.best == 0 else self.ws[self.best - 1]

    @property
    def n_rl_steps(self) -> int:
        """Number of RL steps (value iterations) the run made: ``n_policies - 1``."""
        return self.n_policies - 1


# --------------------------------------------------------------------- steps


def _check_point_set(mus: object, n_features: int | None, name: str = "mus") -> np.ndarray:
    points = check_array(mus, name, ndim=2)
    if points.shape[0] == 0 or points.shape[1] == 0:
        raise ValueError(f"{name}: expected at least one point of at least one feature")
    if n_features is not None and points.shape[1] != n_features:
        raise ValueError(
            f"{name}: expected {n_features} columns (one per feature), got shape {points.shape}"
        )
    return points


def max_margin_step(expert_mu: object, mus: object) -> tuple[float, np.ndarray]:
    """Solve the max-margin step ``max_{||w||_2 <= 1} min_j w^T (mu_E - mu_j)``.

    Abbeel & Ng (2004), Sec. 3, step 2 (the max-margin / SVM form), solved as a
    second-order cone program through :func:`lecture_lib._solvers.solve_cvxpy`.

    Parameters
    ----------
    expert_mu : (k,)
        The expert's feature expectations ``mu_E``.
    mus : (n, k)
        Feature expectations ``mu^(j)`` of the policies found so far (``n >= 1``).

    Returns
    -------
    t : float
        The margin, ``>= 0`` (``w = 0`` is feasible); it equals the distance
        from ``mu_E`` to the convex hull of the rows of ``mus``.
    w : (k,)
        The maximiser, of unit norm (``0`` when ``t = 0``).
    """
    mu_e = check_array(expert_mu, "expert_mu", ndim=1)
    points = _check_point_set(mus, mu_e.size)
    diffs = mu_e[None, :] - points
    # Rescale so the solver sees O(1) numbers (mu grows like 1 / (1 - gamma)).
    scale = max(1.0, float(np.max(np.abs(diffs))))
    w = cp.Variable(mu_e.size)
    t = cp.Variable()
    problem = cp.Problem(cp.Maximize(t), [diffs / scale @ w >= t, cp.norm(w, 2) <= 1])
    solve_cvxpy(problem, "max_margin_step")
    w_val = np.asarray(w.value, dtype=np.float64)
    norm = float(np.linalg.norm(w_val))
    if norm <= 1e-12:
        return 0.0, np.zeros(mu_e.size)
    w_val = w_val / norm
    return max(float(np.min(diffs @ w_val)), 0.0), w_val


def projection_step(expert_mu: object, mu_bar_prev: object, mu_new: object) -> np.ndarray:
    """Project ``mu_E`` onto the line through ``mu_bar_prev`` and ``mu_new`` (projection step).

    Abbeel & Ng (2004), Sec. 3.1::

        mu_bar^(i-1) = mu_bar^(i-2) + [(mu^(i-1) - mu_bar^(i-2))^T (mu_E - mu_bar^(i-2))
                        / ||mu^(i-1) - mu_bar^(i-2)||^2] (mu^(i-1) - mu_bar^(i-2))

    The step is clipped to ``[0, 1]`` so the result stays on the segment (in
    the paper's setting, ``mu^(i-1)`` optimal for ``w = mu_E - mu_bar^(i-2)``,
    the unclipped step already lies in ``[0, 1]``).

    Parameters
    ----------
    expert_mu : (k,)
        ``mu_E``.
    mu_bar_prev : (k,)
        ``mu_bar^(i-2)``, the previous projected point.
    mu_new : (k,)
        ``mu^(i-1)``, the feature expectations of the newest policy.

    Returns
    -------
    (k,)
        ``mu_bar^(i-1)`` (a copy of ``mu_bar_prev`` if the two points coincide).
    """
    mu_e = check_array(expert_mu, "expert_mu", ndim=1)
    if mu_e.size == 0:
        raise ValueError("expert_mu: expected at least one feature")
    prev = check_array(mu_bar_prev, "mu_bar_prev", shape=(mu_e.size,))
    new = check_array(mu_new, "mu_new", shape=(mu_e.size,))
    d = new - prev
    dd = float(d @ d)
    if dd == 0.0:
        return prev
    step = float(np.clip(d @ (mu_e - prev) / dd, 0.0, 1.0))
    return prev + step * d


def closest_mixture(mus: object, expert_mu: object) -> np.ndarray:
    """Mixture weights ``lambda`` minimising ``||lambda @ mus - mu_E||_2`` over the simplex.

    The paper's QP (Abbeel & Ng 2004, Sec. 3): ``min ||mu_E - mu||_2`` s.t.
    ``mu = sum_i lambda_i mu^(i)``, ``lambda >= 0``, ``sum_i lambda_i = 1``.
    Solved through :func:`lecture_lib._solvers.solve_cvxpy` (a second-order
    cone program in the norm, which keeps distances accurate to the solver
    tolerance), then polished: the equality-constrained least-squares problem
    on the solver's support is solved exactly and kept if it stays feasible
    and is no worse; the nearest single point is kept if it is better still.

    Parameters
    ----------
    mus : (n, k)
        The points ``mu^(i)`` (``n >= 1``).
    expert_mu : (k,)
        The target ``mu_E``.

    Returns
    -------
    (n,)
        ``lambda >= 0`` summing to 1.
    """
    points = _check_point_set(mus, None)
    mu_e = check_array(expert_mu, "expert_mu", shape=(points.shape[1],))
    n = points.shape[0]
    if n == 1:
        return np.ones(1)
    scale = max(1.0, float(np.max(np.abs(points - mu_e))))
    centred = (points - mu_e) / scale
    lam = cp.Variable(n)
    problem = cp.Problem(cp.Minimize(cp.norm(centred.T @ lam, 2)), [lam >= 0, cp.sum(lam) == 1])
    solve_cvxpy(problem, "closest_mixture")
    weights = np.clip(np.asarray(lam.value, dtype=np.float64), 0.0, None)
    weights /= weights.sum()

    def objective(x: np.ndarray) -> float:
        return float(np.sum((x @ centred) ** 2))

    support = np.flatnonzero(weights > 1e-7 * weights.max())
    if support.size >= 2:
        # KKT system of min ||C_S^T x||^2 s.t. 1^T x = 1 on the support S.
        C = centred[support]
        m = support.size
        kkt = np.zeros((m + 1, m + 1))
        kkt[:m, :m] = 2.0 * C @ C.T
        kkt[:m, m] = 1.0
        kkt[m, :m] = 1.0
        rhs = np.zeros(m + 1)
        rhs[m] = 1.0
        x = np.linalg.lstsq(kkt, rhs, rcond=None)[0][:m]
        if np.all(x >= 0) and abs(x.sum() - 1.0) < 1e-9:
            polished = np.zeros(n)
            polished[support] = x / x.sum()
            if objective(polished) <= objective(weights):
                weights = polished
    # Never worse than the best single vertex (guards the solver's tolerance).
    nearest = int(np.argmin(np.sum(centred**2, axis=1)))
    if objective(np.eye(n)[nearest]) <= objective(weights):
        weights = np.eye(n)[nearest]
    return weights


# ----------------------------------------------------------------- algorithm


@legacy_arguments(
    positional=("method", "tol", "max_iter", "rng"),
    renamed={"eps": "tol", "expert_mu": "expert"},
)
def apprenticeship(
    mdp: TabularMDP,
    features: object,
    expert: object,
    *,
    method: str = "projection",
    tol: float = 1e-3,
    max_iter: int = 100,
    rng: np.random.Generator | int | None = None,
    start: str = "mdp",
    progress: bool = False,
) -> ApprenticeshipResult:
    """Abbeel & Ng (2004) apprenticeship learning (the algorithm of the module docstring).

    Parameters
    ----------
    mdp : TabularMDP
        The MDP without reward (``gamma`` and the start rule define ``mu``).
    features : (S, k)
        State features ``phi``; the reward is ``R(s) = w^T phi(s)``.
    expert : Trajectories or (k,)
        The demonstrations (``mu_E`` is their discounted empirical feature
        expectation over all ``H + 1`` states) or ``mu_E`` itself.
    method : {"projection", "max_margin"}
        The step that computes ``w^(i)`` and ``t^(i)``.
    tol : float
        Stop when ``t^(i) <= tol`` (``> 0``; in the units of ``mu``).
    max_iter : int
        At most this many iterations (so at most ``max_iter - 1`` RL steps).
    rng : None, int or numpy.random.Generator
        For the random initial deterministic policy ``pi^(0)`` (SPEC 7).
    start : {"mdp", "demonstrations"}
        Where the learner's own ``mu`` starts (:mod:`lecture_lib.irl.expert`):
        ``mdp.initial`` (the paper's rule) or the demonstrations' start states
        (this book's variance reduction; needs ``expert`` as Trajectories).
    progress : bool
        Show a tqdm bar over the iterations.

    Returns
    -------
    ApprenticeshipResult
        ``converged`` is ``t <= tol`` (the paper's stopping rule: some point
        of the hull of the policies found is within ``tol`` of ``mu_E``).

    Notes
    -----
    The earlier signature ``apprenticeship(mdp, features, expert_mu, method,
    eps, max_iter, rng)`` still works, with a ``DeprecationWarning``.
    """
    mdp = check_mdp(mdp)
    phi = check_features(features, mdp.n_states)
    mu_e = expert_feature_expectations(mdp, phi, expert)
    method = check_choice(method, "method", METHODS)
    tol = check_tol(tol)
    max_iter = check_int(max_iter, "max_iter", 1)
    rng = check_rng(rng)
    start = check_choice(start, "start", START_RULES)
    progress = check_bool(progress, "progress")
    p0 = start_distribution(mdp, expert, start)
    learner_mdp = mdp if start == "mdp" else mdp.with_initial(p0)

    history = HistoryRecorder()
    policies = [rng.integers(0, mdp.n_actions, size=mdp.n_states).astype(np.int64)]
    occupancies = [occupancy(learner_mdp, policies[0])]
    mus = [occupancies[0] @ phi]
    ws: list[np.ndarray] = []
    ts: list[float] = []
    mu_bars: list[np.ndarray] = []
    mu_bar = mus[0].copy()
    converged = False
    bar = tqdm(total=max_iter, desc=f"apprenticeship ({method})", disable=not progress, leave=False)
    for i in range(1, max_iter + 1):
        if method == "projection":
            if i >= 2:
                mu_bar = projection_step(mu_e, mu_bar, mus[-1])
            w = mu_e - mu_bar
            t = float(np.linalg.norm(w))
            mu_bars.append(mu_bar.copy())
        else:
            t, w = max_margin_step(mu_e, np.asarray(mus))
            mu_bars.append(mu_e - t * w)
        ws.append(w)
        ts.append(t)
        history.record(t=t)
        bar.update(1)
        if t <= tol:
            converged = True
            break
        if i == max_iter:
            break
        reward = phi @ w
        _, _, policy = value_iteration(mdp, reward, tol=planning_tol(reward, mdp.gamma))
        policies.append(policy)
        occupancies.append(occupancy(learner_mdp, policy))
        mus.append(occupancies[-1] @ phi)
    bar.close()

    mus_arr = np.asarray(mus)
    lam = closest_mixture(mus_arr, mu_e)
    mixture_mu = lam @ mus_arr
    # the stationary policy with the mixture's state-action occupancy
    x = np.zeros((mdp.n_states, mdp.n_actions))
    states = np.arange(mdp.n_states)
    for weight, policy, d in zip(lam, policies, occupancies, strict=True):
        if weight > 0:
            np.add.at(x, (states, policy), weight * d)
    # policies that differ only where the start never leads share mu in exact
    # arithmetic: the first of the closest, not the one rounding favours
    best = first_minimum(np.linalg.norm(mus_arr - mu_e, axis=1))
    w_last = np.asarray(ws[-1])
    return ApprenticeshipResult(
        w=w_last,
        reward=phi @ w_last,
        # the exact solves can leave -1e-16 where an occupancy is 0
        policy=occupancy_policy(np.clip(x, 0.0, None)),
        mu=mixture_mu,
        expert_mu=mu_e,
        converged=converged,
        n_iter=len(ts),
        history=history.as_dict(),
        method=method,
        seconds=history.elapsed,
        policies=np.asarray(policies, dtype=np.int64),
        mus=mus_arr,
        ws=np.asarray(ws),
        t=np.asarray(ts),
        mu_bars=np.asarray(mu_bars),
        mixture=lam,
        mixture_mu=mixture_mu,
        distance=float(np.linalg.norm(mixture_mu - mu_e)),
        best=best,
        initial=p0,
    )


# ------------------------------------------------------------------ baseline


def mimic_expert_policy(
    mdp: TabularMDP,
    expert: Trajectories,
    *,
    default: int | None = None,
    rng: np.random.Generator | int | None = None,
) -> np.ndarray:
    """Mimic the expert: the baseline of Abbeel & Ng (2004), Sec. 5.1, ``(S,)`` int.

    In every state the demonstrations visit, take the expert's most frequent
    action there (ties to the lowest action index); in unvisited states take
    ``default`` if given, else a uniformly random action. Behavioural cloning
    with a lookup table.

    Parameters
    ----------
    mdp : TabularMDP
        The MDP (its sizes).
    expert : Trajectories
        The demonstrations.
    default : int, optional
        The action of unvisited states (default: random).
    rng : None, int or numpy.random.Generator
        For the random actions of unvisited states (SPEC 7).

    Returns
    -------
    (S,) int64
        The policy.

    Notes
    -----
    The earlier order ``mimic_expert_policy(trajectories, mdp, default, rng)``
    still works, with a ``DeprecationWarning``.
    """
    mdp = check_mdp(mdp)
    trajectories = as_trajectories(expert, mdp.n_states, mdp.n_actions)
    S, A = mdp.n_states, mdp.n_actions
    states, actions = trajectories.pairs()
    counts = np.zeros((S, A))
    np.add.at(counts, (states, actions), 1.0)
    if default is None:
        fallback = check_rng(rng).integers(0, A, size=S)
    else:
        default = check_int(default, "default", 0, A - 1)
        fallback = np.full(S, default)
    visited = counts.sum(axis=1) > 0
    return np.where(visited, np.argmax(counts, axis=1), fallback).astype(np.int64)


def _mimic_legacy_order(func):
    """Accept the earlier ``(trajectories, mdp, default, rng)`` order of the baseline."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        if len(args) >= 2 and isinstance(args[0], Trajectories) and isinstance(args[1], TabularMDP):
            extra = args[2:]
            if len(extra) > 2:
                raise TypeError("mimic_expert_policy() takes at most 4 positional arguments")
            for key, value in zip(("default", "rng"), extra, strict=False):
                if key in kwargs:
                    raise TypeError(f"mimic_expert_policy() got multiple values for {key!r}")
                kwargs[key] = value
            warnings.warn(
                "mimic_expert_policy: the order (trajectories, mdp, ...) is deprecated; "
                "write mimic_expert_policy(mdp, expert, default=..., rng=...)",
                DeprecationWarning,
                stacklevel=2,
            )
            args = (args[1], args[0])
        return func(*args, **kwargs)

    return wrapper


mimic_expert_policy = _mimic_legacy_order(mimic_expert_policy)
