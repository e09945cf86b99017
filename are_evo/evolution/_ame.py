"""Asynchronous morpho-evolution (AME): the steady-state loop as ask/tell.

:class:`AME` holds the population and the FIFO evaluation queue and decides everything
(the convention of pycma and pyribs): ``ask()`` gives a candidate to evaluate,
``tell(candidate, result)`` takes its result. Any scheduler can drive it;
:func:`are_evo.evolution._run.drive` does it with an executor of :mod:`are_evo.executors` and
records every result in a :class:`~are_evo.evolution.RunDatabase` together with the
loop's state, so that a run killed at any instant resumes (:meth:`AME.from_state`).

The rules (``docs/method/evolution.md``):

* the queue starts with ``population_size`` random genomes; ``ask()`` takes the oldest;
  when it is empty, a new design is made: a random genome while the population is not
  full, else a mutated copy of a tournament winner (``tournament_size`` distinct
  members drawn at random, the fittest wins);
* a non-viable result does not count against the budget; a fresh random genome takes
  its place at the back of the queue;
* any other result (``ok``, ``unstable`` or ``failed``, the last two with their fitness
  0) counts and joins the population; beyond ``population_size`` the member with the
  lowest fitness leaves (the oldest of equals);
* the run is done after ``budget`` counted results.

The queue's random genomes are drawn when they are asked, not when they join it, and the
state stores how many wait rather than the genomes: nothing else draws from the generator
while any wait (a tournament needs an empty queue), so a seed gives the same genomes,
with the same ids, as drawing them up front did (state version 1, which still resumes).
"""

from __future__ import annotations

import math
import re
from collections import deque
from collections.abc import Mapping
from contextvars import ContextVar
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from are_design import Genome, mutate, random_genome
from are_design.physics import TIMESTEP, TIMESTEP_HELP, control_substeps
from are_sim.names import DEFAULT_PROFILE, TASK_NAMES

METHODS = {"mehk": "hk", "mefc": "fixed", "mefc-are": "fixed-are"}
"""The evolution methods and the controller each evaluates with: homeokinesis, the fixed
random controller as the paper describes it (new weights every evaluation), and as ARE's
code runs it (one weight and one bias for the whole run,
:func:`~are_evo.evolution._evaluation.controller_params`)."""


def rescore_drive(controller: str, method: str) -> str:
    """The controller that drives a re-scoring of a ``method``'s run under ``controller``
    (one of :data:`~are_evo.evolution.RESCORE_CONTROLLERS`): the method's own
    (:data:`METHODS`) for ``own``, else the one named."""
    return METHODS[method] if controller == "own" else controller

TASK = "explore"
"""The task evolution evaluates by default (a run's configuration may name another)."""

MAX_POPULATION = 10_000
"""The largest population a run may have: the run state lists every member's id and
fitness with every commit (17 bytes a member: 170 kB and 25 to 36 ms a commit at 10000) and
the loop holds the members' genomes in memory (65 MB at 10000; both as
``benchmarks/bench_ame_state.py`` printed them), while the budget, at least the
population, is as many commits; the paper's population is 100."""
MAX_BUDGET = 1_000_000
"""The largest budget a run may have: a run's evaluations are read in one query, which
the run database bounds at ten million rows (:data:`are_evo.sqlite_store.MAX_ROWS`), and
this leaves room for nine uncounted (non-viable) evaluations per counted one; the
paper's budget is 10000."""
_LIMITS = (("population", MAX_POPULATION, "the run state lists the whole population with "
            "every commit (are_evo.evolution._ame.MAX_POPULATION)"),
           ("budget", MAX_BUDGET, "a run's evaluations are read in one bounded query "
            "(are_evo.evolution._ame.MAX_BUDGET)"))
STATE_FORMAT = "are-ame-state"
STATE_VERSION = 2


@dataclass(frozen=True)
class Candidate:
    """A design to evaluate.

    Attributes:
        id: its id in the run (0, 1, 2, ... in the order the loop made them).
        parent_id: the id of the genome it was mutated from; None for a random genome.
        genome: the genome.
    """

    id: int
    parent_id: int | None
    genome: Genome


@dataclass(frozen=True)
class _Member:
    fitness: float
    genome: Genome


