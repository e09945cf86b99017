"""The run database: schema, WAL mode, atomic records, readers while it is written."""

import ctypes
import json
import os
import shutil
import sqlite3
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from are_design import decode
from are_evo.evolution import AME, RunConfig
from are_evo.evolution._database import DatabaseError, RunDatabase
from are_evo.sqlite_store import driver_running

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
        with pytest.raises(DatabaseError, match="readonly"):  # a reader cannot write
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


def test_a_killed_creations_temporaries_are_removed_by_the_next(tmp_path):
    config = RunConfig(budget=10, population=3, duration=5.0, seed=2)
    left = [tmp_path / ".run.db.4242.tmp", tmp_path / ".run.db.4242.tmp-wal"]
    for path in left:
        path.write_text("half")
    (tmp_path / ".run.db.notes.tmp").write_text("mine")
    RunDatabase.create(tmp_path / "run.db", config.to_dict(), config.new_loop().state(),
                       executor="serial", workers=1).close()
    assert not any(path.exists() for path in left)
    assert (tmp_path / ".run.db.notes.tmp").read_text() == "mine"


def test_a_failed_creation_leaves_nothing_it_made(tmp_path):
    config = RunConfig(budget=10, population=3, duration=5.0, seed=2)
    state = config.new_loop().state()
    with pytest.raises(TypeError):
        RunDatabase.create(tmp_path / "a" / "b" / "run.db", config.to_dict(),
                           {**state, "rng": object()}, executor="serial", workers=1)
    assert list(tmp_path.iterdir()) == []
    (tmp_path / "kept").mkdir()
    with pytest.raises(TypeError):
        RunDatabase.create(tmp_path / "kept" / "run.db", config.to_dict(),
                           {**state, "rng": object()}, executor="serial", workers=1)
    assert (tmp_path / "kept").is_dir() and list((tmp_path / "kept").iterdir()) == []


def test_a_lock_file_removed_while_it_is_taken_is_not_what_is_held(tmp_path, monkeypatch):
    """A failed creation removes its lock file: a driver that opened that file just before
    locks the file in place, not the removed one (else two would hold the lock)."""
    import fcntl
    import os

    from are_evo import sqlite_store

    path, flocked = tmp_path / "run.db", []
    real = fcntl.flock

    def flock(fd, operation):
        if not flocked:  # between the open and the lock: the file is removed
            sqlite_store.lock_path(path).unlink()
        flocked.append(fd)
        return real(fd, operation)

    monkeypatch.setattr(fcntl, "flock", flock)
    held = sqlite_store.take_lock(path, "test")
    assert len(flocked) == 2 and os.path.samestat(
        os.fstat(held), os.stat(sqlite_store.lock_path(path)))
    monkeypatch.undo()
    with pytest.raises(sqlite_store.DatabaseError, match="another test"):
        sqlite_store.take_lock(path, "test")
    os.close(held)


def test_a_failed_write_says_the_cause_sqlite_hides(tmp_path, monkeypatch):
    import shutil
    import sqlite3

    from are_evo.write_faults import write_failure

    io_error = sqlite3.OperationalError("disk I/O error")
    io_error.sqlite_errorname = "SQLITE_IOERR_WRITE"
    monkeypatch.setattr(shutil, "disk_usage", lambda path: shutil._ntuple_diskusage(9, 9, 0))
    assert write_failure(io_error, tmp_path / "run" / "run.db") == \
        "disk I/O error (no space left on the device)"
    locked = sqlite3.OperationalError("database is locked")
    locked.sqlite_errorname = "SQLITE_BUSY"
    assert write_failure(locked, tmp_path) == "database is locked"
    monkeypatch.undo()
    read_error = sqlite3.OperationalError("disk I/O error")
    read_error.sqlite_errorname = "SQLITE_IOERR_READ"  # not a write: no cause guessed
    assert write_failure(read_error, tmp_path) == "disk I/O error"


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


