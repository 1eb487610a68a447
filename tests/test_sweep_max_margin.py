"""Bad-input sweep of every public callable of lecture_lib.irl.max_margin(_widgets).

Each case must raise the named error with a message that starts with the
argument's name (``^name\\b``); the accepted cases check that NumPy scalars
and integer arrays pass where Python numbers and float arrays do.
"""

from __future__ import annotations

import warnings

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest

from lecture_lib.envs.random_mdp import random_mdp
from lecture_lib.irl.max_margin import (
    Constraint,
    MarginProblem,
    best_policy_other_than,
    enumerate_policies,
    hamming_loss,
    margin_problem,
    margin_qp,
    max_margin,
    max_margin_multi,
    most_violated_constraint,
)
from lecture_lib.irl.max_margin_widgets import (
    animate_constraint_generation,
    max_margin_explorer,
    plot_convergence,
    plot_feature_space,
)
from lecture_lib.mdp import Trajectories, value_iteration

COVERS = [
    Constraint,
    MarginProblem.constraint,
    MarginProblem.most_violated,
    animate_constraint_generation,
    best_policy_other_than,
    enumerate_policies,
    hamming_loss,
    margin_problem,
    margin_qp,
    max_margin,
    max_margin_explorer,
    max_margin_multi,
    most_violated_constraint,
    plot_convergence,
    plot_feature_space,
]

RNG = np.random.default_rng(0)
MDP = random_mdp(3, 2, 0.9, np.random.default_rng(1))
PHI = np.random.default_rng(2).normal(size=(3, 2))
_, _, EXPERT = value_iteration(MDP, PHI @ np.array([1.0, -0.5]))
MUS = np.random.default_rng(3).normal(size=(8, 2))
BAD_TRAJ = Trajectories(states=np.array([[0, 5]]), actions=np.array([[0]]))
BAD_ACTION_TRAJ = Trajectories(states=np.array([[0, 1]]), actions=np.array([[4]]))
NAN_PHI = PHI.copy()
NAN_PHI[0, 0] = np.nan
OTHER = random_mdp(3, 2, 0.9, np.random.default_rng(4))


def _result(**kwargs):
    return max_margin(MDP, PHI, EXPERT, **kwargs)


CG = _result()
SG = _result(C=1.0, method="subgradient", max_iter=5)
PROBLEM = margin_problem(MDP, PHI, EXPERT, loss="hamming")
FIG, AX = plt.subplots()
_, AXES = plt.subplots(2, 1)


def mm(**kwargs):
    return lambda: max_margin(MDP, PHI, EXPERT, **kwargs)


def multi(problems=None, **kwargs):
    problems = [(MDP, PHI, EXPERT), (OTHER, PHI, EXPERT)] if problems is None else problems
    return lambda: max_margin_multi(problems, **kwargs)


