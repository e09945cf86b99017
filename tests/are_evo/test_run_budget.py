"""A run's budget extended: evolve(resume=True, budget=N), recorded in the run database
with its history (are_evo.evolution._budget), the same evaluations as a run started with
that budget."""

import json
import sqlite3

import pytest

from are_evo.evolution import (
    DatabaseError,
    KeptConfigError,
    RunConfig,
    RunDatabase,
    evolve,
    plan_run,
    run_config,
)
from are_evo.executors import SerialExecutor
from are_evo.run_status import run_status

CONFIG = RunConfig(budget=4, population=2, duration=1.0, seed=5)
#: The columns of an evaluation row that change from one execution to the next.
TIMING = ("wall_time_s", "recorded_at", "worker")


def stored(run_dir):
    """A run's evaluation rows (but their timings), loop state (but its time) and
    configuration as its database holds them, read with sqlite3 alone."""
    with sqlite3.connect(run_dir / "run.db") as conn:
        conn.row_factory = sqlite3.Row
        rows = [{k: row[k] for k in row.keys() if k not in TIMING}
                for row in conn.execute("SELECT * FROM evaluation ORDER BY id")]
        (state,) = conn.execute("SELECT ame FROM state").fetchone()
        (config,) = conn.execute("SELECT config FROM run").fetchone()
    return rows, state, json.loads(config)


@pytest.fixture(scope="module")
def budget_7(tmp_path_factory):
    """A run started with budget 7, as stored."""
    run_dir = tmp_path_factory.mktemp("whole") / "run"
    evolve(run_dir, RunConfig(**{**CONFIG.to_dict(), "budget": 7}), executor="serial")
    return stored(run_dir)


def test_a_finished_run_extended_evaluates_what_a_longer_run_does(tmp_path, budget_7):
    run_dir = tmp_path / "run"
    evolve(run_dir, CONFIG, executor="serial")
    before = stored(run_dir)
    assert "extensions" not in before[2]  # a run never extended stores what it did before
    seen = []
    summary = evolve(run_dir, executor=SerialExecutor(), resume=True, budget=7,
                     on_record=seen.append)
    assert summary.counted == 7 and summary.finished and summary.info.status == "finished"
    assert seen[0].budget == 7 and seen[0].counted == 4 and seen[0].resumed
    rows, state, config = stored(run_dir)
    assert rows == budget_7[0] and state == budget_7[1]  # bit for bit
    history = config.pop("extensions")
    assert config == budget_7[2]
    assert [(e["previous"], e["budget"], e["counted"]) for e in history] == [(4, 7, 4)]
    assert run_config(run_dir).budget == 7


def test_an_interrupted_run_extended_goes_on_to_the_new_budget(tmp_path, budget_7):
    def stop_after_two(state):
        if state.counted == 2 and state.last is not None:
            raise KeyboardInterrupt

    run_dir = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        evolve(run_dir, CONFIG, executor="serial", on_record=stop_after_two)
    evolve(run_dir, CONFIG, executor="serial", resume=True, budget=7)  # config: the stored
    rows, state, _ = stored(run_dir)
    assert rows == budget_7[0] and state == budget_7[1]


def test_the_history_reads_back_and_the_status_says_it(tmp_path):
    run_dir = tmp_path / "run"
    evolve(run_dir, CONFIG, executor="serial")
    evolve(run_dir, executor="serial", resume=True, budget=4)  # the same budget: no raise
    with RunDatabase.open(run_dir / "run.db", readonly=True) as database:
        assert database.run_info().extensions == ()
    evolve(run_dir, executor="serial", resume=True, budget=5)
    evolve(run_dir, executor="serial", resume=True, budget=6)
    with RunDatabase.open(run_dir / "run.db", readonly=True) as database:
        info = database.run_info()
        assert "extensions" not in info.config and info.config["budget"] == 6
        assert [(e.previous, e.budget, e.counted) for e in info.extensions] == [(4, 5, 4),
                                                                                 (5, 6, 5)]
        first = run_status(database).splitlines()[0]
    assert "budget 6 (extended from 4 on 20" in first and ", extended from 5 on " in first


def test_a_budget_below_the_stored_one_or_for_a_new_run_is_refused(tmp_path):
    run_dir = tmp_path / "run"
    with pytest.raises(ValueError, match=r"^budget: extends a resumed run \(resume=True\)"):
        evolve(run_dir, CONFIG, executor="serial", budget=5)
    assert not run_dir.exists()
    evolve(run_dir, CONFIG, executor="serial")
    for budget in (3, 0):
        with pytest.raises(KeptConfigError, match=rf"^budget={budget}: the run's budget is "
                                                  r"4, .* can only grow: give 4 or more$"):
            evolve(run_dir, executor="serial", resume=True, budget=budget)
    with pytest.raises(ValueError, match="must be a whole number"):
        evolve(run_dir, executor="serial", resume=True, budget=5.0)
    with pytest.raises(ValueError, match=r"given budget 6 \(stored 4\); pass budget=6 to "):
        evolve(run_dir, RunConfig(**{**CONFIG.to_dict(), "budget": 6}), executor="serial",
               resume=True)
    assert plan_run(run_dir, {"budget": 9, "seed": 5}, resume=True) is None
    with pytest.raises(KeptConfigError, match=r"^budget=3: the run's budget is 4"):
        plan_run(run_dir, {"budget": 3}, resume=True)
    with pytest.raises(KeptConfigError, match=r"^seed=6: "):
        plan_run(run_dir, {"budget": 9, "seed": 6}, resume=True)
    assert run_config(run_dir).budget == 4


def test_the_raise_is_recorded_once_the_session_starts_and_a_driven_run_is_refused(tmp_path):
    run_dir = tmp_path / "run"
    evolve(run_dir, CONFIG, executor="serial")
    with pytest.raises(ValueError, match="unknown executor"):
        evolve(run_dir, executor="nope", resume=True, budget=6)
    assert run_config(run_dir).budget == 4  # nothing evaluated, nothing recorded
    with RunDatabase.open(run_dir / "run.db"), \
            pytest.raises(DatabaseError, match="another 'are evolve' is driving this run"):
        evolve(run_dir, executor="serial", resume=True, budget=6)
    assert run_config(run_dir).budget == 4
