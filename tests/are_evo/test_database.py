"""The run database: schema, WAL mode, atomic records, readers while it is written."""

import json
import sqlite3

import numpy as np
import pytest

from are_evo.ame import AME, RunConfig
from are_evo.database import DatabaseError, RunDatabase, driver_running

RESULT = {"fitness": 0.25, "status": "ok", "wall_time_s": 0.5, "sim_time_s": 60.0,
          "voxel_count": 321, "extents": [0.2, 0.1, 0.05],
          "organ_counts": {"wheel": 2, "limb": 1, "sensor": 3, "castor": 0},
          "descriptor": [[5, 1], [77, 3]], "summary": {"cells_visited": 16}, "error": "",
          "worker": "host:1"}


@pytest.fixture
def run(tmp_path):
    config = RunConfig(budget=10, population=3, duration=5.0, seed=2)
    ame = config.new_loop()
    database = RunDatabase.create(tmp_path / "run" / "run.db", config.to_dict(), ame.state(),
                                  executor="serial", workers=1)
    yield database, config, ame
    database.close()


def test_create_stores_config_versions_and_state(run):
    database, config, ame = run
    assert database.journal_mode() == "wal"
    info = database.run_info()
    assert info.config == config.to_dict() and info.seed == 2 and info.status == "running"
    assert {"python", "numpy", "mujoco", "are-toolkit"} <= set(info.versions)
    assert (info.executor, info.workers) == ("serial", 1)
    assert database.state() == json.loads(json.dumps(ame.state()))
    assert not list(database.path.parent.glob(".*"))  # no temporary file left


def test_record_round_trip(run):
    database, _, ame = run
    candidate = ame.ask()
    assert ame.tell(candidate, RESULT)
    database.record(candidate, RESULT, True, ame.state())
    (row,) = database.query("SELECT * FROM evaluation")
    assert row["id"] == candidate.id and row["parent_id"] is None
    assert row["genome"] == candidate.genome.to_json()
    assert (row["fitness"], row["status"], row["counted"]) == (0.25, "ok", 1)
    assert (row["wall_time_s"], row["sim_time_s"], row["worker"]) == (0.5, 60.0, "host:1")
    assert (row["voxel_count"], row["wheels"], row["limbs"], row["sensors"],
            row["castors"]) == (321, 2, 1, 3, 0)
    assert json.loads(row["extents"]) == RESULT["extents"]
    assert json.loads(row["descriptor"]) == RESULT["descriptor"]
    assert json.loads(row["summary"]) == RESULT["summary"]
    assert database.state()["counted"] == 1
    assert database.genomes([candidate.id, 999]) == {candidate.id: candidate.genome}
    restored = AME.from_state(database.state(), database.genomes(ame.population))
    assert restored.state() == json.loads(json.dumps(ame.state()))


def test_a_record_and_its_state_commit_together(run):
    database, _, ame = run
    candidate = ame.ask()
    ame.tell(candidate, RESULT)
    database.record(candidate, RESULT, True, ame.state())
    before = database.state()
    with pytest.raises(sqlite3.IntegrityError):  # the same id twice
        database.record(candidate, RESULT, True, {"changed": True})
    assert database.state() == before
    assert len(database.query("SELECT id FROM evaluation")) == 1


def test_readable_while_the_driver_writes(run):
    database, _, ame = run
    with RunDatabase.open(database.path, readonly=True) as reader:
        assert reader.query("SELECT count(*) FROM evaluation")[0][0] == 0
        for _ in range(3):
            candidate = ame.ask()
            ame.tell(candidate, RESULT)
            database.record(candidate, RESULT, True, ame.state())
            (n,) = reader.query("SELECT count(*) FROM evaluation")[0]
            assert n == ame.told  # each commit is visible at once
        assert reader.state()["counted"] == 3
        with pytest.raises(sqlite3.OperationalError, match="readonly"):
            reader.query("DELETE FROM evaluation")


def test_one_driver_at_a_time(run):
    database, _, _ = run
    assert driver_running(database.path)
    with pytest.raises(DatabaseError, match="another 'are evolve'"):
        RunDatabase.open(database.path)
    database.close()
    assert not driver_running(database.path)
    RunDatabase.open(database.path).close()


def test_set_status(run):
    database, _, _ = run
    database.set_status("interrupted")
    info = database.run_info()
    assert info.status == "interrupted" and info.ended >= info.started
    database.set_status("running", executor="process", workers=2)
    info = database.run_info()
    assert (info.status, info.ended, info.executor, info.workers) == ("running", None,
                                                                      "process", 2)


def test_create_refuses_an_existing_file(run):
    database, config, ame = run
    with pytest.raises(FileExistsError):
        RunDatabase.create(database.path, config.to_dict(), ame.state(), executor="serial",
                           workers=1)


def test_open_refuses_what_is_not_a_run_database(tmp_path):
    with pytest.raises(DatabaseError, match="no run database"):
        RunDatabase.open(tmp_path / "run.db")
    garbage = tmp_path / "garbage.db"
    garbage.write_bytes(np.random.default_rng(0).bytes(4096))
    with pytest.raises(DatabaseError, match="corrupt or not a run database"):
        RunDatabase.open(garbage)
    other = tmp_path / "other.db"
    sqlite3.connect(other).execute("CREATE TABLE t (x)").connection.close()
    with pytest.raises(DatabaseError, match="not an ARE run database"):
        RunDatabase.open(other, readonly=True)



def _record(database, ame, fitness, status="ok", counted=None):
    candidate = ame.ask()
    result = {**RESULT, "fitness": fitness, "status": status}
    told = ame.tell(candidate, result)
    database.record(candidate, result, told if counted is None else counted, ame.state())
    return candidate.id


def test_best_summary_and_evaluations_read_what_was_recorded(run):
    database, _, ame = run
    ids = [_record(database, ame, f, s) for f, s in
           ((0.25, "ok"), (0.75, "unstable"), (0.5, "ok"), (None, "non-viable"))]
    assert [row.id for row in database.best(5)] == [ids[2], ids[0]]  # ok only
    assert [row.id for row in database.best(2, ok_only=False)] == [ids[1], ids[2]]
    assert database.best(0) == []
    row = database.best(1)[0]
    assert (row.fitness, row.status, row.counted, row.wheels, row.voxel_count) == (
        0.5, "ok", True, 2, 321)
    summary = database.summary()
    assert summary.counted == database.counted() == 3 and summary.evaluated == 4
    assert summary.by_status == {"ok": 2, "unstable": 1, "non-viable": 1}
    assert summary.best.id == ids[1] and summary.budget == 10 and not summary.finished
    assert summary.wall_time_median_s == 0.5 and summary.wall_time_total_s == 1.5
    assert summary.first_recorded <= summary.last_recorded
    table = database.counted_evaluations()
    assert list(table.ids) == ids[:3] and list(table.ok) == [True, False, True]
    assert table.extents.shape == (3, 3) and list(table.organs["sensors"]) == [3, 3, 3]
    described = database.descriptors(["ok"])
    assert [(i, status) for i, _, status, _ in described] == [(ids[0], "ok"), (ids[2], "ok")]
    assert described[0][3] == RESULT["descriptor"]


def test_an_empty_run_summarises(run):
    summary = run[0].summary()
    assert (summary.counted, summary.evaluated, summary.best) == (0, 0, None)
    assert summary.wall_time_median_s is None and summary.first_recorded is None
