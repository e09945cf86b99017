"""Selection of diverse, fit robots from a run for downstream training.

The method of docs/method/downstream.md (Selection for downstream tasks): keep the designs whose
fitness is above a threshold (0.4 for MEHK, 0.2 for MEFC), score each one's *sparsity*
(the mean Euclidean distance from its morphological descriptor to its 15 nearest
neighbours among all evaluated designs of the run), take the Pareto front of (fitness,
sparsity) and pick three members: the fittest end, the sparsest end and the middle.

Descriptors are sparse (:attr:`are_design.Design.descriptor`: [flat voxel index, ARE type
code] pairs of an 11 x 11 x 11 matrix, at most a few non-zeros), so distances are computed
from a CSR matrix with ``|a - b|^2 = |a|^2 + |b|^2 - 2 a.b``, one block of rows at a time;
with integer codes every squared distance is an exact integer (computed in float32, which
holds it exactly), so the result does not depend on the block size or the order of the
designs.
"""

from __future__ import annotations

import json
import math
import sqlite3
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from are_design.grid import N
from are_design.jsonio import bounded_text, load_json
from are_evo.evolution._database import FILENAME, DatabaseError, RunDatabase
from exports.files import write_text_atomic

if TYPE_CHECKING:
    import scipy.sparse

#: Cells of the dense descriptor (11 x 11 x 11).
DESCRIPTOR_SIZE = N**3
DEFAULT_THRESHOLDS = {"mehk": 0.4, "mefc": 0.2, "mefc-are": 0.2}
"""The default fitness threshold per method at the paper's 1200 s episodes
(docs/method/downstream.md); :func:`default_threshold` scales it to shorter ones."""
#: The episode length (s) at which :data:`DEFAULT_THRESHOLDS` hold.
THRESHOLD_DURATION = 1200.0


def default_threshold(method: str, duration: float) -> float:
    """The default selection threshold of a run: its method's (:data:`DEFAULT_THRESHOLDS`)
    scaled by its episode length below the paper's 1200 s, since a shorter episode
    explores less of the arena.

    Args:
        method: the run's method.
        duration: its episode length, s.

    Returns:
        the threshold, in [0, 1].

    Raises:
        KeyError: an unknown method.
    """
    return DEFAULT_THRESHOLDS[method] * min(1.0, float(duration) / THRESHOLD_DURATION)
#: Neighbours averaged in the sparsity score (the paper's 15).
DEFAULT_K = 15
#: The file :func:`write_selection` writes into the run directory.
SELECTION_FILENAME = "selection.json"
#: The statuses whose designs were simulated (the reference set of the sparsity).
EVALUATED_STATUSES = ("ok", "unstable")
#: The pick names, in the order of the front.
PICK_NAMES = ("fittest", "middle", "sparsest")

# entries of one (block x n) distance array: bounds the memory (16 MB) and stays in cache
_BLOCK_ENTRIES = 1 << 21
# squared norms below this keep every integer squared distance exact in float32 (2^24)
_EXACT32 = 1 << 22


def descriptor_matrix(descriptors: Sequence[Sequence[Sequence[float]]]) -> scipy.sparse.csr_array:
    """The sparse descriptors as the rows of a CSR matrix (n x 1331, float64).

    Args:
        descriptors: one descriptor per design: [flat voxel index, value] pairs, each index
            in [0, 1331) at most once per descriptor (as :attr:`are_design.Design.descriptor`).

    Returns:
        the matrix whose row i is descriptor i in its dense form.

    Raises:
        ValueError: a pair that is not two numbers, an index out of range or not an
            integer, a value that is not finite, an index listed twice in a descriptor.
    """
    try:
        lengths = np.array([len(d) for d in descriptors], dtype=np.int64)
        pairs = [pair for d in descriptors for pair in d]
        table = np.asarray(pairs, dtype=np.float64).reshape(len(pairs), 2)
    except (TypeError, ValueError):
        raise ValueError("each descriptor must be a list of [flat voxel index, value] "
                         "pairs of numbers") from None
    rows = np.repeat(np.arange(len(lengths)), lengths)
    index, values = table[:, 0], table[:, 1]
    bad = ~((index >= 0) & (index < DESCRIPTOR_SIZE) & (index == np.floor(index))
            & np.isfinite(values))
    if bad.any():
        first = int(np.argmax(bad))
        raise ValueError(f"descriptor {rows[first]}: pair {pairs[first]} needs an integer "
                         f"voxel index in [0, {DESCRIPTOR_SIZE}) and a finite value")
    columns = index.astype(np.int64)
    keys = np.sort(rows * DESCRIPTOR_SIZE + columns)
    twice = keys[1:][keys[1:] == keys[:-1]]
    if twice.size:
        row, column = divmod(int(twice[0]), DESCRIPTOR_SIZE)
        raise ValueError(f"descriptor {row}: voxel index {column} is listed twice; "
                         "pass each voxel at most once")
    import scipy.sparse  # here: importing the module loads no scipy (are select --help)

    return scipy.sparse.csr_array((values, (rows, columns)),
                                  shape=(len(lengths), DESCRIPTOR_SIZE))


