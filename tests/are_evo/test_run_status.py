"""A run's status text, its evaluation tables and its configuration file
(:mod:`are_evo.run_status`), read from a small real run."""

from __future__ import annotations

import csv
import io
import json
import os
import shutil
import sqlite3
import tomllib

import pytest

from are_evo.evolution import RunConfig, RunDatabase, evolve
from are_evo.run_status import (
    TABLE_FORMATS,
    check_outputs,
    format_duration,
    local_time,
    recent_pace,
    run_config_toml,
    run_status,
    write_outputs,
    write_record,
    write_tables,
)
from are_evo.sqlite_store import take_lock


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("status") / "run"
    evolve(run_dir, RunConfig(budget=4, population=4, duration=1.0, seed=3),
           executor="serial")
    return run_dir


@pytest.mark.parametrize(("seconds", "text"), [
    (0.4, "0 s"), (42, "42 s"), (185, "3 min 05 s"), (7620, "2 h 07 min")])
def test_format_duration(seconds, text):
    assert format_duration(seconds) == text


def test_run_status_names_the_configuration_and_the_best(run_dir):
    with RunDatabase.open(run_dir / "run.db", readonly=True) as database:
        text = run_status(database, top=2)
        (best,) = database.best(1, ok_only=False)
        assert "best" not in run_status(database, top=0).split("\n")[-1]
        with pytest.raises(ValueError, match="top must be 0 or more"):
            run_status(database, top=-1)
    lines = text.splitlines()
    assert lines[0].startswith("run:       mehk, budget 4, population 4")
    assert lines[1].startswith("status:    finished;")
    assert "4/4 counted evaluations" in text
    assert lines[-4] == "best 2:" and lines[-2].split()[0] == str(best.id)


def test_write_tables_to_files_and_a_stream(run_dir, tmp_path):
    written, stream = [], io.StringIO()
    with RunDatabase.open(run_dir / "run.db", readonly=True) as database:
        write_tables(database, {"csv": tmp_path / "t.csv", "json": None}, stream=stream,
                     on_write=lambda path, rows: written.append((path, rows)))
        evaluated = database.summary().evaluated
        with pytest.raises(ValueError, match="unknown format 'xml'"):
            write_tables(database, {"xml": None})
    assert written == [(tmp_path / "t.csv", evaluated)]
    assert len(list(csv.DictReader((tmp_path / "t.csv").open()))) == evaluated
    assert len(json.loads(stream.getvalue())) == evaluated
    assert set(TABLE_FORMATS) == {"csv", "json"}


def test_run_config_toml_is_the_stored_configuration(run_dir):
    text = run_config_toml(run_dir)
    assert text.startswith("# a run's configuration")
    assert tomllib.loads(text) == RunConfig(budget=4, population=4, duration=1.0,
                                            seed=3).to_dict()


def test_a_run_left_running_without_a_driver_says_to_resume(run_dir, tmp_path):
    copy = tmp_path / "run.db"
    shutil.copy(run_dir / "run.db", copy)
    conn = sqlite3.connect(copy)
    conn.execute("UPDATE run SET status = 'running'")
    conn.commit()
    conn.close()
    with RunDatabase.open(copy, readonly=True) as database:
        assert "status:    stopped without finishing (killed?): continue it with " \
            "resume=True;" in run_status(database)


@pytest.mark.parametrize(("times", "pace"), [
    ([], None), ([5.0], None), ([0, 1000], None), ([0, 10, 20, 30, 40], None),  # < 5 gaps
    ([0] * 6, None), ([0, 10, 20, 30, 40, 50], 0.1), ([0, 10, 30, 40, 50, 60], 5 / 60),
    ([0, 10, 20, 1000, 1010, 1020, 1030], 0.1),  # the 980 s pause left out
    ([0, 0, 0, 0, 5, 5], 1.0)])  # a median gap of 0 keeps every gap
def test_recent_pace_leaves_pauses_out(times, pace):
    assert recent_pace(times) == (None if pace is None else pytest.approx(pace))


