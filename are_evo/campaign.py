"""A campaign: the paper's whole protocol over replicates of MEHK and MEFC, as one call.

For every method and replicate, :func:`run_campaign` evolves a run
(``DIR/<method>-<rr>/run.db``, :func:`are_evo.evolution.evolve`), re-scores its fittest
designs on fresh seeds under the controllers the campaign names, if any
(:func:`are_evo.evolution.rescore`: the confirmation's endpoint and cross-evaluation),
selects its three picks
(``selection.json``, :func:`are_evo.downstream.select_and_export`) and trains each pick on every
downstream task with NCMA-ES (``train.db`` beside the run, :func:`are_evo.downstream.train`).
``DIR/campaign.json`` holds the configuration; every step resumes where it stopped, so the
same call (or ``are campaign DIR``) continues a stopped campaign.

A :class:`CampaignConfig` holds the configuration of its runs (a
:class:`~are_evo.evolution.RunConfig`) and of their trainings (a
:class:`~are_evo.downstream.TrainConfig`); each run takes its method and its
replicate as seed from the campaign. ``campaign.json`` version 5 (this one) stores them
as two objects, ``run`` and ``train``, beside the campaign's own fields; version 4, the
same without the first seed and the re-scoring, reads with seeds from 1 and no
re-scoring. The versions before it stored their fields flat
(:data:`FLAT_FIELDS`) and still read: version 1, written before NCMA-ES's stop rules,
reads with the rules off, as its runs were trained; version 3 added the physics step, and
a file written before it reads with ``timestep`` None: such a campaign can be read, not
continued (its runs ran on the former physics).
"""

from __future__ import annotations

import functools
import json
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from types import SimpleNamespace
from typing import TYPE_CHECKING, Any

from are_design.jsonio import load_json
from are_evo.downstream import (
    DOWNSTREAM_TASKS,
    StopRules,
    TrainConfig,
    TrainDatabase,
    parse_tasks,
)
from are_evo.downstream._selection import (
    PICK_NAMES,
    SELECTION_FILENAME,
    Selection,
    default_threshold,
)
from are_evo.downstream._train_database import FILENAME as TRAIN_FILENAME
from are_evo.evolution import RunConfig, RunSummary, check_kept
from are_evo.evolution._ame import METHODS, rescore_drive
from are_evo.evolution._database import FILENAME as RUN_FILENAME
from are_evo.evolution._rescore_summary import RESCORE_CONTROLLERS
from are_evo.executors import Executor, opened_executor
from are_evo.options import MAX_SEED
from exports.files import write_text_atomic

if TYPE_CHECKING:  # the driver's modules are imported by run_campaign (--help loads none)
    from are_evo.downstream import JobResult, TrainProgress
    from are_evo.evolution import RescoreRow, Rescoring, RunProgress

#: The campaign's configuration file in its directory.
__all__ = ["CampaignConfig", "CampaignStep", "run_campaign", "stored_campaign"]

FILENAME = "campaign.json"
FORMAT = "are-campaign"
VERSION = 5
#: The fields of the flat layout (``campaign.json`` versions 1 to 3, and the options of
#: ``are campaign``) that belong to the runs' or the trainings' configuration:
#: flat name -> (``run`` or ``train``, the field there). ``timestep`` is both's.
FLAT_FIELDS: dict[str, tuple[str, str]] = {
    "budget": ("run", "budget"), "population": ("run", "population"),
    "duration": ("run", "duration"), "train_budget": ("train", "budget"),
    "train_population": ("train", "population"), "novelty_step": ("train", "novelty_step"),
    **{name: ("train", name) for name in StopRules().stop_rules()}}
#: The configurations a campaign holds (its fields ``run`` and ``train``), and the fields
#: of each that every run sets itself (its method, its replicate as seed).
_PARTS = {"run": ("method", "seed"), "train": ("seed",)}


#: The list fields of a campaign: the names each may hold, and whether it may be empty.
LIST_FIELDS: dict[str, tuple[tuple[str, ...], bool]] = {
    "methods": (tuple(METHODS), False), "tasks": (DOWNSTREAM_TASKS, False),
    "rescore": (RESCORE_CONTROLLERS, True)}