def sparsity(descriptors: Sequence[Sequence[Sequence[float]]], *, k: int = DEFAULT_K,
             rows: Sequence[int] | None = None) -> np.ndarray:
    """The sparsity score: mean Euclidean distance to the k nearest other descriptors.

    Each descriptor is treated as its dense 1331-vector; the neighbours are sought among
    ALL the given descriptors, the design itself excluded (an identical descriptor of
    another design is a neighbour at distance 0). With fewer than ``k + 1`` descriptors
    the mean is over all the others; a lone descriptor scores 0.

    Args:
        descriptors: one sparse descriptor per design ([flat voxel index, value] pairs,
            see :func:`descriptor_matrix`).
        k: how many nearest neighbours to average (at least 1).
        rows: the positions of the designs to score (default: every one); the others
            still count as neighbours.

    Returns:
        float64 array of the scores, one per entry of ``rows`` (or per descriptor).

    Raises:
        ValueError: ``k`` below 1, a row out of range, or a malformed descriptor.
    """
    _check_k(k)
    return _sparsity(descriptor_matrix(descriptors), k, rows)


def _check_k(k: int) -> None:
    if isinstance(k, bool) or not isinstance(k, int | np.integer) or k < 1:
        raise ValueError(f"k must be an integer of at least 1, got {k!r}")


