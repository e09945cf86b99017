"""Run records: what the report needs of a run, in one small JSON file, and the reading of
runs and campaigns from run directories and records alike.

A run's ``run.db`` is too large (and too live) to keep in git; its record is what to keep
instead. :func:`write_run_record` (``are runs RUN --record OUT.json``) writes the record of
a run read by :func:`~are_evo.report.data.load_run`; :func:`load_run_record` reads it back
into the same :class:`~are_evo.report.data.RunData`, so that :func:`load_runs` (``are
report``) draws the same figures from records as from run directories, and records from
several sessions make one campaign's report.

A record (:data:`RECORD_FORMAT`, version :data:`RECORD_VERSION`) is one JSON object:

* ``format``, ``version``;
* ``name``, ``config`` (the stored configuration), ``versions`` (package -> version, as
  the run database stores them, with the toolkit's git commit in a checkout), ``started``,
  ``status``, ``evaluated``, ``last_recorded``: the run's row and counts;
* ``evaluations``: the counted evaluations with a score
  (:class:`~are_evo.evolution.Evaluations`), one array per field: ``ids``, ``fitness``,
  ``ok``, ``wall_time_s``, ``voxel_count``, ``extents`` (``[x, y, z]`` per evaluation)
  and ``organs`` (organ count column -> counts); ``null`` where the database has none
  (NaN in the arrays);
* ``genomes``: ``[{"id", "genome"}, ...]``, the genome documents of the
  :data:`~are_evo.report.data.TOP_GENOMES` fittest designs and of the selection's picks
  (version 1: of the best design and the picks);
* ``selection``: the selection the report shows (``selection.json``'s, or the one
  computed from the run database, see :func:`are_evo.downstream.select_run`) as
  ``selection.json``'s document (``threshold``, ``front``, ``picks``, ``designs``) with its
  ``source``; ``null`` without one;
* ``rescores`` (version 2): the run's re-evaluations on fresh seeds
  (:func:`are_evo.evolution.rescore`), ``[{"evaluation_id", "controller", "seed_index",
  "seed", "fitness", "status", "wall_time_s"}, ...]``;
* ``jobs`` (version 3): the training jobs of the run's ``train.db`` (``[]`` without one),
  ``[{"id", "robot", "evaluation_id", "method", "task", "status", "best_score",
  "evaluations", "wall_time_s", "curve"}, ...]`` (:class:`~are_evo.report.data.JobData`;
  ``curve`` as ``[[evaluations, best], ...]``, best ``null`` where unknown).

A record holds no controllers (the trained parameters stay in ``train.db``), no
evaluations that did not count and no episode summaries. Numbers are written as Python
writes them (:func:`repr`), so a record reads back exactly what the databases held.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from are_design import Genome
from are_design.errors import FormatError
from are_design.jsonio import bounded_text, load_json
from are_evo.evolution._database import FILENAME, ORGAN_COLUMNS, Evaluations, RescoreRow
from are_evo.report.data import (
    JobData,
    ReportError,
    RunData,
    load_run,
    missing_pick,
    run_method,
    selection_from_document,
)
from exports.files import write_text_atomic

RECORD_FORMAT = "are-run-record"
"""The ``format`` of a run record."""
RECORD_VERSION = 3
"""The ``version`` of the run records this toolkit writes (it reads 1 to 3)."""
RECORD_SUFFIX = ".run.json"
"""How the name of a run record ends where a campaign directory is searched for them (a
record named as an argument needs only ``.json``)."""

_KEYS = ("name", "config", "versions", "started", "status", "evaluated", "last_recorded",
         "evaluations", "genomes", "selection")
_RESCORE_KEYS = tuple(field.name for field in dataclasses.fields(RescoreRow))
_JOB_KEYS = tuple(field.name for field in dataclasses.fields(JobData))
_EVALUATION_KEYS = tuple(field.name for field in dataclasses.fields(Evaluations))
_ORGAN_KEYS = tuple(ORGAN_COLUMNS.values())


# -- writing ----------------------------------------------------------------------------


def run_record(run: RunData) -> dict[str, Any]:
    """A run's record, as a JSON-ready document (see the module's description).

    Args:
        run: the run (:func:`~are_evo.report.data.load_run`, its training jobs read).

    Returns:
        the document: plain lists, numbers, ``None`` for NaN.
    """
    ev = run.evaluations
    selection = run.selection
    return {
        "format": RECORD_FORMAT, "version": RECORD_VERSION, "name": run.name,
        "config": run.config, "versions": run.versions, "started": run.started,
        "status": run.status, "evaluated": run.evaluated, "last_recorded": run.last_recorded,
        "evaluations": {
            "ids": ev.ids.astype(np.int64).tolist(), "fitness": _nullable(ev.fitness),
            "ok": ev.ok.astype(bool).tolist(), "wall_time_s": _nullable(ev.wall_time_s),
            "voxel_count": _nullable(ev.voxel_count, whole=True),
            "extents": [_nullable(row) for row in ev.extents],
            "organs": {key: _nullable(counts, whole=True) for key, counts in ev.organs.items()},
        },
        "genomes": [{"id": int(i), "genome": genome.to_dict()}
                    for i, genome in sorted(run.genomes.items())],
        "selection": None if selection is None else {
            "threshold": selection.threshold, "front": list(selection.front),
            "picks": dict(selection.picks),
            "designs": [{"id": i, "fitness": f, "sparsity": s} for i, f, s in zip(
                selection.ids.tolist(), selection.fitness.tolist(),
                selection.sparsity.tolist(), strict=True)],
            "source": selection.source,
        },
        "rescores": [dataclasses.asdict(row) for row in run.rescores],
        "jobs": [{**{key: getattr(job, key) for key in _JOB_KEYS if key != "curve"},
                  "curve": [[int(n), None if b != b else b] for n, b in job.curve.tolist()]}
                 for job in run.jobs],
    }


def record_text(record: Mapping[str, Any]) -> str:
    """A record document as the text of its file: one line per top-level entry, and per
    entry of ``evaluations`` and ``selection`` and per genome, each value compact.

    Args:
        record: the document (:func:`run_record`).

    Returns:
        the JSON text, ending with a newline.

    Raises:
        ValueError: a NaN or infinite number in the document.
    """
    return _layout(record, 0) + "\n"


def write_run_record(run: RunData, path: str | Path) -> Path:
    """Write a run's record to a file, atomically (a reader never sees half a file).

    Args:
        run: the run (:func:`~are_evo.report.data.load_run`).
        path: the file (its folder is created); name it ``*.run.json`` to have a campaign
            directory's search find it.

    Returns:
        ``path`` as a Path.
    """
    return write_text_atomic(path, record_text(run_record(run)))


def _nullable(values: np.ndarray, *, whole: bool = False) -> list[float | int | None]:
    """An array's values with None for NaN (``whole``: whole numbers written as such)."""
    return [None if v != v else int(v) if whole and float(v).is_integer() else v
            for v in values.tolist()]