def test_a_running_evolution_says_its_time_left(run_dir, tmp_path, running_copy):
    """6 counted results 10 s apart: 4 more of a budget of 10 take 40 s; a run without a
    driver (killed) says none."""
    copy = running_copy(run_dir / "run.db", tmp_path / "run.db", budget=10,
                        times=[1000, 1010, 1020, 1030, 1040, 1050])
    with RunDatabase.open(copy, readonly=True) as database:
        assert "left:" not in run_status(database)
    lock = take_lock(copy, "test driver")
    try:
        with RunDatabase.open(copy, readonly=True) as database:
            text = run_status(database)
    finally:
        os.close(lock)
    at = local_time(1050, format="%H:%M:%S")
    assert (f"left:      4 counted evaluations, about 40 s after the last counted result "
            f"({at}), at the pace of the last 6 (pauses left out)") in text.splitlines()


def test_text_from_a_crafted_database_reaches_the_terminal_escaped(run_dir, tmp_path):
    """Escape sequences stored in a run (a screen clear, an OSC 52 clipboard write, a
    right-to-left override) are shown as their escapes, never sent raw."""
    from are_evo.run_status import terminal_safe

    copy = tmp_path / "run"
    shutil.copytree(run_dir, copy)
    with sqlite3.connect(copy / "run.db") as conn:
        conn.execute("UPDATE run SET executor = ?", ("x\x1b[2J\x1b]52;c;aGk=\x07\u202e",))
    conn.close()
    with RunDatabase.open(copy / "run.db", readonly=True) as database:
        text = run_status(database)
    assert "\x1b" not in text and "\x07" not in text and "\u202e" not in text
    assert "last session: x\\x1b[2J\\x1b]52;c;aGk=\\x07\\u202e, " in text
    assert terminal_safe("wheel é ✓") == "wheel é ✓"


def test_check_outputs_refuses_before_any_work(run_dir, tmp_path):
    table, record = tmp_path / "t.csv", tmp_path / "r.run.json"
    assert check_outputs(run_dir, {"csv": table, "json": "-", "record": record,
                                   "top": 5, "plot": None}) == {
        "csv": table, "json": None, "record": record}
    assert check_outputs(run_dir, {"csv": None, "json": ""}) == {}
    (tmp_path / "a_file").write_text("x")
    cases = [({"csv": "-", "record": "-"}, "^argument csv=-, argument record=-: only one "),
             ({"json": run_dir / "run.db-wal"}, "^argument json=.*run database's files"),
             ({"record": tmp_path / "r.txt"}, "^argument record=.*expected a .json file"),
             ({"csv": tmp_path / "a_file" / "t.csv"}, "^argument csv: .*is a file"),
             ({"plot": tmp_path / "missing" / "c.png"}, "^argument plot=.*no such folder"),
             ({"plot": tmp_path / "c.pdf"}, r"^argument plot=.*expected a \.png or \.svg"),
             ({"plot": tmp_path / "a_file" / "c.png"}, "^argument plot: .*is a file")]
    for files, match in cases:
        with pytest.raises(ValueError, match=match):
            check_outputs(run_dir, files)


def test_write_record_to_a_file_and_a_stream(run_dir, tmp_path):
    path, counted = write_record(run_dir, tmp_path / "r.run.json")
    assert path == tmp_path / "r.run.json" and counted == 4
    stream = io.StringIO()
    assert write_record(run_dir, None, stream=stream) is None
    assert json.loads(stream.getvalue()) == json.loads(path.read_text())


def test_write_outputs_writes_tables_record_and_curve_in_order(run_dir, tmp_path):
    outputs = check_outputs(run_dir, {"csv": tmp_path / "t.csv", "json": "-",
                                      "record": tmp_path / "r.run.json",
                                      "plot": tmp_path / "curve.svg"})
    assert outputs["plot"] == tmp_path / "curve.svg"
    lines, stream = [], io.StringIO()
    with RunDatabase.open(run_dir / "run.db", readonly=True) as database:
        write_outputs(database, run_dir, outputs, stream=stream, on_write=lines.append)
    evaluations = len(json.loads(stream.getvalue()))  # every one, counted or not
    assert lines == [f"wrote {tmp_path / 't.csv'} ({evaluations} evaluations)",
                     f"wrote {tmp_path / 'r.run.json'} (run record: 4 counted evaluations)",
                     f"wrote {tmp_path / 'curve.svg'}"]
    assert (tmp_path / "curve.svg").read_text().lstrip().startswith("<?xml")


def test_every_output_has_its_help():
    from are_evo.run_status import OUTPUT_HELP, OUTPUT_NAMES

    assert sorted(OUTPUT_HELP) == sorted(OUTPUT_NAMES)
