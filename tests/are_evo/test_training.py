"""Downstream training: the driver (what it records, resume, stop rules), the jobs of a
run, ``are train``. The worker and the database have their own test files."""

import itertools
import json
import re
import sqlite3
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from are_design import decode
from are_design.physics import TIMESTEP
from are_evo.cli import main
from are_evo.downstream import StopRules, evaluate_controller, train
from are_evo.downstream._train_database import FILENAME, TrainConfig, TrainDatabase, TrainJob
from are_evo.evolution import DatabaseError, RunConfig, RunDatabase

# columns that depend on timing or the machine, not on the training's decisions
TIMED = {"wall_time_s", "worker", "recorded_at", "started", "ended"}
# the stop rules off: every job spends its budget (1 s episodes collapse at once)
TINY = TrainConfig(budget=14, population=4, duration=1.0, seed=5, **StopRules.off().stop_rules())
# ARE's rules with a stagnation that fires every 2 generations: 4, 4, then 8, 8 (IPOP up
# to 8), and the job ends after 24 of its 40 evaluations
RESTARTING = replace(TINY, budget=40, **StopRules(
    collapse_std=None, stagnation_generations=2, stagnation_tolerance=1.0,
    max_population=8).stop_rules())


def table(path, name, order):
    conn = sqlite3.connect(path)
    conn.row_factory = sqlite3.Row
    found = [{k: r[k] for k in r.keys() if k not in TIMED}
             for r in conn.execute(f"SELECT * FROM {name} ORDER BY {order}")]
    conn.close()
    return found


def rows(train_dir):
    """Every table of a training without the timing columns."""
    path = Path(train_dir) / FILENAME
    return {name: table(path, name, order) for name, order in
            (("train", "id"), ("job", "id"), ("generation", "job_id, generation"),
             ("candidate", "job_id, generation, k"))}


# -- the driver -----------------------------------------------------------------------


def test_ncmaes_improves_the_locomotion_score(tmp_path, design_json):
    """Pure score from generation 1 on (novelty_step 1): the best of the last
    generations beats the best of generation 0, random controllers, by far."""
    [job] = train(tmp_path, [TrainJob("roller", "locomotion", design_json)],
                  TrainConfig(budget=48, population=8, duration=10.0, seed=0,
                              novelty_step=1.0), executor="serial")
    assert job.status == "done" and job.evaluations == 48 and len(job.curve) == 6
    generations = table(tmp_path / FILENAME, "generation", "generation")
    first = generations[0]["best_score"]
    assert max(g["best_score"] for g in generations[-2:]) > 2 * first
    assert job.best_score == generations[-1]["best_so_far"] > 2 * first
    # the best controller replays to its score (same episode seed, same scene)
    conn = sqlite3.connect(tmp_path / FILENAME)
    (seed,) = conn.execute("SELECT seed FROM candidate WHERE score = ?",
                           (job.best_score,)).fetchone()
    conn.close()
    again = evaluate_controller(design_json, list(job.best_params), task="locomotion",
                                duration=10.0, seed=seed)
    assert again["score"] == job.best_score


def test_the_database_follows_the_contract(tmp_path, design_json):
    jobs = [TrainJob("roller", "locomotion", design_json, 17, "mehk"),
            TrainJob("roller", "push", design_json, 17, "mehk")]
    results = train(tmp_path, jobs, executor="serial", config=TINY)
    with TrainDatabase.open(tmp_path / FILENAME, readonly=True) as database:
        assert database.journal_mode() == "wal"
    found = rows(tmp_path)
    [run] = found["train"]
    assert run["status"] == "done" and run["seed"] == 5
    config = json.loads(run["config"])
    expected = TINY.to_dict()
    assert {k: config[k] for k in expected} == expected
    assert config["tasks"] == ["locomotion", "push"]
    assert config["executor"] == "serial" and "numpy" in json.loads(run["versions"])
    for job, result in zip(found["job"], results, strict=True):
        assert job["robot"] == "roller" and job["evaluation_id"] == 17
        assert job["method"] == "mehk" and job["design"] == design_json
        assert job["status"] == "done" and job["evaluations"] == 14
        assert len(json.loads(job["best_params"])) == 94
        assert job["best_score"] == result.best_score
        assert job["stop_rule"] == result.stop_rule == "budget"
        assert job["stop_generation"] == result.stop_generation == 3
    # train() leaves each job's best controller and the robot's design in trained/
    trained = tmp_path / "trained"
    assert sorted(p.name for p in trained.iterdir()) == [
        "roller-locomotion.params.json", "roller-push.params.json", "roller.design.json"]
    assert json.loads((trained / "roller-push.params.json").read_text()) == \
        list(results[1].best_params)
    curve = [g for g in found["generation"] if g["job_id"] == 1]
    assert [g["evaluations"] for g in curve] == [4, 8, 12, 14]
    assert [g["rule"] for g in curve] == [None, None, None, "budget"]
    assert [g["novelty_weight"] for g in curve] == pytest.approx([1.0, 0.95, 0.9, 0.85])
    assert all(a["best_so_far"] <= b["best_so_far"] for a, b in itertools.pairwise(curve))
    candidates = [c for c in found["candidate"] if c["job_id"] == 1]
    assert len(candidates) == 14
    for c in candidates:
        assert c["status"] == "ok" and len(json.loads(c["behaviour"])) == 2
    for g in curve:
        scores = [c["score"] for c in candidates if c["generation"] == g["generation"]]
        assert g["best_score"] == max(scores)
        assert g["mean_score"] == pytest.approx(np.mean(scores))