def _layout(value: Any, depth: int) -> str:
    compact = json.dumps(value, separators=(",", ":"), allow_nan=False)
    nested = isinstance(value, dict) or (isinstance(value, list) and bool(value)
                                         and isinstance(value[0], dict))
    if depth > 1 or not nested or len(compact) < 80:
        return compact
    pad = " " * (depth + 1)
    items = ([f"{pad}{json.dumps(k)}: {_layout(v, depth + 1)}" for k, v in value.items()]
             if isinstance(value, dict) else [pad + _layout(v, 2) for v in value])
    opening, closing = "{}" if isinstance(value, dict) else "[]"
    return opening + "\n" + ",\n".join(items) + "\n" + " " * depth + closing


# -- reading ----------------------------------------------------------------------------


def load_run_record(path: str | Path, *, name: str | None = None) -> RunData:
    """Read a run record file.

    Args:
        path: the record (:func:`write_run_record`).
        name: the run's label (default: the name the record holds).

    Returns:
        the run's data, as :func:`~are_evo.report.data.load_run` read it from the run
        directory (without training jobs for a record before version 3); its
        ``directory`` is the record file.

    Raises:
        ReportError: ``FILE: problem``, one line: a file that cannot be read, not JSON,
            not a run record of this version, or one whose content does not hold together.
    """
    path = Path(path)
    try:
        text = bounded_text(path)
    except (OSError, UnicodeDecodeError, FormatError) as exc:
        raise ReportError(f"{path}: cannot read ({exc})") from None
    try:
        doc = load_json(text)
    except FormatError as exc:
        raise ReportError(f"{path}: not a run record ({exc})") from None
    return run_from_record(doc, path=path, name=name)