def test_the_evaluation_table_flattens_every_evaluation(run):
    """Plain columns as stored, extents and summary points as axis columns, the summary's
    scalars as columns, grids only beside; CSV and JSON say the same as the rows."""
    import csv
    import io

    database, _, ame = run
    explored = {**RESULT, "summary": {"cells_visited": 7, "final_position": [0.25, 0.75],
                                      "final_position_m": [0.1, -0.2, 0.05], "left": True,
                                      "visited_grid": [[True, False], [False, False]],
                                      "nothing": None}}
    dead = {**RESULT, "fitness": None, "status": "non-viable", "voxel_count": None,
            "extents": None, "organ_counts": None, "descriptor": None,
            "summary": {"reason": "no wheel, limb or castor"}, "error": "x,\"y\"\nz"}
    told = []
    for result in (RESULT, explored, dead):
        candidate = ame.ask()
        database.record(candidate, result, ame.tell(candidate, result), ame.state())
        told.append(candidate)
    table = database.evaluation_table()
    summaries = ["summary.cells_visited", "summary.final_position.x", "summary.final_position.y",
                 "summary.final_position_m.x", "summary.final_position_m.y",
                 "summary.final_position_m.z", "summary.left", "summary.reason"]
    assert table.columns == ("id", "parent_id", "status", "counted", "fitness", "wall_time_s",
                             "sim_time_s", "worker", "voxel_count", "wheels", "limbs",
                             "sensors", "castors", "error", "recorded_at", "extents.x",
                             "extents.y", "extents.z", *summaries, "descriptor")
    assert len(table) == 3 and all(tuple(row) == table.columns for row in table.rows)
    stored = database.query("SELECT * FROM evaluation ORDER BY id")
    for row, record in zip(table.rows, stored, strict=True):
        for name in ("id", "parent_id", "status", "fitness", "wall_time_s", "sim_time_s",
                     "worker", "voxel_count", "wheels", "limbs", "sensors", "castors",
                     "error", "recorded_at"):
            assert row[name] == record[name], name
        assert row["counted"] is bool(record["counted"])
    first, second, third = table.rows
    assert [first[f"extents.{a}"] for a in "xyz"] == RESULT["extents"]
    assert first["summary.cells_visited"] == 16 and first["summary.reason"] is None
    assert first["summary.final_position.x"] is None
    assert (second["summary.cells_visited"], second["summary.left"]) == (7, True)
    assert [second[f"summary.final_position.{a}"] for a in "xy"] == [0.25, 0.75]
    assert [second[f"summary.final_position_m.{a}"] for a in "xyz"] == [0.1, -0.2, 0.05]
    assert (third["counted"], third["fitness"], third["extents.x"], third["wheels"],
            third["descriptor"]) == (False, None, None, None, None)
    assert third["summary.reason"] == "no wheel, limb or castor"
    assert first["descriptor"] == RESULT["descriptor"]
    assert table.summaries[1] == explored["summary"]  # the grid, the None: beside the rows
    assert table.genomes == tuple(json.loads(c.genome.to_json()) for c in told)

    lines = list(csv.reader(io.StringIO(table.to_csv())))
    assert tuple(lines[0]) == table.columns and len(lines) == 4
    for line, row in zip(lines[1:], table.rows, strict=True):
        expected = {name: "" if value is None else json.dumps(value) if name == "descriptor"
                    else repr(value) if isinstance(value, float) else str(value)
                    for name, value in row.items()}
        assert dict(zip(table.columns, line, strict=True)) == expected
    assert lines[3][table.columns.index("error")] == "x,\"y\"\nz"  # quoted, one row
    objects = json.loads(table.to_json())
    assert [o.pop("genome") for o in objects] == list(table.genomes)
    assert [o.pop("summary") for o in objects] == list(table.summaries)
    assert objects == list(table.rows)
    lines = table.to_json().splitlines()  # one evaluation per line, in brackets
    assert len(lines) == 5 and (lines[0], lines[-1]) == ("[", "]")


def test_an_empty_table_and_a_corrupt_one(run):
    database, _, ame = run
    empty = database.evaluation_table()
    assert len(empty) == 0 and empty.to_csv().startswith("id,parent_id,status,counted,")
    assert json.loads(empty.to_json()) == []
    _record(database, ame, 0.5)
    for column, text in (("extents", "[1, 2]"), ("summary", "[1, 2]"), ("descriptor", "[1,"),
                         ("genome", "{")):
        with database._conn:
            saved = database._conn.execute(f"SELECT {column} FROM evaluation").fetchone()[0]
            database._conn.execute(f"UPDATE evaluation SET {column} = ?", (text,))
        with pytest.raises(DatabaseError, match="corrupt run database"):
            database.evaluation_table()
        with database._conn:
            database._conn.execute(f"UPDATE evaluation SET {column} = ?", (saved,))
    assert len(database.evaluation_table()) == 1


