"""Specification of lecture_lib.irl.max_margin (chapter 03).

The reference for every solution is the *full* QP over all deterministic
policies of a tiny MDP (A^S <= 81), enumerated here with dense linear algebra
and solved here with cvxpy -- never the module's own constraint set.
"""

from __future__ import annotations

import itertools
import warnings

import cvxpy as cp
import numpy as np
import pytest
from references import (
    all_deterministic_policies,
    dense_feature_expectations,
    dense_state_occupancy,
    dense_value,
)

from lecture_lib.envs.random_mdp import random_mdp
from lecture_lib.irl.max_margin import (
    Constraint,
    InfeasibleMarginError,
    MarginProblem,
    MaxMarginResult,
    best_policy_other_than,
    enumerate_policies,
    hamming_loss,
    margin_problem,
    margin_qp,
    max_margin,
    max_margin_multi,
    most_violated_constraint,
)
from lecture_lib.irl.result import IRLResult
from lecture_lib.mdp import TabularMDP, Trajectories, sample_trajectories, value_iteration

# ----------------------------------------------------------- dense references


def all_policies(n_states: int, n_actions: int) -> np.ndarray:
    return np.array(list(all_deterministic_policies(n_states, n_actions)))


def dense_reachable(mdp: TabularMDP, pi: np.ndarray, initial=None) -> np.ndarray:
    return dense_state_occupancy(mdp, pi, initial) > 1e-12


def enumerate_constraints(mdp, features, expert, loss, initial=None):
    """All ``(mu(pi), m(pi))`` of the problem, by brute force.

    ``loss``: None (m = 1 for pi differing from the expert on a state the
    expert reaches; ``expert=None`` means demonstrations, m = 1 for all) or an
    (S, A) array ``l`` (m = sum_s d_pi(s) l(s, pi(s))).
    """
    S = mdp.n_states
    rows = []
    reach = None if expert is None else dense_reachable(mdp, expert, initial)
    for pi in all_policies(S, mdp.n_actions):
        d = dense_state_occupancy(mdp, pi, initial)
        if loss is None:
            if expert is not None and np.array_equal(pi[reach], expert[reach]):
                continue
            margin = 1.0
        else:
            margin = float(d @ loss[np.arange(S), pi])
        rows.append((d @ features, margin))
    return rows


def full_qp(problems, C, half=False):
    """Solve min ||w||^2 + C sum_i xi_i over *all* constraints; ``problems`` = [(mu*, rows)].

    ``half=True`` solves Kolter et al.'s scaling 1/2 ||w||^2 + C sum_i xi_i instead.
    """
    k = problems[0][0].size
    w = cp.Variable(k)
    xi = cp.Variable(len(problems))
    constraints = [xi >= 0] if C is not None else [xi == 0]
    for i, (expert_mu, rows) in enumerate(problems):
        G = np.array([expert_mu - mu for mu, _ in rows])
        m = np.array([margin for _, margin in rows])
        constraints.append(G @ w >= m - xi[i])
    norm = (0.5 if half else 1.0) * cp.sum_squares(w)
    objective = norm + (0 if C is None else C * cp.sum(xi))
    problem = cp.Problem(cp.Minimize(objective), constraints)
    # to 1e-11, not Clarabel's default 1e-8: at 1e-8 the reference's w and xi came out up
    # to 4e-7 off and its optimum 7e-8, too close to the checks' 1e-6 and 1e-5
    problem.solve(solver=cp.CLARABEL, tol_gap_abs=1e-11, tol_gap_rel=1e-11, tol_feas=1e-11)
    assert problem.status == cp.OPTIMAL, problem.status
    return np.asarray(w.value), np.asarray(xi.value), float(problem.value)


def tiny_problem(seed: int, n_states: int, n_actions: int, k: int = 3, optimal: bool = True):
    rng = np.random.default_rng(seed)
    mdp = random_mdp(n_states, n_actions, 0.9, rng)
    features = rng.normal(size=(n_states, k))
    if optimal:  # expert optimal for a reward in the feature span: hard margin feasible
        _, _, expert = value_iteration(mdp, features @ rng.normal(size=k))
    else:
        expert = rng.integers(0, n_actions, size=n_states)
    custom = rng.uniform(0.0, 2.0, size=(n_states, n_actions))
    custom[np.arange(n_states), expert] = 0.0
    return mdp, features, expert, custom


def dense_expert_mu(mdp, features, expert):
    return dense_state_occupancy(mdp, expert) @ features


