"""Bad-input sweep of the shared layer: expert parsing, results, stats, tables, io, plotting.

Each case must raise the named error with a message that starts with the
argument's name (``^name\\b``); the accepted cases check that NumPy scalars
pass where Python numbers do.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.animation import FuncAnimation

from lecture_lib import config, io, plotting, stats, tables, ties
from lecture_lib.envs.random_mdp import random_mdp
from lecture_lib.irl import expert as ex
from lecture_lib.irl.result import HistoryRecorder, IRLResult
from lecture_lib.mdp import Trajectories

COVERS = [
    config.fast_mode,
    ex.policy_from_trajectories,
    ex.expert_feature_expectations,
    ex.expert_pairs,
    ex.expert_policy,
    ex.start_distribution,
    ex.truncation_bias,
    HistoryRecorder,
    HistoryRecorder.record,
    IRLResult,
    stats.mean_ci,
    stats.paired_difference,
    stats.cluster_bootstrap,
    tables.markdown_table,
    tables.show_table,
    io.save_npz_atomic,
    io.save_json_atomic,
    io.load_npz,
    plotting.figsize,
    plotting.use_book_style,
    plotting.colour,
    plotting.animation_html,
    ties.first_minimum,
]

MDP = random_mdp(4, 2, 0.9, 0)
PHI = np.eye(4)[:, :3]
TRAJ = Trajectories(states=np.array([[0, 1, 2]]), actions=np.array([[0, 1]]))


def _result(**changes):
    fields = dict(
        w=np.zeros(3),
        reward=np.zeros(4),
        policy=np.zeros(4, dtype=np.int64),
        mu=None,
        expert_mu=None,
        converged=True,
        n_iter=1,
        history={"objective": np.zeros(2)},
        method="m",
        seconds=0.0,
    )
    fields.update(changes)
    return IRLResult(**fields)


def _recorder_with_row():
    recorder = HistoryRecorder()
    recorder.record(objective=1.0)
    return recorder


CASES = [
    # expert parsing
    pytest.param(
        lambda: ex.expert_feature_expectations(MDP, PHI, np.zeros(2)),
        ValueError,
        "expert",
        id="mu_E-wrong-length",
    ),
    pytest.param(
        lambda: ex.expert_feature_expectations(MDP, PHI, [np.nan] * 3),
        ValueError,
        "expert",
        id="mu_E-nan",
    ),
    pytest.param(
        lambda: ex.expert_feature_expectations(MDP, PHI, "abc"),
        TypeError,
        "expert",
        id="mu_E-string",
    ),
    pytest.param(
        lambda: ex.expert_feature_expectations(MDP, PHI[:3], np.zeros(3)),
        ValueError,
        "features",
        id="mu_E-feature-rows",
    ),
    pytest.param(
        lambda: ex.expert_feature_expectations(
            MDP, PHI, Trajectories(states=np.array([[0, 9]]), actions=np.array([[0]]))
        ),
        ValueError,
        "expert",
        id="traj-state-out-of-range",
    ),
    pytest.param(
        lambda: ex.expert_policy(MDP, np.zeros(3, dtype=int)),
        ValueError,
        "expert",
        id="policy-length",
    ),
    pytest.param(
        lambda: ex.expert_policy(MDP, np.zeros(4)), TypeError, "expert", id="policy-float"
    ),
    pytest.param(
        lambda: ex.expert_policy(MDP, np.full(4, 2)), ValueError, "expert", id="policy-action-range"
    ),
    pytest.param(
        lambda: ex.expert_policy(MDP, TRAJ), ValueError, "expert", id="policy-trajectories"
    ),
    pytest.param(
        lambda: ex.expert_pairs(MDP, np.zeros((0, 2), dtype=int)),
        ValueError,
        "expert",
        id="pairs-empty",
    ),
    pytest.param(
        lambda: ex.expert_pairs(MDP, np.array([[0, 5]])),
        ValueError,
        "expert",
        id="pairs-action-range",
    ),
    pytest.param(
        lambda: ex.expert_pairs(MDP, np.array([[0.0, 1.0]])), TypeError, "expert", id="pairs-float"
    ),
    pytest.param(
        lambda: ex.expert_pairs(MDP, np.zeros((2, 3), dtype=int)),
        ValueError,
        "expert",
        id="pairs-shape",
    ),
    pytest.param(
        lambda: ex.expert_pairs(MDP, [([0, 1], [0, 0, 0])]),
        ValueError,
        r"expert\[0\]",
        id="pairs-ragged-trajectory",
    ),
    pytest.param(lambda: ex.expert_pairs(MDP, 3), TypeError, "expert", id="pairs-int"),
    pytest.param(
        lambda: ex.start_distribution(MDP, np.zeros(3), "demonstrations"),
        ValueError,
        "start",
        id="start-needs-trajectories",
    ),
    pytest.param(
        lambda: ex.start_distribution(MDP, TRAJ, "data"), ValueError, "start", id="start-unknown"
    ),
    pytest.param(lambda: ex.start_distribution("mdp", TRAJ), TypeError, "mdp", id="start-mdp-type"),
    pytest.param(lambda: ex.truncation_bias(1.5, 3), ValueError, "gamma", id="bias-gamma"),
    pytest.param(
        lambda: ex.policy_from_trajectories(MDP, TRAJ), ValueError, "expert", id="policy-unseen"
    ),
    pytest.param(
        lambda: ex.policy_from_trajectories(
            random_mdp(2, 2, 0.9, 0),
            Trajectories(states=np.array([[0, 1, 0, 1]]), actions=np.array([[0, 0, 1]])),
        ),
        ValueError,
        "expert",
        id="policy-inconsistent",
    ),
    pytest.param(
        lambda: ex.policy_from_trajectories(MDP, np.zeros(4)),
        TypeError,
        "expert",
        id="policy-array",
    ),
    pytest.param(lambda: ex.truncation_bias(0.9, -1), ValueError, "horizon", id="bias-horizon"),
    pytest.param(
        lambda: ex.truncation_bias(0.9, 2.0), TypeError, "horizon", id="bias-horizon-float"
    ),
    pytest.param(
        lambda: ex.truncation_bias(0.9, 2, -1.0), ValueError, "feature_scale", id="bias-scale"
    ),
    # results
    pytest.param(
        lambda: _result(history={"a": np.zeros(2), "b": np.zeros(3)}),
        ValueError,
        "history",
        id="result-history-lengths",
    ),
    pytest.param(
        lambda: _result(history={"a": np.zeros((2, 2))}),
        ValueError,
        "history",
        id="result-history-2d",
    ),
    pytest.param(
        lambda: _recorder_with_row().record(loss=1.0), ValueError, "history", id="recorder-keys"
    ),
    # stats
    pytest.param(lambda: stats.mean_ci([]), ValueError, "values", id="mean-empty"),
    pytest.param(lambda: stats.mean_ci([1.0, np.nan]), ValueError, "values", id="mean-nan"),
    pytest.param(lambda: stats.mean_ci(np.zeros((2, 2))), ValueError, "values", id="mean-2d"),
    pytest.param(lambda: stats.mean_ci([1, 2], level=1.0), ValueError, "level", id="mean-level"),
    pytest.param(
        lambda: stats.mean_ci([1, 2], clip=(0, np.inf)), ValueError, "clip", id="mean-clip-inf"
    ),
    pytest.param(
        lambda: stats.paired_difference([1, 2], [1, 2, 3]), ValueError, "a/b", id="paired-shapes"
    ),
    pytest.param(lambda: stats.paired_difference("ab", [1, 2]), TypeError, "a", id="paired-type"),
    pytest.param(
        lambda: stats.cluster_bootstrap([1.0, 0.0], [0]),
        ValueError,
        "clusters",
        id="boot-cluster-length",
    ),
    pytest.param(
        lambda: stats.cluster_bootstrap([1.0], [0.5]),
        TypeError,
        "clusters",
        id="boot-cluster-float",
    ),
    pytest.param(
        lambda: stats.cluster_bootstrap([1.0], [0], n_boot=0), ValueError, "n_boot", id="boot-n"
    ),
    pytest.param(
        lambda: stats.cluster_bootstrap([1.0], [0], rng=1.5), TypeError, "rng", id="boot-rng"
    ),
    pytest.param(
        lambda: stats.cluster_bootstrap([1.0], [0], denominator=[1.0, 2.0]),
        ValueError,
        "denominator",
        id="boot-denominator",
    ),
    # tables
    pytest.param(
        lambda: tables.markdown_table([], []), ValueError, "header", id="table-no-columns"
    ),
    pytest.param(
        lambda: tables.markdown_table(["a", "b"], [[1]]),
        ValueError,
        r"rows\[0\]",
        id="table-ragged",
    ),
    pytest.param(
        lambda: tables.markdown_table(["a"], [[1]], align=["middle"]),
        ValueError,
        "align",
        id="table-align",
    ),
    pytest.param(
        lambda: tables.show_table(["a"], [[1]], align="centre"),
        ValueError,
        "align",
        id="show-align",
    ),
    # io
    pytest.param(lambda: io.save_npz_atomic("x.txt", {}), ValueError, "path", id="npz-suffix"),
    pytest.param(lambda: io.load_npz("/nonexistent/x.npz"), ValueError, "path", id="npz-missing"),
    # plotting
    pytest.param(lambda: plotting.figsize(0), ValueError, "columns", id="figsize-columns"),
    pytest.param(lambda: plotting.figsize(1, 1.5), TypeError, "rows", id="figsize-rows"),
    pytest.param(lambda: plotting.figsize(1, width=1.5), ValueError, "width", id="figsize-width"),
    pytest.param(
        lambda: plotting.figsize(1, panel_aspect=0), ValueError, "panel_aspect", id="figsize-aspect"
    ),
    pytest.param(
        lambda: plotting.use_book_style(no_such_param=1),
        ValueError,
        "use_book_style",
        id="style-unknown",
    ),
    pytest.param(lambda: plotting.colour("nobody"), ValueError, "role", id="colour-role"),
    pytest.param(lambda: plotting.colour(3), ValueError, "role", id="colour-type"),
    pytest.param(
        lambda: plotting.animation_html(plt.figure()), TypeError, "animation", id="animation-type"
    ),
    pytest.param(lambda: ties.first_minimum([]), ValueError, "values", id="first-min-empty"),
    pytest.param(lambda: ties.first_minimum([[1.0]]), ValueError, "values", id="first-min-2d"),
    pytest.param(lambda: ties.first_minimum([np.nan]), ValueError, "values", id="first-min-nan"),
    pytest.param(lambda: ties.first_minimum("ab"), TypeError, "values", id="first-min-str"),
    pytest.param(
        lambda: ties.first_minimum([1.0], rtol=-1), ValueError, "rtol", id="first-min-rtol"
    ),
]


@pytest.mark.parametrize(("call", "error", "name"), CASES)
def test_bad_input_is_refused_naming_the_argument(call, error, name):
    with pytest.raises(error, match=rf"^{name}(?!\w)"):
        call()
    plt.close("all")


def test_fast_mode_refuses_a_value_it_cannot_read(monkeypatch):
    monkeypatch.setenv(config.FAST_ENV_VAR, "maybe")
    with pytest.raises(ValueError, match=rf"^environment variable {config.FAST_ENV_VAR}\b"):
        config.fast_mode()
    monkeypatch.setenv(config.FAST_ENV_VAR, " On ")
    assert config.fast_mode() is True
    monkeypatch.setenv(config.FAST_ENV_VAR, "0")
    assert config.fast_mode() is False


def test_policy_from_trajectories_reads_the_demonstrated_action():
    mdp = random_mdp(2, 2, 0.9, 0)
    demo = Trajectories(states=np.array([[0, 1, 0, 1]]), actions=np.array([[1, 0, 1]]))
    np.testing.assert_array_equal(ex.policy_from_trajectories(mdp, demo), [1, 0])


def test_numpy_scalars_are_accepted():
    assert ex.truncation_bias(np.float32(0.5), np.int64(1)) == pytest.approx(0.5)
    assert plotting.figsize(np.int64(2), np.int64(1))[0] == plotting.COLUMN_WIDTH
    assert stats.cluster_bootstrap([1.0, 0.0], [0, 1], n_boot=np.int64(10), rng=0).n == 2
    assert ties.first_minimum(np.array([2, 1, 1], np.int64), rtol=np.float32(0.5)) == 1


def test_animation_of_a_real_figure_is_accepted():
    fig, ax = plt.subplots()
    (line,) = ax.plot([0, 1], [0, 1])
    anim = FuncAnimation(fig, lambda i: (line,), frames=2)
    assert "<script" in plotting.animation_html(anim)


def test_save_and_load_npz_round_trip(tmp_path):
    path = io.save_npz_atomic(tmp_path / "a.npz", {"x": np.arange(3)})
    np.testing.assert_array_equal(io.load_npz(path, required=("x",))["x"], np.arange(3))
    with pytest.raises(ValueError, match="missing"):
        io.load_npz(path, required=("y",))
