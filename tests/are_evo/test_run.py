"""are_evo.evolution._run: a run as one library call (create, resume, interrupt, summarise)."""

import re

import pytest

from are_design.physics import TIMESTEP
from are_evo.evolution import RunConfig, RunDatabase, evolve, run_config
from are_evo.executors import SerialExecutor

CONFIG = RunConfig(budget=4, population=2, duration=2.0, seed=3)


class Refusing(SerialExecutor):
    """An executor that must not be used."""

    def submit(self, fn, /, *args, **kwargs):
        raise AssertionError("nothing should be evaluated")


def test_a_new_run_to_its_budget(tmp_path):
    seen = []
    summary = evolve(tmp_path / "run", CONFIG, executor=SerialExecutor(),
                     on_record=seen.append)
    assert summary.counted == 4 and summary.info.status == "finished" and summary.finished
    assert seen[0].last is None and seen[0].counted == 0 and not seen[0].resumed
    assert all(state.last is not None for state in seen[1:])
    assert seen[-1].counted == 4 and seen[-1].done and seen[-1].best is not None
    assert run_config(tmp_path / "run") == CONFIG


def test_a_mefc_are_run_evaluates_with_its_runs_weight_and_bias(tmp_path):
    """The driver hands every evaluation the run's controller_params (none is refused
    as failed), and the same seed gives the same run."""
    config = RunConfig(method="mefc-are", budget=4, population=2, duration=2.0, seed=3)
    runs = []
    for name in ("a", "b"):
        evolve(tmp_path / name, config, executor=SerialExecutor())
        with RunDatabase.open(tmp_path / name / "run.db", readonly=True) as database:
            runs.append(database.counted_evaluations())
    assert len(runs[0]) and runs[0].ok.all()  # every counted one scored, none failed
    assert list(runs[0].fitness) == list(runs[1].fitness)


def test_interrupted_then_resumed_ends_as_the_uninterrupted_run(tmp_path):
    def stop_after_two(state):
        if state.counted == 2 and state.last is not None:
            raise KeyboardInterrupt

    whole = evolve(tmp_path / "whole", CONFIG, executor=SerialExecutor())
    with pytest.raises(KeyboardInterrupt):
        evolve(tmp_path / "cut", CONFIG, executor=SerialExecutor(), on_record=stop_after_two)
    with RunDatabase.open(tmp_path / "cut" / "run.db", readonly=True) as database:
        assert database.run_info().status == "interrupted" and database.counted() == 2
    resumed = evolve(tmp_path / "cut", executor=SerialExecutor(), resume=True)
    assert resumed.counted == whole.counted == 4 and resumed.info.status == "finished"
    with RunDatabase.open(tmp_path / "whole" / "run.db", readonly=True) as a, \
            RunDatabase.open(tmp_path / "cut" / "run.db", readonly=True) as b:
        assert [(r.id, r.fitness) for r in a.best(4, ok_only=False)] == \
            [(r.id, r.fitness) for r in b.best(4, ok_only=False)]


def test_a_finished_run_resumes_without_evaluating(tmp_path):
    evolve(tmp_path / "run", CONFIG, executor=SerialExecutor())
    seen = []
    summary = evolve(tmp_path / "run", executor=Refusing(), resume=True, on_record=seen.append)
    assert summary.counted == 4 and len(seen) == 1 and seen[0].done and seen[0].resumed


def test_refused_directories_and_configurations(tmp_path):
    evolve(tmp_path / "run", CONFIG, executor=SerialExecutor())
    with pytest.raises(ValueError, match="holds a run: pass resume=True"):
        evolve(tmp_path / "run", CONFIG, executor=Refusing())
    (tmp_path / "file").write_text("x")
    with pytest.raises(ValueError, match="is a file"):
        evolve(tmp_path / "file", CONFIG, executor=Refusing())
    other = RunConfig(budget=6, population=2, duration=2.0, seed=3)
    with pytest.raises(ValueError, match="keeps its configuration; given budget 6"):
        evolve(tmp_path / "run", other, executor=Refusing(), resume=True)


# -- trust: a custom task stored in a run is code, imported on resume only when trusted ---

TASK_MODULE = '''
import pathlib

pathlib.Path(__file__).with_suffix(".imported").touch()  # the proof that it ran

from are_sim.tasks import get_task


def small(*, duration=60.0):
    return get_task("explore", duration=duration)
'''


