"""Evaluation helpers shared by every IRL chapter (chapters 02-05).

What a learned reward or policy is judged by:

* :func:`expected_value_difference` -- the *true* value of the expert minus the
  true value of the policy that is optimal for the *learned* reward (Levine,
  Popović & Koltun 2011, "expected value difference"); the lecture's "for a
  policy to be guaranteed to perform as well as the expert ..." turned into a
  number.
* :func:`misprediction_rate` -- fraction of states where a policy's most likely
  action is not one the reference takes, ties split evenly (optionally
  weighted, e.g. by the expert's occupancy).
* :func:`feature_expectation_gap` -- ``||mu(pi) - mu_E||_2``, the quantity of
  the "Feature expectation matching" slide (Abbeel & Ng 2004, Sec. 3); ``pi``
  may be a *mixture* of policies (a list plus weights), as the algorithms of
  chapter 04 return.

Conventions are those of :mod:`lecture_lib.mdp`: ``policy`` is ``(S,)`` int or
``(S, A)`` rows summing to 1; rewards ``(S,)`` or ``(S, A)``; values are taken
from the MDP's start distribution, ``V(pi) = initial @ V_pi``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from lecture_lib._validate import (
    check_array,
    check_distribution,
    check_features,
    check_policy,
)
from lecture_lib.mdp import (
    TabularMDP,
    check_mdp,
    expected_return,
    feature_expectations,
    planning_tol,
    value_iteration,
)

__all__ = [
    "LIKELY_ATOL",
    "expected_value_difference",
    "feature_expectation_gap",
    "misprediction_rate",
    "mixture_feature_expectations",
]


# ------------------------------------------------------------------ metrics


def expected_value_difference(
    mdp: TabularMDP,
    true_reward: object,
    learned_reward: object,
    expert_policy: object,
) -> float:
    """``V(pi_E; R_true) - V(pi_learned; R_true)``, from ``mdp.initial``.

    Levine, Popovic & Koltun (2011), "expected value difference". Zero when
    the learned reward induces a policy as good as the expert's; negative
    when it beats a suboptimal expert.

    Parameters
    ----------
    mdp : TabularMDP
        The MDP.
    true_reward : (S,) or (S, A)
        The reward the policies are scored by.
    learned_reward : (S,) or (S, A)
        The learned reward; ``pi_learned`` is its optimal (greedy, ties to the
        lowest action) policy, by value iteration to
        :func:`~lecture_lib.mdp.planning_tol`.
    expert_policy : (S,) int or (S, A)
        The expert's policy.

    Returns
    -------
    float
        The difference of the exact values ``initial @ V_pi`` under
        ``true_reward`` (:func:`lecture_lib.mdp.expected_return`).
    """
    mdp = check_mdp(mdp)
    expert = check_policy(expert_policy, mdp.n_states, mdp.n_actions, "expert_policy")
    true = _check_reward(mdp, true_reward, "true_reward")
    learned = _check_reward(mdp, learned_reward, "learned_reward")
    _, _, learned_policy = value_iteration(mdp, learned, tol=planning_tol(learned, mdp.gamma))
    return expected_return(mdp, expert, true) - expected_return(mdp, learned_policy, true)


def _check_reward(mdp: TabularMDP, reward: object, name: str) -> np.ndarray:
    r = check_array(reward, name, ndim=(1, 2))
    if r.shape not in ((mdp.n_states,), (mdp.n_states, mdp.n_actions)):
        raise ValueError(
            f"{name}: expected shape ({mdp.n_states},) or ({mdp.n_states}, {mdp.n_actions}), "
            f"got {r.shape}"
        )
    return r


LIKELY_ATOL = 1e-8
"""Probabilities within this of a row's largest count as tied "most likely" actions.