def reference_loss(kind, mdp, expert, custom):
    if kind is None:
        return None
    if kind == "hamming":
        loss = np.ones((mdp.n_states, mdp.n_actions))
        loss[np.arange(mdp.n_states), expert] = 0.0
        return loss
    return custom


def brute_force_optimal_value(mdp, reward):
    """max over all deterministic policies of initial @ V_pi (dense solves)."""
    return max(
        mdp.initial @ dense_value(mdp, pi, reward)
        for pi in all_policies(mdp.n_states, mdp.n_actions)
    )


CASES = [(0, 4, 2), (1, 3, 3), (2, 4, 3)]


# ------------------------------------------------------ agreement with the full QP


@pytest.mark.parametrize("loss_kind", [None, "hamming", "custom"])
@pytest.mark.parametrize("C", [None, 0.5])
@pytest.mark.parametrize(("seed", "n_states", "n_actions"), CASES)
def test_constraint_generation_equals_full_enumerated_qp(seed, n_states, n_actions, C, loss_kind):
    mdp, phi, expert, custom = tiny_problem(seed, n_states, n_actions, optimal=C is None)
    ref_loss = reference_loss(loss_kind, mdp, expert, custom)
    rows = enumerate_constraints(mdp, phi, expert, ref_loss)
    w_ref, xi_ref, obj_ref = full_qp([(dense_expert_mu(mdp, phi, expert), rows)], C)

    loss = custom if loss_kind == "custom" else loss_kind
    result = max_margin(mdp, phi, expert, C=C, loss=loss)
    assert result.converged
    np.testing.assert_allclose(result.w, w_ref, atol=1e-5)
    assert result.objective == pytest.approx(obj_ref, abs=1e-5, rel=1e-6)
    assert result.xi == pytest.approx(float(xi_ref[0]), abs=1e-5)
    if C is None:
        assert result.xi == 0.0

    # the expert's margin holds for every enumerated policy, up to slack and tol
    expert_value = result.w @ dense_expert_mu(mdp, phi, expert)
    for mu, margin in rows:
        assert expert_value >= result.w @ mu + margin - result.xi - 1e-6


@pytest.mark.parametrize(("seed", "n_states", "n_actions"), CASES)
def test_result_follows_the_learner_convention(seed, n_states, n_actions):
    mdp, phi, expert, _ = tiny_problem(seed, n_states, n_actions, optimal=False)
    result = max_margin(mdp, phi, expert, C=1.0, loss="hamming")
    assert isinstance(result, MaxMarginResult) and isinstance(result, IRLResult)
    assert result.method == "constraint_generation" and result.seconds > 0
    np.testing.assert_allclose(result.reward, phi @ result.w)
    # policy: optimal for the learned reward (brute force), mu: its feature expectations
    best = brute_force_optimal_value(mdp, result.reward)
    assert mdp.initial @ dense_value(mdp, result.policy, result.reward) == pytest.approx(best)
    np.testing.assert_allclose(result.mu, dense_feature_expectations(mdp, result.policy, phi))
    np.testing.assert_allclose(result.expert_mu, dense_expert_mu(mdp, phi, expert))
    # history: a dict of equal-length arrays, one entry per iteration
    keys = {
        "objective",
        "max_violation",
        "lower_bound",
        "upper_bound",
        "time_qp",
        "time_planning",
        "n_added",
        "seconds",
    }
    assert set(result.history) == keys
    assert {v.shape for v in result.history.values()} == {(result.n_iter,)}
    assert result.iterates.shape == (result.n_iter, phi.shape[1])
    assert result.iterate_xi.shape == (result.n_iter, 1)
    np.testing.assert_array_equal(result.iterates[-1], result.w)
    with pytest.raises(ValueError):
        result.iterates[0, 0] = 1.0  # read-only


