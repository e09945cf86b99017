"""Experiment tracking: a run's or a training's progress in TensorBoard or MLflow,
offline (event files, a local store), through the ``on_record`` hook.

:class:`TensorBoardLogger` and :class:`MLflowLogger` are each an ``on_record`` for
:func:`are_evo.evolution.evolve` (called with a :class:`~are_evo.evolution.RunProgress`)
and for :func:`are_evo.downstream.train` (a :class:`~are_evo.downstream.TrainProgress`)::

    from are_evo.tracking import TensorBoardLogger

    with TensorBoardLogger("runs/demo/tensorboard") as logger:
        evolve("runs/demo", config, on_record=logger)

What they log, with the evaluation count as the step:

* a run (tags ``evolution/...``, step: evaluations told): ``best`` and ``median``
  (the population's fitness), ``fitness`` (the evaluation just recorded, when it has
  one), ``counted`` (against the budget), ``evaluated`` and ``evaluations_per_min`` (this
  session's pace); the configuration, the executor's workers and whether the session
  resumed as parameters (TensorBoard's hparams and a text, MLflow's params);
* a training (after each committed generation): per job ``training/best/ROBOT/TASK``
  (best score so far), ``training/generation_best/ROBOT/TASK`` and
  ``training/generation_mean/ROBOT/TASK`` (step: the job's evaluations), and
  ``training/evaluations``, ``training/jobs_done``, ``training/evaluations_per_min``
  (step: evaluations over all jobs); the configuration as parameters.

Neither package is a dependency of the toolkit: install them with
``pip install 'are-toolkit[tracking]'`` (``tensorboardX``, ``mlflow-skinny`` and the
SQLAlchemy store MLflow's local database needs). They are imported when a logger is
made, never by the rest of the toolkit. A logger never changes a run: it only reads
what ``on_record`` is given.

Each session (one call of ``evolve`` or ``train``) is one MLflow run, and one set of
hparams in TensorBoard's folder: a resumed run is a new MLflow run (tag ``are.resumed``),
its steps continuing the earlier ones; a logger given to
:func:`~are_evo.campaign.run_campaign` begins a session at each run and each training
(their steps overlap in TensorBoard's tags: one folder per run reads best). A session
that reaches the end of its budget ends its MLflow run ``FINISHED``; use the logger in a
``with`` block, or call :meth:`close`, to end an unfinished one (``KILLED`` after Ctrl-C,
``FAILED`` after another exception) and release the files.
"""

from __future__ import annotations

import importlib
import re
import time
from collections.abc import Mapping
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any, Self

if TYPE_CHECKING:  # the records' types; evolve and train import their modules anyway
    from are_evo.downstream import TrainProgress
    from are_evo.evolution import RunProgress

    Record = RunProgress | TrainProgress

INSTALL = "pip install 'are-toolkit[tracking]'"
"""The command that installs the trackers' packages."""

_KEY = re.compile(r"[^A-Za-z0-9_\-. /:]")


def _needs(owner: str, module: str) -> Any:
    """``module`` imported, or the one-line ImportError that says how to install it."""
    try:
        return importlib.import_module(module)
    except ImportError:
        raise ImportError(f"{owner} needs the package {module.split('.')[0]}: "
                          f"{INSTALL}") from None


def _key(text: str) -> str:
    """A metric name both trackers accept (MLflow's characters: others become ``_``)."""
    return _KEY.sub("_", text)


def _param(value: Any) -> bool | str | int | float:
    """A parameter value as both trackers store it (None and the rest as text)."""
    return value if isinstance(value, bool | int | float | str) else str(value)


