"""One recorded evaluation again, exactly: :func:`recorded_episode` reads what replays it
from a run (its database) or from an exported bundle (its ``evaluation.json``, with
``genome.json``), and :func:`replay` evaluates it again as the run did: the recorded
score, bit for bit, on the same build of the toolkit.

An exported bundle replays without its run: ``evaluation.json`` holds the method, task,
duration, profile, physics step, episode seed and the run's controller parameters
(:func:`are_evo.evolution._run.provenance`). The genome is decoded as evolution decodes
it (the shipped catalogue, the default voxel size), whatever the bundle was exported with.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from are_design import Genome
from are_evo.evolution._ame import METHODS, RunConfig, is_custom_task
from are_evo.evolution._database import FILENAME, RunDatabase

__all__ = ["EVALUATION_FILE", "RecordedEpisode", "recorded_episode", "replay"]

EVALUATION_FILE = "evaluation.json"
"""The file of an exported bundle that says where its robot comes from."""
_FORMAT, _VERSION = "are-evaluation", 1


@dataclass(frozen=True)
class RecordedEpisode:
    """A recorded evaluation and everything that replays its episode.

    Attributes:
        source: the run directory or the bundle it was read from.
        evaluation_id: the evaluation's id in its run.
        fitness: the fitness the run recorded (None: a non-viable design).
        genome: the evaluated genome.
        config: the run's configuration: method, task, duration, profile and physics step
            (its budget and population are not the run's where read from a bundle).
        seed: the episode's seed.
        params: the run's controller parameters (``mefc-are``'s weight and bias; None for
            the other methods).
    """

    source: Path
    evaluation_id: int
    fitness: float | None
    genome: Genome
    config: RunConfig
    seed: int
    params: list[float] | None

    @property
    def controller(self) -> str:
        """The episode's controller, as :func:`are_sim.run_episode` names it."""
        return METHODS[self.config.method]

    @property
    def settings(self) -> dict[str, Any]:
        """The episode's settings by name: ``task``, ``controller``, ``duration``, ``seed``,
        ``profile`` and ``timestep``, as :func:`are_sim.run_episode` takes them (the
        physics step: :func:`are_sim.build_scene`'s)."""
        config = self.config
        return {"task": config.task, "controller": self.controller, "seed": self.seed,
                "duration": config.duration, "profile": config.profile,
                "timestep": config.timestep}

    def compared(self, score: float) -> str:
        """The line that says a replay's score against the recorded one (``the same``, or
        ``DIFFERENT``), both in full.

        Args:
            score: the replayed episode's score.
        """
        same = "the same" if score == self.fitness else "DIFFERENT"
        return (f"evaluation {self.evaluation_id} of {self.source}: recorded fitness "
                f"{self.fitness!r}, replayed {score!r} ({same})")


def recorded_episode(source: str | Path, evaluation_id: int | None = None, *,
                     trust_task: bool = False) -> RecordedEpisode:
    """What replays a recorded evaluation.

    Args:
        source: a run directory (with ``run.db``) or an exported bundle (with
            ``evaluation.json`` and ``genome.json``), or the bundle's ``evaluation.json``.
        evaluation_id: the evaluation to replay: required for a run; for a bundle, None
            or the one it holds.
        trust_task: allow a task that is code (``package.module:factory``), which the
            replay imports.

    Returns:
        the recorded episode.

    Raises:
        ValueError: a source that is neither, no such evaluation, a run without
            ``evaluation_id``, a malformed ``evaluation.json`` or ``genome.json``, a run of
            the former physics, or a task that is code without ``trust_task``.
        DatabaseError: the run database cannot be read.
    """
    source = Path(source)
    if source.name == EVALUATION_FILE and source.is_file():
        source = source.parent
    if (source / FILENAME).is_file():
        if evaluation_id is None:
            raise ValueError(f"{source}: a run directory: pass evaluation_id=N, the "
                             "evaluation to replay")
        episode = _from_run(source, evaluation_id)
    elif (source / EVALUATION_FILE).is_file():
        episode = _from_bundle(source, evaluation_id)
    else:
        raise ValueError(f"{source}: neither a run directory (with {FILENAME}) nor an exported "
                         f"bundle (with {EVALUATION_FILE})")
    if is_custom_task(episode.config.task) and not trust_task:
        raise ValueError(f"{source}: the run's task {episode.config.task!r} is code (a Python "
                         "module); replaying imports it: pass trust_task=True if you trust it")
    return episode