@pytest.mark.parametrize("loss_kind", [None, "hamming"])
def test_subgradient_approaches_the_qp_objective(loss_kind):
    mdp, phi, expert, custom = tiny_problem(3, 4, 2, optimal=False)
    rows = enumerate_constraints(mdp, phi, expert, reference_loss(loss_kind, mdp, expert, custom))
    _, _, obj_ref = full_qp([(dense_expert_mu(mdp, phi, expert), rows)], 1.0)
    result = max_margin(mdp, phi, expert, C=1.0, loss=loss_kind, method="subgradient", max_iter=600)
    assert result.method == "subgradient"
    # best iterate: never below the optimum, within 2 % of it
    assert obj_ref - 1e-6 <= result.objective <= obj_ref * 1.02 + 1e-6
    # its reported objective is f(w) recomputed from the enumeration
    expert_mu = dense_expert_mu(mdp, phi, expert)
    hinge = max(0.0, max(result.w @ (mu - expert_mu) + m for mu, m in rows))
    assert result.objective == pytest.approx(result.w @ result.w + hinge, abs=1e-8)
    # converged is the certified gap, never claimed while f - lower bound > tol
    gap = result.objective - result.history["lower_bound"][-1]
    assert result.converged == (gap <= 1e-6 * max(1.0, result.objective))


def test_subgradient_reports_its_best_iterate():
    mdp, phi, expert, _ = tiny_problem(4, 3, 3, optimal=False)
    result = max_margin(mdp, phi, expert, C=2.0, loss="hamming", method="subgradient", max_iter=50)
    assert result.objective == pytest.approx(result.history["objective"].min())
    best = int(np.argmin(result.history["objective"]))
    np.testing.assert_array_equal(result.w, result.iterates[best])


# --------------------------------------------------- standard margin, m = 1, exactly


@pytest.mark.parametrize("seed", range(12))
def test_best_policy_other_than_expert_matches_enumeration(seed):
    rng = np.random.default_rng(100 + seed)
    S, A = (4, 2) if seed % 2 else (3, 3)
    # seeds 0, 3, 6, 9: sparse rows and a single start state, so that R* != S
    sparse = seed % 3 == 0
    initial = np.eye(S)[0] if sparse else None
    mdp = random_mdp(S, A, 0.8, rng, branching=2 if sparse else None, initial=initial)
    r = rng.normal(size=S)
    if seed % 4 < 2:  # expert optimal for r: the hard "second best" case
        _, _, expert = value_iteration(mdp, r)
    else:
        expert = rng.integers(0, A, size=S)
    reach = dense_reachable(mdp, expert)
    values = [
        dense_state_occupancy(mdp, pi) @ r
        for pi in all_policies(S, A)
        if not np.array_equal(pi[reach], expert[reach])
    ]
    found = best_policy_other_than(mdp, r, expert)
    assert not np.array_equal(found[reach], expert[reach])
    assert dense_state_occupancy(mdp, found) @ r == pytest.approx(max(values), abs=1e-9)


def test_best_other_policy_with_states_off_the_expert_path():
    # chain 0 -> 1 -> 2 (rewarding loop at 2); state 0 can also go to 3 (a decent
    # loop) that the expert, 0 -> 1 -> 2 -> 2, never reaches.
    S, A = 4, 2
    T = np.zeros((A, S, S))
    T[0, 0, 1], T[1, 0, 3] = 1.0, 1.0
    T[0, 1, 2], T[1, 1, 0] = 1.0, 1.0
    T[0, 2, 2], T[1, 2, 1] = 1.0, 1.0
    T[:, 3, 3] = 1.0
    initial = np.array([1.0, 0.0, 0.0, 0.0])
    mdp = TabularMDP(T, 0.9, initial)
    r = np.array([0.0, 0.0, 1.0, 0.8])
    expert = np.array([0, 0, 0, 0])
    reach = dense_reachable(mdp, expert)
    assert reach.tolist() == [True, True, True, False]
    best_value = max(
        dense_state_occupancy(mdp, pi) @ r
        for pi in all_policies(S, A)
        if not np.array_equal(pi[reach], expert[reach])
    )
    found = best_policy_other_than(mdp, r, expert)
    assert dense_state_occupancy(mdp, found) @ r == pytest.approx(best_value, abs=1e-10)


def test_standard_margin_ignores_policies_differing_only_on_unreachable_states():
    # state 3 is never reached from the start state: policies that differ from the
    # expert only there have the expert's feature expectations and are not "different".
    rng = np.random.default_rng(7)
    S, A = 4, 2
    T = rng.dirichlet(np.ones(3), size=(A, S))  # (A, S, 3) over states 0..2
    T = np.concatenate([T, np.zeros((A, S, 1))], axis=2)
    mdp = TabularMDP(T, 0.9, np.array([0.5, 0.5, 0.0, 0.0]))
    phi = rng.normal(size=(S, 3))
    _, _, expert = value_iteration(mdp, phi @ np.array([1.0, -1.0, 0.5]))
    rows = enumerate_constraints(mdp, phi, expert, None)
    assert len(rows) == 2**3 * 2 - 2  # everything but the 2 copies of the expert on R*
    w_ref, _, obj_ref = full_qp([(dense_expert_mu(mdp, phi, expert), rows)], None)
    result = max_margin(mdp, phi, expert)
    np.testing.assert_allclose(result.w, w_ref, atol=1e-5)
    assert result.objective == pytest.approx(obj_ref, abs=1e-5)