A soft policy computed in floating point carries rounding of order 1e-12
(relative rounding of its Q-values times their scale); two actions tied in
exact arithmetic come out up to that far apart, in either order, depending on
the machine. 1e-8 is far above that noise, and a gap below it decides nothing.
"""


def _action_sets(policy: object, name: str, n_actions: int | None = None) -> np.ndarray:
    """``(S, A)`` bool: each state's most likely actions (a tie keeps every tied action)."""
    if policy is None or isinstance(policy, (str, bytes, dict, set)):
        raise TypeError(
            f"{name}: expected a policy array or a boolean mask, got {type(policy).__name__}"
        )
    pi = np.asarray(policy)
    if pi.ndim == 1:  # no MDP here: any nonnegative action index
        actions = check_array(pi, name, kind="int", minimum=0)
        width = int(actions.max()) + 1 if actions.size else 1
        width = max(width, n_actions or 0)
        sets = np.zeros((actions.size, width), dtype=bool)
        sets[np.arange(actions.size), actions] = True
        return sets
    if pi.ndim == 2 and pi.shape[1] >= 1:
        if pi.dtype == bool:
            if not pi.any(axis=1).all():
                row = int(np.flatnonzero(~pi.any(axis=1))[0])
                raise ValueError(f"{name}: a boolean mask needs an action in every row (row {row})")
            return pi.copy()
        pi = check_policy(pi, pi.shape[0], pi.shape[1], name)
        return pi >= pi.max(axis=1, keepdims=True) - LIKELY_ATOL
    raise ValueError(
        f"{name}: expected shape (S,) int, (S, A) stochastic or an (S, A) boolean mask, "
        f"got {pi.shape}"
    )


def misprediction_rate(
    policy: object,
    reference: object,
    states: object | None = None,
    *,
    weights: object | None = None,
) -> float:
    """Fraction of states where the policy's most likely action is not one the reference takes.

    Each argument is reduced to a set of actions per state: an int policy to
    its action; a stochastic policy to its most likely actions (probabilities
    within :data:`LIKELY_ATOL` of the row's largest); a boolean mask to the
    actions it marks, e.g. ``optimal_actions(Q)``
    (:func:`lecture_lib.mdp.optimal_actions`), the actions an optimal policy
    may take. A state counts by the share of the policy's most likely actions
    that the reference does not take, ``1 - |A & B| / |A|``: a tie is split
    evenly, as if it were broken at random. Two actions tied in exact
    arithmetic therefore count the same on every machine, whichever of them
    rounding put ahead.

    Parameters
    ----------
    policy : (S,) int, (S, A) stochastic or (S, A) bool
        The policy judged.
    reference : (S,) int, (S, A) stochastic or (S, A) bool
        What it is judged against (an expert's policy, or the optimal actions).
    states : optional
        What to compare on: a 1-D int array of state indices (repeats count
        repeatedly, so passing the visited states of demonstrations weights
        by visitation), a boolean ``(S,)`` mask, or ``(S,)`` float weights
        (as ``weights``). Default: all states.
    weights : (S,) float, optional
        Nonnegative weights with a positive sum (e.g. the expert's occupancy
        :func:`lecture_lib.mdp.occupancy`), normalised here. Cannot be
        combined with ``states``.

    Returns
    -------
    float
        The (weighted) mean share of mispredicted most likely actions, in
        ``[0, 1]``; for two ``(S,)`` int policies, the fraction of states
        where they differ.
    """
    a = _action_sets(policy, "policy")
    b = _action_sets(reference, "reference", a.shape[1])
    if a.shape[0] != b.shape[0]:
        raise ValueError(f"reference: expected {a.shape[0]} states (as policy), got {b.shape[0]}")
    width = max(a.shape[1], b.shape[1])
    a = np.pad(a, ((0, 0), (0, width - a.shape[1])))
    b = np.pad(b, ((0, 0), (0, width - b.shape[1])))
    disagree = 1.0 - (a & b).sum(axis=1) / a.sum(axis=1)
    n_states = a.shape[0]
    if states is not None and weights is not None:
        raise ValueError("weights: pass either states or weights, not both")
    if states is not None:
        raw = np.asarray(states) if isinstance(states, (np.ndarray, Sequence)) else None
        if raw is None or isinstance(states, (str, bytes)):
            raise TypeError(
                "states: expected a 1-D int array of state indices, a boolean mask or (S,) "
                f"float weights, got {type(states).__name__}"
            )
        if raw.dtype == bool:
            if raw.shape != (n_states,):
                raise ValueError(
                    f"states: a boolean mask needs shape ({n_states},), got {raw.shape}"
                )
            if not raw.any():
                raise ValueError("states: the mask selects no state")
            return float(disagree[raw].mean())
        if np.issubdtype(raw.dtype, np.floating):
            return misprediction_rate(policy, reference, weights=raw)
        idx = check_array(raw, "states", kind="int", ndim=1, minimum=0, maximum=n_states - 1)
        if idx.size == 0:
            raise ValueError("states: empty (no state to compare on)")
        return float(disagree[idx].mean())
    if weights is not None:
        wts = check_array(weights, "weights", shape=(n_states,), minimum=0.0)
        if wts.sum() <= 0:
            raise ValueError("weights: expected nonnegative weights with a positive sum")
        return float(wts @ disagree / wts.sum())
    return float(disagree.mean())


