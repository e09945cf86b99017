"""One evaluation of a genome: decode, build, simulate the exploration task, score.

:func:`evaluate` is what a worker of evolution runs (the method's controller),
:func:`evaluate_with` what a worker re-scoring a run's designs runs (any controller, the
scripted explorer among them). Their inputs and their output are small and plain
(a genome's JSON text, a few numbers; a dict of numbers, strings and lists), so that any
executor can ship them: every worker builds its own MuJoCo model.
"""

from __future__ import annotations

import os
import socket
import time
from typing import Any

import numpy as np

from are_design import Genome, build, decode
from are_design.physics import TIMESTEP
from are_evo.evolution._ame import METHODS, TASK
from are_sim import build_scene, get_task, run_episode
from are_sim.controllers import SharedWeightController
from are_sim.explorer import ScriptedExplorer
from are_sim.profiles import DEFAULT_PROFILE

#: The statuses of an evaluation: the episode's, and ``non-viable`` (nothing simulated).
STATUSES = ("ok", "unstable", "failed", "non-viable")


def worker_name() -> str:
    """This process as a worker: ``host:pid``."""
    return f"{socket.gethostname()}:{os.getpid()}"


def episode_seed(run_seed: int, candidate_id: int) -> int:
    """The episode seed of a candidate: independent of the order evaluations run in.

    Args:
        run_seed: the run's seed.
        candidate_id: the candidate's id in its run.

    Returns:
        a seed in [0, 2**32).
    """
    return int(np.random.SeedSequence([run_seed, candidate_id]).generate_state(1)[0])


def controller_params(method: str, run_seed: int) -> list[float] | None:
    """The controller parameters a method's run shares among all its evaluations: for
    ``mefc-are`` the run's weight and bias (drawn from a stream of the run's seed that
    nothing else draws from), None for the others.

    Raises:
        ValueError: an unknown method.
    """
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; expected one of {sorted(METHODS)}")
    if METHODS[method] != "fixed-are":
        return None
    stream = np.random.default_rng(np.random.SeedSequence(run_seed, spawn_key=(1,)))
    return list(SharedWeightController.draw(stream))


def evaluate(genome_json: str, *, method: str, duration: float, seed: int,
             task: str = TASK, profile: str = DEFAULT_PROFILE, timestep: float = TIMESTEP,
             params: list[float] | None = None) -> dict[str, Any]:
    """Evaluate a genome on a task (the exploration task) with a fresh controller.

    Never raises: an error anywhere (a malformed genome, a model MuJoCo refuses, a bug)
    gives status ``failed`` and the error text.

    Args:
        genome_json: the genome document (:meth:`are_design.Genome.to_json`).
        method: ``mehk`` (homeokinetic controller), ``mefc`` or ``mefc-are`` (fixed random
            controllers, :data:`METHODS`).
        duration: simulated seconds of the episode.
        seed: seeds the controller and the sensor and motor noise.
        task: the task's name for :func:`are_sim.get_task` (a shipped one, or
            ``"package.module:factory"``).
        profile: the controller profile (:data:`are_sim.profiles.PROFILES`).
        timestep: the physics step, s.
        params: the run's controller parameters (:func:`controller_params`; ``mefc-are``
            needs them).

    Returns:
        a dict with ``fitness`` (the task's score; None when non-viable), ``status``
        (one of :data:`STATUSES`), ``wall_time_s``, ``sim_time_s``, ``voxel_count``,
        ``extents`` ([x, y, z] m), ``organ_counts`` (type -> count), ``descriptor``
        ([flat index, code] pairs), ``summary`` (the episode's; for a non-viable design,
        the reason), ``error`` and ``worker``.
    """
    if method not in METHODS:
        return failed_result(f"ValueError: unknown method {method!r}; expected one of "
                             f"{sorted(METHODS)}", worker_name())
    if (params is None) != (controller_params(method, 0) is None):
        return failed_result(f"ValueError: method {method}: params must be "
                             + ("the run's controller_params" if params is None else "None"),
                             worker_name())
    return evaluate_with(genome_json, controller=METHODS[method], duration=duration, seed=seed,
                         task=task, profile=profile, timestep=timestep, params=params)