# ----------------------------------------------------------------- invariances


def test_solution_does_not_depend_on_the_initial_constraint_set():
    mdp, phi, expert, _ = tiny_problem(5, 4, 3, optimal=False)
    rng = np.random.default_rng(0)
    everything = all_policies(4, 3)
    plain = max_margin(mdp, phi, expert, C=1.0, loss="hamming")
    for _ in range(3):
        seed_set = everything[rng.permutation(len(everything))[:10]]
        seeded = max_margin(mdp, phi, expert, C=1.0, loss="hamming", initial_policies=seed_set)
        np.testing.assert_allclose(seeded.w, plain.w, atol=1e-6)
        assert seeded.objective == pytest.approx(plain.objective, abs=1e-6)
        assert len(seeded.policies) >= 10


def test_solution_does_not_depend_on_the_order_constraints_are_found():
    # the same constraints found in a different order: reversed seed sets, MDPs swapped
    first = tiny_problem(21, 4, 2, optimal=False)
    second = tiny_problem(22, 3, 3, optimal=False)
    triples = [first[:3], second[:3]]
    rng = np.random.default_rng(4)
    seeds = [all_policies(4, 2)[rng.choice(16, 5, replace=False)], all_policies(3, 3)[:6]]
    a = max_margin_multi(triples, C=0.8, loss="hamming", initial_policies=seeds)
    b = max_margin_multi(
        triples[::-1], C=0.8, loss="hamming", initial_policies=[s[::-1] for s in seeds[::-1]]
    )
    np.testing.assert_allclose(a.w, b.w, atol=1e-6)
    np.testing.assert_allclose(a.xi, b.xi[::-1], atol=1e-6)
    assert a.objective == pytest.approx(b.objective, abs=1e-6)


@pytest.mark.parametrize("loss_kind", [None, "hamming"])
def test_solution_is_invariant_to_relabelling_states(loss_kind):
    mdp, phi, expert, _ = tiny_problem(6, 4, 2, optimal=True)
    perm = np.random.default_rng(1).permutation(4)  # new state j is old state perm[j]
    T = mdp.dense_transitions()[:, perm][:, :, perm]
    permuted = TabularMDP(T, mdp.gamma, mdp.initial[perm])
    a = max_margin(mdp, phi, expert, loss=loss_kind)
    b = max_margin(permuted, phi[perm], expert[perm], loss=loss_kind)
    np.testing.assert_allclose(a.w, b.w, atol=1e-6)
    assert a.objective == pytest.approx(b.objective, abs=1e-6)


# -------------------------------------------------------------- several MDPs


def two_mdps():
    first = tiny_problem(8, 4, 2, optimal=False)
    second = tiny_problem(9, 3, 3, optimal=False)
    problems, triples = [], []
    for mdp, phi, expert, _ in (first, second):
        loss = reference_loss("hamming", mdp, expert, None)
        problems.append(
            (dense_expert_mu(mdp, phi, expert), enumerate_constraints(mdp, phi, expert, loss))
        )
        triples.append((mdp, phi, expert))
    return problems, triples


def test_several_mdps_share_w_with_one_slack_each():
    problems, triples = two_mdps()
    w_ref, xi_ref, obj_ref = full_qp(problems, 0.7)
    result = max_margin_multi(triples, C=0.7, loss="hamming")
    assert result.converged
    np.testing.assert_allclose(result.w, w_ref, atol=1e-5)
    assert result.objective == pytest.approx(obj_ref, abs=1e-5)
    assert isinstance(result.xi, np.ndarray) and result.xi.shape == (2,)
    np.testing.assert_allclose(result.xi, xi_ref, atol=1e-5)
    assert len(result.policies) == 2
    assert result.iterate_xi.shape == (result.n_iter, 2)
    # entry i of mu / expert_mu / policy / reward belongs to MDP i
    assert result.mu.shape == result.expert_mu.shape == (2, 3)
    for i, (mdp, phi, expert) in enumerate(triples):
        np.testing.assert_allclose(result.expert_mu[i], dense_expert_mu(mdp, phi, expert))
        np.testing.assert_allclose(result.reward[i], phi @ result.w)
        best = brute_force_optimal_value(mdp, result.reward[i])
        assert mdp.initial @ dense_value(mdp, result.policy[i], result.reward[i]) == (
            pytest.approx(best)
        )
        np.testing.assert_allclose(
            result.mu[i], dense_feature_expectations(mdp, result.policy[i], phi)
        )
    sub = max_margin_multi(triples, C=0.7, loss="hamming", method="subgradient", max_iter=400)
    assert obj_ref - 1e-6 <= sub.objective <= obj_ref * 1.03