CASES = [
    # max_margin: mdp, features, expert
    pytest.param(lambda: max_margin("mdp", PHI, EXPERT), TypeError, "mdp", id="mm-mdp-str"),
    pytest.param(lambda: max_margin(MDP, PHI[:2], EXPERT), ValueError, "features", id="mm-rows"),
    pytest.param(lambda: max_margin(MDP, PHI[:, 0], EXPERT), ValueError, "features", id="mm-1d"),
    pytest.param(lambda: max_margin(MDP, NAN_PHI, EXPERT), ValueError, "features", id="mm-nan"),
    pytest.param(lambda: max_margin(MDP, PHI[:, :0], EXPERT), ValueError, "features", id="mm-k0"),
    pytest.param(lambda: max_margin(MDP, PHI > 0, EXPERT), TypeError, "features", id="mm-bool"),
    pytest.param(lambda: max_margin(MDP, None, EXPERT), TypeError, "features", id="mm-f-none"),
    pytest.param(lambda: max_margin(MDP, PHI, None), TypeError, "expert", id="mm-e-none"),
    pytest.param(lambda: max_margin(MDP, PHI, "pi"), TypeError, "expert", id="mm-e-str"),
    pytest.param(lambda: max_margin(MDP, PHI, EXPERT[:2]), ValueError, "expert", id="mm-e-len"),
    pytest.param(lambda: max_margin(MDP, PHI, EXPERT + 5), ValueError, "expert", id="mm-e-range"),
    pytest.param(lambda: max_margin(MDP, PHI, -EXPERT - 1), ValueError, "expert", id="mm-e-neg"),
    pytest.param(lambda: max_margin(MDP, PHI, EXPERT * 1.0), TypeError, "expert", id="mm-e-float"),
    pytest.param(
        lambda: max_margin(MDP, PHI, np.full((3, 2), 0.5)), TypeError, "expert", id="mm-e-stoch"
    ),
    pytest.param(lambda: max_margin(MDP, PHI, BAD_TRAJ), ValueError, "expert", id="mm-traj-s"),
    pytest.param(
        lambda: max_margin(MDP, PHI, BAD_ACTION_TRAJ), ValueError, "expert", id="mm-traj-a"
    ),
    pytest.param(
        lambda: max_margin(MDP, PHI, np.array([[0, 0], [7, 1]])),
        ValueError,
        "expert",
        id="mm-pairs",
    ),
    pytest.param(
        lambda: max_margin(MDP, PHI, np.zeros((1, 0, 2), dtype=int)),
        ValueError,
        "expert",
        id="mm-pairs-empty",
    ),
    # max_margin: options
    pytest.param(mm(C=0.0), ValueError, "C", id="mm-C-0"),
    pytest.param(mm(C=-1.0), ValueError, "C", id="mm-C-neg"),
    pytest.param(mm(C=np.inf), ValueError, "C", id="mm-C-inf"),
    pytest.param(mm(C=np.nan), ValueError, "C", id="mm-C-nan"),
    pytest.param(mm(C="1"), TypeError, "C", id="mm-C-str"),
    pytest.param(mm(C=True), TypeError, "C", id="mm-C-bool"),
    pytest.param(mm(loss="hinge"), ValueError, "loss", id="mm-loss-name"),
    pytest.param(mm(loss=np.zeros((3, 3))), ValueError, "loss", id="mm-loss-shape"),
    pytest.param(mm(loss=-np.ones((3, 2))), ValueError, "loss", id="mm-loss-neg"),
    pytest.param(mm(loss=np.full((3, 2), np.nan)), ValueError, "loss", id="mm-loss-nan"),
    pytest.param(mm(loss=3), ValueError, "loss", id="mm-loss-int"),
    pytest.param(mm(method="newton"), ValueError, "method", id="mm-method"),
    pytest.param(mm(method="subgradient"), ValueError, "C", id="mm-sg-needs-C"),
    pytest.param(mm(tol=0.0), ValueError, "tol", id="mm-tol-0"),
    pytest.param(mm(tol=np.inf), ValueError, "tol", id="mm-tol-inf"),
    pytest.param(mm(tol=np.nan), ValueError, "tol", id="mm-tol-nan"),
    pytest.param(mm(tol="small"), TypeError, "tol", id="mm-tol-str"),
    pytest.param(mm(max_iter=0), ValueError, "max_iter", id="mm-iter-0"),
    pytest.param(mm(max_iter=2.5), TypeError, "max_iter", id="mm-iter-float"),
    pytest.param(mm(max_iter=True), TypeError, "max_iter", id="mm-iter-bool"),
    pytest.param(
        mm(initial_policies=np.zeros((2, 4), dtype=int)), ValueError, "initial_policies", id="ip-s"
    ),
    pytest.param(
        mm(initial_policies=np.full((1, 3), 2)), ValueError, "initial_policies", id="ip-range"
    ),
    pytest.param(
        mm(initial_policies=np.zeros((1, 3))), TypeError, "initial_policies", id="ip-float"
    ),
    pytest.param(
        mm(C=1.0, method="subgradient", initial_policies=[EXPERT]),
        ValueError,
        "initial_policies",
        id="ip-subgradient",
    ),
    pytest.param(mm(start="first"), ValueError, "start", id="mm-start"),
    pytest.param(mm(start="demonstrations"), ValueError, "start", id="mm-start-policy"),
    pytest.param(mm(progress=1), TypeError, "progress", id="mm-progress"),
    # max_margin_multi
    pytest.param(lambda: max_margin_multi(MDP), TypeError, "problems", id="mu-mdp"),
    pytest.param(lambda: max_margin_multi([]), TypeError, "problems", id="mu-empty"),
    pytest.param(multi([(MDP, PHI)]), TypeError, "problems", id="mu-pair"),
    pytest.param(multi([("m", PHI, EXPERT)]), TypeError, "problems", id="mu-mdp0"),
    pytest.param(
        multi([(MDP, PHI, EXPERT), (MDP, PHI[:, :1], EXPERT)]),
        ValueError,
        "problems",
        id="mu-k",
    ),
    pytest.param(
        multi([(MDP, PHI, EXPERT), (MDP, PHI, EXPERT[:1])]),
        ValueError,
        "problems",
        id="mu-expert",
    ),
    pytest.param(multi(loss=["hamming"]), ValueError, "loss", id="mu-loss-count"),
    pytest.param(multi(loss=[None, np.ones((2, 2))]), ValueError, "loss", id="mu-loss1"),
    pytest.param(multi(initial_policies=[[EXPERT]]), ValueError, "initial_policies", id="mu-ip"),
    pytest.param(multi(C=-2.0), ValueError, "C", id="mu-C"),
    pytest.param(multi(tol=-1.0), ValueError, "tol", id="mu-tol"),
    # margin_problem and its methods
    pytest.param(lambda: margin_problem(None, PHI, EXPERT), TypeError, "mdp", id="mp-mdp"),
    pytest.param(lambda: margin_problem(MDP, PHI.T, EXPERT), ValueError, "features", id="mp-f"),
    pytest.param(lambda: margin_problem(MDP, PHI, [0, 1, 9]), ValueError, "expert", id="mp-e"),
    pytest.param(
        lambda: margin_problem(MDP, PHI, EXPERT, loss="l1"), ValueError, "loss", id="mp-loss"
    ),
    pytest.param(
        lambda: margin_problem(MDP, PHI, EXPERT, start=0), ValueError, "start", id="mp-start"
    ),
    pytest.param(lambda: PROBLEM.most_violated(np.ones(3)), ValueError, "w", id="mv-w-len"),
    pytest.param(lambda: PROBLEM.most_violated([np.nan, 1.0]), ValueError, "w", id="mv-w-nan"),
    pytest.param(lambda: PROBLEM.most_violated("w"), TypeError, "w", id="mv-w-str"),
    pytest.param(lambda: PROBLEM.constraint(EXPERT[:2]), ValueError, "policy", id="c-len"),
    pytest.param(lambda: PROBLEM.constraint(EXPERT + 3), ValueError, "policy", id="c-range"),
    pytest.param(lambda: PROBLEM.constraint(EXPERT * 0.5), TypeError, "policy", id="c-float"),
    # most_violated_constraint
    pytest.param(
        lambda: most_violated_constraint(MDP, PHI, EXPERT, np.ones(5)), ValueError, "w", id="mvc-w"
    ),
    pytest.param(
        lambda: most_violated_constraint(MDP, PHI, EXPERT, np.ones(2), loss=np.ones(3)),
        ValueError,
        "loss",
        id="mvc-loss",
    ),
    pytest.param(
        lambda: most_violated_constraint(MDP, PHI, 1.5, np.ones(2)), TypeError, "expert", id="mvc-e"
    ),
    # best_policy_other_than
    pytest.param(
        lambda: best_policy_other_than(3, np.ones(3), EXPERT), TypeError, "mdp", id="bp-m"
    ),
    pytest.param(
        lambda: best_policy_other_than(MDP, np.ones(4), EXPERT), ValueError, "reward", id="bp-r"
    ),
    pytest.param(
        lambda: best_policy_other_than(MDP, [1.0, np.inf, 0.0], EXPERT),
        ValueError,
        "reward",
        id="bp-r-inf",
    ),
    pytest.param(
        lambda: best_policy_other_than(MDP, np.ones(3), EXPERT + 2),
        ValueError,
        "expert_policy",
        id="bp-e",
    ),
    # hamming_loss, enumerate_policies
    pytest.param(lambda: hamming_loss([], EXPERT), TypeError, "mdp", id="hl-mdp"),
    pytest.param(lambda: hamming_loss(MDP, EXPERT[:1]), ValueError, "expert", id="hl-e"),
    pytest.param(lambda: hamming_loss(MDP, BAD_TRAJ), ValueError, "expert", id="hl-traj"),
    pytest.param(lambda: enumerate_policies("x", PHI), TypeError, "mdp", id="ep-mdp"),
    pytest.param(lambda: enumerate_policies(MDP, PHI[:1]), ValueError, "features", id="ep-f"),
    pytest.param(
        lambda: enumerate_policies(MDP, PHI, max_policies=7), ValueError, "max_policies", id="ep-7"
    ),
    pytest.param(
        lambda: enumerate_policies(MDP, PHI, max_policies=0), ValueError, "max_policies", id="ep-0"
    ),
    pytest.param(
        lambda: enumerate_policies(MDP, PHI, max_policies=8.0), TypeError, "max_policies", id="ep-f"
    ),
    # margin_qp
    pytest.param(
        lambda: margin_qp(np.ones((1, 1, 2)), MUS, np.ones(8)), ValueError, "expert_mu", id="qp-e3"
    ),
    pytest.param(
        lambda: margin_qp([np.nan, 1.0], MUS, np.ones(8)), ValueError, "expert_mu", id="qp-enan"
    ),
    pytest.param(lambda: margin_qp([], MUS, np.ones(8)), ValueError, "expert_mu", id="qp-e0"),
    pytest.param(lambda: margin_qp(np.ones(3), MUS, np.ones(8)), ValueError, "mus", id="qp-k"),
    pytest.param(
        lambda: margin_qp(np.ones(2), MUS * np.nan, np.ones(8)), ValueError, "mus", id="qp-mnan"
    ),
    pytest.param(
        lambda: margin_qp(np.ones(2), MUS, np.ones(7)), ValueError, "margins", id="qp-margins"
    ),
    pytest.param(
        lambda: margin_qp(np.ones(2), MUS, "m"), TypeError, "margins", id="qp-margins-str"
    ),
    pytest.param(lambda: margin_qp(np.ones(2), MUS, np.ones(8), C=0), ValueError, "C", id="qp-C"),
    pytest.param(
        lambda: margin_qp(np.ones((2, 2)), MUS, np.ones(8)), ValueError, "groups", id="qp-g-none"
    ),
    pytest.param(
        lambda: margin_qp(np.ones((2, 2)), MUS, np.ones(8), groups=np.full(8, 2)),
        ValueError,
        "groups",
        id="qp-g-range",
    ),
    pytest.param(
        lambda: margin_qp(np.ones((2, 2)), MUS, np.ones(8), groups=np.zeros(8)),
        TypeError,
        "groups",
        id="qp-g-float",
    ),
    # Constraint
    pytest.param(lambda: Constraint(EXPERT * 1.0, [1.0], 0.0, 0.0), TypeError, "policy", id="c-p"),
    pytest.param(lambda: Constraint(EXPERT, [[1.0]], 0.0, 0.0), ValueError, "mu", id="c-mu"),
    pytest.param(lambda: Constraint(EXPERT, [1.0], -1.0, 0.0), ValueError, "margin", id="c-m"),
    pytest.param(lambda: Constraint(EXPERT, [1.0], "1", 0.0), TypeError, "margin", id="c-m-s"),
    pytest.param(lambda: Constraint(EXPERT, [1.0], 1.0, np.inf), ValueError, "value", id="c-v"),
    # plot_feature_space
    pytest.param(lambda: plot_feature_space("ax", MUS, MUS[0]), TypeError, "ax", id="pf-ax"),
    pytest.param(lambda: plot_feature_space(AX, MUS[:, :1], MUS[0]), ValueError, "mus", id="pf-m"),
    pytest.param(
        lambda: plot_feature_space(AX, MUS, np.ones(3)), ValueError, "expert_mu", id="pf-e"
    ),
    pytest.param(
        lambda: plot_feature_space(AX, MUS, MUS[0], w=[1.0, np.nan]), ValueError, "w", id="pf-w"
    ),
    pytest.param(
        lambda: plot_feature_space(AX, MUS, MUS[0], margins=np.ones(3)),
        ValueError,
        "margins",
        id="pf-margins",
    ),
    pytest.param(
        lambda: plot_feature_space(AX, MUS, MUS[0], constraint_mus=np.ones((2, 3))),
        ValueError,
        "constraint_mus",
        id="pf-cm",
    ),
    pytest.param(
        lambda: plot_feature_space(AX, MUS, MUS[0], newest_mu=np.ones(1)),
        ValueError,
        "newest_mu",
        id="pf-new",
    ),
    pytest.param(
        lambda: plot_feature_space(AX, MUS, MUS[0], title=3), TypeError, "title", id="pf-title"
    ),
    # animate_constraint_generation
    pytest.param(
        lambda: animate_constraint_generation(0, PHI, CG, MUS), TypeError, "mdp", id="an-mdp"
    ),
    pytest.param(
        lambda: animate_constraint_generation(MDP, np.ones((3, 3)), CG, MUS),
        ValueError,
        "features",
        id="an-k",
    ),
    pytest.param(
        lambda: animate_constraint_generation(MDP, PHI, "r", MUS), TypeError, "result", id="an-r"
    ),
    pytest.param(
        lambda: animate_constraint_generation(MDP, PHI, SG, MUS), ValueError, "result", id="an-sg"
    ),
    pytest.param(
        lambda: animate_constraint_generation(MDP, PHI, CG, MUS[:, 0]),
        ValueError,
        "mus",
        id="an-mus",
    ),
    pytest.param(
        lambda: animate_constraint_generation(MDP, PHI, CG, MUS, [1.0]),
        ValueError,
        "expert_mu",
        id="an-e",
    ),
    pytest.param(
        lambda: animate_constraint_generation(MDP, PHI, CG, MUS, dpi=0), ValueError, "dpi", id="dpi"
    ),
    pytest.param(
        lambda: animate_constraint_generation(MDP, PHI, CG, MUS, interval=1.5),
        TypeError,
        "interval",
        id="an-interval",
    ),
    pytest.param(
        lambda: animate_constraint_generation(MDP, PHI, CG, MUS, figsize=(4.0,)),
        ValueError,
        "figsize",
        id="an-figsize",
    ),
    # plot_convergence
    pytest.param(lambda: plot_convergence([CG], 1.0), TypeError, "runs", id="pc-list"),
    pytest.param(lambda: plot_convergence({}, 1.0), TypeError, "runs", id="pc-empty"),
    pytest.param(
        lambda: plot_convergence({"subgradient": 1.0}, 1.0), TypeError, "runs", id="pc-value"
    ),
    pytest.param(lambda: plot_convergence({"newton": CG}, 1.0), ValueError, "runs", id="pc-key"),
    pytest.param(
        lambda: plot_convergence({"subgradient": SG}, np.nan), ValueError, "optimum", id="pc-opt"
    ),
    pytest.param(
        lambda: plot_convergence({"subgradient": SG}, 1.0, axes=[AX]), ValueError, "axes", id="pc-a"
    ),
    # max_margin_explorer
    pytest.param(lambda: max_margin_explorer(None, PHI, EXPERT, MUS), TypeError, "mdp", id="ex-m"),
    pytest.param(
        lambda: max_margin_explorer(MDP, np.ones((3, 1)), EXPERT, MUS),
        ValueError,
        "features",
        id="ex-f",
    ),
    pytest.param(
        lambda: max_margin_explorer(MDP, PHI, EXPERT[:2], MUS), ValueError, "expert", id="ex-e"
    ),
    pytest.param(
        lambda: max_margin_explorer(MDP, PHI, EXPERT, MUS[:, :1]), ValueError, "mus", id="ex-mus"
    ),
]


