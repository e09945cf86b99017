"""``are evolve`` and ``are runs``: small real runs, refusals, kill -9 and Ctrl-C, resume."""

import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from are_evo.cli import main

ARE = str(Path(sys.executable).with_name("are"))  # the installed console script
SMALL = ["--population", "4", "--duration", "2", "--seed", "3"]
# columns that depend on timing or the machine, not on the run's decisions
TIMED = {"wall_time_s", "worker", "recorded_at"}


def run(*argv):
    return main([str(a) for a in argv])


def rows(run_dir):
    """The evaluation table without the timing columns, ordered by id."""
    conn = sqlite3.connect(Path(run_dir) / "run.db")
    conn.row_factory = sqlite3.Row
    found = [{k: r[k] for k in r.keys() if k not in TIMED}
             for r in conn.execute("SELECT * FROM evaluation ORDER BY id")]
    conn.close()
    return found


def counted(run_dir):
    path = Path(run_dir) / "run.db"
    if not path.exists():
        return 0
    conn = sqlite3.connect(path, timeout=30)
    try:
        return conn.execute("SELECT count(*) FROM evaluation WHERE counted = 1").fetchone()[0]
    except sqlite3.OperationalError:  # not created yet
        return 0
    finally:
        conn.close()


def start(run_dir, *options):
    return subprocess.Popen([ARE, "evolve", str(run_dir), *map(str, options)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for(run_dir, n, process, timeout=120):
    deadline = time.monotonic() + timeout
    while counted(run_dir) < n:
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline
        time.sleep(0.05)


def descendants(pid):
    """The ids of a process's living descendants (from /proc)."""
    children = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if fields[0] != "Z":
            children.setdefault(int(fields[1]), []).append(int(stat.parent.name))
    found, todo = [], [pid]
    while todo:
        kids = children.get(todo.pop(), [])
        found += kids
        todo += kids
    return found


def check_complete(run_dir, budget):
    found = rows(run_dir)
    assert sum(r["counted"] for r in found) == budget
    ids = [r["id"] for r in found]
    assert len(ids) == len(set(ids))
    return found


def test_serial_run_report_and_reproducibility(tmp_path, capsys):
    a, b, c = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    assert run("evolve", a, "--budget", 8, "--executor", "serial", *SMALL) == 0
    out = capsys.readouterr().out
    assert "are evolve: 8/8 counted" in out and "evaluations/min" in out  # log lines
    assert "finished: 8 counted evaluations" in out
    assert run("runs", a, "-n", 3) == 0
    report = capsys.readouterr().out
    assert "budget:    8/8 counted evaluations" in report and "status:    finished" in report
    assert "best 3:" in report and "wheels" in report and "numpy" in report
    plot = tmp_path / "curve.png"
    assert run("runs", a, "--plot", plot) == 0
    assert capsys.readouterr().out.endswith(f"wrote {plot}\n")
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for bad, message in ((tmp_path / "missing" / "c.png", "no such folder"),
                         (a / "run.db" / "c.png", "is a file, not a folder"),
                         (tmp_path / "c.pdf", "expected a .png or .svg")):
        assert run("runs", a, "--plot", bad) == 2
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1 and not bad.exists()
    assert run("evolve", b, "--budget", 8, "--executor", "serial", *SMALL) == 0
    assert rows(a) == rows(b)  # same seed, serial: the same run, timings apart
    check_complete(a, 8)
    assert run("evolve", c, "--budget", 8, "--executor", "serial", *SMALL[:-1], 4) == 0
    assert rows(c) != rows(a)


def test_runs_writes_every_evaluation_as_csv_and_json(tmp_path, capsys):
    """``are runs --csv/--json``: the database's evaluations, each value as it holds it;
    ``-`` puts one table, and nothing else, on standard output."""
    import csv
    import json

    run_dir = tmp_path / "run"
    assert run("evolve", run_dir, "--budget", 4, "--executor", "serial", *SMALL) == 0
    capsys.readouterr()
    out_csv, out_json = tmp_path / "new" / "evaluations.csv", tmp_path / "evaluations.json"
    assert run("runs", run_dir, "--csv", out_csv, "--json", out_json) == 0
    printed = capsys.readouterr().out
    assert "budget:    4/4 counted" in printed  # the report too
    conn = sqlite3.connect(run_dir / "run.db")
    conn.row_factory = sqlite3.Row
    stored = conn.execute("SELECT * FROM evaluation ORDER BY id").fetchall()
    conn.close()
    assert f"wrote {out_csv} ({len(stored)} evaluations)" in printed
    assert f"wrote {out_json} ({len(stored)} evaluations)" in printed
    with open(out_csv, newline="") as file:
        lines = list(csv.DictReader(file))
    objects = json.loads(out_json.read_text())
    assert len(lines) == len(objects) == len(stored) >= 4
    assert {"ok", "non-viable"} <= {r["status"] for r in stored}  # both kinds of summary
    plain = ("id", "parent_id", "status", "fitness", "wall_time_s", "sim_time_s", "worker",
             "voxel_count", "wheels", "limbs", "sensors", "castors", "error", "recorded_at")
    for line, obj, record in zip(lines, objects, stored, strict=True):
        for name in plain:
            value = record[name]
            assert obj[name] == value, name
            assert line[name] == ("" if value is None else repr(value)
                                  if isinstance(value, float) else str(value)), name
        assert obj["counted"] is bool(record["counted"])
        assert line["counted"] == str(bool(record["counted"]))
        extents = json.loads(record["extents"])
        assert [obj[f"extents.{a}"] for a in "xyz"] == extents
        assert [float(line[f"extents.{a}"]) for a in "xyz"] == extents
        summary = json.loads(record["summary"])
        assert obj["summary"] == summary
        if record["status"] == "non-viable":
            assert obj["summary.reason"] == line["summary.reason"] == summary["reason"]
            assert obj["summary.cells_visited"] is None and line["summary.cells_visited"] == ""
        elif record["status"] == "ok":
            assert "visited_grid" in summary and line["summary.reason"] == ""
            assert obj["summary.cells_visited"] == summary["cells_visited"]
            assert int(line["summary.cells_visited"]) == summary["cells_visited"]
            assert [obj[f"summary.final_position_m.{a}"] for a in "xyz"] == \
                [float(line[f"summary.final_position_m.{a}"]) for a in "xyz"] == \
                summary["final_position_m"]
        assert obj["descriptor"] == json.loads(line["descriptor"]) == \
            json.loads(record["descriptor"])
        assert obj["genome"] == json.loads(record["genome"]) and "genome" not in line
    assert run("runs", run_dir, "--csv", "-") == 0
    assert capsys.readouterr().out == out_csv.read_text()  # the table only
    plot = tmp_path / "curve.svg"
    assert run("runs", run_dir, "--json", "-", "--plot", plot) == 0
    piped = capsys.readouterr()
    assert piped.out == out_json.read_text() and piped.err == f"wrote {plot}\n"


def test_runs_writes_the_run_s_record(tmp_path, capsys):
    """``are runs --record``: to a file (atomically, with the status report) or, with
    ``-``, alone on standard output; the record reads back as the run's report data."""
    import json

    from are_evo.report import load_run, load_run_record, method_summary

    run_dir = tmp_path / "run"
    assert run("evolve", run_dir, "--budget", 4, "--executor", "serial", *SMALL) == 0
    capsys.readouterr()
    out = tmp_path / "records" / "run.run.json"
    assert run("runs", run_dir, "--record", out) == 0
    printed = capsys.readouterr().out
    assert "budget:    4/4 counted" in printed
    assert printed.endswith(f"wrote {out} (run record: 4 counted evaluations)\n")
    record, loaded = load_run_record(out), load_run(run_dir)
    assert (record.name, record.evaluated, record.config) == \
        ("run", loaded.evaluated, loaded.config)
    assert method_summary([record]) == method_summary([loaded])
    assert run("runs", run_dir, "--record", "-") == 0
    piped = capsys.readouterr()
    assert piped.out == out.read_text() and piped.err == ""  # the record only
    assert json.loads(piped.out)["format"] == "are-run-record"
    assert run("runs", run_dir, "--record", "-", "--csv", tmp_path / "e.csv") == 0
    piped = capsys.readouterr()
    assert piped.out == out.read_text() and piped.err.startswith(f"wrote {tmp_path / 'e.csv'}")
    for argv, message in (((out.with_suffix(".txt"),), "expected a .json file name"),
                          (("-", "--json", "-"), "--json -, --record -: only one table or "
                                                 "record can go to standard output"),
                          ((run_dir / "run.db.json",), "is one of the run database's files"),
                          ((tmp_path,), "is a directory, expected a file"),
                          ((out, "--config"), "leave out --plot, --csv, --json and --record")):
        assert run("runs", run_dir, "--record", *argv) == 2
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1, err
    assert sorted(p.name for p in out.parent.iterdir()) == [out.name]


def test_process_run_and_finished_resume(tmp_path, capsys):
    run_dir = tmp_path / "run"
    assert run("evolve", run_dir, "--budget", 10, "--method", "mefc", "--workers", 2,
               *SMALL) == 0
    check_complete(run_dir, 10)
    assert "2 process worker(s)" in capsys.readouterr().out
    assert run("evolve", run_dir, "--resume") == 0
    assert "the run is finished (10/10" in capsys.readouterr().out


@pytest.mark.parametrize(("argv", "message"), [
    (["--budget", 3, "--population", 4], "budget 3 is below the population 4"),
    (["--population", 0], "--population: expected a whole number from 1"),
    (["--duration", -1], "--duration: expected simulated seconds above 0"),
    (["--workers", 0], "--workers: expected a whole number from 1"),
    (["--executor", "serial", "--workers", 2], "serial executor runs one"),
    (["--resume"], "no run database here"),
    (["--population", 10**9, "--budget", 10**9],  # refused before anything is drawn
     "population 1000000000 is above 10000: the run state lists the whole population"),
    (["--budget", 10**7], "budget 10000000 is above 1000000: a run's evaluations are read"),
])
def test_refused_configurations(tmp_path, capsys, argv, message):
    assert run("evolve", tmp_path / "run", *argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert not (tmp_path / "run").exists()


def test_resume_with_a_larger_budget_extends_the_run(tmp_path, capsys):
    run_dir = tmp_path / "run"
    assert run("evolve", run_dir, "--budget", 4, "--executor", "serial", *SMALL) == 0
    assert run("evolve", run_dir, "--resume", "--budget", 5, "--executor", "serial") == 0
    assert "resumed at 4/5 counted evaluations" in capsys.readouterr().out
    assert counted(run_dir) == 5
    assert run("runs", run_dir) == 0
    assert ", budget 5 (extended from 4 on " in capsys.readouterr().out


def test_dry_runs_time_a_few_evaluations_and_write_nothing(tmp_path, capsys, monkeypatch):
    import are_evo.campaign_estimate as estimates
    from are_evo.campaign import CampaignConfig

    run_dir = tmp_path / "run"
    assert run("evolve", "--dry-run", run_dir, "--duration", 1, "--budget", 300,
               "--population", 10, "--executor", "serial") == 0
    timed, projected = capsys.readouterr().out.splitlines()
    assert timed.startswith("timed: ") and " on 1 serial worker(s): mean " in timed
    assert projected.startswith("projected: 300 counted evaluations, ")
    assert not run_dir.exists()
    assert run("evolve", run_dir, "--resume", "--dry-run") == 2
    assert "not allowed with argument --resume" in capsys.readouterr().err
    # a campaign: its trainings' episodes timed by a stand-in (a real one is 240 s long)
    real = estimates.estimate_campaign
    monkeypatch.setattr(estimates, "estimate_campaign", lambda config, **options: real(
        config, **options, trainer=lambda design, **_: {"wall_time_s": 2.0}))
    camp = tmp_path / "camp"
    argv = ["--executor", "serial", "--duration", 1, "--budget", 20, "--population", 10]
    assert run("campaign", camp, "--dry-run", "--replicates", 3, *argv) == 0
    out = capsys.readouterr().out
    assert "training locomotion mean 2.00 s" in out and "(3 replicates x 2 methods)" in out
    assert not camp.exists()
    camp.mkdir()  # a campaign that exists: its own configuration
    (camp / "campaign.json").write_text(CampaignConfig.from_flat(
        {"replicates": 2, "methods": ("mefc",), "budget": 20, "population": 10,
         "duration": 1.0}).to_json())
    assert run("campaign", camp, "--dry-run", "--executor", "serial") == 0
    assert "(2 replicates x 1 methods)" in capsys.readouterr().out
    assert os.listdir(camp) == ["campaign.json"]


def test_refused_run_directories(tmp_path, capsys):
    run_dir = tmp_path / "run"
    assert run("evolve", run_dir, "--budget", 4, "--executor", "serial", *SMALL) == 0
    capsys.readouterr()
    assert run("evolve", run_dir, "--budget", 4) == 2
    err = capsys.readouterr().err
    assert "holds a run: pass --resume" in err and err.count("\n") == 1
    assert run("evolve", run_dir, "--resume", "--budget", 3) == 2
    assert "--budget 3: the run's budget is 4, and a resumed run's budget can only grow: " \
        "give 4 or more\n" in capsys.readouterr().err
    afile = tmp_path / "file"
    afile.write_text("x")
    assert run("evolve", afile) == 2
    assert "is a file" in capsys.readouterr().err
    corrupt = tmp_path / "corrupt"
    corrupt.mkdir()
    (corrupt / "run.db").write_bytes(b"not a database at all" * 200)
    for argv in (["evolve", corrupt, "--resume"], ["runs", corrupt]):
        assert run(*argv) == 2
        assert "corrupt or not a run database" in capsys.readouterr().err
    assert run("runs", tmp_path / "nothing") == 2
    assert "no run database here" in capsys.readouterr().err
    empty = tmp_path / "empty"
    empty.mkdir()  # an empty directory is fine
    assert run("evolve", empty, "--budget", 4, "--executor", "serial", *SMALL) == 0


@pytest.mark.slow
@pytest.mark.parametrize("executor", [["--executor", "serial"], ["--workers", "2"]])
def test_kill_9_then_resume_gives_exactly_the_budget(tmp_path, executor):
    run_dir, budget = tmp_path / "run", 40
    fresh = ["--budget", budget, *executor, *SMALL]
    for kill_at in (None, 1, 12, 25):  # None: as soon as the driver has started
        resumable = (run_dir / "run.db").exists()
        process = start(run_dir, *(["--resume", *executor] if resumable else fresh))
        if kill_at is None:
            time.sleep(0.3)
        else:
            wait_for(run_dir, kill_at, process)
        workers = descendants(process.pid)
        process.send_signal(signal.SIGKILL)
        process.wait()
        assert counted(run_dir) < budget
        deadline = time.monotonic() + 10
        while any(Path(f"/proc/{p}").exists() for p in workers):  # no orphan is left
            assert time.monotonic() < deadline
            time.sleep(0.1)
    report = subprocess.run([ARE, "runs", str(run_dir)], capture_output=True, text=True)
    assert "stopped without finishing" in report.stdout
    resumed = subprocess.run([ARE, "evolve", str(run_dir), "--resume", *executor],
                             capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr
    assert "resumed at" in resumed.stdout
    found = check_complete(run_dir, budget)
    if executor[-1] == "serial":  # the resumed serial run is the uninterrupted one
        whole = tmp_path / "whole"
        assert run("evolve", whole, *fresh) == 0
        assert rows(whole) == found


@pytest.mark.slow
def test_ctrl_c_stops_cleanly_and_says_how_to_resume(tmp_path):
    # a small run first compiles and caches the numba kernels: with a cold cache the
    # workers' first episodes take seconds and the timing below would not hold
    assert run("evolve", tmp_path / "warm", "--budget", 4, "--executor", "serial", *SMALL) == 0
    run_dir, budget = tmp_path / "run", 300  # large enough not to finish before the signal
    process = start(run_dir, "--budget", budget, "--workers", 2, *SMALL, "--duration", 10)
    wait_for(run_dir, 5, process)
    live = sqlite3.connect(run_dir / "run.db")  # the database is readable while it runs
    assert live.execute("SELECT status FROM run").fetchone()[0] == "running"
    live.close()
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 130, err
    assert f"Resume with: are evolve {run_dir} --resume" in err
    conn = sqlite3.connect(run_dir / "run.db")
    assert conn.execute("SELECT status FROM run").fetchone()[0] == "interrupted"
    conn.close()
    assert not [p for p in os.listdir(run_dir) if p.startswith(".")]
    assert run("evolve", run_dir, "--resume", "--workers", 2) == 0
    check_complete(run_dir, budget)


def test_report_of_a_run_of_failed_evaluations(tmp_path, capsys):
    from are_evo.evolution import RunConfig, RunDatabase
    from are_evo.evolution._run import drive
    from are_evo.executors import SerialExecutor

    config = RunConfig(budget=3, population=2, duration=2.0)
    ame = config.new_loop()
    with RunDatabase.create(tmp_path / "run.db", config.to_dict(), ame.state(),
                            executor="serial", workers=1) as database:
        drive(ame, SerialExecutor(), database, config, evaluator=lambda *a, **k: 1 / 0)
        database.set_status("finished")
    assert run("runs", tmp_path) == 0
    report = capsys.readouterr().out
    assert "3 failed" in report and "(failed)" in report


def test_best_exports_the_fittest_designs(tmp_path, capsys):
    run_dir, out = tmp_path / "run", tmp_path / "best"
    assert run("evolve", run_dir, "--budget", 6, "--executor", "serial", *SMALL) == 0
    capsys.readouterr()
    assert run("best", run_dir, "-n", 2, "-o", out) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 2 and lines[0].startswith("1. evaluation")
    bundles = sorted(out.iterdir())
    assert [b.name[:3] for b in bundles] == ["01_", "02_"]
    for bundle in bundles:
        assert (bundle / "robot.urdf").exists() and (bundle / "genome.json").exists()
    fitness = [float(line.split("fitness ")[1].split()[0]) for line in lines]
    assert fitness == sorted(fitness, reverse=True)
    assert run("best", run_dir, "-n", 2, "-o", out) == 2
    assert "--overwrite" in capsys.readouterr().err
    assert run("best", tmp_path / "nothing", "-o", tmp_path / "x") == 2
    assert run("best", run_dir, "-n", 0, "-o", tmp_path / "y") == 2
