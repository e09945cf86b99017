"""are_evo.run_log: RUN_DIR/run.log written by evolve and TRAIN_DIR/train.log by train, one
line per event; the log never changes a run, and one that cannot be written loses nothing."""

import datetime
import sqlite3

import pytest

from are_evo.downstream import StopRules, TrainConfig, TrainJob, train
from are_evo.evolution import RunConfig, RunDatabase, evolve
from are_evo.evolution._run import check_new_run_dir
from are_evo.executors import SerialExecutor
from are_evo.run_log import RUN_LOG, TRAIN_LOG, RunLog, RunLogWarning

CONFIG = RunConfig(budget=4, population=2, duration=1.0, seed=3)


def parsed(path):
    """Each line of a log as (time, event, {key: value}, tail)."""
    found = []
    for line in path.read_text(encoding="utf-8").splitlines():
        stamp, event, *rest = line.split(" ")
        pairs = {}
        while rest and "=" in rest[0]:
            key, _, value = rest.pop(0).partition("=")
            pairs[key] = value
        found.append((datetime.datetime.fromisoformat(stamp), event, pairs, " ".join(rest)))
    return found


def evaluations(run_dir):
    with RunDatabase.open(run_dir / "run.db", readonly=True) as database:
        return [(r.id, r.parent_id, r.fitness, r.status, r.counted)
                for r in database.best(100, ok_only=False)], database.state()


def test_a_run_logs_each_session_and_each_committed_evaluation(tmp_path):
    def stop_after_two(state):
        if state.counted == 2 and state.last is not None:
            raise KeyboardInterrupt

    run_dir = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        evolve(run_dir, CONFIG, executor=SerialExecutor(), on_record=stop_after_two)
    evolve(run_dir, executor=SerialExecutor(), resume=True)
    evolve(run_dir, executor=SerialExecutor(), resume=True)  # finished: nothing evaluated
    lines = parsed(run_dir / RUN_LOG)
    assert [event for _, event, _, _ in lines] == [
        "start", "evaluation", "evaluation", "end",
        "start", "evaluation", "evaluation", "end", "start", "end"]
    assert [pairs["session"] for _, event, pairs, _ in lines if event != "evaluation"] == [
        "new", "interrupted", "resumed", "finished", "resumed", "finished"]
    start = lines[0][2]
    assert (start["executor"], start["workers"], start["budget"], start["population"],
            start["method"], start["task"]) == ("serial", "1", "4", "2", "mehk", "explore")
    times = [stamp for stamp, _, _, _ in lines]
    assert times == sorted(times) and all(t.tzinfo is not None for t in times)
    stored = {row[0]: row for row in evaluations(run_dir)[0]}
    logged = [pairs for _, event, pairs, _ in lines if event == "evaluation"]
    assert [int(p["id"]) for p in logged] == sorted(stored)
    for pairs in logged:
        _, parent, fitness, status, counted = stored[int(pairs["id"])]
        assert pairs["parent"] == ("-" if parent is None else str(parent))
        assert pairs["status"] == status and pairs["counts"] == ("yes" if counted else "no")
        assert float(pairs["fitness"]) == pytest.approx(fitness, rel=1e-5)
        assert float(pairs["wall_s"]) >= 0 and pairs["counted"].endswith("/4")
    assert [p["counted"] for p in logged] == ["1/4", "2/4", "3/4", "4/4"]
    assert float(logged[-1]["best"]) == pytest.approx(max(r[2] for r in stored.values()),
                                                      rel=1e-5)
    assert lines[-1][2]["counted"] == "4/4" and lines[-1][2]["evaluated"] == "4"


def test_a_log_that_cannot_be_written_warns_and_changes_nothing(tmp_path):
    evolve(tmp_path / "logged", CONFIG, executor=SerialExecutor())
    (tmp_path / "unlogged" / RUN_LOG).mkdir(parents=True)  # open() fails: a folder
    check_new_run_dir(tmp_path / "unlogged")  # a leftover log does not block a start
    with pytest.warns(RunLogWarning, match="cannot write the log"):
        evolve(tmp_path / "unlogged", CONFIG, executor=SerialExecutor())
    assert evaluations(tmp_path / "logged") == evaluations(tmp_path / "unlogged")
    assert (tmp_path / "logged" / RUN_LOG).is_file()