# -- a run the reader cannot write (an archive, a shared folder) -------------------------
#
# The test runs each reader in a child process that the permission bits bind. Run as a
# user, chmod alone does it. Run as root (CI containers), chmod binds nobody, so the
# child drops CAP_DAC_OVERRIDE, CAP_DAC_READ_SEARCH and CAP_FOWNER from its capability
# bounding set before it starts Python: root is then held to the owner's bits of its
# own files like anyone, and SQLite really cannot make the -shm file beside run.db.
# Where neither works (no prctl), the tests skip; the child proves first that it cannot
# create a file in the directory.

REPO = Path(__file__).resolve().parents[2]
_PR_CAPBSET_DROP = 24
_DAC_CAPABILITIES = (1, 2, 3)  # CAP_DAC_OVERRIDE, CAP_DAC_READ_SEARCH, CAP_FOWNER


def _bound_by_permissions() -> None:
    """In the child, before exec: as root, give up what bypasses the permission bits."""
    if os.geteuid() == 0:
        libc = ctypes.CDLL(None, use_errno=True)
        for capability in _DAC_CAPABILITIES:
            if libc.prctl(_PR_CAPBSET_DROP, capability, 0, 0, 0) != 0:
                raise OSError(ctypes.get_errno(), "prctl(PR_CAPBSET_DROP)")


def unprivileged(code: str, *args: Path) -> dict:
    """Run ``code`` (which prints one JSON line) in a child bound by the permission bits,
    with the directory ``args[0]`` checked to be unwritable for it; its JSON."""
    probe = textwrap.dedent("""
        import json, os, sys
        try:
            open(os.path.join(sys.argv[1], "probe"), "x").close()
        except PermissionError:
            pass
        else:
            print(json.dumps({"can_write": True}))
            sys.exit(0)
    """) + textwrap.dedent(code)
    try:
        done = subprocess.run([sys.executable, "-c", probe, *map(str, args)], cwd=REPO,
                              env={**os.environ, "PYTHONPATH": str(REPO)},
                              capture_output=True, text=True, timeout=300,
                              preexec_fn=_bound_by_permissions)
    except (OSError, subprocess.SubprocessError) as exc:
        pytest.skip(f"cannot start a child bound by the permission bits here ({exc})")
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout.strip().splitlines()[-1])
    if result.get("can_write"):
        pytest.skip("this system lets the child write a read-only directory (root "
                    "without a capability bounding set?)")
    return result


def make_run(run_dir: Path, n: int = 12) -> None:
    """A finished run of real random genomes with synthetic scores, and beside it a
    training database of one job (failed: nothing to evaluate)."""
    from are_evo.downstream import TrainDatabase, TrainJob

    config = RunConfig(budget=10, population=3, duration=5.0, seed=5)
    ame = config.new_loop()
    rng = np.random.default_rng(5)
    with RunDatabase.create(run_dir / "run.db", config.to_dict(), ame.state(),
                            executor="serial", workers=1) as database:
        for _ in range(n):
            candidate = ame.ask()
            design = decode(candidate.genome)
            result = {**RESULT, "fitness": float(rng.uniform(0.5, 0.9)) if design.viable
                      else None, "status": "ok" if design.viable else "non-viable",
                      "descriptor": [list(p) for p in design.descriptor]}
            database.record(candidate, result, ame.tell(candidate, result), ame.state())
        database.set_status("finished")
    job = TrainJob("fittest", "hill", design.to_json(), candidate.id, "mehk")
    TrainDatabase.create(run_dir / "train.db", {"seed": 0}, [job], [None], ["untrained"],
                         executor="serial", workers=1).close()


def freeze(directory: Path) -> list[str]:
    """Make a directory and its files read-only (like an archive); its file names."""
    for path in directory.iterdir():
        path.chmod(0o444)
    directory.chmod(0o555)
    return sorted(p.name for p in directory.iterdir())