class _Tracker:
    """What both loggers share: a record turned into parameters and scalars."""

    _owner = "tracker"

    def __init__(self) -> None:
        self._kind: str | None = None  # the open session's: evolution, training or None
        self._closed = False
        self._session_start: tuple[float, int] | None = None  # (monotonic time, step)

    # -- what the backends implement ------------------------------------------------------

    def _log_params(self, params: dict[str, bool | str | int | float], kind: str,
                    resumed: bool) -> None:
        """Begin a session with its parameters."""
        raise NotImplementedError

    def _log_scalars(self, scalars: list[tuple[str, float, int]]) -> None:
        raise NotImplementedError

    def _end(self, status: str) -> None:
        """End the open session."""
        raise NotImplementedError

    def _close(self) -> None:
        """Release what the logger holds (after the last session)."""

    # -- the record -----------------------------------------------------------------------

    def __call__(self, record: Record) -> None:
        """Log one record of ``evolve`` (:class:`~are_evo.evolution.RunProgress`) or
        ``train`` (:class:`~are_evo.downstream.TrainProgress`).

        Args:
            record: what ``on_record`` was called with.

        Raises:
            TypeError: a record of neither kind.
            RuntimeError: the logger was closed.
        """
        if self._closed:
            raise RuntimeError(f"{self._owner}: closed; make a new one")
        if hasattr(record, "counted") and hasattr(record, "config"):
            self._run_record(record)  # type: ignore[arg-type]
        elif hasattr(record, "jobs_done"):
            self._train_record(record)  # type: ignore[arg-type]
        else:
            raise TypeError(f"{self._owner}: expected a RunProgress or a TrainProgress, got "
                            f"{type(record).__name__}")

    def _rate(self, step: int) -> float | None:
        """Evaluations per minute in this session, from the first record's step on."""
        now = time.monotonic()
        if self._session_start is None:
            self._session_start = (now, step)
            return None
        started, first = self._session_start
        return (step - first) * 60.0 / (now - started) if now > started else None

    def _begin(self, kind: str, params: dict[str, bool | str | int | float],
               resumed: bool) -> None:
        """End the open session, if any, and begin one."""
        if self._kind is not None:
            self._end_session("FINISHED")
        self._log_params(params, kind, resumed)
        self._kind = kind
        self._session_start = None

    def _end_session(self, status: str) -> None:
        if self._kind is not None:
            self._kind = None
            self._end(status)

    def _run_record(self, record: RunProgress) -> None:
        step = record.evaluated
        if record.last is None or self._kind != "evolution":  # a session of evolve starts
            config = {k: _param(v) for k, v in record.config.to_dict().items()}
            self._begin("evolution", {**config, "workers": record.workers,
                                      "resumed": record.resumed}, record.resumed)
        rate = self._rate(step)
        if record.last is not None:
            scalars = {"counted": record.counted, "evaluated": record.evaluated,
                       "best": record.best, "median": record.median,
                       "fitness": record.last[1].get("fitness"),
                       "evaluations_per_min": rate}
            self._log_scalars([(f"evolution/{name}", float(value), step)
                               for name, value in scalars.items()
                               if isinstance(value, int | float)])
        if record.done:
            self._end_session("FINISHED")

    def _train_record(self, record: TrainProgress) -> None:
        step = record.evaluations
        if self._kind != "training":  # the first record of a session of train
            config = {} if record.config is None else record.config.to_dict()
            self._begin("training", {**{k: _param(v) for k, v in config.items()},
                                     "jobs": record.jobs}, False)
        rate = self._rate(step)
        if record.generation is not None:
            name, generation = record.generation
            job = _key(name)
            scalars = [(f"training/{tag}/{job}", float(value), generation.evaluations)
                       for tag, value in (("best", generation.best_so_far),
                                          ("generation_best", generation.best_score),
                                          ("generation_mean", generation.mean_score))]
            scalars += [(f"training/{tag}", float(value), step)
                        for tag, value in (("evaluations", record.evaluations),
                                           ("jobs_done", record.jobs_done),
                                           ("evaluations_per_min", rate))
                        if value is not None]
            self._log_scalars(scalars)
        if record.jobs_done >= record.jobs:
            self._end_session("FINISHED")

    # -- the end --------------------------------------------------------------------------

    def close(self, status: str = "FINISHED") -> None:
        """End the open session (its MLflow run, with ``status``) and the logging;
        idempotent.

        Args:
            status: how the open session ended: ``FINISHED``, ``KILLED`` or ``FAILED``.
        """
        if not self._closed:
            self._closed = True
            self._end_session(status)
            self._close()

    def __enter__(self) -> Self:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 traceback: TracebackType | None) -> None:
        self.close("FINISHED" if exc_type is None else
                   "KILLED" if issubclass(exc_type, KeyboardInterrupt) else "FAILED")