def check_names(name: str, values: tuple[str, ...]) -> None:
    """Refuse a list field's value unless it is distinct names among its known ones
    (:data:`LIST_FIELDS`).

    Args:
        name: the field (``methods``, ``tasks`` or ``rescore``).
        values: its names.

    Raises:
        ValueError: ``NAME A,B: expected distinct names among ...``.
    """
    known, empty = LIST_FIELDS[name]
    if any(v not in known for v in values) or not (values or empty) \
            or len(set(values)) != len(values):
        raise ValueError(f"{name} {','.join(values)}: expected distinct names among "
                         f"{', '.join(known)}")


def parse_names(name: str, text: str) -> tuple[str, ...]:
    """A list field's names read from their text: comma-separated; ``tasks`` as
    :func:`are_evo.downstream.parse_tasks` reads them, ``rescore`` ``none`` for none.

    Args:
        name: the field (a key of :data:`LIST_FIELDS`).
        text: its text, as the option takes it.

    Returns:
        the names, in the text's order.

    Raises:
        ValueError: names that :func:`check_names` refuses (tasks: ``argument
            tasks=TEXT: expected ...``).
    """
    if name == "tasks":
        return parse_tasks(text)
    names = () if name == "rescore" and text.strip() == "none" else tuple(
        m.strip() for m in text.split(",") if m.strip())
    check_names(name, names)
    return names


def parse_thresholds(text: str) -> dict[str, float]:
    """Selection thresholds read from their text: ``METHOD=VALUE`` pairs, comma-separated
    (``mehk=0.4,mefc=0.2``), each value in [0, 1]; which methods they name is checked
    against the campaign's (:class:`CampaignConfig`).

    Args:
        text: the pairs, as ``--thresholds`` takes them.

    Returns:
        method -> threshold.

    Raises:
        ValueError: ``argument thresholds=TEXT: expected ...``: not pairs, a method
            named twice, or a value outside [0, 1].
    """
    try:
        pairs = [(m.strip(), float(t))
                 for m, t in (item.split("=") for item in text.split(","))]
    except ValueError:
        raise ValueError(f"argument thresholds={text}: expected METHOD=VALUE pairs, e.g. "
                         "mehk=0.4,mefc=0.2") from None
    thresholds = dict(pairs)
    if len(thresholds) != len(pairs):
        raise ValueError(f"argument thresholds={text}: expected one value per method")
    if not all(0 <= t <= 1 for t in thresholds.values()):
        raise ValueError(f"argument thresholds={text}: expected values in [0, 1]")
    return thresholds


def check_plan(methods: tuple[str, ...], replicates: int, first_seed: int) -> None:
    """Refuse the runs a campaign plans unless they are distinct known methods
    (:func:`check_names`), at least one replicate and seeds within [0, 2**63 - 1].

    Args:
        methods: the campaign's methods.
        replicates: its runs per method.
        first_seed: the first replicate's seed.

    Raises:
        ValueError: what is wrong, naming the field.
    """
    check_names("methods", methods)
    if isinstance(replicates, bool) or not isinstance(replicates, int) or replicates < 1:
        raise ValueError(f"replicates must be a whole number of at least 1, got "
                         f"{replicates!r}")
    last = MAX_SEED - replicates + 1
    if isinstance(first_seed, bool) or not isinstance(first_seed, int) \
            or not 0 <= first_seed <= last:
        raise ValueError(f"first_seed must be a whole number in [0, {last}], got "
                         f"{first_seed!r}")


def run_plan(methods: tuple[str, ...], replicates: int, first_seed: int
             ) -> list[tuple[str, int, str]]:
    """Every run of a campaign as (method, replicate, folder name), replicate-major.

    Replicates come first so that a campaign stopped half-way has as many finished runs
    of each method.

    Args:
        methods: the campaign's methods.
        replicates: its runs per method.
        first_seed: the first replicate's seed (each replicate's seed is its number).

    Returns:
        the runs, folders named ``METHOD-RR`` (``mehk-06``).
    """
    return [(method, r, f"{method}-{r:02d}") for r in
            range(first_seed, first_seed + replicates) for method in methods]