@pytest.fixture
def archived(tmp_path):
    """A finished run in a directory (``tmp_path/run``) that the readers cannot write;
    writable again after the test."""
    run_dir = tmp_path / "run"
    make_run(run_dir)
    yield run_dir
    for directory in tmp_path.iterdir():
        if directory.is_dir():
            directory.chmod(0o755)


READERS = """
from are_evo.evolution._database import DatabaseError, RunDatabase
from are_evo.sqlite_store import driver_running
from are_evo.report import load_run
from are_evo.evolution import evolve, export_best, run_config
from are_evo.downstream import select_run

run, out = sys.argv[1], sys.argv[2]
path = os.path.join(run, "run.db")
seen = {}
with RunDatabase.open(path, readonly=True) as database:
    seen["counted"] = database.counted()
    seen["best"] = [row.id for row in database.best(3)]
seen["driving"] = driver_running(path)
seen["config"] = run_config(run).to_dict()
seen["picks"] = select_run(run).picks
seen["exported"] = [row.id for row, _ in export_best(run, out, 1)]
report = load_run(run)  # run.db, the selection it computes, train.db
seen["report"] = [report.evaluated, [job.robot for job in report.jobs]]
try:
    evolve(run, resume=True, executor="serial")
except DatabaseError as exc:
    seen["resume"] = str(exc)
seen["files"] = sorted(os.listdir(run))
print(json.dumps(seen))
"""


@pytest.mark.parametrize("read_before", [False, True])
def test_an_archived_run_is_read_by_every_reader(archived, tmp_path, read_before):
    """``read_before``: an ordinary SQLite reader (another program) opened it before it
    was archived and left its empty -wal and -shm files; else only run.db is there (its
    driver's last close removed them, and this toolkit's readers make none)."""
    from are_evo.downstream import TrainDatabase, select_run
    from are_evo.evolution import run_config

    with RunDatabase.open(archived / "run.db", readonly=True) as database:
        counted, best = database.counted(), [row.id for row in database.best(3)]
        evaluated = database.summary().evaluated
    expected_picks = select_run(archived).picks
    with TrainDatabase.open(archived / "train.db", readonly=True) as database:
        assert [job.job.robot for job in database.jobs()] == ["fittest"]
    for name in ("run.db", "train.db"):
        for suffix in ("-wal", "-shm"):
            leftover = archived / f"{name}{suffix}"
            assert not leftover.exists()  # the readers above left no trace
            if read_before:
                leftover.touch()
    files = freeze(archived)
    assert ("run.db-wal" in files) == read_before
    seen = unprivileged(READERS, archived, tmp_path / "best")
    assert (seen["counted"], seen["best"]) == (counted, best) and not seen["driving"]
    assert seen["config"] == run_config(archived).to_dict()
    assert seen["picks"] == expected_picks and seen["exported"] == best[:1]
    assert seen["report"] == [evaluated, ["fittest"]]
    assert seen["resume"] == (f"{archived / 'run.db'}: cannot take the driver's lock "
                              "run.db.lock (Permission denied); a run or training is "
                              "written only where its directory can be written")
    assert seen["files"] == files  # nothing made beside it


def test_an_archived_run_with_commits_left_in_its_log_says_so(archived, tmp_path):
    """A run copied while its driver had commits in the write-ahead log (not folded into
    run.db): immutable would read the old file, so the reader refuses in one line; with
    the -shm file copied too, SQLite reads the log."""
    conn = sqlite3.connect(archived / "run.db")
    conn.execute("PRAGMA wal_autocheckpoint = 0")
    with conn:
        conn.execute("UPDATE run SET status = 'in the log'")
    logged, with_shm = tmp_path / "logged", tmp_path / "with_shm"
    for copy, names in ((logged, ("run.db", "run.db-wal")),
                        (with_shm, ("run.db", "run.db-wal", "run.db-shm"))):
        copy.mkdir()
        for name in names:
            shutil.copy(archived / name, copy / name)
    conn.close()
    size = (logged / "run.db-wal").stat().st_size
    assert size > 0
    freeze(logged)
    freeze(with_shm)
    code = """
    from are_evo.evolution import DatabaseError, RunDatabase
    seen = {}
    for run in sys.argv[1:]:
        try:
            with RunDatabase.open(os.path.join(run, "run.db"), readonly=True) as database:
                seen[run] = database.run_info().status
        except DatabaseError as exc:
            seen[run] = str(exc)
    print(json.dumps(seen))
    """
    seen = unprivileged(code, logged, with_shm)
    assert seen[str(logged)] == (
        f"{logged / 'run.db'}: its write-ahead log run.db-wal holds {size} bytes of commits "
        "not yet in the file (its driver was stopped before it could fold them in), and "
        "its directory cannot be written to fold them in now; copy the directory "
        "somewhere writable and read the copy")
    assert seen[str(with_shm)] == "in the log"