def test_several_mdp_mapping_to_the_half_norm_scaling():
    # max_margin_multi(C) solves 1/2 ||w||^2 + (C/2) sum xi (Kolter et al.'s scaling,
    # C_high = C/2): solve that QP independently and compare w, xi and the objective.
    problems, triples = two_mdps()
    C = 0.7
    w_ref, xi_ref, half_obj = full_qp(problems, C / 2.0, half=True)
    result = max_margin_multi(triples, C=C, loss="hamming")
    np.testing.assert_allclose(result.w, w_ref, atol=1e-5)
    np.testing.assert_allclose(result.xi, xi_ref, atol=1e-5)
    assert result.objective == pytest.approx(2.0 * half_obj, abs=1e-5)
    # the same MDP twice with the same expert: the problem of one MDP with price 2C
    mdp, phi, expert = triples[0]
    twice = max_margin_multi([triples[0], triples[0]], C=C, loss="hamming")
    once = max_margin(mdp, phi, expert, C=2.0 * C, loss="hamming")
    np.testing.assert_allclose(twice.w, once.w, atol=1e-5)
    assert twice.xi.sum() == pytest.approx(2.0 * once.xi, abs=1e-5)


def test_one_mdp_through_max_margin_multi_is_max_margin():
    mdp, phi, expert, _ = tiny_problem(30, 4, 2, optimal=False)
    multi = max_margin_multi([(mdp, phi, expert)], C=1.0, loss="hamming")
    single = max_margin(mdp, phi, expert, C=1.0, loss="hamming")
    np.testing.assert_allclose(multi.w, single.w, atol=1e-8)
    assert multi.xi.shape == (1,) and multi.xi[0] == pytest.approx(single.xi, abs=1e-8)


def test_old_list_form_warns_and_delegates_to_max_margin_multi():
    problems, triples = two_mdps()
    w_ref, xi_ref, _ = full_qp(problems, 0.7)
    with pytest.warns(DeprecationWarning, match="max_margin_multi"):
        old = max_margin(triples, C=0.7, loss="hamming")
    np.testing.assert_allclose(old.w, w_ref, atol=1e-5)
    np.testing.assert_allclose(old.xi, xi_ref, atol=1e-5)
    assert len(old.policies) == 2


# ---------------------------------------------------------------- old signatures


def test_old_positional_call_warns_and_gives_the_keyword_result():
    mdp, phi, expert, _ = tiny_problem(31, 4, 2, optimal=False)
    rows = enumerate_constraints(mdp, phi, expert, reference_loss("hamming", mdp, expert, None))
    w_ref, _, obj_ref = full_qp([(dense_expert_mu(mdp, phi, expert), rows)], 1.0)
    with pytest.warns(DeprecationWarning, match="by position"):
        old = max_margin(mdp, phi, expert, 1.0, "hamming", "constraint_generation", 1e-6, 200)
    np.testing.assert_allclose(old.w, w_ref, atol=1e-5)
    assert old.objective == pytest.approx(obj_ref, abs=1e-5)
    with pytest.warns(DeprecationWarning, match="expert_policy"):
        renamed = max_margin(mdp, phi, expert_policy=expert, C=1.0, loss="hamming")
    np.testing.assert_allclose(renamed.w, w_ref, atol=1e-5)
    with pytest.warns(DeprecationWarning, match="by position"):
        c = most_violated_constraint(mdp, phi, expert, np.ones(3), "hamming")
    assert c.value == pytest.approx(
        most_violated_constraint(mdp, phi, expert, np.ones(3), loss="hamming").value
    )


def test_keyword_calls_emit_no_deprecation_warning():
    mdp, phi, expert, _ = tiny_problem(32, 3, 2, optimal=False)
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        max_margin(mdp, phi, expert, C=1.0, loss="hamming")
        max_margin_multi([(mdp, phi, expert)], C=1.0)