@dataclass(frozen=True)
class CampaignConfig:
    """What decides a campaign's results.

    Attributes:
        replicates: runs per method (the paper: 30).
        first_seed: the first replicate's seed: the replicates are seeded ``first_seed``,
            ``first_seed + 1``, ..., and named by it (``mehk-06`` from 6; the
            confirmation's seeds are 6 to 15, since the earlier campaign took 1 to 5).
        methods: the evolution methods, in order (``mehk``, ``mefc``).
        thresholds: the selection's fitness threshold per method; None: the paper's (0.4
            MEHK, 0.2 MEFC), scaled by ``run.duration / 1200`` when episodes are shorter,
            since a shorter episode explores less of the arena (see :meth:`threshold`).
        tasks: the downstream tasks every pick is trained on.
        rescore: the controllers (:data:`~are_evo.evolution.RESCORE_CONTROLLERS`) each
            run's fittest designs are re-scored under once it is evolved, in order; empty:
            none.
        rescore_top: how many of a run's fittest designs are re-scored.
        rescore_seeds: the fresh seeds each of them is re-scored on.
        run: the configuration of every run (the paper's: 10000 counted evaluations, a
            population of 100, 1200 s episodes); its ``method`` and ``seed`` are not
            used: each run takes its method and its replicate (:meth:`run_config`).
        train: the configuration of every training (the paper's budget and population,
            ARE's stop rules); its ``seed`` is not used: each training takes its
            replicate (:meth:`train_config`).

    Raises:
        ValueError: a replicate count below 1, a first seed outside [0, 2**63 - 1 -
            replicates], re-scoring counts below 1, an unknown method, task or
            controller, repeated names,
            thresholds that are not one value in [0, 1] per method, ``run`` or ``train``
            of another type, or a physics step that differs between them.
    """

    # the help sentences of the fields' options (``{default}``: ``default VALUE``;
    # are_evo.cli.common.field_help); ``run`` and ``train`` hold their fields' own, and
    # theirs (by field) the campaign's sentences where those differ
    replicates: int = field(default=30, metadata={"help": "runs per method ({default})"})
    first_seed: int = field(default=1, metadata={
        "help": "the first replicate's seed; the others follow it ({default})"})
    methods: tuple[str, ...] = field(default=("mehk", "mefc"), metadata={
        "help": "comma-separated methods ({default})"})
    thresholds: dict[str, float] | None = field(default=None, metadata={
        "help": "selection fitness thresholds, e.g. {thresholds} (default: those, scaled by "
                "duration/1200 for episodes shorter than 1200 s)"})
    tasks: tuple[str, ...] = field(default=DOWNSTREAM_TASKS, metadata={
        "help": "downstream tasks, comma-separated or all (default all)"})
    rescore: tuple[str, ...] = field(default=(), metadata={
        "help": "after each evolution, re-score the run's fittest designs on fresh seeds "
                "under these controllers, comma-separated: own, hk, fixed, scripted "
                "(default none)"})
    rescore_top: int = field(default=5, metadata={
        "help": "designs per run re-scored ({default})"})
    rescore_seeds: int = field(default=5, metadata={
        "help": "fresh seeds per re-scored design ({default})"})
    run: RunConfig = field(default_factory=RunConfig, metadata={"help": {
        "budget": "counted evaluations per run ({default})",
        "population": "evolution population ({default})",
        "duration": "simulated seconds per evolution episode ({default})"}})
    train: TrainConfig = field(default_factory=TrainConfig, metadata={"help": {
        "budget": "NCMA-ES evaluations per pick and task ({default})",
        "novelty_step": "novelty weight moved to the score per generation ({default})"}})

    def __post_init__(self) -> None:
        check_plan(self.methods, self.replicates, self.first_seed)
        for name in ("rescore_top", "rescore_seeds"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be a whole number of at least 1, got "
                                 f"{value!r}")
        for name in ("tasks", "rescore"):
            check_names(name, getattr(self, name))
        if self.thresholds is not None and (
                set(self.thresholds) != set(self.methods)
                or not all(0 <= t <= 1 for t in self.thresholds.values())):
            given = ",".join(f"{m}={t:g}" for m, t in self.thresholds.items())
            raise ValueError(f"thresholds {given}: give one value in [0, 1] for "
                             f"each method ({', '.join(self.methods)})")
        for name, kind in (("run", RunConfig), ("train", TrainConfig)):
            if not isinstance(getattr(self, name), kind):
                raise ValueError(f"{name} must be a {kind.__name__}, got "
                                 f"{type(getattr(self, name)).__name__}")
        if self.run.timestep != self.train.timestep:
            raise ValueError(f"run.timestep {self.run.timestep} and train.timestep "
                             f"{self.train.timestep} differ: a campaign runs one physics; "
                             "give both the same step")

    @property
    def timestep(self) -> float | None:
        """The physics step of every episode, s (None for a campaign written before
        campaigns recorded it)."""
        return self.run.timestep

    def threshold(self, method: str) -> float:
        """The selection's fitness threshold for a method's runs."""
        if self.thresholds is not None:
            return self.thresholds[method]
        return default_threshold(method, self.run.duration)

    def runs(self) -> list[tuple[str, int, str]]:
        """Every run of the campaign as (method, replicate, folder name)
        (:func:`run_plan`)."""
        return run_plan(self.methods, self.replicates, self.first_seed)

    def rescore_episodes(self, method: str) -> int:
        """The re-evaluations of one run of ``method``: :attr:`rescore_top` designs on
        :attr:`rescore_seeds` seeds under each distinct controller (``own`` is MEHK's
        ``hk``, so MEHK's ``own,hk`` is one)."""
        drives = {rescore_drive(c, method) for c in self.rescore}
        return self.rescore_top * self.rescore_seeds * len(drives)

    def run_config(self, method: str, replicate: int) -> RunConfig:
        """The configuration of the run of a method and replicate: :attr:`run` with that
        method, seeded with the replicate."""
        return replace(self.run, method=method, seed=replicate)

    def train_config(self, replicate: int) -> TrainConfig:
        """The configuration of a replicate's training: :attr:`train` seeded with the
        replicate."""
        return replace(self.train, seed=replicate)

    def flat(self) -> dict[str, Any]:
        """The configuration in the flat layout (the options of ``are campaign``): the
        campaign's own fields, :data:`FLAT_FIELDS` and ``timestep``."""
        own = {f.name: getattr(self, f.name) for f in fields(self)
               if f.name not in _PARTS}
        return {**own, "timestep": self.timestep,
                **{k: getattr(getattr(self, part), name)
                   for k, (part, name) in FLAT_FIELDS.items()}}

    @classmethod
    def from_flat(cls, values: Mapping[str, Any]) -> CampaignConfig:
        """A configuration from values in the flat layout (:meth:`flat`'s names; those
        left out keep their defaults).

        Raises:
            ValueError: unknown names, or values the configurations refuse.
        """
        own = {f.name for f in fields(cls) if f.name not in _PARTS}
        unknown = set(values) - own - set(FLAT_FIELDS) - {"timestep"}
        if unknown:
            raise ValueError(f"unknown campaign fields {sorted(unknown)}")
        parts: dict[str, dict[str, Any]] = {"run": {}, "train": {}}
        for k, (part, name) in FLAT_FIELDS.items():
            if k in values:
                parts[part][name] = values[k]
        if "timestep" in values:
            parts["run"]["timestep"] = parts["train"]["timestep"] = values["timestep"]
        return cls(**{k: v for k, v in values.items() if k in own},
                   run=RunConfig(**parts["run"]), train=TrainConfig(**parts["train"]))

    @staticmethod
    def parse_flat(values: Mapping[str, Any]) -> dict[str, Any]:
        """Values in the flat layout (:meth:`flat`'s names) with the texts of the list
        fields parsed: ``methods`` (comma-separated), ``tasks``
        (:func:`are_evo.downstream.parse_tasks`) and ``thresholds``
        (``METHOD=VALUE`` pairs, comma-separated: ``mehk=0.4,mefc=0.2``); the other values,
        and list fields that are not texts, as given.

        Args:
            values: flat values by name.

        Returns:
            the values, parsed.

        Raises:
            ValueError: names that :func:`parse_names` refuses, or thresholds that
                :func:`parse_thresholds` does.
        """
        parsed = dict(values)
        for name in LIST_FIELDS:
            if isinstance(parsed.get(name), str):
                parsed[name] = parse_names(name, parsed[name])
        if isinstance(parsed.get("thresholds"), str):
            parsed["thresholds"] = parse_thresholds(parsed["thresholds"])
        return parsed

    @classmethod
    def for_directory(cls, directory: str | Path, values: Mapping[str, Any]
                      ) -> CampaignConfig | None:
        """The configuration of a new campaign in ``directory`` from flat values (those
        left out keep their defaults); for a campaign whose ``campaign.json`` exists,
        None once the values are checked against it.

        Args:
            directory: the campaign's directory.
            values: flat values by name (:meth:`from_flat`; texts read by :meth:`parse_flat`).

        Returns:
            the new campaign's configuration, or None for an existing campaign.

        Raises:
            ValueError: texts :meth:`parse_flat` refuses, a ``campaign.json`` that cannot
                be read (the message names it), a value differing from the stored one
                (:class:`~are_evo.evolution.KeptConfigError`), values the configuration
                refuses (``argument config: ...``).
        """
        values = cls.parse_flat(values)
        stored = stored_campaign(directory)
        if stored is not None:
            check_kept(values, SimpleNamespace(**stored.flat()), "campaign",
                       continued="continued")
            return None
        try:
            return cls.from_flat(values)
        except ValueError as exc:
            raise ValueError(f"argument config: {exc}") from None

    def to_json(self) -> str:
        """The configuration document of ``campaign.json`` (version 5)."""
        parts = {name: {k: v for k, v in asdict(getattr(self, name)).items()
                        if k not in skip} for name, skip in _PARTS.items()}
        own = {f.name: getattr(self, f.name) for f in fields(self) if f.name not in _PARTS}
        return json.dumps({"format": FORMAT, "version": VERSION, **own, **parts},
                          indent=1) + "\n"

    @classmethod
    def from_json(cls, text: str) -> CampaignConfig:
        """The configuration of a ``campaign.json`` document, of any version.

        Raises:
            ValueError: not a campaign document, or values the configurations refuse.
        """
        values, version = _document(text)
        for name in ("methods", "tasks", "rescore"):
            if name in values:
                values[name] = tuple(values[name])
        try:
            if version in (4, VERSION):  # version 4: no first seed, no re-scoring: defaults
                run, train = values.pop("run"), values.pop("train")
                return cls(**values, run=RunConfig.from_dict(run),
                           train=TrainConfig(**train))
            values = {"timestep": None, **values}  # before version 3: the former physics
            if version == 1:  # before the stop rules: trained without them
                values = {**StopRules.off().stop_rules(), **values}
            return cls.from_flat(values)
        except (TypeError, KeyError) as exc:
            raise ValueError(f"malformed campaign file ({exc})") from None