def test_a_driven_run_in_an_unwritable_directory_is_not_read_immutable(archived):
    from are_evo.sqlite_store import take_lock

    lock = take_lock(archived / "run.db", "test")  # as a driver would
    try:
        freeze(archived)
        code = """
        from are_evo.evolution._database import DatabaseError, RunDatabase
        from are_evo.sqlite_store import driver_running
        try:
            RunDatabase.open(os.path.join(sys.argv[1], "run.db"), readonly=True).close()
            seen = {"opened": True}
        except DatabaseError as exc:
            seen = {"refused": str(exc)}
        seen["driving"] = driver_running(os.path.join(sys.argv[1], "run.db"))
        print(json.dumps(seen))
        """
        seen = unprivileged(code, archived)
    finally:
        os.close(lock)
    assert seen["driving"]
    assert seen["refused"].startswith(f"{archived / 'run.db'}: cannot be read while 'are "
                                      "evolve' is driving this run: its directory cannot be "
                                      "written (")
    assert seen["refused"].endswith("); read it once the driver has ended")


def test_a_genome_of_a_future_version_is_a_database_error(run):
    database, _, ame = run
    first = _record(database, ame, 0.5)
    second = _record(database, ame, 0.75)
    doc = json.loads(database.query("SELECT genome FROM evaluation WHERE id = ?",
                                    (second,))[0][0])
    with database._conn:
        database._conn.execute("UPDATE evaluation SET genome = ? WHERE id = ?",
                               (json.dumps({**doc, "version": 99}), second))
    assert list(database.genomes([first])) == [first]
    with pytest.raises(DatabaseError) as refused:
        database.genomes([first, second])
    assert str(refused.value) == (f"{database.path}: the genome of evaluation {second} "
                                  "cannot be read (unsupported genome version 99; this "
                                  "toolkit reads version 1)")
    database.set_status("finished")
    database.close()
    from are_evo.evolution import evolve, export_best

    run_dir = database.path.parent
    with pytest.raises(DatabaseError, match=f"the genome of evaluation {second} cannot"):
        export_best(run_dir, run_dir.parent / "best", 1)  # are best
    with pytest.raises(DatabaseError, match=f"the genome of evaluation {second} cannot"):
        evolve(run_dir, resume=True, executor="serial")  # a member of the population
    from are_evo.report import ReportError, load_run

    with pytest.raises(ReportError, match=f"the genome of evaluation {second} cannot"):
        load_run(run_dir)


def test_one_organ_count_column_per_organ_type():
    """The module's own list, kept apart so that a reader of a run does not import the
    catalogue (and its mesh libraries)."""
    from are_design import ORGAN_TYPES
    from are_evo.evolution._database import ORGAN_COLUMNS

    assert set(ORGAN_COLUMNS) == set(ORGAN_TYPES)
    assert len(set(ORGAN_COLUMNS.values())) == len(ORGAN_TYPES)