def test_failures_are_recorded_and_never_stop_the_training(tmp_path, design_json,
                                                           bare_design_json):
    bare = bare_design_json
    calls = []

    def flaky(design, params, **options):
        calls.append(1)
        if len(calls) % 3 == 0:
            raise RuntimeError("boom")
        return evaluate_controller(design, params, **options)

    results = train(tmp_path, [TrainJob("bare", "hill", bare),
                               TrainJob("roller", "hill", design_json)],
                    executor="serial", evaluator=flaky, config=TINY)
    assert [r.status for r in results] == ["failed", "done"]
    assert "outputs" in results[0].error and results[0].evaluations == 0
    assert results[1].evaluations == 14
    failed = [c for c in rows(tmp_path)["candidate"] if c["status"] == "failed"]
    assert len(failed) == 14 // 3
    assert all(c["score"] == 0.0 and c["behaviour"] is None and "boom" in c["error"]
               for c in failed)


class Interrupt:
    """An evaluator that stops the training (as Ctrl-C would) at its n-th call."""

    def __init__(self, n):
        self.n, self.calls = n, 0

    def __call__(self, *args, **options):
        self.calls += 1
        if self.calls == self.n:
            raise KeyboardInterrupt
        return evaluate_controller(*args, **options)


@pytest.mark.parametrize(("options", "sessions", "evaluations"), [
    # n-th call of each session: in job 1's second generation (4 done); at job 2's first
    # candidate (job 1's last 10 done first); right after job 2's first generation
    (TINY, ((7, [4, 0]), (11, [14, 0]), (5, [14, 4])), 14),
    # with restarts: in job 1's second generation; in its third, the first after its
    # restart (8 done, the population doubled); at job 2's first candidate; in job 2's
    # second generation
    (RESTARTING, ((7, [4, 0]), (6, [8, 0]), (17, [24, 0]), (5, [24, 4])), 24)])
def test_a_stopped_training_resumes_to_exactly_the_same_rows(tmp_path, design_json, options,
                                                             sessions, evaluations):
    jobs = [TrainJob("roller", "locomotion", design_json),
            TrainJob("roller", "rough", design_json)]
    train(tmp_path / "whole", jobs, executor="serial", config=options)
    stopped = tmp_path / "stopped"
    for n, committed in sessions:
        with pytest.raises(KeyboardInterrupt):
            train(stopped, jobs, executor="serial", resume=(stopped / FILENAME).exists(),
                  evaluator=Interrupt(n), config=options)
        found = rows(stopped)
        assert found["train"][0]["status"] == "stopped"
        assert [j["evaluations"] for j in found["job"]] == committed
    results = train(stopped, None, executor="serial", resume=True, config=options)
    assert [r.evaluations for r in results] == [evaluations, evaluations]
    assert rows(stopped) == rows(tmp_path / "whole")
    # a finished training resumes to itself
    assert train(stopped, jobs, executor="serial", resume=True, config=options) == results
    if options is RESTARTING:
        curve = [g for g in rows(stopped)["generation"] if g["job_id"] == 1]
        assert [(g["population"], g["restarted"], g["rule"]) for g in curve] == [
            (4, 0, None), (4, 1, "stagnation"), (8, 0, None), (8, 0, "stagnation")]
        assert {(r.stop_rule, r.stop_generation) for r in results} == {("stagnation", 3)}


