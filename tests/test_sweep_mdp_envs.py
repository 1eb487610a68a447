"""Bad-input sweep of lecture_lib.mdp, lecture_lib.envs, lecture_lib.irl.lp and .evaluation.

Every public callable of these modules is called with wrong shapes, NaN and
inf, out-of-range and wrong-typed values, non-stochastic rows, ragged or empty
inputs; each must raise the documented ``TypeError`` / ``ValueError`` whose
message starts with the offending argument's name. NumPy integer and float
scalars must be accepted wherever Python ints and floats are. ``COVERS`` lists
the callables swept (a lead-owned test checks that it lists every public one).
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pytest
import scipy.sparse as sp

from lecture_lib.envs.gridworld import (
    Gridworld,
    gridworld,
    macrocell_features,
    ng_russell_gridworld,
)
from lecture_lib.envs.objectworld import Objectworld, objectworld
from lecture_lib.envs.plotting import (
    plot_grid_values,
    plot_policy,
    plot_reward_bars,
)
from lecture_lib.envs.random_mdp import random_mdp
from lecture_lib.irl.evaluation import (
    expected_value_difference,
    feature_expectation_gap,
    misprediction_rate,
    mixture_feature_expectations,
)
from lecture_lib.irl.lp import (
    LPIRLResult,
    SampledLPIRLResult,
    advantage_matrix,
    consistent_reward,
    is_optimal_policy,
    l1_phase_transition,
    lp_irl,
    lp_irl_sampled,
)
from lecture_lib.mdp import (
    PolicySolver,
    TabularMDP,
    Trajectories,
    as_stochastic_policy,
    bellman_q,
    check_mdp,
    empirical_feature_expectations,
    expected_return,
    feature_expectations,
    greedy_policy,
    occupancy,
    optimal_actions,
    planning_tol,
    policy_evaluation,
    policy_iteration,
    policy_reward,
    policy_transition_matrix,
    sample_trajectories,
    state_action_occupancy,
    value_iteration,
)

COVERS = [
    # lecture_lib.mdp
    PolicySolver,
    TabularMDP,
    Trajectories,
    as_stochastic_policy,
    bellman_q,
    check_mdp,
    empirical_feature_expectations,
    expected_return,
    feature_expectations,
    greedy_policy,
    occupancy,
    optimal_actions,
    planning_tol,
    policy_evaluation,
    policy_iteration,
    policy_reward,
    policy_transition_matrix,
    sample_trajectories,
    state_action_occupancy,
    value_iteration,
    # lecture_lib.envs
    Gridworld,
    gridworld,
    macrocell_features,
    ng_russell_gridworld,
    Objectworld,
    objectworld,
    random_mdp,
    plot_grid_values,
    plot_policy,
    plot_reward_bars,
    # lecture_lib.irl.lp
    LPIRLResult,
    SampledLPIRLResult,
    advantage_matrix,
    consistent_reward,
    is_optimal_policy,
    l1_phase_transition,
    lp_irl,
    lp_irl_sampled,
    # lecture_lib.irl.evaluation
    expected_value_difference,
    feature_expectation_gap,
    misprediction_rate,
    mixture_feature_expectations,
]

# ------------------------------------------------------------------ fixtures

T = np.full((2, 3, 3), 1 / 3)  # (A, S, S)
INIT = np.full(3, 1 / 3)
MDP = TabularMDP(T, 0.9, INIT)
PI = np.array([0, 1, 0])
PI_SA = np.full((3, 2), 0.5)
R = np.array([0.0, 1.0, -1.0])
PHI = np.eye(3)
TRAJ = Trajectories(states=np.array([[0, 1, 2]]), actions=np.array([[0, 1]]))
FAR_TRAJ = Trajectories(states=np.array([[0, 30]]), actions=np.array([[0]]))
GRID, GRID_R = ng_russell_gridworld()
GRID_PI = value_iteration(GRID.mdp, GRID_R)[2]
GRID_PHI = macrocell_features(GRID, 3)
NAN3 = np.array([0.0, np.nan, 1.0])
INF3 = np.array([0.0, np.inf, 1.0])


def _ax(projection=None):
    fig = plt.figure()
    ax = fig.add_subplot(projection=projection)
    plt.close(fig)
    return ax


def _result(cls, **extra):
    base = dict(
        w=np.zeros(3),
        reward=np.zeros(3),
        policy=PI,
        mu=None,
        expert_mu=None,
        converged=True,
        n_iter=1,
        history={"a": np.zeros(2), "b": np.zeros(3)},  # unequal lengths
        method="m",
        seconds=0.0,
    )
    return cls(**base, **extra)


def bad_t(*rows):
    out = T.copy()
    for a, s, value in rows:
        out[a, s] = value
    return out


p = pytest.param
CASES = [
    # ---------------------------------------------------------- TabularMDP
    p(lambda: TabularMDP("abc", 0.9, INIT), TypeError, "transitions", id="mdp-str"),
    p(lambda: TabularMDP(None, 0.9, INIT), TypeError, "transitions", id="mdp-none"),
    p(lambda: TabularMDP(T[0], 0.9, INIT), ValueError, "transitions", id="mdp-2d"),
    p(lambda: TabularMDP(np.zeros((0, 3, 3)), 0.9, INIT), ValueError, "transitions", id="mdp-A0"),
    p(lambda: TabularMDP(np.zeros((2, 0, 0)), 0.9, []), ValueError, "transitions", id="mdp-S0"),
    p(
        lambda: TabularMDP(np.full((2, 3, 4), 0.25), 0.9, INIT),
        ValueError,
        "transitions",
        id="mdp-rect",
    ),
    p(
        lambda: TabularMDP(bad_t((1, 2, [0.5, 0.5, 0.5])), 0.9, INIT),
        ValueError,
        "transitions",
        id="mdp-rowsum",
    ),
    p(
        lambda: TabularMDP(bad_t((0, 1, [-0.5, 1.0, 0.5])), 0.9, INIT),
        ValueError,
        "transitions",
        id="mdp-negative",
    ),
    p(
        lambda: TabularMDP(bad_t((0, 1, [np.nan, 0.5, 0.5])), 0.9, INIT),
        ValueError,
        "transitions",
        id="mdp-nan",
    ),
    p(lambda: TabularMDP(T.astype(bool), 0.9, INIT), TypeError, "transitions", id="mdp-bool"),
    p(
        lambda: TabularMDP(sp.csr_matrix(T[0]), 0.9, INIT),
        TypeError,
        "transitions",
        id="mdp-one-sparse",
    ),
    p(
        lambda: TabularMDP([sp.identity(3), T[0]], 0.9, INIT),
        TypeError,
        "transitions",
        id="mdp-mixed-seq",
    ),
    p(
        lambda: TabularMDP([sp.identity(3), sp.identity(4)], 0.9, INIT),
        ValueError,
        "transitions",
        id="mdp-sparse-shape",
    ),
    p(lambda: TabularMDP([[[1, 0], [1]]], 0.9, [1, 0]), ValueError, "transitions", id="mdp-ragged"),
    p(lambda: TabularMDP(T, 1.0, INIT), ValueError, "gamma", id="mdp-gamma1"),
    p(lambda: TabularMDP(T, -0.1, INIT), ValueError, "gamma", id="mdp-gamma-neg"),
    p(lambda: TabularMDP(T, np.nan, INIT), ValueError, "gamma", id="mdp-gamma-nan"),
    p(lambda: TabularMDP(T, "0.9", INIT), TypeError, "gamma", id="mdp-gamma-str"),
    p(lambda: TabularMDP(T, True, INIT), TypeError, "gamma", id="mdp-gamma-bool"),
    p(lambda: TabularMDP(T, 0.9, np.full(4, 0.25)), ValueError, "initial", id="mdp-init-shape"),
    p(lambda: TabularMDP(T, 0.9, [1.5, -0.5, 0.0]), ValueError, "initial", id="mdp-init-neg"),
    p(lambda: TabularMDP(T, 0.9, [0.5, 0.5, 0.5]), ValueError, "initial", id="mdp-init-sum"),
    p(lambda: TabularMDP(T, 0.9, [np.nan, 0.5, 0.5]), ValueError, "initial", id="mdp-init-nan"),
    p(lambda: TabularMDP(T, 0.9, "abc"), TypeError, "initial", id="mdp-init-str"),
    p(lambda: MDP.transition_matrix(2), ValueError, "a", id="transition_matrix-range"),
    p(lambda: MDP.transition_matrix(1.0), TypeError, "a", id="transition_matrix-float"),
    p(lambda: MDP.with_initial([1.0, 0.0]), ValueError, "initial", id="with_initial-shape"),
    p(lambda: MDP.with_gamma(1.5), ValueError, "gamma", id="with_gamma-range"),
    p(lambda: check_mdp(T), TypeError, "mdp", id="check_mdp"),
    # ------------------------------------------------------------ policies
    p(lambda: as_stochastic_policy(T, PI), TypeError, "mdp", id="as_stochastic-mdp"),
    p(
        lambda: as_stochastic_policy(MDP, np.array([0.0, 1.0, 0.0])),
        TypeError,
        "policy",
        id="as_stochastic-float",
    ),
    p(
        lambda: as_stochastic_policy(MDP, np.array([0, 2, 0])),
        ValueError,
        "policy",
        id="as_stochastic-range",
    ),
    p(
        lambda: as_stochastic_policy(MDP, np.array([0, -1, 0])),
        ValueError,
        "policy",
        id="as_stochastic-neg",
    ),
    p(
        lambda: as_stochastic_policy(MDP, np.array([0, 1])),
        ValueError,
        "policy",
        id="as_stochastic-short",
    ),
    p(
        lambda: as_stochastic_policy(MDP, np.array([True, False, True])),
        TypeError,
        "policy",
        id="as_stochastic-bool",
    ),
    p(
        lambda: as_stochastic_policy(MDP, [[0.5, 0.6], [1, 0], [0, 1]]),
        ValueError,
        "policy",
        id="as_stochastic-rowsum",
    ),
    p(
        lambda: as_stochastic_policy(MDP, [[1.5, -0.5], [1, 0], [0, 1]]),
        ValueError,
        "policy",
        id="as_stochastic-neg-prob",
    ),
    p(
        lambda: as_stochastic_policy(MDP, [[np.nan, 1], [1, 0], [0, 1]]),
        ValueError,
        "policy",
        id="as_stochastic-nan",
    ),
    p(
        lambda: as_stochastic_policy(MDP, np.full((3, 3), 1 / 3)),
        ValueError,
        "policy",
        id="as_stochastic-cols",
    ),
    p(
        lambda: as_stochastic_policy(MDP, np.zeros((3, 2, 1))),
        ValueError,
        "policy",
        id="as_stochastic-3d",
    ),
    p(lambda: as_stochastic_policy(MDP, "up"), TypeError, "policy", id="as_stochastic-str"),
    p(lambda: as_stochastic_policy(MDP, None), TypeError, "policy", id="as_stochastic-none"),
    p(
        lambda: policy_transition_matrix(MDP, np.array([0, 5, 0])),
        ValueError,
        "policy",
        id="policy_transition_matrix",
    ),
    p(lambda: policy_reward(MDP, PI, np.zeros(4)), ValueError, "reward", id="policy_reward-shape"),
    p(lambda: policy_reward(MDP, PI, NAN3), ValueError, "reward", id="policy_reward-nan"),
    p(lambda: policy_reward(MDP, PI[:2], R), ValueError, "policy", id="policy_reward-policy"),
    # ----------------------------------------------------- Bellman, values
    p(lambda: bellman_q(MDP, R, NAN3), ValueError, "V", id="bellman_q-V-nan"),
    p(lambda: bellman_q(MDP, R, np.zeros(4)), ValueError, "V", id="bellman_q-V-shape"),
    p(lambda: bellman_q(MDP, INF3, np.zeros(3)), ValueError, "reward", id="bellman_q-reward-inf"),
    p(lambda: bellman_q("mdp", R, np.zeros(3)), TypeError, "mdp", id="bellman_q-mdp"),
    p(lambda: greedy_policy(np.zeros(3)), ValueError, "Q", id="greedy-1d"),
    p(lambda: greedy_policy(np.zeros((3, 0))), ValueError, "Q", id="greedy-empty"),
    p(lambda: greedy_policy([[0.0, np.nan]]), ValueError, "Q", id="greedy-nan"),
    p(lambda: greedy_policy("Q"), TypeError, "Q", id="greedy-str"),
    p(lambda: optimal_actions(np.zeros(3)), ValueError, "Q", id="optimal_actions-1d"),
    p(lambda: optimal_actions(np.zeros((3, 0))), ValueError, "Q", id="optimal_actions-empty"),
    p(lambda: optimal_actions(np.zeros((1, 2, 2))), ValueError, "Q", id="optimal_actions-3d"),
    p(lambda: optimal_actions([[0.0, np.nan]]), ValueError, "Q", id="optimal_actions-nan"),
    p(lambda: optimal_actions([[0.0, np.inf]]), ValueError, "Q", id="optimal_actions-inf"),
    p(lambda: optimal_actions("Q"), TypeError, "Q", id="optimal_actions-str"),
    p(lambda: optimal_actions([[True, False]]), TypeError, "Q", id="optimal_actions-bool"),
    p(lambda: policy_evaluation(MDP, PI, NAN3), ValueError, "reward", id="policy_evaluation-nan"),
    p(
        lambda: policy_evaluation(MDP, PI, np.zeros((3, 3))),
        ValueError,
        "reward",
        id="policy_evaluation-sa-shape",
    ),
    p(
        lambda: policy_evaluation(MDP, np.array([0.0, 1.0, 0.0]), R),
        TypeError,
        "policy",
        id="policy_evaluation-float",
    ),
    p(lambda: expected_return("mdp", PI, R), TypeError, "mdp", id="expected_return-mdp"),
    p(lambda: expected_return(MDP, PI, INF3), ValueError, "reward", id="expected_return-inf"),
    p(lambda: value_iteration(T, R), TypeError, "mdp", id="value_iteration-mdp"),
    p(lambda: value_iteration(MDP, NAN3), ValueError, "reward", id="value_iteration-nan"),
    p(lambda: value_iteration(MDP, R, tol=0.0), ValueError, "tol", id="value_iteration-tol0"),
    p(lambda: value_iteration(MDP, R, tol=np.inf), ValueError, "tol", id="value_iteration-tolinf"),
    p(lambda: value_iteration(MDP, R, tol="1e-9"), TypeError, "tol", id="value_iteration-tolstr"),
    p(
        lambda: value_iteration(MDP, R, method="pi"),
        ValueError,
        "method",
        id="value_iteration-method",
    ),
    p(
        lambda: value_iteration(MDP, R, max_iter=0),
        ValueError,
        "max_iter",
        id="value_iteration-maxiter0",
    ),
    p(
        lambda: value_iteration(MDP, R, max_iter=10.0),
        TypeError,
        "max_iter",
        id="value_iteration-maxiter-float",
    ),
    p(lambda: planning_tol(NAN3, 0.9), ValueError, "reward", id="planning_tol-nan"),
    p(lambda: planning_tol(R, 1.0), ValueError, "gamma", id="planning_tol-gamma"),
    p(lambda: planning_tol(R, 0.9, 0.0), ValueError, "relative", id="planning_tol-relative"),
    p(
        lambda: policy_iteration(MDP, R, policy=PI_SA),
        ValueError,
        "policy",
        id="policy_iteration-stochastic",
    ),
    p(
        lambda: policy_iteration(MDP, R, fixed=np.array([1, 0, 0])),
        TypeError,
        "fixed",
        id="policy_iteration-fixed-int",
    ),
    p(
        lambda: policy_iteration(MDP, R, fixed=np.array([True, False])),
        ValueError,
        "fixed",
        id="policy_iteration-fixed-shape",
    ),
    p(
        lambda: policy_iteration(MDP, R, max_iter=0),
        ValueError,
        "max_iter",
        id="policy_iteration-maxiter",
    ),
    p(
        lambda: policy_iteration(MDP, R, solver=PolicySolver(GRID.mdp)),
        ValueError,
        "solver",
        id="policy_iteration-solver",
    ),
    p(lambda: policy_iteration(MDP, NAN3), ValueError, "reward", id="policy_iteration-nan"),
    p(lambda: PolicySolver("mdp"), TypeError, "mdp", id="PolicySolver-mdp"),
    p(lambda: PolicySolver(MDP, cache_size=0), ValueError, "cache_size", id="PolicySolver-cache0"),
    p(
        lambda: PolicySolver(MDP, cache_size=2.5),
        TypeError,
        "cache_size",
        id="PolicySolver-cache-float",
    ),
    p(lambda: PolicySolver(MDP, max_rank=-1), ValueError, "max_rank", id="PolicySolver-rank"),
    # ------------------------------------------------------------ occupancy
    p(lambda: occupancy(MDP, np.zeros(4, int)), ValueError, "policy", id="occupancy-shape"),
    p(lambda: occupancy(MDP, PI, state_action=1), TypeError, "state_action", id="occupancy-flag"),
    p(
        lambda: state_action_occupancy(MDP, [[0.5, 0.6], [1, 0], [0, 1]]),
        ValueError,
        "policy",
        id="sa_occupancy",
    ),
    p(
        lambda: feature_expectations(MDP, PI, np.zeros((4, 2))),
        ValueError,
        "features",
        id="fe-rows",
    ),
    p(
        lambda: feature_expectations(MDP, PI, np.zeros((3, 0))),
        ValueError,
        "features",
        id="fe-cols",
    ),
    p(
        lambda: feature_expectations(MDP, PI, np.full((3, 2), np.nan)),
        ValueError,
        "features",
        id="fe-nan",
    ),
    p(lambda: feature_expectations(MDP, PI, "phi"), TypeError, "features", id="fe-str"),
    # -------------------------------------------------------------- sampling
    p(lambda: sample_trajectories(MDP, PI, 0, 5, 0), ValueError, "n", id="sample-n0"),
    p(lambda: sample_trajectories(MDP, PI, 2.0, 5, 0), TypeError, "n", id="sample-n-float"),
    p(lambda: sample_trajectories(MDP, PI, 2, -1, 0), ValueError, "horizon", id="sample-horizon"),
    p(
        lambda: sample_trajectories(MDP, PI, 2, 5.5, 0),
        TypeError,
        "horizon",
        id="sample-horizon-float",
    ),
    p(lambda: sample_trajectories(MDP, PI, 2, 5, 0.5), TypeError, "rng", id="sample-rng-float"),
    p(lambda: sample_trajectories(MDP, PI, 2, 5, -1), ValueError, "rng", id="sample-rng-neg"),
    p(
        lambda: sample_trajectories(MDP, PI, 2, 5, 0, initial=3),
        ValueError,
        "initial",
        id="sample-init-range",
    ),
    p(
        lambda: sample_trajectories(MDP, PI, 2, 5, 0, initial=1.0),
        TypeError,
        "initial",
        id="sample-init-float",
    ),
    p(
        lambda: sample_trajectories(MDP, PI, 2, 5, 0, initial=[0.5, 0.5]),
        ValueError,
        "initial",
        id="sample-init-shape",
    ),
    p(
        lambda: sample_trajectories(MDP, PI, 2, 5, 0, initial=[0.5, 0.6, 0.0]),
        ValueError,
        "initial",
        id="sample-init-sum",
    ),
    p(
        lambda: sample_trajectories(MDP, np.array([0, 3, 0]), 2, 5, 0),
        ValueError,
        "policy",
        id="sample-policy",
    ),
    p(lambda: empirical_feature_expectations(TRAJ, PHI, 1.0), ValueError, "gamma", id="efe-gamma"),
    p(
        lambda: empirical_feature_expectations(np.zeros((0, 3), int), PHI, 0.9),
        ValueError,
        "trajectories",
        id="efe-empty",
    ),
    p(
        lambda: empirical_feature_expectations(np.zeros((2, 0), int), PHI, 0.9),
        ValueError,
        "trajectories",
        id="efe-no-states",
    ),
    p(
        lambda: empirical_feature_expectations([], PHI, 0.9),
        ValueError,
        "trajectories",
        id="efe-empty-list",
    ),
    p(
        lambda: empirical_feature_expectations([np.array([0, 1]), np.zeros(0, int)], PHI, 0.9),
        ValueError,
        "trajectories",
        id="efe-empty-item",
    ),
    p(
        lambda: empirical_feature_expectations(np.array([[0.0, 1.0]]), PHI, 0.9),
        TypeError,
        "trajectories",
        id="efe-float",
    ),
    p(
        lambda: empirical_feature_expectations(np.array([0, 1]), PHI, 0.9),
        ValueError,
        "trajectories",
        id="efe-1d",
    ),
    p(
        lambda: empirical_feature_expectations(np.array([[0, 3]]), PHI, 0.9),
        ValueError,
        "trajectories",
        id="efe-range",
    ),
    p(
        lambda: empirical_feature_expectations([[0, 1], [0.5]], PHI, 0.9),
        TypeError,
        "trajectories",
        id="efe-item-float",
    ),
    p(
        lambda: empirical_feature_expectations("abc", PHI, 0.9),
        TypeError,
        "trajectories",
        id="efe-str",
    ),
    p(
        lambda: empirical_feature_expectations(TRAJ, np.full((3, 1), np.inf), 0.9),
        ValueError,
        "features",
        id="efe-inf",
    ),
    p(
        lambda: Trajectories(states=np.zeros((2, 3)), actions=np.zeros((2, 2), int)),
        TypeError,
        "states",
        id="traj-float",
    ),
    p(
        lambda: Trajectories(states=np.zeros(3, int), actions=np.zeros(2, int)),
        ValueError,
        "states",
        id="traj-1d",
    ),
    p(
        lambda: Trajectories(states=np.zeros((2, 3), int), actions=np.zeros((2, 3), int)),
        ValueError,
        "states",
        id="traj-lengths",
    ),
    p(
        lambda: Trajectories(states=-np.ones((1, 2), int), actions=np.zeros((1, 1), int)),
        ValueError,
        "states",
        id="traj-neg",
    ),
    # ----------------------------------------------------------- gridworld
    p(lambda: gridworld(3.0), TypeError, "size", id="gridworld-float"),
    p(lambda: gridworld((0, 3)), ValueError, "size", id="gridworld-zero"),
    p(lambda: gridworld((2, 3, 4)), ValueError, "size", id="gridworld-triple"),
    p(lambda: gridworld((2, 2.5)), TypeError, "size", id="gridworld-pair-float"),
    p(lambda: gridworld("5"), TypeError, "size", id="gridworld-str"),
    p(lambda: gridworld(3, noise=1.5), ValueError, "noise", id="gridworld-noise"),
    p(lambda: gridworld(3, noise=np.nan), ValueError, "noise", id="gridworld-noise-nan"),
    p(lambda: gridworld(3, noise="0.3"), TypeError, "noise", id="gridworld-noise-str"),
    p(lambda: gridworld(3, gamma=1.0), ValueError, "gamma", id="gridworld-gamma"),
    p(lambda: gridworld(3, absorbing=[9]), ValueError, "absorbing", id="gridworld-absorbing-range"),
    p(
        lambda: gridworld(3, absorbing=[1.0]),
        TypeError,
        "absorbing",
        id="gridworld-absorbing-float",
    ),
    p(lambda: gridworld(3, absorbing=4), TypeError, "absorbing", id="gridworld-absorbing-int"),
    p(lambda: gridworld(3, terminal=[-1]), ValueError, "terminal", id="gridworld-terminal-range"),
    p(
        lambda: gridworld(3, absorbing=[2], terminal=[2]),
        ValueError,
        "terminal",
        id="gridworld-both",
    ),
    p(lambda: gridworld(3, initial=9), ValueError, "initial", id="gridworld-init-range"),
    p(lambda: gridworld(3, initial=2.0), TypeError, "initial", id="gridworld-init-float"),
    p(
        lambda: gridworld(3, initial=np.full(8, 1 / 8)),
        ValueError,
        "initial",
        id="gridworld-init-shape",
    ),
    p(
        lambda: gridworld(3, initial=np.full(9, 0.2)),
        ValueError,
        "initial",
        id="gridworld-init-sum",
    ),
    p(
        lambda: gridworld(3, noise_excludes_intended=1),
        TypeError,
        "noise_excludes_intended",
        id="gridworld-flag1",
    ),
    p(lambda: gridworld(3, stay_action="yes"), TypeError, "stay_action", id="gridworld-flag2"),
    p(lambda: GRID.state(1.0, 2), TypeError, "row", id="state-float-row"),
    p(lambda: GRID.state(1, 2.9), TypeError, "col", id="state-float-col"),
    p(lambda: GRID.state(5, 0), ValueError, "row", id="state-row-range"),
    p(
        lambda: GRID.state(np.array([0, 1]), np.array([0.0, 1.0])),
        TypeError,
        "col",
        id="state-array-float",
    ),
    p(
        lambda: GRID.state(np.array([0, 7]), np.array([0, 1])),
        ValueError,
        "row",
        id="state-array-range",
    ),
    p(
        lambda: GRID.state(np.array([0, 1]), np.array([0, 1, 2])),
        ValueError,
        "row",
        id="state-broadcast",
    ),
    p(lambda: GRID.coords(25), ValueError, "s", id="coords-range"),
    p(lambda: GRID.coords(2.0), TypeError, "s", id="coords-float"),
    p(lambda: GRID.coords(np.array([0.0])), TypeError, "s", id="coords-array-float"),
    p(lambda: GRID.to_grid(np.zeros(24)), ValueError, "values", id="to_grid-rows"),
    p(lambda: GRID.to_grid("abc"), TypeError, "values", id="to_grid-str"),
    p(
        lambda: Gridworld(mdp=T, n_rows=3, n_cols=1, noise=0.3),
        TypeError,
        "mdp",
        id="Gridworld-mdp",
    ),
    p(
        lambda: Gridworld(mdp=MDP, n_rows=2, n_cols=2, noise=0.3),
        ValueError,
        "mdp",
        id="Gridworld-size",
    ),
    p(
        lambda: Gridworld(mdp=MDP, n_rows=3.0, n_cols=1, noise=0.3),
        TypeError,
        "n_rows",
        id="Gridworld-float",
    ),
    p(
        lambda: Gridworld(mdp=MDP, n_rows=3, n_cols=1, noise=2.0),
        ValueError,
        "noise",
        id="Gridworld-noise",
    ),
    p(lambda: ng_russell_gridworld(goal="sticky"), ValueError, "goal", id="ng_russell-goal"),
    p(lambda: ng_russell_gridworld(5.0), TypeError, "size", id="ng_russell-size"),
    p(lambda: ng_russell_gridworld(gamma=1.2), ValueError, "gamma", id="ng_russell-gamma"),
    p(lambda: macrocell_features(MDP, 2), TypeError, "grid", id="macrocell-grid"),
    p(lambda: macrocell_features(GRID, 0), ValueError, "cell_size", id="macrocell-zero"),
    p(lambda: macrocell_features(GRID, 2.5), TypeError, "cell_size", id="macrocell-float"),
    p(lambda: macrocell_features(GRID, (2, 0)), ValueError, "cell_size", id="macrocell-pair"),
    # -------------------------------------------------- objectworld, random MDPs
    p(lambda: objectworld(0, rng=0), ValueError, "n", id="objectworld-n"),
    p(lambda: objectworld(8.0, rng=0), TypeError, "n", id="objectworld-n-float"),
    p(lambda: objectworld(8, rng="seed"), TypeError, "rng", id="objectworld-rng"),
    p(
        lambda: objectworld(8, rng=0, n_colours=1),
        ValueError,
        "n_colours",
        id="objectworld-colours",
    ),
    p(
        lambda: objectworld(8, rng=0, n_colours=2.0),
        TypeError,
        "n_colours",
        id="objectworld-colours-float",
    ),
    p(
        lambda: objectworld(8, rng=0, placement_prob=1.5),
        ValueError,
        "placement_prob",
        id="objectworld-prob",
    ),
    p(
        lambda: objectworld(8, rng=0, placement_prob=np.nan),
        ValueError,
        "placement_prob",
        id="objectworld-prob-nan",
    ),
    p(
        lambda: objectworld(8, rng=0, metric="cosine"),
        ValueError,
        "metric",
        id="objectworld-metric",
    ),
    p(lambda: objectworld(8, rng=0, noise=-0.1), ValueError, "noise", id="objectworld-noise"),
    p(lambda: objectworld(8, rng=0, gamma=1.0), ValueError, "gamma", id="objectworld-gamma"),
    p(lambda: Objectworld(MDP, *[None] * 7), TypeError, "grid", id="Objectworld-grid"),
    p(lambda: random_mdp(0, 2, 0.9, 0), ValueError, "n_states", id="random_mdp-S"),
    p(lambda: random_mdp(3.0, 2, 0.9, 0), TypeError, "n_states", id="random_mdp-S-float"),
    p(lambda: random_mdp(3, 0, 0.9, 0), ValueError, "n_actions", id="random_mdp-A"),
    p(lambda: random_mdp(3, 2, 1.0, 0), ValueError, "gamma", id="random_mdp-gamma"),
    p(lambda: random_mdp(3, 2, 0.9, 1.5), TypeError, "rng", id="random_mdp-rng"),
    p(
        lambda: random_mdp(3, 2, 0.9, 0, branching=4),
        ValueError,
        "branching",
        id="random_mdp-branching",
    ),
    p(
        lambda: random_mdp(3, 2, 0.9, 0, branching=2.0),
        TypeError,
        "branching",
        id="random_mdp-branching-float",
    ),
    p(
        lambda: random_mdp(3, 2, 0.9, 0, initial=[0.5, 0.5]),
        ValueError,
        "initial",
        id="random_mdp-init",
    ),
    p(
        lambda: random_mdp(3, 2, 0.9, 0, initial=[0.5, 0.6, 0.0]),
        ValueError,
        "initial",
        id="random_mdp-init-sum",
    ),
    # -------------------------------------------------------------- plotting
    p(lambda: plot_grid_values("ax", GRID, GRID_R), TypeError, "ax", id="plot_values-ax"),
    p(lambda: plot_grid_values(_ax(), MDP, GRID_R), TypeError, "grid", id="plot_values-grid"),
    p(
        lambda: plot_grid_values(_ax(), GRID, np.zeros(7)),
        ValueError,
        "values",
        id="plot_values-shape",
    ),
    p(
        lambda: plot_grid_values(_ax(), GRID, GRID_R, annotate=1),
        TypeError,
        "annotate",
        id="plot_values-flag",
    ),
    p(
        lambda: plot_policy(_ax(), GRID, np.zeros(3, int)),
        ValueError,
        "policy",
        id="plot_policy-shape",
    ),
    p(lambda: plot_policy(_ax(), GRID, np.zeros(25)), TypeError, "policy", id="plot_policy-float"),
    p(
        lambda: plot_policy(_ax(), GRID, np.full(25, 7)),
        ValueError,
        "policy",
        id="plot_policy-range",
    ),
    p(
        lambda: plot_policy(_ax(), GRID, GRID_PI, stride=0),
        ValueError,
        "stride",
        id="plot_policy-stride",
    ),
    p(
        lambda: plot_policy(_ax(), GRID, GRID_PI, scale=-1.0),
        ValueError,
        "scale",
        id="plot_policy-scale",
    ),
    p(lambda: plot_reward_bars(_ax(), GRID, GRID_R), TypeError, "ax", id="plot_bars-2d-ax"),
    p(
        lambda: plot_reward_bars(_ax("3d"), GRID, np.full(25, np.nan)),
        ValueError,
        "reward",
        id="plot_bars-nan",
    ),
    # --------------------------------------------------------------- LP IRL
    p(
        lambda: lp_irl(GRID.mdp, np.full((25, 4), 0.25)),
        ValueError,
        "expert",
        id="lp_irl-stochastic",
    ),
    p(lambda: lp_irl(GRID.mdp, np.zeros(25)), TypeError, "expert", id="lp_irl-float"),
    p(lambda: lp_irl(GRID.mdp, np.full(25, 4)), ValueError, "expert", id="lp_irl-range"),
    p(lambda: lp_irl(GRID.mdp, GRID_PI[:5]), ValueError, "expert", id="lp_irl-shape"),
    p(lambda: lp_irl(GRID.mdp, TRAJ), ValueError, "expert", id="lp_irl-trajectories"),
    p(lambda: lp_irl("grid", GRID_PI), TypeError, "mdp", id="lp_irl-mdp"),
    p(lambda: lp_irl(GRID.mdp, GRID_PI, l1=-1.0), ValueError, "l1", id="lp_irl-l1"),
    p(lambda: lp_irl(GRID.mdp, GRID_PI, l1=np.inf), ValueError, "l1", id="lp_irl-l1-inf"),
    p(lambda: lp_irl(GRID.mdp, GRID_PI, l1="1"), TypeError, "l1", id="lp_irl-l1-str"),
    p(lambda: lp_irl(GRID.mdp, GRID_PI, r_max=0.0), ValueError, "r_max", id="lp_irl-rmax"),
    p(lambda: lp_irl(GRID.mdp, GRID_PI, r_max=np.nan), ValueError, "r_max", id="lp_irl-rmax-nan"),
    p(lambda: lp_irl(GRID.mdp, GRID_PI, tol=0.0), ValueError, "tol", id="lp_irl-tol"),
    p(
        lambda: lp_irl(GRID.mdp, GRID_PI, max_states=10),
        ValueError,
        "max_states",
        id="lp_irl-max-states",
    ),
    p(
        lambda: lp_irl(GRID.mdp, GRID_PI, max_states=1e4),
        TypeError,
        "max_states",
        id="lp_irl-max-states-float",
    ),
    p(
        lambda: lp_irl(GRID.mdp, GRID_PI, zero_reward_states=[25]),
        ValueError,
        "zero_reward_states",
        id="lp_irl-zero-range",
    ),
    p(
        lambda: lp_irl(GRID.mdp, GRID_PI, zero_reward_states=[1.0]),
        TypeError,
        "zero_reward_states",
        id="lp_irl-zero-float",
    ),
    p(
        lambda: lp_irl(GRID.mdp, GRID_PI, zero_reward_states=3),
        TypeError,
        "zero_reward_states",
        id="lp_irl-zero-int",
    ),
    p(
        lambda: lp_irl(TabularMDP(T[:1], 0.9, INIT), np.zeros(3, int)),
        ValueError,
        "mdp",
        id="lp_irl-one-action",
    ),
    p(lambda: l1_phase_transition(GRID.mdp, np.zeros(25)), TypeError, "expert", id="phase-float"),
    p(
        lambda: l1_phase_transition(GRID.mdp, GRID_PI, zero_reward_states=[-1]),
        ValueError,
        "zero_reward_states",
        id="phase-zero",
    ),
    p(
        lambda: l1_phase_transition(GRID.mdp, GRID_PI, max_states=0),
        ValueError,
        "max_states",
        id="phase-max-states",
    ),
    p(
        lambda: advantage_matrix(GRID.mdp, np.zeros(24, int)),
        ValueError,
        "policy",
        id="advantage-shape",
    ),
    p(lambda: advantage_matrix(T, PI), TypeError, "mdp", id="advantage-mdp"),
    p(
        lambda: is_optimal_policy(GRID.mdp, np.zeros(25), GRID_R),
        TypeError,
        "policy",
        id="is_optimal-float",
    ),
    p(
        lambda: is_optimal_policy(GRID.mdp, np.zeros(24, int), GRID_R),
        ValueError,
        "policy",
        id="is_optimal-shape",
    ),
    p(
        lambda: is_optimal_policy(GRID.mdp, GRID_PI, np.zeros(24)),
        ValueError,
        "reward",
        id="is_optimal-reward",
    ),
    p(
        lambda: is_optimal_policy(GRID.mdp, GRID_PI, np.full(25, np.nan)),
        ValueError,
        "reward",
        id="is_optimal-nan",
    ),
    p(
        lambda: is_optimal_policy(GRID.mdp, GRID_PI, GRID_R, atol=0.0),
        ValueError,
        "atol",
        id="is_optimal-atol",
    ),
    p(
        lambda: consistent_reward(GRID.mdp, GRID_PI, margin=-1.0),
        ValueError,
        "margin",
        id="consistent-margin",
    ),
    p(
        lambda: consistent_reward(GRID.mdp, GRID_PI, margin=np.nan),
        ValueError,
        "margin",
        id="consistent-margin-nan",
    ),
    p(
        lambda: consistent_reward(GRID.mdp, GRID_PI, features=np.zeros((24, 2))),
        ValueError,
        "features",
        id="consistent-features",
    ),
    p(
        lambda: consistent_reward(GRID.mdp, GRID_PI, features=np.full((25, 2), np.inf)),
        ValueError,
        "features",
        id="consistent-features-inf",
    ),
    p(
        lambda: consistent_reward(GRID.mdp, np.zeros(25)),
        TypeError,
        "policy",
        id="consistent-policy",
    ),
    p(
        lambda: lp_irl_sampled(GRID.mdp, GRID_PHI, np.ones(4), max_iter=0),
        ValueError,
        "max_iter",
        id="sampled-maxiter",
    ),
    p(
        lambda: lp_irl_sampled(GRID.mdp, GRID_PHI, np.ones(4), max_iter=2.0),
        TypeError,
        "max_iter",
        id="sampled-maxiter-float",
    ),
    p(
        lambda: lp_irl_sampled(GRID.mdp, GRID_PHI, np.ones(4), w_max=0.0),
        ValueError,
        "w_max",
        id="sampled-wmax",
    ),
    p(
        lambda: lp_irl_sampled(GRID.mdp, GRID_PHI, np.ones(3)),
        ValueError,
        "expert",
        id="sampled-expert-shape",
    ),
    p(
        lambda: lp_irl_sampled(GRID.mdp, GRID_PHI, np.full(4, np.nan)),
        ValueError,
        "expert",
        id="sampled-expert-nan",
    ),
    p(
        lambda: lp_irl_sampled(GRID.mdp, GRID_PHI, "mu"),
        TypeError,
        "expert",
        id="sampled-expert-str",
    ),
    p(
        lambda: lp_irl_sampled(GRID.mdp, GRID_PHI, FAR_TRAJ),
        ValueError,
        "expert",
        id="sampled-expert-traj-range",
    ),
    p(
        lambda: lp_irl_sampled(GRID.mdp, np.zeros((24, 4)), np.ones(4)),
        ValueError,
        "features",
        id="sampled-features",
    ),
    p(
        lambda: lp_irl_sampled(GRID.mdp, GRID_PHI, np.ones(4), value_estimate="mc"),
        ValueError,
        "value_estimate",
        id="sampled-estimate",
    ),
    p(
        lambda: lp_irl_sampled(GRID.mdp, GRID_PHI, np.ones(4), n_trajectories=0),
        ValueError,
        "n_trajectories",
        id="sampled-ntraj",
    ),
    p(
        lambda: lp_irl_sampled(GRID.mdp, GRID_PHI, np.ones(4), horizon=0),
        ValueError,
        "horizon",
        id="sampled-horizon",
    ),
    p(
        lambda: lp_irl_sampled(GRID.mdp, GRID_PHI, np.ones(4), rng=0.5),
        TypeError,
        "rng",
        id="sampled-rng",
    ),
    p(
        lambda: lp_irl_sampled(GRID.mdp, GRID_PHI, np.ones(4), progress=1),
        TypeError,
        "progress",
        id="sampled-progress",
    ),
    p(
        lambda: lp_irl_sampled(GRID.mdp, GRID_PHI, np.ones(4), start="demonstrations"),
        ValueError,
        "start",
        id="sampled-start",
    ),
    p(
        lambda: lp_irl_sampled(GRID.mdp, GRID_PHI, np.ones(4), initial_policy=np.zeros(25)),
        TypeError,
        "initial_policy",
        id="sampled-initial",
    ),
    p(
        lambda: _result(
            LPIRLResult,
            objective=0.0,
            margins=np.zeros(3),
            duality_gap=0.0,
            constraint_violation=0.0,
            dual_violation=0.0,
            l1=0.0,
            r_max=1.0,
        ),
        ValueError,
        "history",
        id="LPIRLResult-history",
    ),
    p(
        lambda: _result(SampledLPIRLResult, policies=(), feature_expectations=np.zeros((0, 3))),
        ValueError,
        "history",
        id="SampledLPIRLResult-history",
    ),
    # ------------------------------------------------------------ evaluation
    p(lambda: expected_value_difference(T, R, R, PI), TypeError, "mdp", id="evd-mdp"),
    p(
        lambda: expected_value_difference(MDP, NAN3, R, PI),
        ValueError,
        "true_reward",
        id="evd-true-nan",
    ),
    p(
        lambda: expected_value_difference(MDP, R, np.zeros(4), PI),
        ValueError,
        "learned_reward",
        id="evd-learned-shape",
    ),
    p(
        lambda: expected_value_difference(MDP, R, INF3, PI),
        ValueError,
        "learned_reward",
        id="evd-learned-inf",
    ),
    p(
        lambda: expected_value_difference(MDP, R, R, np.array([0, 2, 0])),
        ValueError,
        "expert_policy",
        id="evd-policy-range",
    ),
    p(
        lambda: expected_value_difference(MDP, R, R, np.zeros(3)),
        TypeError,
        "expert_policy",
        id="evd-policy-float",
    ),
    p(
        lambda: misprediction_rate(np.array([0, 1]), np.array([0, 1, 1])),
        ValueError,
        "reference",
        id="mispred-shapes",
    ),
    p(
        lambda: misprediction_rate(np.array([0.0, 1.0]), np.array([0, 1])),
        TypeError,
        "policy",
        id="mispred-float",
    ),
    p(
        lambda: misprediction_rate(np.array([0, -1]), np.array([0, 1])),
        ValueError,
        "policy",
        id="mispred-neg",
    ),
    p(
        lambda: misprediction_rate(PI, [[0.5, 0.6], [1, 0], [0, 1]]),
        ValueError,
        "reference",
        id="mispred-rowsum",
    ),
    p(lambda: misprediction_rate(PI, "abc"), TypeError, "reference", id="mispred-str"),
    p(
        lambda: misprediction_rate(PI, np.array([[True, False], [False, False], [False, True]])),
        ValueError,
        "reference",
        id="mispred-mask-empty-row",
    ),
    p(
        lambda: misprediction_rate(PI, np.zeros((3, 2, 2))),
        ValueError,
        "reference",
        id="mispred-3d",
    ),
    p(
        lambda: misprediction_rate(PI, PI, states=np.array([5])),
        ValueError,
        "states",
        id="mispred-states-range",
    ),
    p(
        lambda: misprediction_rate(PI, PI, states=np.array([], int)),
        ValueError,
        "states",
        id="mispred-states-empty",
    ),
    p(
        lambda: misprediction_rate(PI, PI, states=np.array([True, False])),
        ValueError,
        "states",
        id="mispred-mask-shape",
    ),
    p(
        lambda: misprediction_rate(PI, PI, states=np.zeros(3, bool)),
        ValueError,
        "states",
        id="mispred-mask-empty",
    ),
    p(
        lambda: misprediction_rate(PI, PI, states="all"),
        TypeError,
        "states",
        id="mispred-states-str",
    ),
    p(
        lambda: misprediction_rate(PI, PI, weights=[-1.0, 1.0, 1.0]),
        ValueError,
        "weights",
        id="mispred-weights-neg",
    ),
    p(
        lambda: misprediction_rate(PI, PI, weights=[0.0, 0.0, 0.0]),
        ValueError,
        "weights",
        id="mispred-weights-zero",
    ),
    p(
        lambda: misprediction_rate(PI, PI, weights=[np.nan, 1.0, 1.0]),
        ValueError,
        "weights",
        id="mispred-weights-nan",
    ),
    p(
        lambda: misprediction_rate(PI, PI, states=[0], weights=[1.0, 1.0, 1.0]),
        ValueError,
        "weights",
        id="mispred-both",
    ),
    p(
        lambda: mixture_feature_expectations(MDP, [], PHI),
        ValueError,
        "policies",
        id="mixture-empty",
    ),
    p(
        lambda: mixture_feature_expectations(MDP, PI, PHI),
        ValueError,
        "policies",
        id="mixture-one-policy",
    ),
    p(
        lambda: mixture_feature_expectations(MDP, [PI] * 3, PHI, weights=[0.5] * 3),
        ValueError,
        "weights",
        id="mixture-weights",
    ),
    p(
        lambda: mixture_feature_expectations(MDP, [PI] * 2, PHI, weights=[[0.5, 0.5]]),
        ValueError,
        "weights",
        id="mixture-weights-2d",
    ),
    p(
        lambda: mixture_feature_expectations(MDP, "pi", PHI),
        TypeError,
        "policies",
        id="mixture-str",
    ),
    p(
        lambda: mixture_feature_expectations(MDP, [PI, np.array([0, 9, 0])], PHI),
        ValueError,
        "policies",
        id="mixture-range",
    ),
    p(
        lambda: mixture_feature_expectations(MDP, [PI, PI], PHI, weights=[0.5, 0.6]),
        ValueError,
        "weights",
        id="mixture-sum",
    ),
    p(
        lambda: mixture_feature_expectations(MDP, [PI, PI], PHI, weights=[1.5, -0.5]),
        ValueError,
        "weights",
        id="mixture-neg",
    ),
    p(
        lambda: mixture_feature_expectations(MDP, [PI], np.zeros((4, 2))),
        ValueError,
        "features",
        id="mixture-features",
    ),
    p(
        lambda: feature_expectation_gap(MDP, PI, PHI, np.zeros(2)),
        ValueError,
        "expert_mu",
        id="gap-mu-shape",
    ),
    p(
        lambda: feature_expectation_gap(MDP, PI, PHI, np.full(3, np.nan)),
        ValueError,
        "expert_mu",
        id="gap-mu-nan",
    ),
    p(
        lambda: feature_expectation_gap(MDP, PI, PHI, np.zeros(3), weights=[1.0]),
        ValueError,
        "weights",
        id="gap-weights-single",
    ),
    p(
        lambda: feature_expectation_gap(MDP, [PI, PI], PHI, np.zeros(3), weights=[0.5, 0.6]),
        ValueError,
        "weights",
        id="gap-weights-sum",
    ),
    p(
        lambda: feature_expectation_gap(MDP, np.array([0, 5, 0]), PHI, np.zeros(3)),
        ValueError,
        "policy",
        id="gap-policy",
    ),
    p(
        lambda: feature_expectation_gap(MDP, PI, np.zeros((5, 3)), np.zeros(3)),
        ValueError,
        "features",
        id="gap-features",
    ),
]


@pytest.mark.parametrize(("call", "error", "name"), CASES)
def test_bad_input_raises_a_clear_error_naming_the_argument(call, error, name):
    with pytest.raises(error, match=rf"^{name}\b"):
        call()


# -------------------------------------- NumPy scalars are valid ints and floats

i64, f32 = np.int64, np.float32
ACCEPTED = [
    p(lambda: TabularMDP(T, f32(0.9), INIT), id="mdp-gamma-float32"),
    p(lambda: MDP.transition_matrix(i64(1)), id="transition_matrix-int64"),
    p(lambda: value_iteration(MDP, R, tol=f32(1e-6), max_iter=i64(100)), id="vi-numpy"),
    p(
        lambda: sample_trajectories(MDP, PI, i64(2), i64(3), i64(0), initial=i64(1)),
        id="sample-int64",
    ),
    p(lambda: policy_iteration(MDP, R, max_iter=i64(50)), id="pi-int64"),
    p(lambda: PolicySolver(MDP, cache_size=i64(4), max_rank=i64(2)), id="solver-int64"),
    p(lambda: empirical_feature_expectations(TRAJ, PHI, f32(0.9)), id="efe-float32"),
    p(lambda: planning_tol(R, f32(0.9), f32(1e-8)), id="planning_tol-float32"),
    p(
        lambda: gridworld(i64(3), noise=f32(0.2), gamma=f32(0.95), initial=i64(4)),
        id="gridworld-numpy",
    ),
    p(
        lambda: gridworld((i64(2), i64(3)), absorbing=np.array([1]), terminal=[i64(2)]),
        id="gridworld-pair",
    ),
    p(lambda: GRID.state(i64(1), i64(2)), id="state-int64"),
    p(lambda: GRID.coords(i64(7)), id="coords-int64"),
    p(lambda: ng_russell_gridworld(i64(4), f32(0.9)), id="ng_russell-numpy"),
    p(lambda: macrocell_features(GRID, (i64(2), i64(3))), id="macrocell-int64"),
    p(
        lambda: objectworld(i64(6), rng=i64(1), n_colours=i64(2), placement_prob=f32(0.1)),
        id="objectworld-numpy",
    ),
    p(
        lambda: random_mdp(i64(4), i64(2), f32(0.9), i64(3), branching=i64(2)),
        id="random_mdp-numpy",
    ),
    p(
        lambda: plot_policy(_ax(), GRID, GRID_PI, stride=i64(2), scale=f32(0.3)),
        id="plot_policy-numpy",
    ),
    p(
        lambda: lp_irl(GRID.mdp, GRID_PI, l1=f32(1.05), r_max=i64(2), max_states=i64(100)),
        id="lp_irl-numpy",
    ),
    p(
        lambda: lp_irl(GRID.mdp, GRID_PI.astype(np.int32), zero_reward_states=np.array([], int)),
        id="lp_irl-int32",
    ),
    p(
        lambda: l1_phase_transition(GRID.mdp, GRID_PI, zero_reward_states=(i64(0),)),
        id="phase-int64",
    ),
    p(
        lambda: is_optimal_policy(GRID.mdp, GRID_PI, GRID_R, atol=f32(1e-6)),
        id="is_optimal-float32",
    ),
    p(lambda: consistent_reward(GRID.mdp, GRID_PI, margin=f32(0.01)), id="consistent-float32"),
    p(
        lambda: lp_irl_sampled(GRID.mdp, GRID_PHI, np.ones(4), max_iter=i64(2), w_max=f32(1)),
        id="sampled-numpy",
    ),
    p(lambda: misprediction_rate(PI, PI, weights=np.ones(3, np.float32)), id="mispred-float32"),
    p(lambda: misprediction_rate(PI_SA.astype(f32), np.ones((3, 2), bool)), id="mispred-mask"),
    p(lambda: optimal_actions(np.array([[1, 1], [0, 2], [3, 0]], np.int64)), id="optimal-int64"),
    p(lambda: optimal_actions(PI_SA.astype(f32)), id="optimal-float32"),
    p(
        lambda: mixture_feature_expectations(
            MDP, np.stack([PI, PI]), PHI, weights=np.array([0.25, 0.75], np.float32)
        ),
        id="mixture-stacked",
    ),
]


@pytest.mark.parametrize("call", ACCEPTED)
def test_numpy_scalars_are_accepted(call):
    call()
