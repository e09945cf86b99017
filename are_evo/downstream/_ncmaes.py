"""NCMA-ES: CMA-ES with a novelty bonus that fades out, as ask/tell.

The method is in ``docs/method/downstream.md`` ("NCMA-ES").

The downstream training searches the flat parameter vector of an Elman controller
(:meth:`are_sim.controllers.elman.Elman.n_params`) with CMA-ES (the ``cma`` package):
bounds [-1, 1], initial step 1, population 50, budget 10000 evaluations (the paper; all
keyword options). Each candidate's value, maximised, is

    w_n * novelty + (1 - w_n) * score,    w_n = max(0, 1 - novelty_step * generation)

so generation 0 is pure novelty and, with the default step 0.05, generation 20 and
later pure task score. Novelty (:func:`novelty`) is the mean distance of a candidate's
behaviour (the robot's final position normalised by the arena's extent) to its ``k``
(15) nearest among the generation and the archive; after each generation a behaviour
enters the archive if its novelty exceeds 0.9, or else with probability 0.4.

A candidate without a behaviour (an unstable or failed episode) has value 0, the
lowest there is: no novelty, no neighbour of the others, never archived.

Stop rules (ARE's NIPES; the fields of a :class:`StopRules`, the option ``rules``, with
ARE's values by default), checked after each told generation in this order:

* ``solved``: the generation's best task score reached ``target`` (0.95): the search
  ends.
* ``budget``: the budget is spent: the search ends.
* ``stagnation``: over the last ``stagnation_generations`` (20) generations of the
  current CMA-ES, the generation's best task score (``stagnation_of="best"``, or its
  mean with ``"mean"``) has moved by at most ``stagnation_tolerance`` (0.05): its
  largest minus its smallest value. A restarted CMA-ES starts a new window.
* ``collapse``: every dimension of the generation's behaviours has a standard deviation
  (over the candidates with a behaviour, at least 2 of them) of at most
  ``collapse_std`` (0.01).
* ``cma``: CMA-ES stops by its own criteria (flat values, a step too small to matter...).

The last three restart CMA-ES from a new random mean with step 1, as ARE's NIPES does.
With IPOP (``ipop``, on) each restart doubles the population, up to ``max_population``
(80; a doubling past it gives it), and a restart asked at the maximum population (or
above it: a search that starts above it never doubles) ends the search instead: a search
goes on until it is solved, its budget is spent or its population is at the maximum and
stops again. Without IPOP a restart keeps the population and only ``solved`` or
``budget`` end the search. The novelty schedule counts generations over the whole search.

Every random draw (the initial means, CMA-ES's samples, the archive's coin flips) comes
from the generator passed in, in an order fixed by the values told: a search replayed
by telling the same values asks exactly the same candidates, which is how a stopped
training resumes (:mod:`are_evo.downstream._training`).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["NCMAES", "STOP_RULES", "GenerationRecord", "StopRules", "check_rules", "novelty",
           "novelty_weight"]

#: A behaviour with a novelty above this always enters the archive.
ARCHIVE_NOVELTY = 0.9
#: The probability that any other behaviour enters it.
ARCHIVE_PROBABILITY = 0.4
#: The rules that end or restart a search, in the order they are checked.
STOP_RULES = ("solved", "budget", "stagnation", "collapse", "cma")


def novelty_weight(generation: int, *, step: float = 0.05) -> float:
    """The weight of novelty in a generation's values: ``max(0, 1 - step * generation)``.

    Args:
        generation: the generation, 0-based.
        step: how much weight moves from novelty to score each generation (0.05: pure
            score from generation 20; 0 keeps pure novelty).

    Returns:
        the weight in [0, 1]; the score's is one minus it.

    Raises:
        ValueError: a negative generation, or a step that is negative or not finite.
    """
    if generation < 0:
        raise ValueError(f"generation must be 0 or more, got {generation}")
    if not (math.isfinite(step) and step >= 0):
        raise ValueError(f"step must be a finite number of at least 0, got {step}")
    return max(0.0, 1.0 - step * generation)


def novelty(behaviours: ArrayLike, archive: ArrayLike, *, k: int = 15) -> NDArray[np.float64]:
    """Each behaviour's mean distance to its ``k`` nearest among the others and the archive.

    A behaviour is never its own neighbour; an equal behaviour of another candidate is
    one at distance 0. With fewer than ``k`` others available, the mean is over all of
    them; a behaviour with none scores 0.

    Args:
        behaviours: (n, d) behaviours of the current generation.
        archive: (m, d) archived behaviours (m may be 0).
        k: how many neighbours to average, at least 1.

    Returns:
        (n,) novelty of each behaviour (Euclidean distances).

    Raises:
        ValueError: ``k`` below 1, arrays that are not 2-D with the same number of
            columns, or non-finite values.
    """
    if isinstance(k, bool) or not isinstance(k, int | np.integer) or k < 1:
        raise ValueError(f"k must be an integer of at least 1, got {k!r}")
    points = np.asarray(behaviours, dtype=np.float64)
    if points.ndim != 2:
        raise ValueError(f"behaviours must be (n, d), got shape {points.shape}")
    stored = np.asarray(archive, dtype=np.float64)
    if stored.size == 0:
        stored = np.zeros((0, points.shape[1]))
    if stored.ndim != 2 or stored.shape[1] != points.shape[1]:
        raise ValueError(f"archive must be (m, {points.shape[1]}), got shape {stored.shape}")
    if not (np.isfinite(points).all() and np.isfinite(stored).all()):
        raise ValueError("behaviours and archive must be finite")
    everyone = np.concatenate([points, stored])
    others = min(k, len(everyone) - 1)
    if len(points) == 0 or others == 0:
        return np.zeros(len(points))
    from scipy.spatial import cKDTree  # here: importing the module loads no scipy (--help)

    # the nearest of each query is a point at distance 0 (itself, or an equal one)
    distances, _ = cKDTree(everyone).query(points, k=others + 1)
    return distances[:, 1:].mean(axis=1)


@dataclass(frozen=True)
class GenerationRecord:
    """What one told generation gave (a row of the learning curve).

    Attributes:
        generation: its number, 0-based over the whole search.
        evaluations: evaluations told so far, this generation's included.
        novelty_weight: the weight of novelty in its values.
        scores: (n,) the task scores told.
        novelty: (n,) each candidate's novelty (0 without a behaviour).
        values: (n,) the values CMA-ES maximised.
        archived: (n,) whether each behaviour entered the archive.
        best_score: the generation's best task score.
        mean_score: its mean task score.
        best_so_far: the best task score of the search up to this generation.
        archive_size: behaviours in the archive after it.
        population: the population it was asked with (IPOP doubles it).
        restarted: whether CMA-ES stopped after it and was started again.
        rule: the rule of :data:`STOP_RULES` that fired after it (it restarted the search,
            or ended it when ``restarted`` is false); None when none did.
    """

    generation: int
    evaluations: int
    novelty_weight: float
    scores: NDArray[np.float64]
    novelty: NDArray[np.float64]
    values: NDArray[np.float64]
    archived: NDArray[np.bool_]
    best_score: float
    mean_score: float
    best_so_far: float
    archive_size: int
    population: int
    restarted: bool
    rule: str | None = None


def _whole(name: str, value: Any, least: int) -> None:
    """Raise ValueError unless ``value`` is an integer (not a bool) of at least ``least``."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < least:
        raise ValueError(f"{name} must be an integer of at least {least}, got {value!r}")