def replay(source: str | Path, evaluation_id: int | None = None, *, trust_task: bool = False
           ) -> tuple[float | None, dict]:
    """Evaluate one recorded design again exactly as the run did (its episode seed, the
    run's controller parameters, task, duration, profile and physics step): the same
    score, bit for bit, on the same build of the toolkit.

    Args:
        source: the run directory, or an exported bundle (:func:`recorded_episode`).
        evaluation_id: the evaluation to replay (for a bundle: None, its own).
        trust_task: import the run's task when it is code (``package.module:factory``).

    Returns:
        (the fitness the run recorded, the result of the replayed evaluation:
        :func:`~are_evo.evolution.evaluate`'s dict).

    Raises:
        ValueError: as :func:`recorded_episode`.
        DatabaseError: the run database cannot be read.
    """
    from are_evo.evolution._evaluation import evaluate

    episode = recorded_episode(source, evaluation_id, trust_task=trust_task)
    config = episode.config
    return episode.fitness, evaluate(
        episode.genome.to_json(), method=config.method, duration=config.duration,
        seed=episode.seed, task=config.task, profile=config.profile,
        timestep=_recorded_step(source, config), params=episode.params)


def _from_run(run_dir: Path, evaluation_id: int) -> RecordedEpisode:
    """The recorded episode of evaluation ``evaluation_id`` of a run."""
    from are_evo.evolution._evaluation import controller_params, episode_seed
    from are_evo.evolution._run import stored_config

    path = run_dir / FILENAME
    with RunDatabase.open(path, readonly=True) as database:
        config = stored_config(database)
        _recorded_step(path, config)
        rows = database.rows([evaluation_id])
        genomes = database.genomes([evaluation_id])
    if evaluation_id not in rows or evaluation_id not in genomes:
        raise ValueError(f"{path}: no evaluation {evaluation_id}")
    return RecordedEpisode(run_dir, evaluation_id, rows[evaluation_id].fitness,
                           genomes[evaluation_id], config,
                           episode_seed(config.seed, evaluation_id),
                           controller_params(config.method, config.seed))


def _from_bundle(bundle: Path, evaluation_id: int | None) -> RecordedEpisode:
    """The recorded episode of an exported bundle's ``evaluation.json``."""
    from are_design.jsonio import load_json, read_text

    path = bundle / EVALUATION_FILE
    doc = load_json(read_text(path))
    if not isinstance(doc, dict) or (doc.get("format"), doc.get("version")) != (_FORMAT,
                                                                                _VERSION):
        raise ValueError(f"{path}: not an evaluation record ({_FORMAT} version {_VERSION})")
    try:
        config = RunConfig.from_dict({k: doc[k] for k in ("method", "task", "duration",
                                                          "profile", "timestep")},
                                     import_task=False)
        number = _whole(doc["evaluation_id"], "evaluation_id")
        seed = _whole(doc["episode_seed"], "episode_seed")
        fitness, params = doc["fitness"], doc["controller_params"]
    except KeyError as exc:
        raise ValueError(f"{path}: no {exc.args[0]!r}") from None
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
    _recorded_step(path, config)
    if fitness is not None and not _finite(fitness):
        raise ValueError(f"{path}: fitness must be a finite number or null, got {fitness!r}")
    shared = METHODS[config.method] == "fixed-are"
    if (params is not None or shared) and not (
            isinstance(params, list) and shared and all(map(_finite, params))):
        raise ValueError(f"{path}: controller_params must be "
                         + ("a list of finite numbers" if shared else "null")
                         + f" for method {config.method}")
    if evaluation_id is not None and evaluation_id != number:
        raise ValueError(f"{path}: holds evaluation {number}, not {evaluation_id}")
    genome_file = bundle / "genome.json"
    text = read_text(genome_file)  # its refusal names the file
    try:
        genome = Genome.from_json(text)
    except ValueError as exc:
        raise ValueError(f"{genome_file}: {exc}") from None
    return RecordedEpisode(bundle, number, fitness, genome, config, seed, params)


def _whole(value: Any, name: str) -> int:
    """A field that must be a whole number >= 0."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ValueError(f"{name} must be a whole number >= 0, got {value!r}")
    return value


def _finite(value: Any) -> bool:
    """Whether a JSON value is a finite number."""
    return isinstance(value, int | float) and not isinstance(value, bool) \
        and math.isfinite(value)


def _recorded_step(path: str | Path, config: RunConfig) -> float:
    """The run's physics step; a run made before runs recorded it ran on the former
    physics, which no episode of today's toolkit reproduces: refused."""
    if config.timestep is None:
        raise ValueError(f"{path}: the run was made on the former physics (it records no "
                         "physics step); evaluating its designs again on today's would not "
                         "be the run's episodes")
    return config.timestep