@pytest.mark.parametrize("sql", [
    # a trigger that would rewrite every result a resumed run records
    "CREATE TRIGGER rewrite AFTER INSERT ON evaluation BEGIN "
    "UPDATE evaluation SET fitness = 1 WHERE id = NEW.id; END",
    # a view that never ends, named as a reader might query
    "CREATE VIEW forever AS WITH RECURSIVE n(i) AS (SELECT 1 UNION ALL SELECT i + 1 FROM n) "
    "SELECT i FROM n",
    # a table to copy genomes to
    "CREATE TABLE hidden (genome TEXT)",
    "CREATE INDEX mine ON evaluation (genome)",
])
def test_a_database_holding_sql_of_its_own_is_refused_unread(tmp_path, sql):
    """Triggers, views, tables and indexes the toolkit never writes are refused on opening,
    for reading and for writing, before any of the file's SQL can run."""
    path = tmp_path / "run.db"
    config = RunConfig(budget=2, population=2)
    RunDatabase.create(path, config.to_dict(), config.new_loop().state(), executor="serial",
                       workers=1).close()
    with sqlite3.connect(path) as conn:
        conn.execute(sql)
    conn.close()
    for readonly in (True, False):
        with pytest.raises(DatabaseError, match="holds what this toolkit never writes") as e:
            RunDatabase.open(path, readonly=readonly)
        assert str(e.value).startswith(f"{path}: the run database holds what")
        assert "\n" not in str(e.value)


def crafted_run(path, schema, version=2):
    """A run database of ``schema`` (the toolkit's, or a variant of it) at ``version``,
    holding a real new run's ``run`` and ``state`` rows."""
    config = RunConfig(budget=2, population=2)
    real = path.with_name(f"real-{path.name}")
    RunDatabase.create(real, config.to_dict(), config.new_loop().state(), executor="serial",
                       workers=1).close()
    conn = sqlite3.connect(path)
    conn.execute(f"PRAGMA application_id = {RunDatabase.FORMAT.application_id}")
    conn.execute(f"PRAGMA user_version = {version}")
    conn.execute("PRAGMA journal_mode = WAL")
    conn.executescript(schema)
    conn.execute("ATTACH ? AS real", (str(real),))
    with conn:
        for table in ("run", "state"):
            conn.execute(f"INSERT INTO main.{table} SELECT * FROM real.{table}")
    conn.close()
    return path


LAST_COLUMN = "    recorded_at REAL NOT NULL\n);\nCREATE INDEX"


@pytest.mark.parametrize("table, old, new", [
    # a CHECK that makes the toolkit's own writes fail
    ("table 'evaluation'", LAST_COLUMN,
     LAST_COLUMN.replace("NULL\n", "NULL,\n    CHECK (fitness < 0.5)\n")),
    # a generated column that forges every score read
    ("table 'evaluation'", "    fitness REAL,",
     "    fitness REAL GENERATED ALWAYS AS (1.0) VIRTUAL,"),
    ("table 'evaluation'", "    counted INTEGER NOT NULL,",
     "    counted INTEGER NOT NULL DEFAULT 1,"),  # another DEFAULT
    ("table 'evaluation'", LAST_COLUMN, LAST_COLUMN.replace("NULL\n", "NULL,\n    extra\n")),
    ("table 'evaluation'", "    status TEXT NOT NULL,\n    counted",
     "    status TEXT NOT NULL COLLATE NOCASE,\n    counted"),
    ("table 'evaluation'", "    fitness REAL,", "    fitness TEXT,"),
    ("table 'run'", "    ended REAL,", "    ended REAL NOT NULL ON CONFLICT IGNORE,"),
    ("table 'state'", "    saved_at REAL NOT NULL\n)", "    saved_at REAL NOT NULL\n) STRICT"),
    ("table 'rescore'", "    controller TEXT NOT NULL,", "    controller TEXT NOT NULL UNIQUE,"),
    ("index 'evaluation_fitness'", "(counted, fitness)", "(fitness)"),
    ("index 'evaluation_fitness'", "(counted, fitness)", "(counted, fitness) WHERE counted"),
])
def test_a_table_or_index_unlike_the_toolkits_is_refused_unread(tmp_path, table, old, new):
    """A table or an index of the toolkit's name whose SQL is not the toolkit's is refused
    on opening, naming it, for reading and for writing: its constraints, defaults and
    generated columns would run inside the toolkit."""
    from are_evo.evolution._database import _SCHEMA

    assert old in _SCHEMA
    path = crafted_run(tmp_path / "run.db", _SCHEMA.replace(old, new, 1))
    for readonly in (True, False):
        with pytest.raises(DatabaseError) as refused:
            RunDatabase.open(path, readonly=readonly)
        assert str(refused.value) == (f"{path}: the run database's {table} is not as this "
                                      "toolkit writes it at version 2 (its SQL differs): "
                                      "refused unread, since its SQL would run here")


