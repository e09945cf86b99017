"""What a training's worker runs: one episode of a design on a downstream task under an
Elman controller (the sibling of :mod:`are_evo.evolution._evaluation`, which is evolution's).

:func:`evaluate_controller` takes small plain inputs (the design's JSON, the parameter
list, the task name, a seed) and gives a plain dict, never an exception. The scene of a
design in a task is built once per worker process (an LRU cache keyed on the design's
JSON and the task), so a generation of 50 pays one build.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from are_design import Design, build
from are_design.physics import TIMESTEP
from are_evo.evolution._evaluation import worker_name
from are_sim import Scene, Task, build_scene, get_task, run_episode
from are_sim.controllers import Elman

#: Hidden neurons of the trained Elman controller (the paper).
HIDDEN = 6


@functools.lru_cache(maxsize=8)
def _task(name: str) -> Task:
    """A task by name, made once per process."""
    return get_task(name)


@functools.lru_cache(maxsize=8)
def _scene(design_json: str, task: str, timestep: float) -> Scene:
    """The scene of a design in a task's arena, built once per process."""
    return build_scene(build(Design.from_json(design_json)), _task(task), timestep=timestep)


def controller_size(design_json: str, task: str) -> tuple[int, int, int]:
    """The Elman controller a design needs: inputs, outputs and parameter count.

    Args:
        design_json: the design document (:meth:`are_design.Design.to_json`).
        task: the task's name (its arena holds the robot).

    Returns:
        (n_inputs, n_outputs, ``Elman.n_params(n_inputs, n_outputs, hidden=6)``).

    Raises:
        ValueError: a malformed design, an unknown task, or a robot without a motor or
            without a sensor (nothing to train).
    """
    io = _scene(design_json, task, TIMESTEP).io  # the I/O of every step's scene
    if io.n_outputs == 0 or io.n_inputs == 0:
        raise ValueError(f"the robot has {io.n_inputs} controller inputs and "
                         f"{io.n_outputs} outputs; training needs at least one of each")
    return io.n_inputs, io.n_outputs, Elman.n_params(io.n_inputs, io.n_outputs, hidden=HIDDEN)


def evaluate_controller(design_json: str, params: Sequence[float], *, task: str,
                        duration: float | None, seed: int,
                        timestep: float = TIMESTEP) -> dict[str, Any]:
    """One episode of a design on a downstream task under an Elman controller.

    Never raises: an error anywhere gives status ``failed``, score 0 and the error text.
    An unstable episode scores 0 (the runner's rule) and has no behaviour.

    Args:
        design_json: the design document.
        params: the Elman controller's flat parameters (``Elman.n_params`` numbers).
        task: ``locomotion``, ``rough``, ``hill`` or ``push`` (any task of
            :data:`are_sim.TASKS` works).
        duration: simulated seconds; None: the task's own duration.
        seed: seeds the sensor and motor noise.
        timestep: the physics step, s.

    Returns:
        a dict with ``score`` (float in [0, 1]), ``status`` (``ok``, ``unstable`` or
        ``failed``), ``behaviour`` ([x, y], the final position normalised by the arena's
        extent, or None), ``wall_time_s``, ``sim_time_s``, ``error`` and ``worker``.
    """
    started = time.perf_counter()
    result: dict[str, Any] = {"score": 0.0, "status": "failed", "behaviour": None,
                              "sim_time_s": 0.0, "error": "", "worker": worker_name()}
    try:
        episode = run_episode(_scene(design_json, task, timestep), _task(task), "elman",
                              duration,
                              seed, params=np.asarray(params, dtype=np.float64))
        final = episode.summary.get("final_position")
        result.update(score=float(episode.score), status=episode.status,
                      sim_time_s=float(episode.sim_time_s), error=episode.error,
                      behaviour=None if final is None else [float(v) for v in final])
    except Exception as exc:  # one bad evaluation is recorded, never stops a training
        result["error"] = f"{type(exc).__name__}: {exc}"
    result["wall_time_s"] = time.perf_counter() - started
    return result


def failed_evaluation(error: str) -> dict[str, Any]:
    """The result of an evaluation that never answered (its worker died, or it raised).

    Args:
        error: what went wrong.

    Returns:
        a dict as :func:`evaluate_controller` returns, status ``failed``, score 0.
    """
    return {"score": 0.0, "status": "failed", "behaviour": None, "sim_time_s": 0.0,
            "wall_time_s": 0.0, "error": error, "worker": ""}


def candidate_seed(seed: int, job_id: int, generation: int, k: int) -> int:
    """The episode seed of a candidate: independent of the order evaluations run in.

    Args:
        seed: the training's seed.
        job_id: the job's id (1, 2, ...).
        generation: the generation, 0-based.
        k: the candidate's place in its generation.

    Returns:
        a seed in [0, 2**32).
    """
    return int(np.random.SeedSequence([seed, job_id, generation, k]).generate_state(1)[0])