def _sparsity(matrix: scipy.sparse.csr_array, k: int, rows: ArrayLike | None) -> np.ndarray:
    n = matrix.shape[0]
    wanted = np.arange(n) if rows is None else np.asarray(rows, dtype=np.int64).reshape(-1)
    if wanted.size and (wanted.min() < 0 or wanted.max() >= n):
        raise ValueError(f"rows must be positions in [0, {n}), got {wanted.min()}..{wanted.max()}")
    out = np.zeros(wanted.size)
    neighbours = min(k, n - 1)
    if neighbours == 0 or wanted.size == 0:
        return out
    norms = np.asarray(matrix.multiply(matrix).sum(axis=1)).reshape(-1)
    if np.array_equal(matrix.data, np.round(matrix.data)) and norms.max(initial=0) < _EXACT32:
        # integer codes: float32 holds every dot product and squared distance exactly,
        # and moves half the memory
        matrix, norms = matrix.astype(np.float32), norms.astype(np.float32)
    transposed = matrix.T.tocsr()
    block = max(1, _BLOCK_ENTRIES // n)
    for start in range(0, wanted.size, block):
        chosen = wanted[start:start + block]
        squared = (matrix[chosen] @ transposed).toarray()  # the dot products, then in place:
        squared *= -2
        squared += norms[None, :]
        squared += norms[chosen, None]
        np.maximum(squared, 0, out=squared)  # rounding, for non-integer values
        squared[np.arange(chosen.size), chosen] = np.inf  # never its own neighbour
        nearest = np.partition(squared, neighbours - 1, axis=1)[:, :neighbours]
        # sorted, so that the sum's rounding does not depend on where the row sat
        nearest = np.sort(nearest.astype(np.float64), axis=1)
        out[start:start + chosen.size] = np.sqrt(nearest).mean(axis=1)
    return out


def _scores(values: Sequence[float] | np.ndarray, name: str) -> np.ndarray:
    array = np.asarray(values, dtype=np.float64)
    if array.ndim != 1 or not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be a 1-D sequence of finite numbers")
    return array


def pareto_front(fitness: Sequence[float] | np.ndarray,
                 sparsity: Sequence[float] | np.ndarray) -> np.ndarray:
    """The non-dominated points of (fitness, sparsity), both maximised.

    A point is dominated when another is at least as good in both and better in one.
    Points with identical (fitness, sparsity) do not dominate each other: all of them are
    on the front, in increasing position.

    Args:
        fitness: one value per design.
        sparsity: one value per design, same length.

    Returns:
        int64 array of the positions of the front's members, ordered from the fittest end
        (highest fitness; of those, the sparsest) to the sparsest end: fitness falls and
        sparsity rises along it; ties between identical points by position.

    Raises:
        ValueError: lengths differ, or a value is not finite.
    """
    f, s = _scores(fitness, "fitness"), _scores(sparsity, "sparsity")
    if f.shape != s.shape:
        raise ValueError(f"fitness and sparsity must have one value per design, got "
                         f"{f.size} and {s.size}")
    if f.size == 0:
        return np.zeros(0, dtype=np.int64)
    order = np.lexsort((np.arange(f.size), -s, -f))
    fs, ss = f[order], s[order]
    best_before = np.concatenate(([-np.inf], np.maximum.accumulate(ss)[:-1]))
    beats_all_before = ss > best_before
    # identical points are adjacent in this order; each follows the first of its run
    same_as_previous = np.concatenate(([False], (fs[1:] == fs[:-1]) & (ss[1:] == ss[:-1])))
    run_start = np.maximum.accumulate(np.where(same_as_previous, 0, np.arange(f.size)))
    return order[beats_all_before[run_start]].astype(np.int64)


def picks(front: Sequence[int] | np.ndarray, fitness: Sequence[float] | np.ndarray,
          sparsity: Sequence[float] | np.ndarray) -> dict[str, int]:
    """The three designs to take from a Pareto front: both ends and the middle.

    ``fittest`` is the front's first member and ``sparsest`` its last (the front as
    :func:`pareto_front` orders it). ``middle`` is the member closest to the midpoint of
    the front's arc length: the front is drawn as a polyline through its members in
    order, in coordinates where fitness and sparsity are each scaled by their range over
    the front (a range of 0 is left unscaled), and the member whose distance along that
    line is nearest to half the total is chosen; a tie goes to the fitter member (the
    earlier one). So a front of one design picks it three times, a front of two picks
    the fittest as the middle, and a front of identical points picks its first member.

    Args:
        front: positions of the front's members, fittest end first.
        fitness: the fitness of every design, indexed by those positions.
        sparsity: the sparsity of every design, indexed the same way.

    Returns:
        ``{"fittest": i, "middle": j, "sparsest": k}``, positions (they may repeat).

    Raises:
        ValueError: an empty front, positions out of range, or values not finite.
    """
    members = np.asarray(front, dtype=np.int64).reshape(-1)
    f, s = _scores(fitness, "fitness"), _scores(sparsity, "sparsity")
    if members.size == 0:
        raise ValueError("the front is empty; pass at least one member")
    if members.min() < 0 or members.max() >= min(f.size, s.size):
        raise ValueError("front positions must index into fitness and sparsity")
    points = np.column_stack((f[members], s[members]))
    spread = np.ptp(points, axis=0)
    points = points / np.where(spread > 0, spread, 1.0)
    along = np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))))
    middle = int(np.argmin(np.abs(along - along[-1] / 2.0)))  # first of equals: the fitter
    return {"fittest": int(members[0]), "middle": int(members[middle]),
            "sparsest": int(members[-1])}