@pytest.mark.parametrize(("call", "error", "name"), CASES)
def test_bad_input_names_the_argument(call, error, name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # the deprecated pair arrays
        with pytest.raises(error, match=rf"^{name}\b"):
            call()
    plt.close("all")


def test_numpy_scalars_and_int_arrays_are_accepted():
    # The reference sees the same feature values (float32-rounded, as float64), so the two
    # runs differ only in the types of the arguments: the same QPs, the same w. (Against
    # the unrounded PHI, w moved by ~1e-7, within 12x of the atol.)
    phi32 = PHI.astype(np.float32)
    reference = max_margin(
        MDP, phi32.astype(np.float64), EXPERT, C=1.0, loss="hamming", tol=1e-6, max_iter=50
    )
    result = max_margin(
        MDP,
        phi32,
        EXPERT.astype(np.int32),
        C=np.float32(1.0),
        loss="hamming",
        tol=np.float64(1e-6),
        max_iter=np.int64(50),
        progress=np.bool_(False),
    )
    np.testing.assert_allclose(result.w, reference.w, atol=1e-6)
    integer_features = np.array([[1, 0], [0, 1], [1, 1]])
    assert max_margin(MDP, integer_features, EXPERT, C=1.0).converged
    assert enumerate_policies(MDP, PHI, max_policies=np.int64(8))[0].shape == (8, 3)
    qp = margin_qp(np.float32([1.0, 1.0]), MUS, np.ones(8, dtype=np.int64), C=np.float32(2.0))
    assert qp.w.shape == (2,)
    plot_feature_space(AX, MUS, MUS[0], w=np.float32([1.0, 0.5]), margins=np.arange(8))
    anim = animate_constraint_generation(MDP, PHI, CG, MUS, dpi=np.int64(40), interval=np.int32(9))
    anim.to_jshtml()
    plt.close("all")