class TensorBoardLogger(_Tracker):
    """An ``on_record`` that writes TensorBoard event files (``tensorboardX``), offline.

    View them with ``tensorboard --logdir LOG_DIR`` (``pip install tensorboard``).

    Args:
        log_dir: the folder of the event files (created if needed); each session adds
            one file.
        flush: flush the file after every record, so that TensorBoard shows a running
            session at once (default); False leaves it to the writer (every 2 minutes) and
            to the end of each session.

    Raises:
        ImportError: ``tensorboardX`` is not installed (the message says how to).
    """

    _owner = "TensorBoardLogger"

    def __init__(self, log_dir: str | Path, *, flush: bool = True) -> None:
        tensorboardx = _needs(self._owner, "tensorboardX")
        super().__init__()
        self.log_dir = Path(log_dir)
        self._flush = flush
        self._writer: Any = tensorboardx.SummaryWriter(str(self.log_dir))
        self._hparams = _needs(self._owner, "tensorboardX.summary").hparams

    def _log_params(self, params: dict[str, bool | str | int | float], kind: str,
                    resumed: bool) -> None:
        metric = "evolution/best" if kind == "evolution" else "training/evaluations"
        for summary in self._hparams(params, {metric: 0.0}):  # the hparams plugin's view
            self._writer.file_writer.add_summary(summary)
        self._writer.add_text(f"{kind}/config", "  \n".join(
            f"{key}: {value}" for key, value in params.items()))
        self._writer.flush()

    def _log_scalars(self, scalars: list[tuple[str, float, int]]) -> None:
        for tag, value, step in scalars:
            self._writer.add_scalar(tag, value, step)
        if self._flush:
            self._writer.flush()

    def _end(self, status: str) -> None:
        self._writer.flush()

    def _close(self) -> None:
        self._writer.close()


class MLflowLogger(_Tracker):
    """An ``on_record`` that logs to MLflow (``mlflow-skinny``), offline in a local store.

    ``tracking_uri`` is any MLflow tracking URI; offline, a SQLite file
    (``sqlite:///runs/mlflow.db``: MLflow's local store, with the ``[tracking]`` extra's
    SQLAlchemy) or a folder (``file:./mlruns``; MLflow 3 wants
    ``MLFLOW_ALLOW_FILE_STORE=true`` in the environment for it). View it with
    ``mlflow ui --backend-store-uri URI`` (``pip install mlflow``).

    Args:
        tracking_uri: where MLflow stores the runs.
        experiment: the MLflow experiment (created if it does not exist).
        run_name: the MLflow run's name (default: MLflow's).
        tags: more tags for the MLflow run (``are.kind``, evolution or training, and
            ``are.resumed`` are set).

    Raises:
        ImportError: ``mlflow`` is not installed (the message says how to).
    """

    _owner = "MLflowLogger"

    def __init__(self, tracking_uri: str, experiment: str = "are", *,
                 run_name: str | None = None, tags: Mapping[str, str] | None = None) -> None:
        mlflow = _needs(self._owner, "mlflow")
        self._entities = _needs(self._owner, "mlflow.entities")
        super().__init__()
        self.tracking_uri = tracking_uri
        self.client: Any = mlflow.MlflowClient(tracking_uri=tracking_uri)
        found = self.client.get_experiment_by_name(experiment)
        self.experiment_id: str = (found.experiment_id if found is not None
                                   else self.client.create_experiment(experiment))
        self._run_name = run_name
        self._tags = dict(tags or {})
        self.run_id: str | None = None
        """The MLflow run's id, once the first record has made it."""

    def _log_params(self, params: dict[str, bool | str | int | float], kind: str,
                    resumed: bool) -> None:
        tags = {**self._tags, "are.kind": kind, "are.resumed": str(resumed).lower()}
        run = self.client.create_run(self.experiment_id, run_name=self._run_name, tags=tags)
        self.run_id = run.info.run_id
        self.client.log_batch(self.run_id, params=[
            self._entities.Param(key, str(value)) for key, value in params.items()])

    def _log_scalars(self, scalars: list[tuple[str, float, int]]) -> None:
        now = int(time.time() * 1000)
        self.client.log_batch(self.run_id, metrics=[
            self._entities.Metric(tag, value, now, step) for tag, value, step in scalars])

    def _end(self, status: str) -> None:
        if self.run_id is not None:
            self.client.set_terminated(self.run_id, status=status)