def _document(text: str) -> tuple[dict[str, Any], int]:
    """A ``campaign.json`` document's values (all but its format and version) and its
    version, refused (ValueError) unless it is a campaign document of a version read."""
    doc: dict[str, Any] = load_json(text)  # its FormatError is a ValueError
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise ValueError(f"not a campaign file (format {FORMAT!r} expected)")
    version = doc.get("version")
    if not isinstance(version, int) or version not in range(1, VERSION + 1):
        raise ValueError(f"campaign file version {version!r}: this toolkit reads "
                         f"versions 1 to {VERSION}")
    return {k: v for k, v in doc.items() if k not in ("format", "version")}, version


@dataclass(frozen=True)
class CampaignStep:
    """Where a campaign stands, given to :func:`run_campaign`'s ``on_step``.

    Attributes:
        phase: ``evolve`` (a run starts, or resumes), ``evolved`` (its budget is
            counted), ``rescore`` (a re-scoring of its designs starts, or continues;
            one per controller of :attr:`CampaignConfig.rescore`), ``rescored`` (it is
            done), ``selected`` (its picks were just made; a run whose
            ``selection.json`` exists skips it), ``train`` (its training starts, or
            resumes) or ``trained`` (its training is done).
        number: the run's place in :meth:`CampaignConfig.runs` (1, 2, ...).
        total: the campaign's runs.
        method: the run's method.
        replicate: its replicate (its seed).
        run_dir: its directory.
        summary: the run's summary (from ``evolved`` on).
        controller: the re-scoring's controller (``rescore``, ``rescored``).
        rescoring: its re-evaluations (``rescored``).
        selection: the picks made (``selected``).
        jobs: the training's jobs (from ``train`` on).
        train_config: the training's configuration (from ``train`` on).
        workers: evaluations at once (from ``train`` on).
        results: each job as finally recorded (``trained``).
    """

    phase: str
    number: int
    total: int
    method: str
    replicate: int
    run_dir: Path
    summary: RunSummary | None = None
    controller: str | None = None
    rescoring: Rescoring | None = None
    selection: Selection | None = None
    jobs: int = 0
    train_config: TrainConfig | None = None
    workers: int = 0
    results: tuple[JobResult, ...] = ()