CONTROLLERS = ("hk", "fixed", "fixed-are", "scripted")
"""What :func:`evaluate_with` drives a design with: the controllers of :data:`METHODS`
and ``scripted``, the scripted explorer (:class:`are_sim.explorer.ScriptedExplorer`)."""


def evaluate_with(genome_json: str, *, controller: str, duration: float, seed: int,
                  task: str = TASK, profile: str = DEFAULT_PROFILE,
                  timestep: float = TIMESTEP, params: list[float] | None = None
                  ) -> dict[str, Any]:
    """Evaluate a genome as :func:`evaluate` does, driven by any of :data:`CONTROLLERS`.

    Never raises, as :func:`evaluate`.

    Args:
        genome_json: the genome document.
        controller: one of :data:`CONTROLLERS`.
        duration, seed, task, profile, timestep: as for :func:`evaluate`.
        params: ``fixed-are``'s weight and bias (None: drawn from the episode's seed).

    Returns:
        the result dict of :func:`evaluate`.
    """
    started = time.perf_counter()
    result = failed_result("", worker_name())
    try:
        result.update(_evaluate(genome_json, controller, duration, seed, task, profile,
                                timestep, params))
    except Exception as exc:  # one bad evaluation is recorded, never stops a run
        result["error"] = f"{type(exc).__name__}: {exc}"
    result["wall_time_s"] = time.perf_counter() - started
    return result


def failed_result(error: str, worker: str = "") -> dict[str, Any]:
    """The result of an evaluation that failed before it could say anything else.

    Args:
        error: what went wrong.
        worker: the worker it ran on, if known.

    Returns:
        a result dict as :func:`evaluate` returns, with status ``failed`` and fitness 0.
    """
    return {"fitness": 0.0, "status": "failed", "wall_time_s": 0.0, "sim_time_s": 0.0,
            "voxel_count": None, "extents": None, "organ_counts": None, "descriptor": None,
            "summary": {}, "error": error, "worker": worker}


def _evaluate(genome_json: str, controller: str, duration: float, seed: int, task: str,
              profile: str, timestep: float, params: list[float] | None) -> dict[str, Any]:
    if controller not in CONTROLLERS:
        raise ValueError(f"unknown controller {controller!r}; expected one of "
                         f"{', '.join(CONTROLLERS)}")
    design = decode(Genome.from_json(genome_json))
    traits = design.traits
    out: dict[str, Any] = {
        "voxel_count": traits.voxel_count, "extents": list(traits.extents),
        "organ_counts": dict(traits.organ_counts),
        "descriptor": [list(pair) for pair in design.descriptor],
    }
    if not design.viable:
        return {**out, "fitness": None, "status": "non-viable",
                "summary": {"reason": design.reason}}
    the_task = get_task(task)
    if controller == "scripted":
        scene = build_scene(build(design), the_task, timestep=timestep)
        explorer = ScriptedExplorer(scene, rng=np.random.default_rng(seed))
        episode = run_episode(scene, the_task, explorer, duration, seed, profile=profile,
                              on_control_step=explorer.observe)
    else:
        episode = run_episode(build(design), the_task, controller, duration, seed,
                              params=None if params is None else np.asarray(params),
                              profile=profile, timestep=timestep)
    return {**out, "fitness": float(episode.score), "status": episode.status,
            "sim_time_s": float(episode.sim_time_s), "summary": episode.summary,
            "error": episode.error}


def unrecorded_physics(path: str | os.PathLike, what: str) -> str:
    """The refusal to continue a run or training made before the physics step was
    recorded (one line): its evaluations ran on a physics this toolkit no longer has."""
    return (f"{path}: the {what} was made before the toolkit recorded its physics step (it "
            "ran on the former physics: 0.3 mm of ground clearance, the chassis at 1.16 g per "
            "voxel); "
            f"continuing it on today's physics would mix two simulations: start a new {what}")
