"""The slide's training data: every decision's chosen next state and its alternatives.

Each of the demonstrator's decisions ``i`` offers a set of next states
(after-states); the demonstrator picked ``s_+^(i)`` and could have picked
``s_{j-}^(i)``, ``j = 1..m_i``. A :class:`DecisionDataset` stores every chosen
feature vector, all alternatives stacked, and ``offsets`` delimiting each
decision's alternatives. Every function of :mod:`lecture_lib.bc` also accepts
a plain sequence of pairs ``(phi_chosen (d,), phi_alternatives (m_i, d))``.

:func:`make_synthetic_decisions` draws Tetris-like decisions from a noisy
linear chooser (tests and benchmarks).
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Literal

import numpy as np

from lecture_lib._validate import check_array, check_int, check_nonnegative, check_rng
from lecture_lib.io import load_npz, save_npz_atomic

__all__ = ["DecisionDataset", "as_dataset", "make_synthetic_decisions"]

_FORMAT_VERSION = 1
_EXTRA_PREFIX = "extra__"


def _readonly(array: np.ndarray) -> np.ndarray:
    view = array.view()
    view.flags.writeable = False
    return view


def _as_real_array(value: Any, name: str, dtype: type) -> np.ndarray:
    """Numeric array of ``dtype``; refuse bool, complex and object input."""
    array = np.asarray(value)
    if array.dtype == object or array.dtype.kind not in "iuf":
        raise TypeError(f"{name}: expected a real numeric array, got dtype {array.dtype}")
    if np.dtype(dtype).kind in "iu" and array.dtype.kind == "f":
        raise TypeError(f"{name}: expected an integer array, got dtype {array.dtype}")
    return array.astype(dtype, copy=False)


@dataclass(frozen=True, eq=False)
class DecisionDataset:
    """The demonstrator's decisions: chosen next state vs the alternatives it had.

    Fields
    ------
    chosen : (n, d) float64
        ``phi(s_+^(i))``, the features of the next state the demonstrator chose.
    alternatives : (M, d) float64
        ``phi(s_{j-}^(i))`` of every decision, stacked: decision ``i`` owns rows
        ``offsets[i]:offsets[i + 1]``.
    offsets : (n + 1,) int64
        Non-decreasing, ``offsets[0] == 0``, ``offsets[-1] == M``; every decision
        has at least one alternative.
    chosen_position : (n,) int64 or None
        Optional: where the chosen candidate sat in the environment's candidate
        order (``0..m_i``); the alternatives are then in that order with the
        chosen one removed. Used only to break ties as the policy does (module
        docstring). ``None``: ties count as disagreement.
    extras : mapping of name -> (n, ...) array
        Optional per-decision metadata (e.g. ``boards``), carried along by
        :meth:`subset`, :meth:`concatenate`, :meth:`save` and :meth:`load`.
        Numeric or bool arrays only.

    Integer feature arrays are converted to float64 (exact for the small counts
    of Tetris features); the stored arrays are read-only views.
    """

    chosen: np.ndarray
    alternatives: np.ndarray
    offsets: np.ndarray
    chosen_position: np.ndarray | None = None
    extras: Mapping[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        """Check every field (shapes, offsets, finiteness) and freeze the arrays."""
        chosen = _as_real_array(self.chosen, "chosen", np.float64)
        alternatives = _as_real_array(self.alternatives, "alternatives", np.float64)
        offsets = _as_real_array(self.offsets, "offsets", np.int64)
        if chosen.ndim != 2:
            raise ValueError(f"chosen: expected shape (n, d), got {chosen.shape}")
        n, d = chosen.shape
        if n == 0:
            raise ValueError("chosen: expected at least one decision, got 0")
        if d == 0:
            raise ValueError("chosen: expected at least one feature, got d = 0")
        if alternatives.ndim != 2 or alternatives.shape[1] != d:
            raise ValueError(
                f"alternatives: expected shape (M, {d}) to match chosen's {d} features, "
                f"got {alternatives.shape}"
            )
        if offsets.shape != (n + 1,):
            raise ValueError(f"offsets: expected shape ({n + 1},) for n = {n}, got {offsets.shape}")
        if offsets[0] != 0 or offsets[-1] != alternatives.shape[0]:
            raise ValueError(
                f"offsets: expected offsets[0] == 0 and offsets[-1] == len(alternatives) = "
                f"{alternatives.shape[0]}, got {offsets[0]} and {offsets[-1]}"
            )
        counts = np.diff(offsets)
        if np.any(counts < 1):
            bad = np.flatnonzero(counts < 1)
            kind = "decreasing offsets" if np.any(counts < 0) else "no alternative"
            raise ValueError(
                f"offsets: every decision needs at least one alternative; decision(s) "
                f"{bad[:5].tolist()} have {kind}"
            )
        if not np.all(np.isfinite(chosen)):
            rows = np.flatnonzero(~np.all(np.isfinite(chosen), axis=1))
            raise ValueError(f"chosen: non-finite (NaN/inf) features in decision(s) {rows[:5]}")
        if not np.all(np.isfinite(alternatives)):
            rows = np.flatnonzero(~np.all(np.isfinite(alternatives), axis=1))
            owners = np.searchsorted(offsets, rows, side="right") - 1
            raise ValueError(
                f"alternatives: non-finite (NaN/inf) features in decision(s) "
                f"{np.unique(owners)[:5].tolist()}"
            )
        position = self.chosen_position
        if position is not None:
            position = _as_real_array(position, "chosen_position", np.int64)
            if position.shape != (n,):
                raise ValueError(f"chosen_position: expected shape ({n},), got {position.shape}")
            if np.any(position < 0) or np.any(position > counts):
                bad = np.flatnonzero((position < 0) | (position > counts))
                raise ValueError(
                    f"chosen_position: expected 0 <= chosen_position[i] <= m_i (number of "
                    f"alternatives); violated in decision(s) {bad[:5].tolist()}"
                )
            position = _readonly(position)
        if not isinstance(self.extras, Mapping):
            raise TypeError(f"extras: expected a mapping name -> array, got {type(self.extras)}")
        extras = {}
        for key, value in self.extras.items():
            if not isinstance(key, str) or not key.isidentifier():
                raise ValueError(f"extras: keys must be identifiers, got {key!r}")
            array = np.asarray(value)
            if array.dtype == object or array.dtype.kind not in "biuf":
                raise TypeError(f"extras[{key!r}]: expected a numeric or bool array")
            if array.ndim == 0 or array.shape[0] != n:
                raise ValueError(
                    f"extras[{key!r}]: expected a leading dimension of n = {n}, got {array.shape}"
                )
            extras[key] = _readonly(array)
        object.__setattr__(self, "chosen", _readonly(chosen))
        object.__setattr__(self, "alternatives", _readonly(alternatives))
        object.__setattr__(self, "offsets", _readonly(offsets))
        object.__setattr__(self, "chosen_position", position)
        object.__setattr__(self, "extras", MappingProxyType(extras))

    # ----------------------------------------------------------------- views
    @property
    def n_decisions(self) -> int:
        """Number of decisions ``n``."""
        return int(self.chosen.shape[0])

    @property
    def n_features(self) -> int:
        """Number of features ``d``."""
        return int(self.chosen.shape[1])

    @property
    def n_alternatives(self) -> np.ndarray:
        """``(n,)`` int64: ``m_i``, the number of alternatives of each decision."""
        return np.diff(self.offsets)

    @property
    def n_pairs(self) -> int:
        """Number of (decision, alternative) pairs = margin constraints of the QP."""
        return int(self.alternatives.shape[0])

    def __len__(self) -> int:
        """Number of decisions ``n``."""
        return self.n_decisions

    def __getitem__(self, index: int) -> tuple[np.ndarray, np.ndarray]:
        """Decision ``index`` as ``(phi_chosen (d,), phi_alternatives (m_i, d))``."""
        index = check_int(index, "index")  # slices and index arrays: use subset()
        n = self.n_decisions
        if not -n <= index < n:
            raise IndexError(f"index: {index} out of range for {n} decisions")
        index = int(index) % n
        lo, hi = self.offsets[index], self.offsets[index + 1]
        return self.chosen[index], self.alternatives[lo:hi]

    def __iter__(self) -> Iterator[tuple[np.ndarray, np.ndarray]]:
        """The decisions as ``(phi_chosen, phi_alternatives)`` pairs."""
        for index in range(self.n_decisions):
            yield self[index]

    def __repr__(self) -> str:
        """Sizes and extras, without the arrays."""
        return (
            f"DecisionDataset(n_decisions={self.n_decisions}, n_features={self.n_features}, "
            f"n_pairs={self.n_pairs}, chosen_position={'yes' if self.has_positions else 'no'}, "
            f"extras={sorted(self.extras)})"
        )

    @property
    def has_positions(self) -> bool:
        """Whether ``chosen_position`` is recorded (the first-best tie rule applies)."""
        return self.chosen_position is not None

    def differences(self) -> np.ndarray:
        """``(M, d)``: ``x_ij = phi_+^(i) - phi_{j-}^(i)``, one row per margin constraint."""
        owner = np.repeat(np.arange(self.n_decisions), self.n_alternatives)
        return self.chosen[owner] - self.alternatives

    # ----------------------------------------------------------- constructors
    @classmethod
    def from_pairs(
        cls, pairs: Sequence[tuple[Any, Any]], name: str = "decisions"
    ) -> DecisionDataset:
        """Build from ``[(phi_chosen (d,), phi_alternatives (m_i, d)), ...]``."""
        try:
            pairs = list(pairs)
        except TypeError:
            raise TypeError(
                f"{name}: expected a DecisionDataset or a sequence of (phi_chosen, "
                f"phi_alternatives) pairs, got {type(pairs).__name__}"
            ) from None
        if not pairs:
            raise ValueError(f"{name}: expected at least one decision, got an empty sequence")
        chosen_rows, blocks, counts = [], [], []
        d = None
        for i, pair in enumerate(pairs):
            if not isinstance(pair, tuple | list) or len(pair) != 2:
                raise TypeError(f"{name}[{i}]: expected a pair (phi_chosen, phi_alternatives)")
            phi_chosen = _as_real_array(pair[0], f"{name}[{i}][0] (phi_chosen)", np.float64)
            phi_alt = _as_real_array(pair[1], f"{name}[{i}][1] (phi_alternatives)", np.float64)
            if phi_chosen.ndim != 1:
                raise ValueError(
                    f"{name}[{i}][0] (phi_chosen): expected shape (d,), got {phi_chosen.shape}"
                )
            if d is None:
                d = phi_chosen.shape[0]
            if phi_chosen.shape[0] != d:
                raise ValueError(
                    f"{name}[{i}][0] (phi_chosen): expected {d} features like decision 0, "
                    f"got {phi_chosen.shape[0]}"
                )
            if phi_alt.ndim != 2 or phi_alt.shape[1] != d:
                raise ValueError(
                    f"{name}[{i}][1] (phi_alternatives): expected shape (m, {d}), "
                    f"got {phi_alt.shape}"
                )
            if phi_alt.shape[0] == 0:
                raise ValueError(f"{name}[{i}][1] (phi_alternatives): no alternatives (m = 0)")
            if not (np.all(np.isfinite(phi_chosen)) and np.all(np.isfinite(phi_alt))):
                raise ValueError(f"{name}[{i}]: non-finite (NaN/inf) features")
            chosen_rows.append(phi_chosen)
            blocks.append(phi_alt)
            counts.append(phi_alt.shape[0])
        offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        return cls(
            chosen=np.stack(chosen_rows), alternatives=np.concatenate(blocks), offsets=offsets
        )

    @classmethod
    def concatenate(
        cls,
        datasets: Sequence[DecisionDataset],
        extras: Literal["same", "common", "none"] = "same",
    ) -> DecisionDataset:
        """Stack datasets decision-wise (DAgger's aggregation ``D <- D u D_new``).

        ``extras``: ``"same"`` requires every dataset to carry the same extras
        (else ValueError); ``"common"`` keeps the extras every dataset has;
        ``"none"`` drops them. ``chosen_position`` must be present in all
        datasets or in none.
        """
        datasets = list(datasets)
        if not datasets:
            raise ValueError("datasets: expected at least one DecisionDataset")
        if extras not in ("same", "common", "none"):
            raise ValueError(f"extras: expected 'same', 'common' or 'none', got {extras!r}")
        for k, ds in enumerate(datasets):
            if not isinstance(ds, DecisionDataset):
                raise TypeError(f"datasets[{k}]: expected a DecisionDataset, got {type(ds)}")
        d = datasets[0].n_features
        for k, ds in enumerate(datasets):
            if ds.n_features != d:
                raise ValueError(
                    f"datasets[{k}]: {ds.n_features} features, but datasets[0] has {d}"
                )
        with_pos = {ds.has_positions for ds in datasets}
        if len(with_pos) != 1:
            raise ValueError("datasets: either all or none must have chosen_position")
        keys = set(datasets[0].extras)
        if extras == "none":
            keys = set()
        elif extras == "common":
            keys = keys.intersection(*(ds.extras for ds in datasets))
        else:
            for k, ds in enumerate(datasets):
                if set(ds.extras) != keys:
                    raise ValueError(
                        f"datasets[{k}]: extras {sorted(ds.extras)} differ from datasets[0]'s "
                        f"{sorted(keys)}; pass extras='common' or extras='none'"
                    )
        shift = np.cumsum([0] + [ds.n_pairs for ds in datasets[:-1]])
        offsets = np.concatenate(
            [[0]] + [ds.offsets[1:] + s for ds, s in zip(datasets, shift, strict=True)]
        ).astype(np.int64)
        position = (
            np.concatenate([ds.chosen_position for ds in datasets]) if with_pos == {True} else None
        )
        stacked = {}
        for key in sorted(keys):
            try:
                stacked[key] = np.concatenate([ds.extras[key] for ds in datasets])
            except ValueError as error:
                raise ValueError(f"datasets: extras[{key!r}] cannot be stacked: {error}") from None
        return cls(
            chosen=np.concatenate([ds.chosen for ds in datasets]),
            alternatives=np.concatenate([ds.alternatives for ds in datasets]),
            offsets=offsets,
            chosen_position=position,
            extras=stacked,
        )

    def subset(self, indices: Any) -> DecisionDataset:
        """The decisions ``indices`` (integer indices, repeats allowed, or a bool mask)."""
        idx = np.asarray(indices)
        if idx.dtype == bool:
            if idx.shape != (self.n_decisions,):
                raise ValueError(
                    f"indices: a bool mask must have shape ({self.n_decisions},), got {idx.shape}"
                )
            idx = np.flatnonzero(idx)
        elif idx.dtype.kind not in "iu" or idx.ndim != 1:
            raise TypeError(f"indices: expected a 1-D integer array or bool mask, got {idx.dtype}")
        if idx.size == 0:
            raise ValueError("indices: selects no decision")
        n = self.n_decisions
        if np.any(idx < -n) or np.any(idx >= n):
            raise IndexError(f"indices: out of range for {n} decisions")
        idx = idx.astype(np.int64) % n
        counts = self.n_alternatives[idx]
        starts = self.offsets[idx]
        # rows of the kept alternatives, block by block, without a Python loop
        within = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
        rows = np.repeat(starts, counts) + within
        return DecisionDataset(
            chosen=self.chosen[idx],
            alternatives=self.alternatives[rows],
            offsets=np.concatenate([[0], np.cumsum(counts)]).astype(np.int64),
            chosen_position=None if self.chosen_position is None else self.chosen_position[idx],
            extras={key: value[idx] for key, value in self.extras.items()},
        )

    # ------------------------------------------------------------------- files
    def save(self, path: str | os.PathLike) -> None:
        """Write to ``path`` (``.npz``) atomically with :func:`lecture_lib.io.save_npz_atomic`."""
        arrays: dict[str, np.ndarray] = {
            "format_version": np.int64(_FORMAT_VERSION),
            "chosen": self.chosen,
            "alternatives": self.alternatives,
            "offsets": self.offsets,
        }
        if self.chosen_position is not None:
            arrays["chosen_position"] = self.chosen_position
        for key, value in self.extras.items():
            arrays[_EXTRA_PREFIX + key] = value
        save_npz_atomic(path, arrays)

    @classmethod
    def load(cls, path: str | os.PathLike) -> DecisionDataset:
        """Read a file written by :meth:`save` (no pickle). Malformed files raise ValueError."""
        data = load_npz(path, required=("chosen", "alternatives", "offsets"))
        expected = {
            "chosen": (np.float64, 2),
            "alternatives": (np.float64, 2),
            "offsets": (np.int64, 1),
            "chosen_position": (np.int64, 1),
        }
        for key, (dtype, ndim) in expected.items():
            if key not in data:
                continue
            if data[key].dtype != dtype or data[key].ndim != ndim:
                raise ValueError(
                    f"{str(path)!r}: array {key!r} should be {ndim}-D {np.dtype(dtype)}, got "
                    f"{data[key].ndim}-D {data[key].dtype}"
                )
        known = {*expected, "format_version"}
        unknown = [k for k in data if k not in known and not k.startswith(_EXTRA_PREFIX)]
        if unknown:
            raise ValueError(f"{str(path)!r}: unexpected arrays {sorted(unknown)}")
        extras = {
            key.removeprefix(_EXTRA_PREFIX): value
            for key, value in data.items()
            if key.startswith(_EXTRA_PREFIX)
        }
        try:
            return cls(
                chosen=data["chosen"],
                alternatives=data["alternatives"],
                offsets=data["offsets"],
                chosen_position=data.get("chosen_position"),
                extras=extras,
            )
        except (ValueError, TypeError) as error:
            raise ValueError(f"{str(path)!r} is not a valid DecisionDataset: {error}") from error


def as_dataset(decisions: Any, name: str = "decisions") -> DecisionDataset:
    """``decisions`` as a :class:`DecisionDataset` (a sequence of pairs is converted, checked)."""
    if isinstance(decisions, DecisionDataset):
        return decisions
    if isinstance(decisions, np.ndarray):
        raise TypeError(
            f"{name}: expected a DecisionDataset or a sequence of (phi_chosen, phi_alternatives) "
            f"pairs, got a bare array of shape {decisions.shape}"
        )
    return DecisionDataset.from_pairs(decisions, name=name)


def make_synthetic_decisions(
    n_decisions: int,
    *,
    n_features: int = 22,
    n_alternatives: int | tuple[int, int] = 23,
    noise: float = 1.0,
    theta_true: np.ndarray | None = None,
    rng: Any = None,
) -> tuple[DecisionDataset, np.ndarray]:
    """Tetris-like decisions from a noisy linear chooser, for tests and benchmarks.

    Every decision draws ``m + 1`` candidate feature vectors (small non-negative
    integers around a common per-decision base, like Tetris after-states of one
    board); the demonstrator picks ``argmax theta_true^T phi + noise * Gumbel``,
    i.e. a softmax chooser with temperature ``noise`` (``noise = 0``: greedy).

    Parameters
    ----------
    n_decisions : int
        Number of decisions, ``>= 1``.
    n_features : int
        ``d``, ``>= 1``.
    n_alternatives : int or (low, high)
        Alternatives per decision: a count, or a range (inclusive), ``>= 1``.
    noise : float
        Temperature of the Gumbel noise, ``>= 0``.
    theta_true : (d,) array_like, optional
        The chooser's weights (default: drawn ``N(0, 1/d)``).
    rng : None, int or numpy.random.Generator
        SPEC 7.

    Returns
    -------
    dataset : DecisionDataset
        With ``chosen_position`` (the chosen candidate's place among ``m + 1``).
    theta_true : (d,) numpy.ndarray
    """
    rng = check_rng(rng)
    n_decisions = check_int(n_decisions, "n_decisions", 1)
    n_features = check_int(n_features, "n_features", 1)
    noise = check_nonnegative(noise, "noise")
    if theta_true is None:
        theta_true = rng.normal(size=n_features) / np.sqrt(n_features)
    theta_true = check_array(theta_true, "theta_true", shape=(n_features,))
    if isinstance(n_alternatives, tuple):
        if len(n_alternatives) != 2:
            raise ValueError(
                f"n_alternatives: expected a count or (low, high), got {n_alternatives!r}"
            )
        low = check_int(n_alternatives[0], "n_alternatives", 1)
        high = check_int(n_alternatives[1], "n_alternatives", low)
        counts = rng.integers(low, high + 1, size=n_decisions)
    else:
        counts = np.full(n_decisions, check_int(n_alternatives, "n_alternatives", 1))
    total = int((counts + 1).sum())
    owner = np.repeat(np.arange(n_decisions), counts + 1)
    base = rng.integers(0, 8, size=(n_decisions, n_features))
    candidates = (base[owner] + rng.integers(0, 4, size=(total, n_features))).astype(np.float64)
    # theta^T phi summed feature by feature (elementwise IEEE operations, no BLAS): equal
    # candidates score bit-identically on every machine, so noise = 0 ties stay ties
    utility = noise * rng.gumbel(size=total)
    score = np.zeros(total)
    for k in range(n_features):
        score += candidates[:, k] * theta_true[k]
    utility += score
    starts = np.concatenate([[0], np.cumsum(counts + 1)[:-1]])
    best = np.maximum.reduceat(utility, starts)
    is_best = utility == best[owner]
    first = np.full(n_decisions, total)
    np.minimum.at(first, owner[is_best], np.flatnonzero(is_best))
    keep = np.ones(total, dtype=bool)
    keep[first] = False
    dataset = DecisionDataset(
        chosen=candidates[first],
        alternatives=candidates[keep],
        offsets=np.concatenate([[0], np.cumsum(counts)]).astype(np.int64),
        chosen_position=(first - starts).astype(np.int64),
    )
    return dataset, theta_true