def run_campaign(directory: str | Path, config: CampaignConfig | None = None, *,
                 executor: Executor | str = "process", workers: int | None = None,
                 address: str | None = None,
                 on_step: Callable[[CampaignStep], None] | None = None,
                 on_record: Callable[[RunProgress | TrainProgress], None] | None = None,
                 on_rescore: Callable[[RescoreRow, int, int], None] | None = None
                 ) -> list[CampaignStep]:
    """Evolve, select and train every run of a campaign, or continue a stopped one.

    Every step resumes what it finds: a run whose ``run.db`` exists is resumed, one with
    a ``selection.json`` keeps its picks, a training whose ``train.db`` exists is
    resumed. Ctrl-C (KeyboardInterrupt) is passed on as :func:`~are_evo.evolution.evolve` and
    :func:`~are_evo.downstream.train` pass it, everything finished being saved.

    Args:
        directory: the campaign directory (created if needed).
        config: the configuration of a new campaign (default :class:`CampaignConfig`'s:
            the paper's); for a campaign whose ``campaign.json`` exists, None keeps the
            stored one, and one given must equal it.
        executor: where evaluations run: an :class:`~are_evo.executors.Executor` (left
            open), or a name for :func:`~are_evo.executors.make_executor` (started with
            ``workers`` and ``address`` once for the whole campaign, closed here).
        workers: the worker count, with an executor name.
        address: the Ray cluster to join, with ``executor="ray"``.
        on_step: called at each step of each run with a :class:`CampaignStep`.
        on_record: the runs' and trainings' progress (:func:`~are_evo.evolution.evolve`'s and
            :func:`~are_evo.downstream.train`'s ``on_record``).
        on_rescore: the re-scorings' progress (:func:`~are_evo.evolution.rescore`'s
            ``on_record``).

    Returns:
        the ``trained`` step of every run, in :meth:`CampaignConfig.runs` order.

    Raises:
        ValueError: ``directory`` is a file, a ``campaign.json`` that cannot be read or
            holds another configuration, a campaign written before campaigns recorded
            their physics step, a run whose selection finds no design above its
            threshold (lower the campaign's ``thresholds``), or what
            :func:`~are_evo.evolution.evolve` and :func:`~are_evo.downstream.train` refuse.
        DatabaseError: a run or training database that cannot be read.
        KeyboardInterrupt: passed on once the run or training is marked stopped.
    """
    from are_evo.downstream._training import in_flight_limit

    directory = Path(directory)
    config = _open_campaign(directory, config)
    runs = config.runs()
    done = []
    if workers is not None:  # more than a run's budget or a training's jobs would wait
        workers = min(workers, max(config.run.budget, in_flight_limit(
            config.train, len(PICK_NAMES) * len(config.tasks))))
    # an executor made here is closed here, abandoning its calls on an exception
    with opened_executor(executor, workers, address) as pool:
        for number, (method, replicate, name) in enumerate(runs, 1):
            step = functools.partial(_step, on_step, number=number, total=len(runs),
                                     method=method, replicate=replicate,
                                     run_dir=directory / name)
            done.append(_run(directory / name, method, replicate, config, pool, step,
                             on_record, on_rescore))
    return done