@pytest.fixture
def custom_run(tmp_path, monkeypatch):
    """A run of the custom task ``trust_me:small`` stopped after 2 of its 4 counted
    evaluations; the module is then forgotten (not in sys.modules, its proof removed)."""
    import importlib
    import sys

    (tmp_path / "trust_me.py").write_text(TASK_MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    importlib.invalidate_caches()
    sys.modules.pop("trust_me", None)
    config = RunConfig(budget=4, population=2, duration=2.0, seed=3, task="trust_me:small")

    def stop_after_two(state):
        if state.counted == 2 and state.last is not None:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        evolve(tmp_path / "run", config, executor=SerialExecutor(), on_record=stop_after_two)
    del sys.modules["trust_me"]
    proof = tmp_path / "trust_me.imported"
    proof.unlink()
    yield tmp_path / "run", config, proof
    sys.modules.pop("trust_me", None)


def test_resuming_a_custom_task_needs_trust(custom_run):
    import sys

    run_dir, config, proof = custom_run
    stored = run_config(run_dir)  # reads the configuration without importing the task
    assert stored == config and not stored.task_built
    assert not proof.exists() and "trust_me" not in sys.modules
    message = (f"{run_dir / 'run.db'}: the run's task 'trust_me:small' is code (a Python "
               "module); resuming imports it: pass task='trust_me:small' again in the "
               "configuration, or trust_task=True, if you trust it")
    with pytest.raises(ValueError) as refused:
        evolve(run_dir, executor=Refusing(), resume=True)
    assert str(refused.value) == message
    with pytest.raises(ValueError) as refused:  # a configuration read back is not a vouch
        evolve(run_dir, stored, executor=Refusing(), resume=True)
    assert str(refused.value) == message
    other = RunConfig(budget=4, population=2, duration=2.0, seed=3)  # explore
    with pytest.raises(ValueError, match="keeps its configuration; given task 'explore' "
                                         r"\(stored 'trust_me:small'\)"):
        evolve(run_dir, other, executor=Refusing(), resume=True)
    assert not proof.exists() and "trust_me" not in sys.modules
    with RunDatabase.open(run_dir / "run.db", readonly=True) as database:
        assert database.run_info().status == "interrupted" and database.counted() == 2


def test_trust_task_resumes_a_custom_task(custom_run):
    run_dir, _, proof = custom_run
    summary = evolve(run_dir, executor=SerialExecutor(), resume=True, trust_task=True)
    assert summary.counted == 4 and summary.info.status == "finished" and proof.exists()


def test_naming_the_task_again_resumes_it(custom_run):
    run_dir, config, proof = custom_run
    again = RunConfig(**config.to_dict())  # what --task trust_me:small builds: imports it
    assert again.task_built and proof.exists()
    summary = evolve(run_dir, again, executor=SerialExecutor(), resume=True)
    assert summary.counted == 4 and summary.info.status == "finished"


def test_a_task_planted_in_a_run_database_never_runs_unasked(tmp_path, monkeypatch):
    """A run directory someone sent: its stored task names a module that is on the path."""
    import json
    import sqlite3
    import sys

    (tmp_path / "planted.py").write_text(
        "import pathlib\npathlib.Path(__file__).with_suffix('.imported').touch()\n"
        "def factory(**options):\n    return 42\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "planted", raising=False)

    def stop_after_two(state):
        if state.counted == 2 and state.last is not None:
            raise KeyboardInterrupt

    evolve(tmp_path / "done", CONFIG, executor=SerialExecutor())
    with pytest.raises(KeyboardInterrupt):
        evolve(tmp_path / "run", CONFIG, executor=SerialExecutor(), on_record=stop_after_two)
    for run_dir in (tmp_path / "done", tmp_path / "run"):
        with sqlite3.connect(run_dir / "run.db") as db:
            db.execute("UPDATE run SET config = ?",
                       (json.dumps({**CONFIG.to_dict(), "task": "planted:factory"}),))
        db.close()
        assert run_config(run_dir).task == "planted:factory"
    # a finished run evaluates nothing: it resumes without importing anything
    assert evolve(tmp_path / "done", executor=Refusing(), resume=True).counted == 4
    with pytest.raises(ValueError, match="the run's task 'planted:factory' is code"):
        evolve(tmp_path / "run", executor=Refusing(), resume=True)
    assert "planted" not in sys.modules and not (tmp_path / "planted.imported").exists()
    with pytest.raises(ValueError, match=r"run\.db: task 'planted:factory': the factory "
                                         "returned int"):
        evolve(tmp_path / "run", executor=Refusing(), resume=True, trust_task=True)
    assert (tmp_path / "planted.imported").exists()  # trusted: imported, and checked


@pytest.mark.parametrize("task", ["planted:factory\nrm -rf /", "no colon", 5, ["x"]])
def test_a_malformed_stored_task_is_a_corrupt_configuration(tmp_path, task):
    import json
    import sqlite3

    from are_evo.evolution import DatabaseError

    evolve(tmp_path / "run", CONFIG, executor=SerialExecutor())
    with sqlite3.connect(tmp_path / "run" / "run.db") as db:
        db.execute("UPDATE run SET config = ?", (json.dumps({**CONFIG.to_dict(),
                                                             "task": task}),))
    db.close()
    for read in (lambda: run_config(tmp_path / "run"),
                 lambda: evolve(tmp_path / "run", executor=Refusing(), resume=True)):
        with pytest.raises(DatabaseError, match="corrupt run configuration") as refused:
            read()
        assert "\n" not in str(refused.value).replace("\\n", "")


def _forget_the_step(run_dir) -> None:
    """Make a run look as one made before runs recorded their physics step."""
    import json
    import sqlite3

    conn = sqlite3.connect(run_dir / "run.db")
    with conn:
        (text,) = conn.execute("SELECT config FROM run").fetchone()
        doc = json.loads(text)
        del doc["timestep"]
        conn.execute("UPDATE run SET config = ?", (json.dumps(doc),))
    conn.close()


def test_a_run_resumes_at_its_own_step_and_one_without_a_recorded_step_is_refused(tmp_path):
    """The step is part of the stored configuration: a resume with another is refused; a
    run stored without one (made before the toolkit recorded it) reads with None and is
    refused on resume, unless finished (nothing to evaluate)."""
    config = RunConfig(budget=4, population=2, duration=2.0, seed=3, timestep=0.01)

    def stop_after_two(state):
        if state.counted == 2 and state.last is not None:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        evolve(tmp_path / "cut", config, executor=SerialExecutor(), on_record=stop_after_two)
    assert run_config(tmp_path / "cut").timestep == 0.01
    with pytest.raises(ValueError, match=re.escape(f"timestep {TIMESTEP} (stored 0.01)")):
        evolve(tmp_path / "cut", RunConfig(budget=4, population=2, duration=2.0, seed=3),
               executor=Refusing(), resume=True)
    _forget_the_step(tmp_path / "cut")
    assert run_config(tmp_path / "cut").timestep is None
    with pytest.raises(ValueError, match="before the toolkit recorded its physics step"):
        evolve(tmp_path / "cut", executor=Refusing(), resume=True)
    evolve(tmp_path / "done", CONFIG, executor=SerialExecutor())
    _forget_the_step(tmp_path / "done")
    assert evolve(tmp_path / "done", executor=Refusing(), resume=True).counted == 4


def test_the_step_reaches_every_episode(tmp_path):
    """The driver hands the run's step to every evaluation."""
    from are_evo.evolution import evaluate
    from are_evo.evolution._run import drive

    seen = []

    def evaluator(genome_json, **options):
        seen.append(options["timestep"])
        return evaluate(genome_json, **options)

    config = RunConfig(budget=2, population=2, duration=1.0, seed=3, timestep=0.02)
    with RunDatabase.create(tmp_path / "run.db", config.to_dict(),
                            config.new_loop().state(), executor="serial",
                            workers=1) as database:
        drive(config.new_loop(), SerialExecutor(), database, config, evaluator=evaluator)
    assert seen == [0.02, 0.02]


def test_workers_are_capped_at_the_budget(tmp_path):
    seen = []
    evolve(tmp_path / "run", RunConfig(budget=2, population=2, duration=1.0, seed=3),
           executor="process", workers=50, on_record=seen.append)
    assert seen[0].workers == 2


def test_an_exported_robot_says_where_it_comes_from(tmp_path):
    """evaluation.json in every bundle of are best (and are select -o) names the run, the
    evaluation, its score and what replays its episode."""
    import json

    from are_evo.downstream import select_and_export
    from are_evo.evolution import episode_seed, export_best

    run_dir = tmp_path / "run"
    evolve(run_dir, CONFIG, executor=SerialExecutor())
    ((row, bundle),) = export_best(run_dir, tmp_path / "best", 1)
    doc = json.loads((bundle.directory / "evaluation.json").read_text())
    assert (doc["format"], doc["evaluation_id"], doc["fitness"]) == ("are-evaluation", row.id,
                                                                     row.fitness)
    assert doc["episode_seed"] == episode_seed(3, row.id) and doc["run"] == str(run_dir.resolve())
    assert (doc["method"], doc["task"], doc["duration"], doc["timestep"]) == (
        "mehk", "explore", 2.0, TIMESTEP) and "version" in doc["toolkit"]
    assert "evaluation.json" in bundle.files
    done = select_and_export(run_dir, tmp_path / "picks", threshold=0.0)
    for name, picked in done.bundles.items():
        doc = json.loads((picked.directory / "evaluation.json").read_text())
        assert doc["evaluation_id"] == done.selection.picks[name]