def _at_least_zero(name: str, value: Any, *, optional: bool = False) -> None:
    """Raise ValueError unless ``value`` is a finite number of at least 0 (or None)."""
    if optional and value is None:
        return
    if isinstance(value, bool) or not isinstance(value, int | float | np.number) or \
            not (math.isfinite(value) and value >= 0):
        raise ValueError(f"{name} must be a finite number of at least 0"
                         f"{' (or None: off)' if optional else ''}, got {value!r}")


@dataclass(frozen=True)
class StopRules:
    """ARE's stop and restart rules of a search (see the module docstring), with ARE's
    values as defaults.

    Attributes:
        target: the task score that solves the task and ends the search; None: off.
        stagnation_generations: the window of the stagnation rule, in generations; 0: off.
        stagnation_tolerance: how far the watched score may move in that window and still
            stagnate.
        stagnation_of: the score watched: ``best`` (the generation's best) or ``mean``.
        collapse_std: the standard deviation at or below which a behaviour dimension has
            collapsed; None: off.
        ipop: restarts double the population (and one at the maximum, or above it, ends
            the search); False: restarts keep it.
        max_population: the largest population IPOP gives.

    Raises:
        ValueError: a target that is not a number, a window of 1 or a negative one, a
            negative or non-finite tolerance or deviation, an unknown ``stagnation_of``,
            a maximum population below 2.
    """

    # each field's help sentence (its metadata) is the one ``are`` shows for its option
    # (``{default}``: ``default VALUE``; are_evo.cli.common.field_help)
    target: float | None = field(default=0.95, metadata={
        "help": "end a job once a candidate's task score reaches SCORE (solved; {default}; "
                "off: never)"})
    stagnation_generations: int = field(default=20, metadata={
        "help": "restart a job's CMA-ES when its score has moved by at most "
                "--stagnation-tolerance over its last N generations ({default}; 0: off)"})
    stagnation_tolerance: float = field(default=0.05, metadata={
        "help": "see --stagnation-generations ({default})"})
    stagnation_of: str = field(default="best", metadata={
        "help": "the score the stagnation watches: each generation's best or mean task "
                "score ({default})"})
    collapse_std: float | None = field(default=0.01, metadata={
        "help": "restart a job's CMA-ES when every dimension of its generation's behaviours "
                "(final positions, normalised by the arena) has a standard deviation of at "
                "most S ({default}; off: never)"})
    ipop: bool = field(default=True, metadata={
        "help": "on: each restart doubles the population up to {max_flag}, and one asked at "
                "that maximum (or above it) ends the job; off: restarts keep the population, "
                "and only --target or the budget end a job ({default})"})
    max_population: int = field(default=80, metadata={
        "help": "the largest NCMA-ES population IPOP gives ({default})"})

    def __post_init__(self) -> None:
        if self.target is not None and (isinstance(self.target, bool) or not isinstance(
                self.target, int | float | np.number) or not math.isfinite(self.target)):
            raise ValueError(f"target must be a finite score (or None: off), got "
                             f"{self.target!r}")
        _whole("stagnation_generations", self.stagnation_generations, 0)
        if self.stagnation_generations == 1:
            raise ValueError("stagnation_generations must be 0 (off) or at least 2, got 1")
        _at_least_zero("stagnation_tolerance", self.stagnation_tolerance)
        if self.stagnation_of not in ("best", "mean"):
            raise ValueError(f"stagnation_of must be 'best' or 'mean', got "
                             f"{self.stagnation_of!r}")
        _at_least_zero("collapse_std", self.collapse_std, optional=True)
        if not isinstance(self.ipop, bool):
            raise ValueError(f"ipop must be True or False, got {self.ipop!r}")
        _whole("max_population", self.max_population, 2)

    @classmethod
    def off(cls) -> StopRules:
        """No rule but the budget: no target, no stagnation, no collapse, restarts (by
        CMA-ES's own criteria) that keep the population."""
        return cls(target=None, stagnation_generations=0, collapse_std=None, ipop=False)

    @classmethod
    def of(cls, config: Any) -> StopRules:
        """The rules of a configuration that extends them (such as
        :class:`are_evo.downstream.TrainConfig`), as a plain :class:`StopRules`.

        Args:
            config: any object with the rules' fields as attributes.

        Returns:
            a :class:`StopRules` (never a subclass) with those values.

        Raises:
            ValueError: a value out of range, as by the constructor.
        """
        return StopRules(**StopRules.stop_rules(config))

    @staticmethod
    def parse_texts(values: Mapping[str, Any]) -> dict[str, Any]:
        """Configuration values by field with the rules' texts read: ``off`` for a rule
        is None (the rule off), ``ipop`` is True for ``on`` (False otherwise); any other
        value (``off`` for another field too) as given, for its field to check.

        Args:
            values: values by field name (those of the command line: ``are train``'s).

        Returns:
            the values, the rules' read.
        """
        rules = {f.name for f in fields(StopRules)}
        return {k: (v == "on" if k == "ipop" else None if v == "off" and k in rules else v)
                for k, v in values.items()}

    def stop_rules(self) -> dict[str, Any]:
        """The rules' values by name (of this object, or of a configuration that extends
        it), as a stored configuration holds them."""
        return {f.name: getattr(self, f.name) for f in fields(StopRules)}