def test_white_space_is_all_that_may_differ_from_the_toolkits_schema(tmp_path):
    from are_evo.evolution._database import _SCHEMA

    spaced = _SCHEMA.replace("    ", "\t \r\n").replace("(", " ( ").replace(",", " ,")
    with RunDatabase.open(crafted_run(tmp_path / "run.db", spaced), readonly=True) as database:
        assert database.evaluation_ids() == []
    for other in ("NOT NULL", "NOT/**/NULL"), ("INTEGER NOT NULL", "integer not null"), \
            ("ended REAL", "ended\xa0REAL"), ("ended REAL", '"ended" REAL'), \
            ("ended REAL", "ended REAL -- a comment\n"):
        path = crafted_run(tmp_path / f"{len(list(tmp_path.iterdir()))}.db",
                           _SCHEMA.replace(*other, 1))
        with pytest.raises(DatabaseError, match="is not as this toolkit writes it"):
            RunDatabase.open(path, readonly=True)


def test_a_run_database_lacking_a_table_is_refused(tmp_path):
    from are_evo.evolution._database import _SCHEMA_1

    path = crafted_run(tmp_path / "run.db", _SCHEMA_1)  # version 2 without its rescore table
    with pytest.raises(DatabaseError) as refused:
        RunDatabase.open(path, readonly=True)
    assert str(refused.value) == (f"{path}: corrupt run database: it lacks table 'rescore', "
                                  "which this toolkit writes at version 2")
    # and a version-1 file holding version 2's table
    from are_evo.evolution._database import _SCHEMA

    path = crafted_run(tmp_path / "v1.db", _SCHEMA, version=1)
    with pytest.raises(DatabaseError, match=r"holds what this toolkit never writes .*'rescore'"):
        RunDatabase.open(path, readonly=True)


def test_a_version_1_run_database_as_version_1_wrote_it_opens_and_migrates(tmp_path):
    """A file of schema version 1 (created by version 1's script) opens for a reader, which
    migrates a copy in memory and leaves the file as it is; the driver migrates it in
    place, and the migrated schema opens again."""
    from are_evo.evolution._database import _SCHEMA_1

    path = crafted_run(tmp_path / "run.db", _SCHEMA_1, version=1)
    before = path.read_bytes()
    with RunDatabase.open(path, readonly=True) as database:
        assert database.rescores() == [] and database.run_info().status == "running"
    assert path.read_bytes() == before
    RunDatabase.open(path).close()  # the driver: migrated in place
    with sqlite3.connect(path) as conn:
        assert conn.execute("PRAGMA user_version").fetchone() == (2,)
    conn.close()
    for readonly in (True, False):
        with RunDatabase.open(path, readonly=readonly) as database:
            assert database.rescores() == []


def new_run(path, evaluations):
    """A new run's database at ``path`` with ``evaluations`` rows of one genome, fast."""
    config = RunConfig(budget=2, population=2)
    ame = config.new_loop()
    RunDatabase.create(path, config.to_dict(), ame.state(), executor="serial",
                       workers=1).close()
    with sqlite3.connect(path) as conn:
        conn.execute("WITH RECURSIVE n(i) AS (SELECT 1 UNION ALL SELECT i + 1 FROM n WHERE "
                     "i < ?) INSERT INTO evaluation (id, genome, fitness, status, counted, "
                     "wall_time_s, sim_time_s, error, recorded_at) SELECT i, ?, i * 0.5, "
                     "'ok', 1, 0.5, 1, '', i FROM n", (evaluations, ame.ask().genome.to_json()))
    conn.close()
    return path