def run_from_record(doc: Any, *, path: str | Path, name: str | None = None) -> RunData:
    """A run's data from a parsed run record, checked (see :func:`load_run_record`).

    Args:
        doc: the parsed document.
        path: the record's file, named by every message (and the run's ``directory``).
        name: the run's label (default: the name the record holds).

    Returns:
        the run's data.

    Raises:
        ReportError: ``FILE: problem``: another format or version, a missing key, a value
            of the wrong type, arrays of unequal lengths, a genome that cannot be read,
            a pick or a best design without its genome.
    """
    path = Path(path)

    def refuse(problem: str) -> ReportError:
        return ReportError(f"{path}: {problem}")

    if not isinstance(doc, dict):
        raise refuse(f"not a run record (a JSON {type(doc).__name__}, expected an object)")
    if doc.get("format") != RECORD_FORMAT:
        raise refuse(f"format is {_shown(doc.get('format'))}, expected {RECORD_FORMAT!r} "
                     "(a run record, written by 'are runs RUN --record')")
    version = doc.get("version")
    if isinstance(version, bool) or not isinstance(version, int) \
            or not 1 <= version <= RECORD_VERSION:
        raise refuse(f"unsupported run record version {_shown(version)}; this "
                     f"toolkit reads versions 1 to {RECORD_VERSION}")
    keys = (*_KEYS, *("rescores", "jobs")[:version - 1])
    missing = [key for key in keys if key not in doc]
    if missing:
        raise refuse(f"not a complete run record: missing {', '.join(missing)}")
    try:
        fields = _fields(doc)
        evaluations = _evaluations(doc["evaluations"])
        genomes = _genomes(doc["genomes"])
        rescores = _rescores(doc.get("rescores", []))
        jobs = _jobs(doc.get("jobs", []))
    except ValueError as exc:
        raise refuse(str(exc)) from None
    selection = doc["selection"]
    if selection is not None:
        try:
            selection = selection_from_document(selection, source=_text(selection, "source"))
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise refuse(f"selection: not a selection document (expected threshold, front, "
                         f"picks, designs, source; {type(exc).__name__}: {exc})") from None
    if name:
        fields["name"] = name
    run = RunData(directory=path, method=run_method(fields["config"]), evaluations=evaluations,
                  genomes=genomes, selection=selection, jobs=jobs, rescores=rescores, **fields)
    if run.best_id is not None and run.best_id not in genomes:
        raise refuse(f"genomes: no genome of evaluation {run.best_id}, the best design")
    missing_genome = missing_pick(run)
    if missing_genome is not None:
        pick, i, has_genome = missing_genome
        raise refuse(f"selection: pick {pick} is evaluation {i}, which is not "
                     + ("among its designs" if has_genome else "among the record's genomes"))
    return run


def _shown(value: Any) -> str:
    """A value of a record as a message shows it: its repr, cut to 80 characters."""
    return repr(value)[:80]


def _text(doc: Mapping[str, Any], key: str) -> str:
    value = doc[key]
    if not isinstance(value, str) or not value:
        raise ValueError(f"{key}: expected a text, got {_shown(value)}")
    return value


def _number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _fields(doc: Mapping[str, Any]) -> dict[str, Any]:
    """The run's own entries of a record, checked."""
    config, versions = doc["config"], doc["versions"]
    if not isinstance(config, dict):
        raise ValueError("config: expected an object (the stored configuration)")
    for key in ("budget", "population"):  # what the report computes with
        value = config.get(key, 1)
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ValueError(f"config.{key}: expected a whole number of at least 1, got "
                             f"{_shown(value)}")
    if not isinstance(versions, dict) or not all(isinstance(v, str) for v in versions.values()):
        raise ValueError("versions: expected an object of package -> version texts")
    evaluated, started, last = doc["evaluated"], doc["started"], doc["last_recorded"]
    if not _number(started):
        raise ValueError(f"started: expected a number (Unix time), got {_shown(started)}")
    if not (last is None or _number(last)):
        raise ValueError(f"last_recorded: expected a number or null, got {_shown(last)}")
    if isinstance(evaluated, bool) or not isinstance(evaluated, int) or evaluated < 0:
        raise ValueError(f"evaluated: expected a count, got {_shown(evaluated)}")
    return {"name": _text(doc, "name"), "config": config, "versions": versions,
            "started": float(started), "status": _text(doc, "status"), "evaluated": evaluated,
            "last_recorded": None if last is None else float(last)}


def _column(values: Any, where: str, *, kind: str = "number") -> np.ndarray:
    """A list of a record as an array: ``number`` (float, null -> NaN), ``id`` (int64),
    ``bool``."""
    allowed = {"number": lambda v: v is None or _number(v),
               "id": lambda v: isinstance(v, int) and not isinstance(v, bool),
               "bool": lambda v: isinstance(v, bool)}[kind]
    if not isinstance(values, list):
        raise ValueError(f"{where}: expected an array")
    wrong = next((k for k, v in enumerate(values) if not allowed(v)), None)
    if wrong is not None:
        expected = {"number": "a number or null", "id": "a whole number",
                    "bool": "true or false"}[kind]
        raise ValueError(f"{where}[{wrong}]: expected {expected}, got "
                         f"{_shown(values[wrong])}")
    if kind == "id":
        try:
            return np.array(values, dtype=np.int64)
        except OverflowError:
            raise ValueError(f"{where}: an id beyond 64 bits") from None
    if kind == "bool":
        return np.array(values, dtype=bool)
    return np.array([np.nan if v is None else v for v in values], dtype=float)