def test_a_rule_ends_a_real_training_and_train_db_records_it(tmp_path, design_json):
    """ARE's rules (IPOP up to 8 here): 1 s episodes leave every behaviour where it
    started, so the behaviours collapse; a restart doubles the population, and the
    collapse at the maximum population ends the job, well before its budget."""
    seen = []
    [job] = train(tmp_path, [TrainJob("roller", "locomotion", design_json)],
                  TrainConfig(budget=100, population=4, duration=1.0, seed=5,
                              max_population=8), executor="serial", on_record=seen.append)
    assert (job.status, job.stop_rule, job.stop_generation, job.evaluations) == \
        ("done", "collapse", 1, 12)
    found = rows(tmp_path)
    assert [(g["generation"], g["evaluations"], g["population"], g["restarted"], g["rule"])
            for g in found["generation"]] == [(0, 4, 4, 1, "collapse"),
                                              (1, 12, 8, 0, "collapse")]
    assert (found["job"][0]["stop_rule"], found["job"][0]["stop_generation"]) == \
        ("collapse", 1)
    stored = json.loads(found["train"][0]["config"])
    assert {k: stored[k] for k in StopRules().stop_rules()} == \
        StopRules(max_population=8).stop_rules()
    # the progress counts the budget the rule left as done
    assert (seen[-1].evaluations, seen[-1].total, seen[-1].jobs_done) == (100, 100, 1)
    assert [p.evaluations for p in seen[:-1]] == list(range(1, 12))


def version_1(path: Path) -> None:
    """Turn a finished or stopped training database back into schema version 1 as
    version 1 of the toolkit wrote it: no stop rules' columns, ``restarts`` in its
    configuration and none of the rules."""
    conn = sqlite3.connect(path)
    (text,) = conn.execute("SELECT config FROM train").fetchone()
    config = {k: v for k, v in json.loads(text).items() if k not in StopRules().stop_rules()}
    with conn:
        conn.execute("UPDATE train SET config = ?", (json.dumps({**config, "restarts": 0}),))
        for table, column in (("job", "stop_rule"), ("job", "stop_generation"),
                              ("generation", "rule")):
            conn.execute(f"ALTER TABLE {table} DROP COLUMN {column}")
    conn.execute("PRAGMA user_version = 1")
    conn.close()


def test_a_version_1_database_opens_and_resumes_as_it_would_have(tmp_path, design_json):
    """A training of toolkit version 1 (no stop rules): a reader opens it without
    changing it; a resume migrates it in place and ends it exactly as version 1 would
    have (the rules off), recording the budget as what stopped each job."""
    jobs = [TrainJob("roller", "locomotion", design_json),
            TrainJob("roller", "rough", design_json)]
    train(tmp_path / "whole", jobs, executor="serial", config=TINY)
    old = tmp_path / "old"
    with pytest.raises(KeyboardInterrupt):
        train(old, jobs, executor="serial", evaluator=Interrupt(19), config=TINY)
    version_1(old / FILENAME)
    before = (old / FILENAME).read_bytes()
    with TrainDatabase.open(old / FILENAME, readonly=True) as database:
        assert [(j.status, j.evaluations, j.stop_rule) for j in database.jobs()] == \
            [("done", 14, "budget"), ("running", 4, None)]
        assert TrainConfig.from_dict(database.config()) == TINY
    assert (old / FILENAME).read_bytes() == before  # the reader changed nothing
    # the CLI resumes it with its stored configuration, the rules off
    assert main(["train", str(design_json_file(tmp_path, design_json)), "-o", str(old),
                 "--resume", "--executor", "serial"]) == 0
    conn = sqlite3.connect(old / FILENAME)
    assert conn.execute("PRAGMA user_version").fetchone() == (2,)
    conn.close()
    found, whole = rows(old), rows(tmp_path / "whole")
    config = json.loads(found["train"][0]["config"])
    assert config.pop("restarts") == 0
    assert {**found, "train": []} == {**whole, "train": []}
    assert config == json.loads(whole["train"][0]["config"])


def design_json_file(directory: Path, design_json: str) -> Path:
    """The design as a robot file ``roller.json`` (the jobs' robot name)."""
    path = directory / "roller.json"
    path.write_text(design_json)
    return path