def mixture_feature_expectations(
    mdp: TabularMDP,
    policies: Sequence[object],
    features: object,
    weights: object | None = None,
) -> np.ndarray:
    """``sum_i lambda_i mu(pi_i)``: feature expectations of a mixture of policies.

    A mixture picks policy ``i`` with probability ``lambda_i`` once, at the
    start, and follows it (Abbeel & Ng 2004, Sec. 3); by linearity its feature
    expectations are the weighted average.

    Parameters
    ----------
    mdp : TabularMDP
        The MDP.
    policies : sequence of policies, or an (n, S) / (n, S, A) array
        The mixed policies (each ``(S,)`` int or ``(S, A)`` stochastic).
    features : (S, k) array
        The features (an ``(S,)`` vector counts as one feature).
    weights : (n,) array, optional
        Mixture weights, nonnegative and summing to 1 (default uniform).

    Returns
    -------
    (k,) float
        ``mu`` of the mixture.
    """
    mdp = check_mdp(mdp)
    phi = check_features(features, mdp.n_states, allow_vector=True)
    if isinstance(policies, (str, bytes)) or not isinstance(policies, (Sequence, np.ndarray)):
        raise TypeError(
            "policies: expected a sequence of policies or an array stacking them "
            f"((n, S) int or (n, S, A)), got {type(policies).__name__}"
        )
    if isinstance(policies, np.ndarray) and policies.ndim < 2:
        raise ValueError(
            f"policies: expected a sequence of policies or an (n, S) / (n, S, A) array, "
            f"got an array of shape {policies.shape} (one policy: pass [policy])"
        )
    policies = list(policies)
    if not policies:
        raise ValueError("policies: empty (no policy to mix)")
    checked = [
        check_policy(p, mdp.n_states, mdp.n_actions, f"policies[{i}]")
        for i, p in enumerate(policies)
    ]
    if weights is None:
        lam = np.full(len(checked), 1.0 / len(checked))
    else:
        lam = check_distribution(weights, "weights", len(checked))
        if lam.ndim != 1:
            raise ValueError(f"weights: expected shape ({len(checked)},), got {lam.shape}")
    mus = np.stack([feature_expectations(mdp, p, phi) for p in checked])
    return lam @ mus


def feature_expectation_gap(
    mdp: TabularMDP,
    policy: object,
    features: object,
    expert_mu: object,
    weights: object | None = None,
) -> float:
    """``||mu(pi) - mu_E||_2``, the gap the feature-matching algorithms close.

    ``mu(pi) = E[sum_t gamma^t phi(s_t) | pi, s_0 ~ initial]``; Abbeel & Ng
    (2004), Sec. 3.

    Parameters
    ----------
    mdp : TabularMDP
        The MDP.
    policy : policy, or a list of policies
        One policy (``(S,)`` int or ``(S, A)``), or a list (or ``(n, S, A)``
        array) of policies forming a mixture with ``weights``.
    features : (S, k) array
        The features.
    expert_mu : (k,) array
        The expert's feature expectations.
    weights : (n,) array, optional
        Mixture weights (only with a list of policies; default uniform).

    Returns
    -------
    float
        The Euclidean distance.
    """
    mdp = check_mdp(mdp)
    phi = check_features(features, mdp.n_states, allow_vector=True)
    mu_e = check_array(expert_mu, "expert_mu", shape=(phi.shape[1],))
    if isinstance(policy, (list, tuple)) or (isinstance(policy, np.ndarray) and policy.ndim == 3):
        mu = mixture_feature_expectations(mdp, policy, phi, weights)
    else:
        if weights is not None:
            raise ValueError("weights: only meaningful with a list of policies")
        mu = feature_expectations(mdp, check_policy(policy, mdp.n_states, mdp.n_actions), phi)
    return float(np.linalg.norm(mu - mu_e))