def check_rules(rules: Any) -> StopRules:
    """The ``rules`` option of :class:`NCMAES`, checked.

    Args:
        rules: a :class:`StopRules` (or a configuration that extends it: its rules are
            taken, nothing else).

    Returns:
        its rules as a plain :class:`StopRules`.

    Raises:
        ValueError: ``rules`` is not a :class:`StopRules` (the message says what to pass).
    """
    if isinstance(rules, StopRules):
        return StopRules.of(rules)
    if isinstance(rules, Mapping):
        hint = "StopRules(**rules)"
    elif rules is None:
        hint = "StopRules.off() for no rule but the budget"
    elif isinstance(rules, type) and issubclass(rules, StopRules):
        hint = f"{rules.__name__}() (an instance, not the class)"
    else:
        hint = "StopRules() (ARE's), StopRules.off() or StopRules(target=..., ...)"
    raise ValueError(f"rules must be a StopRules (from are_evo.downstream); pass {hint}, not "
                     f"a {type(rules).__name__}")


class NCMAES:
    """Novelty-driven CMA-ES over a box, as ask/tell.

    ``ask()`` gives the candidates of the next generation (every one, as a matrix), and
    ``tell(scores, behaviours)`` their results, before the next ``ask()``. The last
    generation is cut to what is left of the budget, so exactly ``budget`` candidates
    are asked in all, unless a stop rule ends the search before (:attr:`done`,
    :attr:`stop_rule`).

    Args:
        n_params: the search vector's length (``Elman.n_params(n_in, n_out, hidden=6)``).
        rng: the source of every random draw.
        population: candidates per generation (CMA-ES's lambda), at least 2.
        budget: evaluations in all, at least 1.
        novelty_step: see :func:`novelty_weight`.
        k: neighbours of the novelty, at least 1.
        rules: the stop rules (ARE's by default; :meth:`StopRules.off`: only the budget
            ends the search); kept as :attr:`rules`.
        sigma0: CMA-ES's initial step.
        bounds: (low, high) of every parameter.

    Raises:
        ValueError: a size, budget, step or count out of range (the message says which),
            ``rules`` that is not a :class:`StopRules`, bounds with low >= high.
        TypeError: ``rng`` is not a :class:`numpy.random.Generator`.
    """

    def __init__(self, n_params: int, rng: np.random.Generator, *, population: int = 50,
                 budget: int = 10000, novelty_step: float = 0.05, k: int = 15,
                 rules: StopRules = StopRules(), sigma0: float = 1.0,
                 bounds: tuple[float, float] = (-1.0, 1.0)) -> None:
        for name, value, least in (("n_params", n_params, 1), ("population", population, 2),
                                   ("budget", budget, 1), ("k", k, 1)):
            _whole(name, value, least)
        #: the stop rules
        self.rules = check_rules(rules)
        novelty_weight(0, step=novelty_step)  # checks the step
        if not (math.isfinite(sigma0) and sigma0 > 0):
            raise ValueError(f"sigma0 must be a positive number, got {sigma0}")
        low, high = (float(b) for b in bounds)
        if not low < high:
            raise ValueError(f"bounds must be (low, high) with low < high, got {bounds}")
        if not isinstance(rng, np.random.Generator):
            raise TypeError("rng must be a numpy.random.Generator "
                            f"(numpy.random.default_rng(seed)), got {type(rng).__name__}")
        self.n_params, self.budget, self.k = int(n_params), int(budget), int(k)
        self.novelty_step, self.sigma0 = float(novelty_step), float(sigma0)
        self.bounds = (low, high)
        self._rng = rng
        self.population = int(population)
        self.restarts_done = 0
        #: the rule that ended the search (None while it goes on)
        self.stop_rule: str | None = None
        # the watched score of the current CMA-ES's last generations (stagnation)
        self._watched: deque[float] = deque(maxlen=max(1, self.rules.stagnation_generations))
        self.generation = 0
        self.evaluations = 0
        self._archive = np.zeros((0, 2))
        self._asked: NDArray[np.float64] | None = None
        self.best_score = -math.inf
        self.best_params: NDArray[np.float64] | None = None
        self._es = self._start()

    def _start(self) -> Any:
        """A fresh CMA-ES at a random mean, sampling from a child of the generator."""
        import cma  # here: it imports scipy.stats, a second every ``are`` command would pay

        low, high = self.bounds
        mean = self._rng.uniform(low, high, self.n_params)
        sampler = self._rng.spawn(1)[0]
        options = {
            "bounds": [low, high], "popsize": self.population, "seed": math.nan,
            "randn": lambda *shape: sampler.standard_normal(shape),
            "verbose": -9, "verb_log": 0, "verb_disp": 0,
            "maxiter": math.inf, "maxfevals": math.inf,
        }
        return cma.CMAEvolutionStrategy(mean, self.sigma0, options)

    # -- the loop -----------------------------------------------------------------------

    @property
    def done(self) -> bool:
        """Whether the search has ended: its budget is told, or a rule ended it
        (:attr:`stop_rule` says which)."""
        return self.stop_rule is not None

    @property
    def archive(self) -> NDArray[np.float64]:
        """The archived behaviours, (m, 2), oldest first (a copy)."""
        return self._archive.copy()

    def ask(self) -> NDArray[np.float64]:
        """The candidates of the next generation.

        Returns:
            (n, n_params) parameter vectors inside the bounds; n is the population, or
            what is left of the budget when that is less.

        Raises:
            RuntimeError: the search has ended, or the last generation was not told.
        """
        if self.done:
            raise RuntimeError(f"the search has ended ({self.stop_rule}) after "
                               f"{self.evaluations} of its {self.budget} evaluations")
        if self._asked is not None:
            raise RuntimeError("tell the results of the asked generation before asking again")
        asked = np.array(self._es.ask(), dtype=np.float64)
        self._asked = asked[:self.budget - self.evaluations]
        return self._asked.copy()

    def tell(self, scores: ArrayLike, behaviours: ArrayLike) -> GenerationRecord:
        """Take the results of the asked generation.

        Args:
            scores: (n,) each candidate's task score, finite (0 for a failed episode).
            behaviours: (n, 2) each one's final position normalised by the arena's
                extent; a row of NaN for a candidate without one.

        Returns:
            the generation's record.

        Raises:
            RuntimeError: nothing was asked.
            ValueError: shapes that do not match the asked generation, non-finite scores,
                a behaviour row that is partly NaN or infinite.
        """
        if self._asked is None:
            raise RuntimeError("ask a generation before telling its results")
        n = len(self._asked)
        score = np.asarray(scores, dtype=np.float64)
        where = np.asarray(behaviours, dtype=np.float64)
        if score.shape != (n,) or where.shape != (n, 2):
            raise ValueError(f"expected {n} scores and ({n}, 2) behaviours, got shapes "
                             f"{score.shape} and {where.shape}")
        if not np.isfinite(score).all():
            raise ValueError("scores must be finite (tell 0 for a failed episode)")
        known = np.isfinite(where).all(axis=1)
        if not (known | np.isnan(where).all(axis=1)).all():
            raise ValueError("a behaviour must be two finite numbers, or two NaN for none")
        weight = novelty_weight(self.generation, step=self.novelty_step)
        novel = np.zeros(n)
        novel[known] = novelty(where[known], self._archive, k=self.k)
        values = np.where(known, weight * novel + (1.0 - weight) * score, 0.0)
        coins = self._rng.random(int(known.sum()))
        archived = np.zeros(n, dtype=bool)
        archived[known] = (novel[known] > ARCHIVE_NOVELTY) | (coins < ARCHIVE_PROBABILITY)
        self._archive = np.concatenate([self._archive, where[archived]])
        best = int(np.argmax(score))
        if score[best] > self.best_score:
            self.best_score, self.best_params = float(score[best]), self._asked[best].copy()
        self.evaluations += n
        asked_with, restarted = self.population, False
        rule: str | None
        if self.rules.target is not None and score[best] >= self.rules.target:
            rule = self.stop_rule = "solved"
        elif self.evaluations >= self.budget:  # a cut last generation ends here too
            rule = self.stop_rule = "budget"
        else:
            self._es.tell(list(self._asked), list(-values))
            rule = self._restart_rule(score, where[known])
        if rule is not None and self.stop_rule is None:
            if not self.rules.ipop:
                restarted = True
            elif self.population < self.rules.max_population:
                self.population = min(2 * self.population, self.rules.max_population)
                restarted = True
            else:  # IPOP at its maximum population: the search ends
                self.stop_rule = rule
            if restarted:
                self.restarts_done += 1
                self._watched.clear()
                self._es = self._start()
        record = GenerationRecord(
            generation=self.generation, evaluations=self.evaluations, novelty_weight=weight,
            scores=score, novelty=novel, values=values, archived=archived,
            best_score=float(score[best]), mean_score=float(score.mean()),
            best_so_far=self.best_score, archive_size=len(self._archive),
            population=asked_with, restarted=restarted, rule=rule)
        self._asked = None
        self.generation += 1
        return record

    def _restart_rule(self, scores: NDArray[np.float64], behaviours: NDArray[np.float64]
                      ) -> str | None:
        """The first restart rule (stagnation, collapse, cma) that a whole generation told
        to CMA-ES fires; None: none.

        Args:
            scores: (n,) its task scores.
            behaviours: (m, 2) its known behaviours.
        """
        rules = self.rules
        if rules.stagnation_generations:
            self._watched.append(float(scores.max() if rules.stagnation_of == "best"
                                       else scores.mean()))
            if len(self._watched) == rules.stagnation_generations and \
                    max(self._watched) - min(self._watched) <= rules.stagnation_tolerance:
                return "stagnation"
        if rules.collapse_std is not None and len(behaviours) >= 2 and \
                bool(np.all(behaviours.std(axis=0) <= rules.collapse_std)):
            return "collapse"
        if self._es.stop():
            return "cma"
        return None