def test_a_version_1_training_with_restarts_is_read_but_not_resumed(tmp_path, design_json):
    jobs = [TrainJob("roller", "hill", design_json)]
    with pytest.raises(KeyboardInterrupt):
        train(tmp_path, jobs, executor="serial", evaluator=Interrupt(6), config=TINY)
    version_1(tmp_path / FILENAME)
    conn = sqlite3.connect(tmp_path / FILENAME)
    with conn:
        conn.execute("UPDATE train SET config = json_set(config, '$.restarts', 2)")
    conn.close()
    with TrainDatabase.open(tmp_path / FILENAME, readonly=True) as database:
        assert [j.evaluations for j in database.jobs()] == [4]
    with pytest.raises(ValueError, match=r"restarts=2.*it can be read, not resumed"):
        train(tmp_path, jobs, executor="serial", resume=True, config=TINY)


def test_a_training_without_a_recorded_step_is_read_but_not_resumed(tmp_path, design_json):
    """A training stored before trainings recorded their physics step: its configuration
    reads with ``timestep`` None, and it is not continued on today's physics."""
    jobs = [TrainJob("roller", "hill", design_json)]
    with pytest.raises(KeyboardInterrupt):
        train(tmp_path, jobs, executor="serial", evaluator=Interrupt(6), config=TINY)
    conn = sqlite3.connect(tmp_path / FILENAME)
    with conn:
        conn.execute("UPDATE train SET config = json_remove(config, '$.timestep')")
    conn.close()
    with TrainDatabase.open(tmp_path / FILENAME, readonly=True) as database:
        assert TrainConfig.from_dict(database.config()).timestep is None
        assert [j.evaluations for j in database.jobs()] == [4]
    with pytest.raises(ValueError, match="before the toolkit recorded its physics step"):
        train(tmp_path, jobs, executor="serial", resume=True, config=TINY)
    train(tmp_path / "other", jobs, executor="serial", config=TINY)
    with pytest.raises(ValueError, match=re.escape(f"timestep 0.01 (stored {TIMESTEP})")):
        train(tmp_path / "other", jobs, executor="serial", resume=True,
              config=replace(TINY, timestep=0.01))


def test_resume_and_start_refusals(tmp_path, design_json):
    jobs = [TrainJob("roller", "hill", design_json)]
    with pytest.raises(ValueError, match="config must be a TrainConfig"):
        train(tmp_path, jobs, TINY.to_dict(), executor="serial")
    assert not (tmp_path / FILENAME).exists()
    with pytest.raises(ValueError, match="no training to resume"):
        train(tmp_path, jobs, executor="serial", resume=True, config=TINY)
    with pytest.raises(ValueError, match="no jobs"):
        train(tmp_path, [], executor="serial", config=TINY)
    with pytest.raises(KeyboardInterrupt):
        train(tmp_path, jobs, executor="serial", evaluator=Interrupt(2), config=TINY)
    with pytest.raises(ValueError, match="exists"):
        train(tmp_path, jobs, executor="serial", config=TINY)
    with pytest.raises(ValueError, match="budget 20"):
        train(tmp_path, jobs, executor="serial", resume=True, config=replace(TINY, budget=20))
    with pytest.raises(ValueError, match="other robots"):
        train(tmp_path, [TrainJob("roller", "push", design_json)], executor="serial",
              resume=True, config=TINY)
    with TrainDatabase.open(tmp_path / FILENAME), pytest.raises(DatabaseError,
                                                                match="another"):
        train(tmp_path, jobs, executor="serial", resume=True, config=TINY)
    with pytest.raises(ValueError, match="downstream task"):
        TrainJob("roller", "explore", design_json)
    with pytest.raises(ValueError, match="population"):
        TrainConfig(population=1)
    for field, value in (("population", 10**9), ("max_population", 20_000),
                         ("budget", 10**7)):  # nothing is allocated before the check
        with pytest.raises(ValueError, match=f"{field} {value} is above .*, the most a "
                                             "training holds"):
            TrainConfig(**{field: value})