def _evaluations(doc: Any) -> Evaluations:
    """The record's ``evaluations``, checked: every field, arrays of one length."""
    if not isinstance(doc, dict):
        raise ValueError("evaluations: expected an object of arrays")
    missing = [key for key in _EVALUATION_KEYS if key not in doc]
    if missing:
        raise ValueError(f"evaluations: missing {', '.join(missing)}")
    organs = doc["organs"]
    if not isinstance(organs, dict) or sorted(organs) != sorted(_ORGAN_KEYS):
        raise ValueError(f"evaluations.organs: expected an object of {', '.join(_ORGAN_KEYS)}")
    extents = doc["extents"]
    if not isinstance(extents, list) or not all(isinstance(e, list) and len(e) == 3
                                                for e in extents):
        raise ValueError("evaluations.extents: expected an array of [x, y, z]")
    columns = {"ids": _column(doc["ids"], "evaluations.ids", kind="id"),
               "fitness": _column(doc["fitness"], "evaluations.fitness"),
               "ok": _column(doc["ok"], "evaluations.ok", kind="bool"),
               "wall_time_s": _column(doc["wall_time_s"], "evaluations.wall_time_s"),
               "voxel_count": _column(doc["voxel_count"], "evaluations.voxel_count"),
               "extents": _column([v for e in extents for v in e], "evaluations.extents"
                                  ).reshape(-1, 3),
               **{f"organs.{key}": _column(organs[key], f"evaluations.organs.{key}")
                  for key in _ORGAN_KEYS}}
    lengths = {key: len(values) for key, values in columns.items()}
    if len(set(lengths.values())) > 1:
        raise ValueError("evaluations: arrays of unequal lengths (" + ", ".join(
            f"{key} {n}" for key, n in lengths.items()) + ")")
    ids = columns["ids"]
    if (np.diff(ids) <= 0).any():
        raise ValueError("evaluations.ids: not in increasing order (each id once)")
    if np.isnan(columns["fitness"]).any():
        raise ValueError("evaluations.fitness: null (a counted evaluation has a score)")
    return Evaluations(ids=ids, fitness=columns["fitness"], ok=columns["ok"],
                       wall_time_s=columns["wall_time_s"],
                       voxel_count=columns["voxel_count"], extents=columns["extents"],
                       organs={key: columns[f"organs.{key}"] for key in _ORGAN_KEYS})


def _genomes(doc: Any) -> dict[int, Genome]:
    """The record's ``genomes``, each read by :meth:`are_design.Genome.from_dict`."""
    if not isinstance(doc, list) or not all(isinstance(g, dict) and {"id", "genome"} <= set(g)
                                            for g in doc):
        raise ValueError('genomes: expected an array of {"id", "genome"}')
    genomes: dict[int, Genome] = {}
    for entry in doc:
        i = entry["id"]
        if isinstance(i, bool) or not isinstance(i, int) or i in genomes:
            raise ValueError(f"genomes: id {_shown(i)} is not a whole number, or twice")
        try:
            genomes[i] = Genome.from_dict(entry["genome"])
        except (FormatError, TypeError, RecursionError) as exc:
            raise ValueError(f"genomes: the genome of evaluation {i} cannot be read "
                             f"({exc})") from None
    return genomes


def _rescores(doc: Any) -> tuple[RescoreRow, ...]:
    """The record's ``rescores``, each checked for its keys and types."""
    types: dict[str, type | tuple[type, ...]] = {
        "evaluation_id": int, "controller": str, "seed_index": int, "seed": int,
        "fitness": (int, float), "status": str, "wall_time_s": (int, float)}
    if not isinstance(doc, list):
        raise ValueError("rescores: expected an array")
    rows = []
    for k, entry in enumerate(doc):
        if not (isinstance(entry, dict) and set(entry) == set(_RESCORE_KEYS) and all(
                isinstance(entry[key], kind) and not isinstance(entry[key], bool)
                for key, kind in types.items())):
            raise ValueError(f"rescores[{k}]: expected an object of "
                             f"{', '.join(_RESCORE_KEYS)} (numbers and texts)")
        rows.append(RescoreRow(**entry))
    return tuple(rows)


