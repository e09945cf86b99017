"""are_evo.run: a run as one library call (create, resume, interrupt, summarise)."""

import pytest

from are_evo.ame import RunConfig
from are_evo.database import RunDatabase
from are_evo.executors import SerialExecutor
from are_evo.run import evolve, run_config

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
    with pytest.raises(ValueError, match="holds a run: pass --resume"):
        evolve(tmp_path / "run", CONFIG, executor=Refusing())
    (tmp_path / "file").write_text("x")
    with pytest.raises(ValueError, match="is a file"):
        evolve(tmp_path / "file", CONFIG, executor=Refusing())
    other = RunConfig(budget=6, population=2, duration=2.0, seed=3)
    with pytest.raises(ValueError, match="keeps its configuration; given budget 6"):
        evolve(tmp_path / "run", other, executor=Refusing(), resume=True)