def test_a_run_log_alone_is_a_leftover_beside_a_run_it_is_not(tmp_path):
    (tmp_path / "left").mkdir()
    (tmp_path / "left" / RUN_LOG).write_text("start session=new\n", encoding="utf-8")
    (tmp_path / "left" / "run.db.lock").touch()
    check_new_run_dir(tmp_path / "left")
    (tmp_path / "left" / "run.db").touch()
    with pytest.raises(ValueError, match="holds a run: pass resume=True"):
        check_new_run_dir(tmp_path / "left")
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").touch()
    with pytest.raises(ValueError, match="exists and is not empty"):
        check_new_run_dir(tmp_path / "other")


def test_a_failed_session_ends_its_log_with_the_error_on_one_escaped_line(tmp_path):
    def fail(state):
        if state.last is not None:
            raise ValueError("bad\nline \x1b[31mred")

    with pytest.raises(ValueError, match="bad"):
        evolve(tmp_path / "run", CONFIG, executor=SerialExecutor(), on_record=fail)
    text = (tmp_path / "run" / RUN_LOG).read_text(encoding="utf-8")
    assert "\x1b" not in text and "\r" not in text
    last = text.splitlines()[-1]
    assert " end session=failed " in last
    assert last.endswith("error: ValueError: bad\\nline \\x1b[31mred")


def test_run_log_lines_escape_and_append(tmp_path):
    path = tmp_path / "some.log"
    with RunLog(path) as log:
        log.line("start", {"task": "a b\x1b]52;c;\x07", "x": 0.1234567891, "n": None,
                           "ok": True})
    with RunLog(path) as log:
        log.line("end")
    first, second = path.read_text(encoding="utf-8").splitlines()
    assert first.split(" ", 1)[1] == "start task=a_b\\x1b]52;c;\\x07 x=0.123457 n=- ok=yes"
    assert second.endswith(" end")
    assert not (tmp_path / "never.log").exists()
    RunLog(tmp_path / "never.log").close()  # opened on the first line only
    assert not (tmp_path / "never.log").exists()


def test_a_training_logs_its_sessions_jobs_and_generations(tmp_path, design_json):
    config = TrainConfig(budget=8, population=4, duration=1.0, seed=5,
                         **StopRules.off().stop_rules())
    jobs = [TrainJob("roller", "locomotion", design_json)]
    [job] = train(tmp_path, jobs, config, executor="serial")
    lines = parsed(tmp_path / TRAIN_LOG)
    assert [event for _, event, _, _ in lines] == [
        "start", "job", "generation", "generation", "end"]
    start, running, *generations, end = (pairs for _, _, pairs, _ in lines)
    assert (start["session"], start["jobs"], start["budget"], start["executor"]) == (
        "new", "1", "8", "serial")
    assert (running["job"], running["status"], running["evaluations"]) == (
        "roller/locomotion", "running", "0/8")
    conn = sqlite3.connect(tmp_path / "train.db")
    stored = conn.execute("SELECT generation, best_score, best_so_far FROM generation "
                          "ORDER BY generation").fetchall()
    conn.close()
    assert [int(g["generation"]) for g in generations] == [row[0] for row in stored]
    for pairs, (_, best, best_so_far) in zip(generations, stored, strict=True):
        assert float(pairs["best"]) == pytest.approx(best, rel=1e-5)
        assert float(pairs["best_so_far"]) == pytest.approx(best_so_far, rel=1e-5)
    assert generations[-1]["done"] == "yes" and generations[-1]["evaluations"] == "8/8"
    assert float(generations[-1]["best_so_far"]) == pytest.approx(job.best_score, rel=1e-5)
    assert (end["session"], end["jobs_done"], end["evaluations"]) == ("done", "1/1", "8/8")