@dataclass(frozen=True)
class Selection:
    """The designs of a run chosen for downstream training.

    Attributes:
        threshold: the fitness a design had to exceed.
        method: the run's method (``mehk``, ``mefc`` or ``mefc-are``).
        k: the neighbours averaged in the sparsity.
        ids: evaluation ids of the designs above the threshold, in increasing id.
        fitness: their fitness, in the order of ``ids``.
        sparsity: their sparsity (among all evaluated designs of the run), same order.
        front: evaluation ids of the Pareto front of (fitness, sparsity), fittest end first.
        picks: pick name (``fittest``, ``middle``, ``sparsest``) -> evaluation id; ids
            repeat when the front has fewer than three members.
    """

    threshold: float
    method: str
    k: int
    ids: tuple[int, ...]
    fitness: tuple[float, ...]
    sparsity: tuple[float, ...]
    front: tuple[int, ...]
    picks: dict[str, int]

    def to_dict(self) -> dict[str, Any]:
        """The selection as the document of ``selection.json``.

        Returns:
            ``{"threshold", "method", "k", "front", "picks", "designs": [{"id",
            "fitness", "sparsity"}, ...]}``, designs in increasing id.
        """
        return {
            "threshold": self.threshold, "method": self.method, "k": self.k,
            "front": list(self.front), "picks": dict(self.picks),
            "designs": [{"id": i, "fitness": f, "sparsity": s}
                        for i, f, s in zip(self.ids, self.fitness, self.sparsity, strict=True)],
        }

    def to_text(self) -> str:
        """The selection as ``are select`` prints it: the threshold, the front (fittest end
        first) with each member's fitness and sparsity, then the picks.

        Returns:
            lines of text, each ending in a newline.
        """
        by_id = dict(zip(self.ids, zip(self.fitness, self.sparsity, strict=True),
                         strict=True))
        lines = [f"threshold: fitness above {self.threshold:g} ({self.method}); "
                 f"{len(self.ids)} design(s) passed; sparsity over k = {self.k} neighbours "
                 "among all evaluated designs", f"front ({len(self.front)}, fittest end first):",
                 f"  {'id':>6} {'fitness':>8} {'sparsity':>8}"]
        lines += [f"  {i:>6} {by_id[i][0]:>8.4f} {by_id[i][1]:>8.4f}" for i in self.front]
        lines.append("picks:")
        lines += [f"  {name:<8} evaluation {i}: fitness {by_id[i][0]:.4f}, "
                  f"sparsity {by_id[i][1]:.4f}" for name, i in self.picks.items()]
        return "".join(line + "\n" for line in lines)


def _check_threshold(threshold: float) -> float:
    if isinstance(threshold, bool) or not isinstance(threshold, int | float | np.floating) \
            or not 0.0 <= float(threshold) <= 1.0:
        raise ValueError(f"threshold must be a number in [0, 1], got {threshold!r}")
    return float(threshold)