class AME:
    """The asynchronous steady-state loop, as ask/tell.

    All randomness comes from the generator passed in, so a run is reproducible given
    its seed and the order of the results told.

    Args:
        rng: the source of every random choice (random genomes, tournaments, mutation).
        population_size: the population's size once full (the paper: 100).
        budget: the number of counted evaluations (the paper: 10000).
        tournament_size: members drawn for a tournament (the paper: 4).

    Raises:
        ValueError: a size or budget below 1.
    """

    def __init__(self, rng: np.random.Generator, *, population_size: int = 100,
                 budget: int = 10000, tournament_size: int = 4) -> None:
        self._setup(rng, population_size, budget, tournament_size)
        self._random_waiting = population_size

    def _setup(self, rng: np.random.Generator, population_size: int, budget: int,
               tournament_size: int) -> None:
        for name, value in (("population_size", population_size), ("budget", budget),
                            ("tournament_size", tournament_size)):
            if value < 1:
                raise ValueError(f"{name} must be at least 1, got {value}")
        self._rng = rng
        self.population_size = population_size
        self.budget = budget
        self.tournament_size = tournament_size
        self._queue: deque[Candidate] = deque()  # candidates drawn: restored from a state
        self._random_waiting = 0  # random genomes waiting behind them, drawn when asked
        self._in_flight: dict[int, Candidate] = {}
        self._population: dict[int, _Member] = {}
        self._next_id = 0
        self.counted = 0
        self.told = 0

    # -- the loop -----------------------------------------------------------------------

    def ask(self) -> Candidate:
        """The next design to evaluate (always one: the queue is refilled as needed)."""
        if self._queue:
            candidate = self._queue.popleft()
        elif self._random_waiting:
            self._random_waiting -= 1
            candidate = self._random()
        elif len(self._population) < self.population_size:
            candidate = self._random()
        else:
            parent = self.select_parent()
            candidate = self._new(parent, mutate(self._population[parent].genome, self._rng))
        self._in_flight[candidate.id] = candidate
        return candidate

    def tell(self, candidate: Candidate, result: Mapping[str, Any]) -> bool:
        """Take the result of an asked candidate.

        Args:
            candidate: a candidate from :meth:`ask`, not told before.
            result: its evaluation: ``status`` (``non-viable`` or another) and, unless
                non-viable, a finite ``fitness``.

        Returns:
            whether the result counted against the budget (False for a non-viable
            design, and for any result told once the budget is used up).

        Raises:
            ValueError: the candidate is not in flight, or the fitness is not finite.
        """
        if self._in_flight.get(candidate.id) is not candidate:
            raise ValueError(f"candidate {candidate.id} was not asked, or was told already")
        viable = result["status"] != "non-viable"
        fitness = float(result["fitness"]) if viable else 0.0
        if not math.isfinite(fitness):
            raise ValueError(f"candidate {candidate.id}: fitness {fitness} is not finite")
        del self._in_flight[candidate.id]
        self.told += 1
        if not viable:
            self._random_waiting += 1
            return False
        if self.done:
            return False
        self.counted += 1
        self._population[candidate.id] = _Member(fitness, candidate.genome)
        if len(self._population) > self.population_size:
            worst = min(self._population, key=lambda i: (self._population[i].fitness, i))
            del self._population[worst]
        return True

    def select_parent(self) -> int:
        """A tournament: ``tournament_size`` distinct members drawn, the fittest's id.

        Ties go to the first drawn. With fewer members than that, all of them take part.
        """
        ids = sorted(self._population)
        drawn = self._rng.choice(len(ids), size=min(self.tournament_size, len(ids)),
                                 replace=False)
        return max((ids[k] for k in drawn), key=lambda i: self._population[i].fitness)

    # -- what it holds ------------------------------------------------------------------

    @property
    def done(self) -> bool:
        """Whether the budget of counted evaluations is used up."""
        return self.counted >= self.budget

    @property
    def remaining(self) -> int:
        """How many more candidates may be in flight without any risk of passing the
        budget: budget - counted - in flight (a driver asks only while it is positive)."""
        return self.budget - self.counted - len(self._in_flight)

    @property
    def population(self) -> dict[int, float]:
        """The population: member id -> fitness (a copy)."""
        return {i: m.fitness for i, m in self._population.items()}

    @property
    def waiting(self) -> int:
        """How many candidates wait in the queue (not counting those in flight)."""
        return len(self._queue) + self._random_waiting

    @property
    def in_flight(self) -> tuple[Candidate, ...]:
        """The candidates asked and not yet told, in the order they were asked."""
        return tuple(self._in_flight.values())

    # -- state ----------------------------------------------------------------------------

    def state(self) -> dict[str, Any]:
        """The loop's whole state as plain JSON data; see :meth:`from_state`.

        The candidates in flight are saved at the head of the queue: restored, they are
        asked again, first; the random genomes waiting behind them are a count. The
        population is saved as ids and fitness (its genomes are in the run database).
        """
        return {
            "format": STATE_FORMAT, "version": STATE_VERSION,
            "population_size": self.population_size, "budget": self.budget,
            "tournament_size": self.tournament_size, "next_id": self._next_id,
            "counted": self.counted, "told": self.told,
            "population": [[i, self._population[i].fitness] for i in sorted(self._population)],
            "queue": [{"id": c.id, "parent_id": c.parent_id, "genome": c.genome.to_dict()}
                      for c in (*self._in_flight.values(), *self._queue)],
            "random_waiting": self._random_waiting,
            "rng": self._rng.bit_generator.state,
        }

    @classmethod
    def from_state(cls, state: Mapping[str, Any], genomes: Mapping[int, Genome]) -> AME:
        """The loop as :meth:`state` saved it, with its random generator's state.

        Args:
            state: what :meth:`state` returned (e.g. read back from JSON), of this
                version or version 1 (whose queue holds every waiting genome).
            genomes: the genome of every population member, by id.

        Returns:
            the loop, nothing in flight, ready to ask.

        Raises:
            ValueError: the state is malformed or a member's genome is missing.
        """
        if state.get("format") != STATE_FORMAT:
            raise ValueError("not an AME state")
        version = state.get("version")
        if type(version) is not int or not 1 <= version <= STATE_VERSION:
            raise ValueError(f"an AME state of version {version!r}: this toolkit reads "
                             f"versions 1 to {STATE_VERSION}")
        try:
            rng_state = state["rng"]
            rng = np.random.Generator(getattr(np.random, rng_state["bit_generator"])())
            rng.bit_generator.state = rng_state
            ame = cls.__new__(cls)
            ame._setup(rng, int(state["population_size"]), int(state["budget"]),
                       int(state["tournament_size"]))
            ame._next_id = int(state["next_id"])
            ame.counted, ame.told = int(state["counted"]), int(state["told"])
            ame._population = {int(i): _Member(float(f), genomes[int(i)])
                               for i, f in state["population"]}
            ame._queue.extend(Candidate(int(c["id"]), c["parent_id"],
                                        Genome.from_dict(c["genome"]))
                              for c in state["queue"])
            waiting = state["random_waiting"] if version > 1 else 0
            if type(waiting) is not int or waiting < 0:
                raise TypeError(f"random_waiting {waiting!r} is not a count")
            ame._random_waiting = waiting
        except KeyError as exc:
            raise ValueError(f"AME state: missing {exc.args[0]!r}") from None
        except (TypeError, AttributeError) as exc:
            raise ValueError(f"AME state: malformed ({exc})") from None
        return ame

    # -- making candidates --------------------------------------------------------------

    def _random(self) -> Candidate:
        return self._new(None, random_genome(self._rng))

    def _new(self, parent_id: int | None, genome: Genome) -> Candidate:
        candidate = Candidate(self._next_id, parent_id, genome)
        self._next_id += 1
        return candidate