def stored_campaign(directory: str | Path) -> CampaignConfig | None:
    """The configuration in ``directory/campaign.json``, of any version; None where there
    is none.

    Raises:
        ValueError: a ``campaign.json`` that cannot be read (the message names it).
    """
    path = Path(directory) / FILENAME
    if not path.exists():
        return None
    try:
        return CampaignConfig.from_json(path.read_text())
    except (OSError, ValueError) as exc:
        raise ValueError(f"{path}: {exc}") from None


def stored_run_plan(directory: str | Path) -> list[tuple[str, int, str]] | None:
    """The runs ``directory/campaign.json`` plans (:func:`run_plan`), read without building
    its configuration (which builds each run's task, and so loads the simulator): for a
    status. None where there is no ``campaign.json``.

    Raises:
        ValueError: a ``campaign.json`` that cannot be read, or whose methods, replicates
            or first seed :func:`check_plan` refuses (the message names it).
    """
    path = Path(directory) / FILENAME
    if not path.exists():
        return None
    try:
        values, _ = _document(path.read_text())
        stored, replicates = values["methods"], values["replicates"]
        if not isinstance(stored, list):
            raise ValueError(f"methods must be a list of names, got {stored!r}")
        methods, first_seed = tuple(stored), values.get("first_seed", 1)  # before v5: 1
        check_plan(methods, replicates, first_seed)
    except KeyError as exc:
        raise ValueError(f"{path}: malformed campaign file (no {exc})") from None
    except (OSError, ValueError) as exc:
        raise ValueError(f"{path}: {exc}") from None
    return run_plan(methods, replicates, first_seed)


