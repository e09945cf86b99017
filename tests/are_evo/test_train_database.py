"""The training database: what it refuses to open, the robot names it keeps, and the
trained files, which never leave TRAIN_DIR/trained."""

import sqlite3
from pathlib import Path

import pytest

from are_evo.downstream._train_database import FILENAME, TrainDatabase, TrainJob
from are_evo.sqlite_store import DatabaseError

UP = "../"  # hostile names climb: spelt with it, so that no file here names a real path
ESCAPE = f"{UP}{UP}x"


def tree(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


def test_open_refuses_what_is_not_a_training_database(tmp_path):
    with pytest.raises(DatabaseError, match="no training database"):
        TrainDatabase.open(tmp_path / FILENAME)
    (tmp_path / FILENAME).write_text("hello")
    with pytest.raises(DatabaseError, match="corrupt"):
        TrainDatabase.open(tmp_path / FILENAME, readonly=True)


@pytest.mark.parametrize("robot", ["roller", "fittest", "robot-2.v1", "_x", "robôt",
                                   "a" * 64])
def test_robot_names_that_are_plain_file_names(robot, design_json):
    assert TrainJob(robot, "hill", design_json).robot == robot


@pytest.mark.parametrize("robot", [f"{UP}x", "..", ".", ".hidden", "-rf", "a/b", "a\\b",
                                   "/abs", "a b", "a\nb", "", "a" * 65, "x\0y", 5])
def test_robot_names_that_could_name_a_path_are_refused(robot, design_json):
    with pytest.raises(ValueError, match=r"robot name .*\(it names files\)"):
        TrainJob(robot, "hill", design_json)


def _result(design_json, robot, task="hill"):
    """A finished job result; the robot name set past TrainJob's check, as a hostile
    caller could."""
    from are_evo.downstream import JobResult

    job = TrainJob("roller", task, design_json)
    object.__setattr__(job, "robot", robot)
    return JobResult(1, job, "done", 0.5, (0.1, 0.2), 14, 1.0)


def test_write_trained_writes_only_into_trained(tmp_path, design_json):
    from are_evo.downstream._train_database import write_trained

    train_dir = tmp_path / "a" / "b"
    train_dir.mkdir(parents=True)
    written = write_trained(train_dir, [_result(design_json, "roller")])
    assert [p.relative_to(train_dir) for p in written] == [
        Path("trained/roller.design.json"), Path("trained/roller-hill.params.json")]
    before = tree(tmp_path)
    for robot in (ESCAPE, "/tmp/are-escape", "..", f"a/{UP}{ESCAPE}"):
        with pytest.raises(ValueError):  # nothing written, not even the good one first
            write_trained(train_dir, [_result(design_json, "good"),
                                      _result(design_json, robot)])
        assert tree(tmp_path) == before
    assert not Path("/tmp/are-escape.design.json").exists()


def test_write_trained_does_not_follow_a_trained_link_out(tmp_path, design_json):
    from are_evo.downstream._train_database import write_trained

    train_dir, elsewhere = tmp_path / "run", tmp_path / "elsewhere"
    train_dir.mkdir()
    elsewhere.mkdir()
    (train_dir / "trained").symlink_to(elsewhere)  # planted in a run directory
    with pytest.raises(ValueError, match="leads out of"):
        write_trained(train_dir, [_result(design_json, "roller")])
    assert not any(elsewhere.iterdir())


def test_a_training_database_with_a_hostile_robot_name_is_refused(tmp_path, design_json):
    path = tmp_path / FILENAME
    TrainDatabase.create(path, {"seed": 0}, [TrainJob("roller", "hill", design_json)],
                         [None], ["cannot train"], executor="serial", workers=1).close()
    with sqlite3.connect(path) as conn:
        conn.execute("UPDATE job SET robot = ?", (ESCAPE,))
    conn.close()
    with TrainDatabase.open(path, readonly=True) as database, \
            pytest.raises(DatabaseError) as refused:
        database.jobs()
    assert str(refused.value).startswith(f"{path}: job 1 cannot be read (robot name "
                                         f"{ESCAPE!r}: expected")


def crafted_train(path, schema, version=2):
    """A training database of ``schema`` (the toolkit's, or a variant of it) at
    ``version``, with its ``train`` row and one job."""
    form = TrainDatabase.FORMAT
    conn = sqlite3.connect(path)
    conn.execute(f"PRAGMA application_id = {form.application_id}")
    conn.execute(f"PRAGMA user_version = {version}")
    conn.execute("PRAGMA journal_mode = WAL")
    conn.executescript(schema)
    with conn:
        conn.execute("INSERT INTO train (id, config, versions, seed, started, status) "
                     "VALUES (1, '{\"seed\": 0}', '{}', 0, 0, 'stopped')")
        conn.execute("INSERT INTO job (id, robot, task, design, status, evaluations, "
                     "wall_time_s, error) VALUES (1, 'roller', 'hill', '{}', 'done', 4, 0, '')")
    conn.close()
    return path


def test_a_version_1_training_database_as_version_1_wrote_it_opens_and_migrates(tmp_path):
    """Version 1's schema (before the stop rules) opens: a reader migrates a copy in
    memory, the driver the file in place, whose migrated schema then opens again."""
    from are_evo.downstream._train_database import _SCHEMA_1

    path = crafted_train(tmp_path / FILENAME, _SCHEMA_1, version=1)
    with sqlite3.connect(path) as conn:  # version 1's columns, as version 1 wrote them
        assert [c[1] for c in conn.execute("PRAGMA table_info(job)")][-3:] == \
            ["wall_time_s", "n_params", "error"]
        assert [c[1] for c in conn.execute("PRAGMA table_info(generation)")][-2:] == \
            ["restarted", "recorded_at"]
    conn.close()
    before = path.read_bytes()
    with TrainDatabase.open(path, readonly=True) as database:
        assert [(j.status, j.stop_rule) for j in database.jobs()] == [("done", "budget")]
    assert path.read_bytes() == before
    TrainDatabase.open(path).close()  # migrated in place
    for readonly in (True, False):
        with TrainDatabase.open(path, readonly=readonly) as database:
            assert [j.stop_rule for j in database.jobs()] == ["budget"]


@pytest.mark.parametrize("old, new", [
    ("    score REAL NOT NULL,", "    score REAL NOT NULL CHECK (score < 0.5),"),
    ("    best_score REAL,", "    best_score REAL GENERATED ALWAYS AS (1.0) STORED,"),
])
def test_a_training_database_unlike_the_toolkits_is_refused_unread(tmp_path, old, new):
    from are_evo.downstream._train_database import _SCHEMA

    assert old in _SCHEMA
    path = crafted_train(tmp_path / FILENAME, _SCHEMA.replace(old, new))
    with pytest.raises(DatabaseError) as refused:
        TrainDatabase.open(path, readonly=True)
    table = "candidate" if "score <" in new else "job"
    assert str(refused.value) == (f"{path}: the training database's table {table!r} is not "
                                  "as this toolkit writes it at version 2 (its SQL differs): "
                                  "refused unread, since its SQL would run here")