# -- a run: configuration and driver --------------------------------------------------


def is_custom_task(name: str) -> bool:
    """Whether a task name is code to import (``package.module:factory``, see
    :func:`are_sim.get_task`) rather than a shipped task of :data:`are_sim.TASKS`."""
    return name not in TASK_NAMES


# the form of a custom task's name: module path (dotted) and factory
_TASK_NAME = re.compile(r"\w+(\.\w+)*:\w+")
# False while RunConfig.from_dict(..., import_task=False) builds a configuration
_IMPORT_TASK: ContextVar[bool] = ContextVar("are_evo_import_task", default=True)


@dataclass(frozen=True)
class RunConfig:
    """Everything that decides a run's results (the run database stores it).

    Attributes:
        method: ``mehk``, ``mefc`` or ``mefc-are`` (see :data:`are_evo.evolution.METHODS`).
        budget: counted evaluations.
        population: the population's size.
        tournament: members drawn per tournament.
        duration: simulated seconds per evaluation (the paper: 1200).
        seed: seeds the loop; each episode's seed derives from it and the candidate id.
        task: the task evaluated: ``explore`` (the paper's), another shipped task, or
            your own as ``"package.module:factory"`` (see :func:`are_sim.get_task`). Your
            own task is code: making the configuration imports its module (but
            :meth:`from_dict` with ``import_task=False``), as every evaluation does.
        profile: the controller profile of the episodes (:data:`are_sim.profiles.PROFILES`:
            how the controllers see and drive the body, homeokinesis' settings).
        timestep: the physics step of the episodes, s (it must divide the 0.1 s control
            period). A run resumes at its own step. None only in the configuration of a
            run made before runs recorded their step (:meth:`from_dict`): such a run can
            be read, not resumed (:attr:`recorded_physics`).

    Raises:
        ValueError: an unknown method or task, sizes below 1, a population above
            :data:`MAX_POPULATION` or a budget above :data:`MAX_BUDGET`, a budget below
            the population, a duration that is not a positive number, a physics step
            that does not divide the control period.
    """

    # each field's help sentence (its metadata) is the one ``are`` shows for its option:
    # ``{default}`` stands for ``default VALUE``, ``{value}`` for the value alone,
    # ``{choices}`` for the option's choices (are_evo.cli.common.add_field_option)
    method: str = field(default="mehk", metadata={
        "help": "mehk: homeokinetic controller (default), mefc: fixed random one (the paper's), "
                "mefc-are: fixed random one as ARE's code runs it"})
    budget: int = field(default=10000, metadata={"help": "counted evaluations ({default})"})
    population: int = field(default=100, metadata={"help": "population size ({default})"})
    tournament: int = field(default=4, metadata={
        "help": "members drawn per tournament ({default})"})
    duration: float = field(default=1200.0, metadata={
        "help": "simulated seconds per evaluation ({default})"})
    seed: int = field(default=0, metadata={"help": "the run's seed ({default})"})
    task: str = field(default=TASK, metadata={
        "help": "the task scored: {value} (default: the paper's), another shipped task, or "
                "your own as package.module:factory"})
    profile: str = field(default=DEFAULT_PROFILE, metadata={
        "help": "how the controllers see and drive the body: {choices} (default {value}; "
                "docs/homeokinesis.md)"})
    timestep: float | None = field(default=TIMESTEP, metadata={"help": TIMESTEP_HELP})

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(f"unknown method {self.method!r}; expected "
                             + " or ".join(sorted(METHODS)))
        if not isinstance(self.task, str):
            raise ValueError(f"task must be a task name, got {self.task!r}")
        built = _IMPORT_TASK.get() or not is_custom_task(self.task)
        if built:
            from are_sim import get_task

            get_task(self.task)  # raises ValueError for a task that cannot be built
        elif not _TASK_NAME.fullmatch(self.task):
            raise ValueError(f"unknown task {self.task!r}; valid tasks: {', '.join(TASK_NAMES)}, "
                             "or your own as 'package.module:factory'")
        object.__setattr__(self, "_task_built", built)  # not a field: not compared
        from are_sim.profiles import get_profile

        get_profile(self.profile)  # ... and for an unknown profile
        for name in ("population", "tournament", "budget"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be at least 1, got {getattr(self, name)}")
        for name, most, why in _LIMITS:
            if getattr(self, name) > most:
                raise ValueError(f"{name} {getattr(self, name)} is above {most}: {why}")
        if self.budget < self.population:
            raise ValueError(f"budget {self.budget} is below the population {self.population}")
        if not (math.isfinite(self.duration) and self.duration > 0):
            raise ValueError(f"duration must be positive seconds, got {self.duration}")
        if self.timestep is not None:
            control_substeps(self.timestep)

    @property
    def recorded_physics(self) -> bool:
        """Whether the configuration names its physics step (a run made before the
        toolkit recorded it does not, and cannot be resumed on today's physics)."""
        return self.timestep is not None

    @property
    def task_built(self) -> bool:
        """Whether the task was built (its module imported) when this configuration was
        made: always, but for a custom task read with ``from_dict(import_task=False)``."""
        return vars(self)["_task_built"]

    def to_dict(self) -> dict[str, Any]:
        """The configuration as plain JSON data."""
        return asdict(self)

    @classmethod
    def from_dict(cls, doc: Mapping[str, Any], *, import_task: bool = True) -> RunConfig:
        """A configuration from :meth:`to_dict`'s data.

        Args:
            doc: the data.
            import_task: build the task to check it, as the constructor does. False
                checks only the form of a custom task's name (``package.module:factory``)
                and imports nothing: for a configuration read from a file or a run
                database, whose custom task is code that must not run unless trusted.

        Raises:
            ValueError: unknown or missing fields, or values refused as by the constructor.
        """
        unknown = set(doc) - set(cls.__dataclass_fields__)
        if unknown:
            raise ValueError(f"unknown configuration fields {sorted(unknown)}")
        token = _IMPORT_TASK.set(bool(import_task))
        try:
            return cls(**{"timestep": None, **doc})
        except TypeError as exc:
            raise ValueError(f"malformed configuration ({exc})") from None
        finally:
            _IMPORT_TASK.reset(token)

    def new_loop(self) -> AME:
        """A fresh loop for this configuration, seeded with :attr:`seed`."""
        return AME(np.random.default_rng(self.seed), population_size=self.population,
                   budget=self.budget, tournament_size=self.tournament)