# ---------------------------------------------------------------- demonstrations


def test_demonstrations_use_empirical_mu_and_observed_states():
    mdp, phi, expert, _ = tiny_problem(10, 4, 3, optimal=False)
    # start in states 0 or 1 only, short trajectories: not every state is observed
    mdp = mdp.with_initial(np.array([0.5, 0.5, 0.0, 0.0]))
    rng = np.random.default_rng(3)
    traj = sample_trajectories(mdp, expert, n=3, horizon=2, rng=rng)
    discounts = mdp.gamma ** np.arange(traj.states.shape[1])
    mu_emp = np.mean([discounts @ phi[s] for s in traj.states], axis=0)
    observed = np.zeros(4, dtype=bool)
    observed[traj.states[:, :-1].ravel()] = True
    loss = np.zeros((4, 3))
    loss[observed] = 1.0
    loss[np.arange(4), expert] = 0.0
    np.testing.assert_array_equal(hamming_loss(mdp, traj), loss)

    rows = enumerate_constraints(mdp, phi, expert, loss)
    w_ref, _, obj_ref = full_qp([(mu_emp, rows)], 1.0)
    result = max_margin(mdp, phi, traj, C=1.0, loss="hamming")
    np.testing.assert_allclose(result.w, w_ref, atol=1e-5)
    assert result.objective == pytest.approx(obj_ref, abs=1e-5)
    np.testing.assert_allclose(result.expert_mu, mu_emp)

    # deprecated (m, T, 2) state-action pairs: mu_E over the T paired states
    pairs = np.stack([traj.states[:, :-1], traj.actions], axis=2)
    mu_pairs = np.mean([discounts[:-1] @ phi[s] for s in traj.states[:, :-1]], axis=0)
    w_ref2, _, obj_ref2 = full_qp([(mu_pairs, rows)], 1.0)
    with pytest.warns(DeprecationWarning, match="Trajectories"):
        result2 = max_margin(mdp, phi, pairs, C=1.0, loss="hamming")
    np.testing.assert_allclose(result2.w, w_ref2, atol=1e-5)
    assert result2.objective == pytest.approx(obj_ref2, abs=1e-5)


def test_demonstrations_start_rule():
    # start="demonstrations": the learner's mu (and so every constraint) starts from the
    # empirical distribution of the trajectories' start states
    mdp, phi, expert, _ = tiny_problem(33, 4, 2, optimal=False)
    traj = sample_trajectories(mdp, expert, n=4, horizon=40, rng=np.random.default_rng(5))
    empirical = np.bincount(traj.states[:, 0], minlength=4) / 4.0
    assert not np.allclose(empirical, mdp.initial)
    mu_emp = np.mean([(mdp.gamma ** np.arange(41)) @ phi[s] for s in traj.states], axis=0)
    counts = np.zeros((4, 2))
    np.add.at(counts, (traj.states[:, :-1].ravel(), traj.actions.ravel()), 1.0)
    seen = counts.sum(axis=1) > 0
    loss = np.zeros((4, 2))
    loss[seen] = 1.0 - counts[seen] / counts[seen].sum(axis=1, keepdims=True)
    for start, initial in (("mdp", None), ("demonstrations", empirical)):
        rows = enumerate_constraints(mdp, phi, expert, loss, initial=initial)
        w_ref, _, obj_ref = full_qp([(mu_emp, rows)], 1.0)
        result = max_margin(mdp, phi, traj, C=1.0, loss="hamming", start=start)
        np.testing.assert_allclose(result.w, w_ref, atol=1e-5)
        assert result.objective == pytest.approx(obj_ref, abs=1e-5)


def test_demonstrations_with_standard_margin_count_every_policy():
    mdp, phi, expert, _ = tiny_problem(11, 3, 2, optimal=False)
    states = np.array([[0, 1, 2]])
    traj = Trajectories(states=states, actions=expert[states[:, :-1]])
    mu_emp = sum(mdp.gamma**t * phi[s] for t, s in enumerate([0, 1, 2]))
    rows = enumerate_constraints(mdp, phi, None, None)
    assert len(rows) == 8
    w_ref, _, obj_ref = full_qp([(mu_emp, rows)], 1.0)
    result = max_margin(mdp, phi, traj, C=1.0)
    np.testing.assert_allclose(result.w, w_ref, atol=1e-5)
    assert result.objective == pytest.approx(obj_ref, abs=1e-5)