def test_a_training_started_with_the_indented_design_layout_resumes(tmp_path, design_json):
    """design.json had one number per line before; the same design resumes its training."""
    indented = json.dumps(json.loads(design_json), indent=1, allow_nan=False) + "\n"
    assert indented != design_json
    with pytest.raises(KeyboardInterrupt):
        train(tmp_path, [TrainJob("roller", "hill", indented)], executor="serial",
              evaluator=Interrupt(2), config=TINY)
    results = train(tmp_path, [TrainJob("roller", "hill", design_json)], executor="serial",
                    resume=True, config=TINY)
    assert [r.evaluations for r in results] == [TINY.budget]


def test_two_processes_give_the_rows_of_the_serial_executor(tmp_path, design_json):
    jobs = [TrainJob("roller", "locomotion", design_json),
            TrainJob("roller", "push", design_json)]
    seen = []
    train(tmp_path / "serial", jobs, executor="serial", config=TINY)
    train(tmp_path / "process", jobs, executor="process", workers=2, on_record=seen.append,
          config=TINY)
    assert rows(tmp_path / "process")["candidate"] == rows(tmp_path / "serial")["candidate"]
    assert rows(tmp_path / "process")["job"] == rows(tmp_path / "serial")["job"]
    assert [p.evaluations for p in seen] == list(range(1, 29))
    assert seen[-1].jobs_done == 2 and seen[-1].total == 28


# -- are train ------------------------------------------------------------------------


def make_run(run_dir, fitness):
    """A finished run database whose first viable random designs have these fitness
    values (non-viable ones recorded as such)."""
    config = RunConfig(method="mefc", budget=100, population=10, duration=5.0, seed=4)
    ame = config.new_loop()
    ids = []
    with RunDatabase.create(run_dir / "run.db", config.to_dict(), ame.state(),
                            executor="serial", workers=1) as database:
        while len(ids) < len(fitness):
            candidate = ame.ask()
            design = decode(candidate.genome)
            result = {"fitness": fitness[len(ids)] if design.viable else None,
                      "status": "ok" if design.viable else "non-viable",
                      "wall_time_s": 0.1, "sim_time_s": 5.0, "error": "",
                      "descriptor": [list(p) for p in design.descriptor]}
            database.record(candidate, result, ame.tell(candidate, result), ame.state())
            if design.viable:
                ids.append(candidate.id)
        database.set_status("finished")
    return ids


ARGS = ["--executor", "serial", "--budget", "6", "--population", "3", "--duration", "1"]


def test_are_train_a_robot_file(tmp_path, design_json, capsys):
    robot = tmp_path / "roller.json"
    robot.write_text(design_json)
    out = tmp_path / "out"
    assert main(["train", str(robot), "--task", "locomotion,hill", "-o", str(out), *ARGS]) == 0
    printed = capsys.readouterr().out
    assert "roller" in printed and "done" in printed
    params = json.loads((out / "trained" / "roller-hill.params.json").read_text())
    assert len(params) == 94
    assert (out / "trained" / "roller.design.json").read_text() == design_json
    # the controller runs under 'are sim'
    assert main(["sim", str(robot), "--task", "hill", "--controller", "elman", "--params",
                 str(out / "trained" / "roller-hill.params.json"), "--duration", "1"]) == 0
    assert main(["train", str(robot), "-o", str(out), "--resume"]) == 0  # finished: as is
    assert [j["evaluations"] for j in rows(out)["job"]] == [6, 6]


def test_are_train_a_run_trains_its_three_picks(tmp_path, capsys):
    ids = make_run(tmp_path, [0.5, 0.3, 0.8])
    assert main(["train", str(tmp_path), "--task", "push", *ARGS]) == 0
    selection = json.loads((tmp_path / "selection.json").read_text())
    assert selection["method"] == "mefc" and set(selection["picks"].values()) <= set(ids)
    jobs = rows(tmp_path)["job"]
    assert [j["robot"] for j in jobs] == ["fittest", "middle", "sparsest"]
    for job in jobs:
        assert job["evaluation_id"] == selection["picks"][job["robot"]]
        assert job["method"] == "mefc" and job["task"] == "push"
        assert job["status"] == "done" and job["evaluations"] == 6
    assert main(["train", str(tmp_path), "--resume"]) == 0