def select_run(run_dir: str | Path, *, threshold: float | None = None,
               k: int = DEFAULT_K) -> Selection:
    """Select the fit and diverse designs of a run (docs/method/downstream.md, Selection).

    Reads ``RUN_DIR/run.db`` read-only, so it works while the run goes on (on the
    evaluations committed so far). The sparsity's reference set is every simulated
    design of the run: each evaluation with status ``ok`` or ``unstable`` and a
    descriptor, counted or not (non-viable and failed evaluations were never simulated).
    The candidates are the ``ok`` ones among them whose fitness is strictly above the
    threshold (an unstable episode's score is not trusted, as in ``are best``); the front
    and the picks are taken among those. With one or two candidates on the front the
    picks repeat (see :func:`picks`).

    Args:
        run_dir: the run directory.
        threshold: the fitness to exceed, in [0, 1]; default by the run's method and
            episode length (:func:`default_threshold`: 0.4 for mehk, 0.2 for mefc and
            mefc-are at 1200 s, in proportion below).
        k: the neighbours averaged in the sparsity (at least 1).

    Returns:
        the :class:`Selection`.

    Raises:
        DatabaseError: no run database in ``run_dir``, or one that cannot be read (also a
            malformed descriptor in it).
        ValueError: a threshold outside [0, 1], ``k`` below 1, or no design above the
            threshold (the message says how many were evaluated and the best fitness).
    """
    if threshold is not None:
        threshold = _check_threshold(threshold)
    _check_k(k)
    path = Path(run_dir) / FILENAME
    with RunDatabase.open(path, readonly=True) as database:
        try:
            stored = database.run_info().config
            method = str(stored.get("method"))
            found = database.descriptors(EVALUATED_STATUSES)
        except sqlite3.DatabaseError as exc:
            raise DatabaseError(f"{path}: corrupt run database ({exc})") from None
    if threshold is None:
        if method not in DEFAULT_THRESHOLDS:
            raise DatabaseError(f"{path}: unknown method {method!r} in the run's configuration")
        threshold = default_threshold(method, stored.get("duration", THRESHOLD_DURATION))
    try:
        matrix = descriptor_matrix([descriptor for *_, descriptor in found])
    except ValueError as exc:
        raise DatabaseError(f"{path}: malformed descriptor in the evaluation table ({exc})") \
            from None
    fitness = np.array([math.nan if f is None else f for _, f, _, _ in found])
    is_ok = np.array([status == "ok" for _, _, status, _ in found], dtype=bool)
    chosen = np.flatnonzero(is_ok & (fitness > threshold))
    if chosen.size == 0:
        ok = fitness[is_ok]
        best = f"; the best fitness is {np.nanmax(ok):.4f}" if np.isfinite(ok).any() else ""
        raise ValueError(f"{run_dir}: no design has a fitness above {threshold:g} "
                         f"({ok.size} evaluated with status ok{best}); pass a lower threshold")
    scores = _sparsity(matrix, int(k), chosen)
    kept = fitness[chosen]
    front = pareto_front(kept, scores)
    chosen_picks = picks(front, kept, scores)
    ids = [int(found[i][0]) for i in chosen]
    return Selection(threshold=threshold, method=method, k=int(k), ids=tuple(ids),
                     fitness=tuple(float(v) for v in kept),
                     sparsity=tuple(float(v) for v in scores),
                     front=tuple(ids[i] for i in front),
                     picks={name: ids[i] for name, i in chosen_picks.items()})


def check_picks(picks: Any) -> dict[str, int]:
    """The picks of a selection document, checked: each name one of :data:`PICK_NAMES`
    (they name files, e.g. the training's ``trained/fittest.design.json``), each id a
    whole number.

    Args:
        picks: the document's ``picks`` value.

    Returns:
        pick name -> evaluation id.

    Raises:
        ValueError: not an object, an empty one, another name, or an id that is not a
            whole number.
    """
    if not isinstance(picks, dict) or not picks:
        raise ValueError(f"picks must map {', '.join(PICK_NAMES)} to evaluation ids")
    for name, i in picks.items():
        if name not in PICK_NAMES:
            raise ValueError(f"unknown pick name {str(name)[:80]!r}; expected "
                             f"{', '.join(PICK_NAMES)}")
        if isinstance(i, bool) or not isinstance(i, int):
            raise ValueError(f"pick {name}: evaluation id {str(i)[:80]!r} is not a whole "
                             "number")
    return dict(picks)


def read_picks(run_dir: str | Path) -> tuple[dict[str, int], str]:
    """The picks and the method of ``RUN_DIR/selection.json``.

    Returns:
        (pick name -> evaluation id, the run's method).

    Raises:
        ValueError: the file cannot be read or is not a selection document (the message
            names the file), or a pick that :func:`check_picks` refuses.
    """
    path = Path(run_dir) / SELECTION_FILENAME
    try:
        doc = load_json(bounded_text(path))
        picks, method = check_picks(doc["picks"]), doc["method"]
        if not isinstance(method, str):
            raise ValueError(f"method {str(method)[:80]!r} is not a name")
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise ValueError(f"{path}: cannot read ({exc})") from None
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"{path}: not a selection document ({type(exc).__name__}: "
                         f"{exc})") from None
    return picks, method


def write_selection(run_dir: str | Path, selection: Selection) -> Path:
    """Write ``RUN_DIR/selection.json`` atomically (replacing an older one).

    Args:
        run_dir: the run directory.
        selection: what :func:`select_run` returned.

    Returns:
        the path written.
    """
    text = json.dumps(selection.to_dict(), indent=1, allow_nan=False) + "\n"
    return write_text_atomic(Path(run_dir) / SELECTION_FILENAME, text)