def test_mixed_demonstration_actions_give_fractional_hamming_loss():
    mdp, _, _, _ = tiny_problem(12, 3, 2)
    # pairs (0, 0), (0, 1), (0, 1), (2, 0)
    traj = Trajectories(states=np.array([[0, 0, 1], [0, 2, 1]]), actions=np.array([[0, 1], [1, 0]]))
    loss = hamming_loss(mdp, traj)
    np.testing.assert_allclose(loss, [[2 / 3, 1 / 3], [0, 0], [0, 1]])


# ------------------------------------------------------------------ log, helpers


def test_history_logs_increasing_objective_and_final_violation_below_tol():
    mdp, phi, expert, _ = tiny_problem(13, 4, 3, optimal=False)
    result = max_margin(mdp, phi, expert, C=1.0, loss="hamming", tol=1e-7)
    objectives = result.history["objective"]
    assert all(b >= a - 1e-7 for a, b in itertools.pairwise(objectives))
    violations = result.history["max_violation"]
    assert violations[-1] <= 1e-7 and np.all(violations[:-1] > 1e-7)
    assert len(result.policies) == result.history["n_added"].sum()


def test_converged_is_false_when_the_cap_stops_a_violated_run():
    mdp, phi, expert, _ = tiny_problem(13, 4, 3, optimal=False)
    result = max_margin(mdp, phi, expert, C=1.0, loss="hamming", max_iter=2)
    assert result.n_iter == 2 and not result.converged
    assert result.history["max_violation"][-1] > 1e-6


@pytest.mark.parametrize("method", ["constraint_generation", "subgradient"])
def test_logged_bounds_bracket_the_optimal_objective(method):
    mdp, phi, expert, _ = tiny_problem(18, 4, 2, optimal=False)
    rows = enumerate_constraints(mdp, phi, expert, reference_loss("hamming", mdp, expert, None))
    _, _, obj_ref = full_qp([(dense_expert_mu(mdp, phi, expert), rows)], 1.0)
    result = max_margin(mdp, phi, expert, C=1.0, loss="hamming", method=method, max_iter=100)
    lower, upper = result.history["lower_bound"], result.history["upper_bound"]
    assert np.all(lower <= obj_ref + 1e-6) and np.all(obj_ref <= upper + 2e-6)
    if method == "constraint_generation":
        assert upper[-1] - lower[-1] <= 1e-5


def test_most_violated_constraint_is_the_enumerated_argmax():
    mdp, phi, expert, custom = tiny_problem(14, 4, 2, optimal=False)
    w = np.array([0.3, -1.0, 0.5])
    for loss, ref in ((custom, custom), ("hamming", reference_loss("hamming", mdp, expert, 0))):
        rows = enumerate_constraints(mdp, phi, expert, ref)
        c = most_violated_constraint(mdp, phi, expert, w, loss=loss)
        assert isinstance(c, Constraint)
        assert c.value == pytest.approx(max(w @ mu + m for mu, m in rows), abs=1e-9)
        d = dense_state_occupancy(mdp, c.policy)
        np.testing.assert_allclose(c.mu, d @ phi, atol=1e-10)
        assert c.margin == pytest.approx(d @ ref[np.arange(4), c.policy], abs=1e-10)


def test_margin_problem_search_for_several_mdps():
    # the search issue 13 builds on: one MarginProblem per MDP, most_violated per problem
    problems, triples = two_mdps()
    prepared = [margin_problem(*t, loss="hamming") for t in triples]
    assert all(isinstance(p, MarginProblem) for p in prepared)
    w = np.array([0.4, 0.1, -0.7])
    for (expert_mu, rows), problem in zip(problems, prepared, strict=True):
        np.testing.assert_allclose(problem.expert_mu, expert_mu)
        c = problem.most_violated(w)
        assert c.value == pytest.approx(max(w @ mu + m for mu, m in rows), abs=1e-9)
        again = problem.constraint(c.policy)  # the constraint of a given policy
        np.testing.assert_allclose(again.mu, c.mu)
        assert again.margin == pytest.approx(c.margin) and np.isnan(again.value)
    # standard margin: the expert (on its reachable states) is no constraint
    mdp, phi, expert = triples[0]
    assert margin_problem(mdp, phi, expert).constraint(expert) is None