def test_are_train_ctrl_c_then_resume(tmp_path, design_json, capsys, monkeypatch):
    import are_evo.downstream._train_evaluation as training

    robot = tmp_path / "roller.json"
    robot.write_text(design_json)
    out = tmp_path / "out"
    real, calls = training.run_episode, []

    def interrupted(*args, **options):
        calls.append(1)
        if len(calls) == 4:
            raise KeyboardInterrupt
        return real(*args, **options)

    monkeypatch.setattr(training, "run_episode", interrupted)
    assert main(["train", str(robot), "--task", "rough", "-o", str(out), *ARGS]) == 130
    err = capsys.readouterr().err
    assert f"are train {robot} -o {out} --resume" in err
    assert main(["train", str(robot), "--task", "rough", "-o", str(out), *ARGS]) == 2
    assert "--resume" in capsys.readouterr().err
    assert main(["train", str(robot), "-o", str(out), "--resume", "--budget", "7"]) == 2
    assert "started with 6" in capsys.readouterr().err
    assert main(["train", str(robot), "-o", str(out), "--resume"]) == 0
    assert [j["evaluations"] for j in rows(out)["job"]] == [6]


def test_are_train_stop_rule_options(tmp_path, design_json, capsys):
    robot = design_json_file(tmp_path, design_json)
    out, off = tmp_path / "out", tmp_path / "off"
    # ARE's rules with IPOP's maximum at the population: the 1 s episodes collapse at once
    assert main(["train", str(robot), "--task", "locomotion", "-o", str(out), *ARGS,
                 "--max-population", "3"]) == 0
    assert "best" in (printed := capsys.readouterr().out)
    assert "after 3 evaluations (collapse at generation 0)" in printed
    assert [(j["stop_rule"], j["evaluations"]) for j in rows(out)["job"]] == [("collapse", 3)]
    # every rule off: the budget is spent
    rules_off = ["--target", "off", "--stagnation-generations", "0", "--collapse-std", "off",
                 "--ipop", "off"]
    assert main(["train", str(robot), "--task", "locomotion", "-o", str(off), *ARGS,
                 *rules_off]) == 0
    stored = json.loads(rows(off)["train"][0]["config"])
    assert {k: stored[k] for k in StopRules().stop_rules()} == StopRules.off().stop_rules()
    assert [(j["stop_rule"], j["evaluations"]) for j in rows(off)["job"]] == [("budget", 6)]
    capsys.readouterr()
    assert main(["train", str(robot), "-o", str(off), "--resume", "--ipop", "on"]) == 2
    assert "--ipop on: the training was started with False" in capsys.readouterr().err
    assert main(["train", str(robot), "-o", str(off), "--resume", *rules_off]) == 0