def _open_campaign(directory: str | Path, config: CampaignConfig | None = None
                  ) -> CampaignConfig:
    """A campaign's configuration: the one its ``campaign.json`` holds (checked against
    ``config``), or ``config`` written there as a new campaign's; refused as
    :func:`run_campaign` says of ``directory``, ``campaign.json`` and the physics step."""
    directory = Path(directory)
    path = directory / FILENAME
    if directory.exists() and not directory.is_dir():
        raise ValueError(f"{directory}: is a file, expected a campaign directory")
    stored = stored_campaign(directory)
    if stored is not None:
        if config is not None and config != stored:
            given, kept = config.flat(), stored.flat()
            differ = [f"{k} {v!r} (stored {kept[k]!r})" for k, v in given.items()
                      if kept[k] != v]
            raise ValueError(f"{path}: a continued campaign keeps its configuration; given "
                             + ", ".join(differ or ["another run or train configuration"]))
        config = stored
    else:
        config = config or CampaignConfig()
        directory.mkdir(parents=True, exist_ok=True)
        write_text_atomic(path, config.to_json())
    if config.timestep is None:
        from are_evo.evolution._evaluation import unrecorded_physics

        raise ValueError(unrecorded_physics(path, "campaign"))
    return config


def _run(run_dir: Path, method: str, replicate: int, config: CampaignConfig,
         pool: Executor, step: Callable[..., CampaignStep],
         on_record: Callable[[Any], None] | None,
         on_rescore: Callable[[RescoreRow, int, int], None] | None) -> CampaignStep:
    """One run of the campaign: evolve, re-score, select, train, each step given to
    ``step``; its ``trained`` step."""
    from are_evo.downstream import run_jobs, select_and_export, train
    from are_evo.evolution import evolve, rescore

    step("evolve")
    summary = evolve(run_dir, config.run_config(method, replicate), executor=pool,
                     resume=(run_dir / RUN_FILENAME).exists(), on_record=on_record)
    step("evolved", summary=summary)
    for controller in config.rescore:  # re-evaluations recorded before are kept
        step("rescore", summary=summary, controller=controller)
        rescoring = rescore(run_dir, top=config.rescore_top, seeds=config.rescore_seeds,
                            controller=controller, executor=pool, on_record=on_rescore)
        step("rescored", summary=summary, controller=controller, rescoring=rescoring)
    if not (run_dir / SELECTION_FILENAME).exists():
        try:
            selection = select_and_export(run_dir, threshold=config.threshold(method)).selection
        except ValueError as exc:
            raise ValueError(f"{run_dir}: {exc}; lower the campaign's thresholds") from None
        step("selected", summary=summary, selection=selection)
    resume = (run_dir / TRAIN_FILENAME).exists()
    if resume:
        with TrainDatabase.open(run_dir / TRAIN_FILENAME, readonly=True) as database:
            count = len(database.jobs())
        jobs = None
    else:
        jobs = run_jobs(run_dir, config.tasks)
        count = len(jobs)
    train_config = config.train_config(replicate)
    training = {"summary": summary, "jobs": count, "workers": pool.workers,
                "train_config": train_config}
    step("train", **training)
    results = train(run_dir, jobs, train_config, executor=pool, resume=resume,
                    on_record=on_record)
    return step("trained", **training, results=tuple(results))


def _step(on_step: Callable[[CampaignStep], None] | None, phase: str,
          **details: Any) -> CampaignStep:
    """A step made and given to ``on_step``."""
    made = CampaignStep(phase, **details)
    if on_step is not None:
        on_step(made)
    return made