def test_margin_qp_on_a_given_constraint_set_matches_an_independent_qp():
    mdp, phi, expert, _ = tiny_problem(34, 4, 2, optimal=False)
    rows = enumerate_constraints(mdp, phi, expert, reference_loss("hamming", mdp, expert, None))
    subset = [rows[j] for j in np.random.default_rng(0).choice(len(rows), 5, replace=False)]
    mu_e = dense_expert_mu(mdp, phi, expert)
    mus, margins = np.array([mu for mu, _ in subset]), np.array([m for _, m in subset])
    for C in (None, 0.3, 5.0):
        try:
            w_ref, xi_ref, obj_ref = full_qp([(mu_e, subset)], C)
        except AssertionError:  # infeasible hard margin
            with pytest.raises(InfeasibleMarginError, match="Set C"):
                margin_qp(mu_e, mus, margins, C=C)
            continue
        qp = margin_qp(mu_e, mus, margins, C=C)
        np.testing.assert_allclose(qp.w, w_ref, atol=1e-6)
        assert qp.xi == pytest.approx(float(xi_ref[0]), abs=1e-6)
        assert qp.objective == pytest.approx(obj_ref, abs=1e-6)
    # no constraints: w = 0
    empty = margin_qp(mu_e, np.zeros((0, 3)), np.zeros(0))
    np.testing.assert_array_equal(empty.w, 0.0)
    # several MDPs: rows grouped by MDP
    problems, _ = two_mdps()
    experts = np.array([p[0] for p in problems])
    mus = np.array([mu for _, rows in problems for mu, _ in rows])
    margins = np.array([m for _, rows in problems for _, m in rows])
    groups = np.repeat([0, 1], [len(rows) for _, rows in problems])
    w_ref, xi_ref, obj_ref = full_qp(problems, 0.7)
    qp = margin_qp(experts, mus, margins, C=0.7, groups=groups)
    np.testing.assert_allclose(qp.w, w_ref, atol=1e-6)
    np.testing.assert_allclose(qp.xi, xi_ref, atol=1e-6)


# ------------------------------------------------------------- infeasible, edges


def test_infeasible_hard_margin_is_reported_with_advice():
    mdp, _, expert, _ = tiny_problem(17, 3, 2)
    constant = np.ones((3, 1))  # every policy has the same mu: no margin is possible
    with pytest.raises(InfeasibleMarginError, match="Set C") as info:
        max_margin(mdp, constant, expert)
    assert isinstance(info.value, ValueError)
    result = max_margin(mdp, constant, expert, C=1.0)  # with slack it is fine
    assert result.converged and result.xi == pytest.approx(1.0, abs=1e-6)


def test_enumerate_policies_lists_every_policy_with_its_mu():
    mdp, phi, _, _ = tiny_problem(19, 3, 2)
    policies, mus = enumerate_policies(mdp, phi)
    expected = all_policies(3, 2)
    np.testing.assert_array_equal(policies, expected)
    for pi, mu in zip(policies, mus, strict=True):
        np.testing.assert_allclose(mu, dense_state_occupancy(mdp, pi) @ phi, atol=1e-10)
    with pytest.raises(ValueError, match="max_policies"):
        enumerate_policies(mdp, phi, max_policies=7)


def test_no_other_policy_with_a_single_action():
    rng = np.random.default_rng(20)
    mdp = random_mdp(3, 1, 0.9, rng)
    expert = np.zeros(3, dtype=np.int64)
    assert best_policy_other_than(mdp, rng.normal(size=3), expert) is None
    result = max_margin(mdp, rng.normal(size=(3, 2)), expert)  # nothing to separate from
    assert result.converged and np.allclose(result.w, 0.0)


# ------------------------------------------------------------------ pictures


def test_explorer_and_animation_follow_the_solver():
    pytest.importorskip("ipywidgets")
    import matplotlib.pyplot as plt

    from lecture_lib.irl.max_margin_widgets import (
        animate_constraint_generation,
        max_margin_explorer,
    )

    mdp, phi, expert, _ = tiny_problem(23, 3, 2, k=2)
    _, mus = enumerate_policies(mdp, phi)
    panel = max_margin_explorer(mdp, phi, expert, mus)
    _, hard, loss = panel.children[0].children
    assert loss.label == "m = 1"  # a real selection, not ipywidgets' empty one
    loss.value = "hamming"
    loss.index = 0
    assert loss.label == "m = 1"
    hard.value = True
    result = max_margin(mdp, phi, expert)
    anim = animate_constraint_generation(mdp, phi, result, mus)
    assert len(list(anim.new_frame_seq())) == result.n_iter
    anim.to_jshtml()  # renders every frame
    plt.close("all")