@pytest.mark.parametrize(("argv", "message"), [
    (["ROBOT", "--task", "hill", "-o", "OUT", "--target", "2"],
     "--target: expected a number from 0 to 1 or off, got '2'"),
    (["ROBOT", "--task", "hill", "-o", "OUT", "--collapse-std", "-1"],
     "--collapse-std: expected a number from 0 to 1 or off, got '-1'"),
    (["ROBOT", "--task", "hill", "-o", "OUT", "--stagnation-generations", "1"],
     "stagnation_generations must be 0 (off) or at least 2"),
    (["ROBOT", "--task", "hill", "-o", "OUT", "--stagnation-of", "worst"], "--stagnation-of"),
    (["ROBOT", "--task", "hill", "-o", "OUT", "--ipop", "yes"], "--ipop"),
    (["ROBOT", "--task", "hill", "-o", "OUT", "--max-population", "1"], "--max-population"),
    (["MISSING"], "no such file or directory"),
    (["ROBOT", "--task", "hill"], "needs -o DIR"),
    (["ROBOT", "--task", "walk", "-o", "OUT"], "--task: expected locomotion, rough, hill, "
                                               "push, a comma-separated list of them, or "
                                               "all, got 'walk'"),
    (["ROBOT", "-o", "OUT"], "--task: say which"),
    (["ROBOT", "--task", "hill", "-o", "OUT", "--budget", "0"], "--budget: expected a whole"),
    (["ROBOT", "--task", "hill", "-o", "OUT", "--population", "1"], "population must be"),
    (["ROBOT", "--task", "hill", "-o", "OUT", "--duration", "-1"], "--duration: expected"),
    (["ROBOT", "--task", "hill", "-o", "OUT", "--workers", "0"], "--workers"),
    (["ROBOT", "--task", "hill", "-o", "OUT", "--resume"], "no training database"),
    (["ROBOT", "--task", "hill", "-o", "ROBOT"], "is a file"),
    (["BARE", "--task", "hill", "-o", "OUT"], "not viable"),
    (["NOTJSON", "--task", "hill", "-o", "OUT"], "NOTJSON"),
    (["DIR", "--task", "hill"], "not a run directory"),
    (["DIR", "--task", "hill", "-o", "OUT"], "trains in place"),
])
def test_are_train_refuses_bad_input(tmp_path, design_json, bare_design_json, capsys, argv,
                                     message):
    (tmp_path / "ROBOT").write_text(design_json)
    (tmp_path / "BARE").write_text(bare_design_json)
    (tmp_path / "NOTJSON").write_text("{")
    (tmp_path / "DIR").mkdir()
    argv = [str(tmp_path / a) if a in ("MISSING", "ROBOT", "BARE", "NOTJSON", "DIR", "OUT")
            else a for a in argv]
    assert main(["train", *argv, "--executor", "serial"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("are: ") and err.count("\n") == 1 and message in err
    assert not (tmp_path / "OUT").exists()


# -- containment: names from data never lead a file out of TRAIN_DIR/trained ------------


UP = "../"  # hostile names climb: spelt with it, so that no file here names a real path
ESCAPE = f"{UP}{UP}x"


def tree(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


@pytest.mark.parametrize("name", [ESCAPE, "/tmp/are-escape", f"fittest/{ESCAPE}",
                                  f"trained/{ESCAPE}", "", "Fittest", "fittest "])
def test_a_selection_whose_pick_names_are_paths_is_refused(tmp_path, name, capsys):
    from are_evo.downstream import run_jobs

    run_dir = tmp_path / "deep" / "run"
    ids = make_run(run_dir, [0.5, 0.3, 0.8])
    (run_dir / "selection.json").write_text(json.dumps(
        {"method": "mefc", "picks": {"middle": ids[0], name: ids[2]}}))
    before = tree(tmp_path)
    with pytest.raises(ValueError) as refused:
        run_jobs(run_dir, ["push"])
    assert str(refused.value).startswith(f"{run_dir / 'selection.json'}: not a selection "
                                         "document (ValueError: unknown pick name")
    assert main(["train", str(run_dir), "--task", "push", *ARGS]) == 2  # one line, exit 2
    err = capsys.readouterr().err
    assert err.startswith("are: ") and err.count("\n") == 1 and "unknown pick name" in err
    assert tree(tmp_path) == before and not Path("/tmp/are-escape.design.json").exists()


@pytest.mark.parametrize("picks, message", [
    ({"fittest": "3"}, "is not a whole number"),
    ({"fittest": True}, "is not a whole number"),
    ({"fittest": 2.5}, "is not a whole number"),
    ({}, "picks must map"),
    (["fittest"], "picks must map"),
])
def test_a_selection_with_malformed_picks_is_refused(tmp_path, picks, message):
    from are_evo.downstream import run_jobs

    make_run(tmp_path, [0.5, 0.3, 0.8])
    (tmp_path / "selection.json").write_text(json.dumps({"method": "mefc", "picks": picks}))
    with pytest.raises(ValueError, match=message):
        run_jobs(tmp_path, ["push"])




def test_workers_are_capped_at_the_evaluations_a_training_can_have_in_flight(
        tmp_path, design_json, monkeypatch):
    """--workers 100000 starts no more processes than every job's largest generation
    (its population, or IPOP's maximum, at most its budget), new or resumed."""
    from are_evo.downstream import _training

    opened, real = [], _training.opened_executor

    def capture(executor, workers, address):
        opened.append(workers)
        return real("serial", None, None)  # what was asked is recorded; the work is serial

    monkeypatch.setattr(_training, "opened_executor", capture)
    jobs = [TrainJob("roller", task, design_json) for task in ("locomotion", "push")]
    train(tmp_path, jobs, TINY, executor="process", workers=100_000)
    assert opened == [2 * 4]  # two jobs of population 4, IPOP off
    train(tmp_path, None, executor="process", workers=100_000, resume=True)
    assert opened == [8, 8]  # the stored jobs and configuration
    with_ipop = replace(RESTARTING, budget=6)  # IPOP up to 8, but a budget of 6
    train(tmp_path / "ipop", jobs[:1], with_ipop, executor="process", workers=100_000)
    assert opened[-1] == 6
    train(tmp_path / "few", jobs[:1], TINY, executor="process", workers=3)
    assert opened[-1] == 3  # fewer asked than could be used: as asked