def test_a_query_past_its_time_bound_is_stopped_in_one_line(tmp_path, monkeypatch):
    """Each statement is stopped once it has run MAX_QUERY_SECONDS (here 0: past the
    first look at the clock, after 10000 steps of SQLite's machine): a read of a crafted
    table that takes long is one line naming the file, and the next query runs."""
    from are_evo import sqlite_store

    path = new_run(tmp_path / "run.db", 20_000)
    monkeypatch.setattr(sqlite_store, "MAX_QUERY_SECONDS", 0.0)
    for readonly in (True, False):
        with RunDatabase.open(path, readonly=readonly) as database:  # small statements run
            assert database.run_info().status == "running"
            for read in (database.summary, database.evaluation_ids, database.counted,
                         database.evaluation_table, lambda: database.genomes(range(20_000))):
                with pytest.raises(DatabaseError) as stopped:
                    read()
                assert str(stopped.value) == (f"{path}: a query of the run database ran past "
                                              "0 s (are_evo.sqlite_store.MAX_QUERY_SECONDS): "
                                              "stopped")
            assert database.state()["budget"] == 2  # the next query runs
    monkeypatch.setattr(sqlite_store, "MAX_QUERY_SECONDS", 60.0)
    with RunDatabase.open(path, readonly=True) as database:
        assert database.counted() == 20_000


def test_a_query_past_its_row_bound_is_refused_in_one_line(tmp_path, monkeypatch):
    """A query gives at most MAX_ROWS rows (here 13, then 12), whether fetched all at
    once, a few at a time or one by one: beyond, the read is one line naming the file."""
    from are_evo import sqlite_store

    path = new_run(tmp_path / "run.db", 13)
    monkeypatch.setattr(sqlite_store, "MAX_ROWS", 13)
    with RunDatabase.open(path, readonly=True) as database:
        assert len(database.evaluation_ids()) == len(database.evaluation_table().rows) == 13
        assert len(database.genomes(range(20))) == database.summary().counted == 13
    monkeypatch.setattr(sqlite_store, "MAX_ROWS", 12)
    with RunDatabase.open(path, readonly=True) as database:
        for read in (database.evaluation_ids, database.evaluation_table, database.summary,
                     lambda: database.genomes(range(20)),
                     lambda: database.query("SELECT id FROM evaluation")):
            with pytest.raises(DatabaseError) as refused:
                read()
            assert str(refused.value) == (f"{path}: a query of the run database gives more "
                                          "than 12 rows (are_evo.sqlite_store.MAX_ROWS): "
                                          "refused")
        assert database.counted() == 13  # one row: within the bound


def test_sql_tokens_drop_only_white_space():
    from are_evo.sqlite_schema import sql_tokens

    assert sql_tokens("CREATE TABLE t (a INTEGER NOT NULL)") == \
        sql_tokens("CREATE  TABLE\tt(\r\n a INTEGER NOT NULL )") == \
        ("CREATE", "TABLE", "t", "(", "a", "INTEGER", "NOT", "NULL", ")")
    assert sql_tokens("a b") != sql_tokens("ab")
    assert sql_tokens("x DEFAULT 'a  b'") == ("x", "DEFAULT", "'a  b'")
    assert sql_tokens("x DEFAULT 'it''s'") == ("x", "DEFAULT", "'it''s'")
    assert sql_tokens('"a b" [c d] `e f`') == ('"a b"', "[c d]", "`e f`")
    assert sql_tokens("a -- b c\nd /* e  f */ g") == ("a", "-- b c", "d", "/* e  f */", "g")
    assert sql_tokens("a\xa0b") == ("a\xa0b",) and sql_tokens("a\vb") == ("a", "\v", "b")
    assert sql_tokens("x<=1") == ("x", "<", "=", "1") and sql_tokens(None) is None


def test_the_csv_table_runs_no_formula(run):
    """Texts a crafted database holds (a worker, an error, a summary key) reach the CSV
    table with a leading quote when a spreadsheet would run them."""
    database, _, ame = run
    candidate = ame.ask()
    hostile = {**RESULT, "worker": "@SUM(1+1)", "error": '=HYPERLINK("http://x","y")',
               "summary": {"=cmd": "+cmd|' /C calc'!A0"}}
    ame.tell(candidate, hostile)
    database.record(candidate, hostile, True, ame.state())
    text = database.evaluation_table().to_csv()
    assert "'@SUM(1+1)" in text and "'=HYPERLINK" in text and "'summary.=cmd" not in text
    header, row = text.splitlines()[:2]
    assert all(not cell.startswith(("=", "+", "@")) for cell in header.split(",") + row.split(","))