def _jobs(doc: Any) -> tuple[JobData, ...]:
    """The record's ``jobs``, each checked for its keys and types."""
    if not isinstance(doc, list):
        raise ValueError("jobs: expected an array")
    jobs = []
    for k, entry in enumerate(doc):
        where = f"jobs[{k}]"
        if not isinstance(entry, dict) or set(entry) != set(_JOB_KEYS):
            raise ValueError(f"{where}: expected an object of {', '.join(_JOB_KEYS)}")
        whole = [entry[key] for key in ("id", "evaluations")]
        if entry["evaluation_id"] is not None:
            whole.append(entry["evaluation_id"])
        texts = [entry[key] for key in ("robot", "method", "task", "status")]
        score = entry["best_score"]
        curve = entry["curve"]
        if not (all(isinstance(v, int) and not isinstance(v, bool) for v in whole)
                and all(isinstance(v, str) for v in texts) and _number(entry["wall_time_s"])
                and (score is None or _number(score)) and isinstance(curve, list)
                and all(isinstance(p, list) and len(p) == 2 for p in curve)):
            raise ValueError(f"{where}: expected whole numbers (id, evaluation_id, "
                             "evaluations), texts (robot, method, task, status), numbers "
                             "(best_score, wall_time_s) and a curve of [evaluations, best]")
        points = _column([v for p in curve for v in p], f"{where}.curve").reshape(-1, 2)
        jobs.append(JobData(**{**entry, "wall_time_s": float(entry["wall_time_s"]),
                               "best_score": None if score is None else float(score),
                               "curve": points}))
    return tuple(jobs)


# -- runs and campaigns -------------------------------------------------------------------


def find_runs(paths: Iterable[str | Path]) -> list[Path]:
    """The runs named by run directories, run records or campaign directories.

    Args:
        paths: run directories (holding ``run.db``), run records (``*.json`` files) or
            campaign directories (whose subdirectories holding ``run.db`` and whose
            ``*.run.json`` files are the runs).

    Returns:
        the run directories and record files, in argument order (a campaign's sorted by
        name), each once.

    Raises:
        ReportError: a path that does not exist, a file that is not ``.json``, or a
            directory with no run.db in it or in its subdirectories and no record.
    """
    found: list[Path] = []
    for given in paths:
        path = Path(given)
        if path.is_file() and path.suffix.lower() == ".json":
            runs = [path]
        elif not path.is_dir():
            problem = ("is a file, expected a run or campaign directory or a run record "
                       "(.json)") if path.exists() else "no such directory or run record"
            raise ReportError(f"{path}: {problem}")
        elif (path / FILENAME).is_file():
            runs = [path]
        else:
            runs = sorted(p for p in path.iterdir() if (p / FILENAME).is_file() or (
                p.name.endswith(RECORD_SUFFIX) and p.is_file()))
        if not runs:
            raise ReportError(f"{path}: no {FILENAME} here or in its subdirectories, and no "
                              f"run record (*{RECORD_SUFFIX})")
        found += [r for r in runs if r.resolve() not in {f.resolve() for f in found}]
    return found


def load_runs(paths: Iterable[str | Path]) -> list[RunData]:
    """Read every run named by ``paths`` (see :func:`find_runs`), from its run directory
    (:func:`~are_evo.report.data.load_run`) or its record (:func:`load_run_record`).

    A record of a run that is also read from its run directory, or from an earlier
    record, is left out (the same run: the same start and configuration), so that no run
    counts twice.

    Args:
        paths: run or campaign directories, run records.

    Returns:
        the runs, named by their directory or by the name their record holds (with the
        name of the folder holding the directory or record where two clash).

    Raises:
        ReportError: no run under a path, or a database or file that cannot be read.
    """
    found = find_runs(paths)
    read = [(p, load_run(p) if p.is_dir() else load_run_record(p)) for p in found]
    seen = {_identity(run) for p, run in read if p.is_dir()}
    kept: list[tuple[Path, RunData]] = []
    for path, run in read:
        if not path.is_dir():
            if _identity(run) in seen:
                continue
            seen.add(_identity(run))
        kept.append((path, run))
    names = [run.name for _, run in kept]
    return [dataclasses.replace(run, name=f"{path.resolve().parent.name}/{run.name}")
            if names.count(run.name) > 1 else run for path, run in kept]


def _identity(run: RunData) -> tuple[float, str]:
    """What tells one run from another: its start and configuration."""
    return run.started, json.dumps(run.config, sort_keys=True)

