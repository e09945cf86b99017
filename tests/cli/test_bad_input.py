"""The bad-input suite: hostile files, options, paths and databases against every command.

Each case must end with exit status 2 and one line on stderr (no traceback), and must
leave every file as it was: nothing created, changed or removed anywhere under the test's
folder. A hypothesis test then mutates valid genome, design, catalogue and run files and
asserts the same of whatever the commands make of them.
"""

from __future__ import annotations

import json
import os
import sqlite3
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from are_design import decode, random_genome
from are_evo.cli import main
from are_evo.evolution import RunConfig, evolve
from are_evo.executors import SerialExecutor


def call(argv, capsys) -> tuple[int, str]:
    """Run ``are ARGV`` in process: (exit status, stderr)."""
    try:
        status = main([str(a) for a in argv])
    except SystemExit as exc:  # argparse's errors
        status = exc.code
    return status, capsys.readouterr().err


def snapshot(root: Path) -> dict[str, bytes | None]:
    """Every path under ``root`` with its bytes (None for a folder)."""
    return {str(p.relative_to(root)): (None if p.is_dir() else p.read_bytes())
            for p in sorted(root.rglob("*"))}


def assert_refused(status: int, err: str) -> None:
    assert status == 2, err
    assert err.count("\n") == 1 and err.endswith("\n"), err
    assert "Traceback" not in err and err.strip(), err


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    """A folder with valid inputs (genome, design, catalogue, a finished run) and hostile
    ones; each case runs in a copy-free way: it must not change anything here."""
    root = tmp_path_factory.mktemp("world")
    genome = random_genome(np.random.default_rng(3))
    design = decode(genome)
    (root / "genome.json").write_text(genome.to_json())
    (root / "design.json").write_text(design.to_json())
    evolve(root / "run", RunConfig(budget=2, population=2, duration=1.0, seed=1),
           executor=SerialExecutor())
    hostile = {
        "empty.json": "",
        "garbage.json": "\x00\xff\xfe not json",
        "array.json": "[1, 2, 3]",
        "deep.json": "[" * 100_000 + "]" * 100_000,
        "future-genome.json": json.dumps({**json.loads(genome.to_json()), "version": 99}),
        "future-design.json": json.dumps({**json.loads(design.to_json()), "version": 99}),
        "empty-design.json": json.dumps({**json.loads(design.to_json()), "voxels": [],
                                         "organs": []}),
        "organ-in-air.json": json.dumps({**json.loads(design.to_json()), "organs": [
            {"type": "wheel", "voxel": [5, 5, 5], "normal": [1, 0, 0]}]}),
        "huge-size.json": json.dumps({**json.loads(design.to_json()), "voxel_size": 1e308}),
        "params.json": json.dumps(["a", "b"]),
        "deep.toml": "a = " + "[" * 100_000 + "]" * 100_000,
        "typo.toml": "budget = 4\npopulaton = 2\n",
    }
    for name, text in hostile.items():
        (root / name).write_bytes(text.encode("utf-8", "surrogateescape"))
    (root / "a_dir").mkdir()
    (root / "a_file").write_text("x")
    (root / "full").mkdir()
    (root / "full" / "keep.txt").write_text("keep")
    for name, content in {"garbage": b"SQLite format 3\x00" + b"\x13" * 5000,
                          "empty": b"", "text": b"hello"}.items():
        (root / f"db-{name}").mkdir()
        (root / f"db-{name}" / "run.db").write_bytes(content)
    other = root / "db-other" / "run.db"
    other.parent.mkdir()
    sqlite3.connect(other).execute("CREATE TABLE t (x)").connection.close()
    future = root / "db-future"
    future.mkdir()
    (future / "run.db").write_bytes((root / "run" / "run.db").read_bytes())
    conn = sqlite3.connect(future / "run.db")
    conn.execute("PRAGMA user_version = 99")
    conn.close()
    (root / "no-run").mkdir()
    return root


BAD_FILES = ["missing.json", "a_dir", "empty.json", "garbage.json", "array.json",
             "deep.json", "future-genome.json"]
BAD_ROBOTS = [*BAD_FILES, "future-design.json", "empty-design.json", "organ-in-air.json",
              "huge-size.json"]
BAD_RUNS = ["no-run", "a_file", "missing-dir", "db-garbage", "db-empty", "db-text",
            "db-other", "db-future"]

CASES = [
    *[("mutate", f, "--seed", 1, "-o", "out.json") for f in BAD_FILES],
    *[("design", f) for f in BAD_FILES],
    *[(command, f) for command in ("check", "bom") for f in BAD_ROBOTS],
    *[("export", f, "-o", "bundle") for f in BAD_ROBOTS],
    *[("sim", f, "--duration", 1) for f in BAD_ROBOTS],
    *[("runs", r) for r in BAD_RUNS],
    *[("runs", r, "--csv", "table.csv") for r in BAD_RUNS],
    *[("best", r, "-o", "best") for r in BAD_RUNS],
    *[("select", r) for r in BAD_RUNS],
    *[("report", r, "-o", "report") for r in BAD_RUNS],
    *[("report", f, "-o", "report") for f in BAD_FILES],  # not run records
    ("report", "a_file", "-o", "report"),
    *[("evolve", r, "--resume") for r in BAD_RUNS],
    *[("train", r, "--task", "hill") for r in BAD_RUNS if r != "missing-dir"],
    # options: numbers, names, choices
    ("random", "--seed", -1, "-o", "g.json"),
    ("random", "--seed", 2**64, "-o", "g.json"),
    ("random", "--seed", "1.5", "-o", "g.json"),
    ("design", "genome.json", "--voxel-size", "nan"),
    ("design", "genome.json", "--voxel-size", "inf"),
    ("design", "genome.json", "--voxel-size", "1e308"),
    ("design", "genome.json", "--voxel-size", "-0.02"),
    ("design", "genome.json", "--voxel-size", "0.0175"),
    ("check", "genome.json", "--printer", ""),
    ("check", "genome.json", "--printer", "nosuchprinter"),
    ("check", "genome.json", "--catalogue", "garbage.json"),
    ("check", "genome.json", "--catalogue", "deep.json"),
    ("export", "genome.json", "-o", "bundle", "--formats", "stl,nosuchformat"),
    ("export", "genome.json", "-o", "bundle", "--mesh-uri", "package://Not_ROS/"),
    ("export", "genome.json", "-o", "bundle", "--mesh-uri", "file:///elsewhere/"),
    ("view", "missing.json"),
    ("view", "genome.json", "--task", "nosuchtask"),
    ("view", "genome.json", "--duration", "nan"),
    ("sim", "genome.json", "--duration", "inf"),
    ("sim", "genome.json", "--duration", "0"),
    ("sim", "genome.json", "--duration", "nan"),
    ("sim", "genome.json", "--task", "nosuchtask"),
    ("sim", "genome.json", "--controller", "elman", "--params", "params.json"),
    ("sim", "genome.json", "--seed", -5),
    ("evolve", "new-run", "--duration", "1e308"),
    ("evolve", "new-run", "--budget", 0),
    ("evolve", "new-run", "--workers", 0),
    ("evolve", "new-run", "--seed", 2**63),
    ("evolve", "new-run", "--task", "nosuchmodule_xyz:factory", "--budget", 2,
     "--population", 2, "--executor", "serial"),
    ("evolve", "run", "--budget", 1, "--resume"),  # below the run's 2: a budget only grows
    ("runs", "run", "--top", -1),
    ("best", "run", "-n", 0, "-o", "best"),
    ("select", "run", "--threshold", 2),
    ("select", "run", "-k", 0),
    ("report", "run", "-o", "report", "--gallery", -1),
    ("train", "genome.json", "--task", "nosuchtask", "-o", "train"),
    ("campaign", "camp", "--replicates", 0),
    ("campaign", "camp", "--methods", "mehk,nosuch"),
    ("campaign", "camp", "--thresholds", "mehk"),
    *[("campaign", "camp", flag, "off") for flag in ("--methods", "--tasks", "--thresholds")],
    # the physics step: not a number, not positive, not finite, not a divisor of 0.1 s
    *[(*argv, "--timestep", step)
      for argv in (("sim", "genome.json", "--duration", 1), ("view", "genome.json"),
                   ("evolve", "new-run"), ("train", "genome.json", "--task", "hill", "-o",
                                           "train"), ("campaign", "camp"))
      for step in ("abc", "nan", "inf", "0", "-0.005", "0.03", "1e-300")],
    ("evolve", "run", "--resume", "--timestep", "0.01"),
    # --config files: not TOML, too deep, an unknown key, unreadable
    *[(*argv, "--config", f) for argv in (("evolve", "new-run"), ("campaign", "camp"),
                                          ("train", "genome.json", "--task", "hill", "-o",
                                           "train"))
      for f in ("garbage.json", "array.json", "deep.toml", "typo.toml", "missing.toml",
                "a_dir")],
    ("runs", "run", "--config", "--plot", "c.png"),
    # output paths: a directory for a file, a path under a file, non-empty, the cwd
    ("random", "--seed", 1, "-o", "a_dir"),
    ("random", "--seed", 1, "-o", "a_file/g.json"),
    ("design", "genome.json", "-o", "a_dir"),
    ("export", "genome.json", "-o", "full"),
    ("export", "genome.json", "-o", "a_file"),
    ("export", "genome.json", "-o", ".", "--overwrite"),
    ("export", "genome.json", "-o", "a_file/bundle"),
    ("sim", "genome.json", "--duration", 1, "--trajectory-out", "a_dir"),
    ("sim", "genome.json", "--duration", 1, "--scene-out", "a_file/scene.xml"),
    ("runs", "run", "--csv", "a_dir"),
    ("runs", "run", "--json", "a_file/table.json"),
    ("runs", "run", "--csv", "-", "--json", "-"),
    ("runs", "run", "--csv", "run/run.db"),
    ("runs", "run", "--json", "run/run.db-wal"),
    ("runs", "run", "--record", "a_dir"),
    ("runs", "run", "--record", "a_file/record.json"),
    ("runs", "run", "--record", "record.txt"),
    ("runs", "run", "--record", "-", "--csv", "-"),
    ("runs", "run", "--record", "run/run.db.json"),
    *[("runs", r, "--record", "record.json") for r in BAD_RUNS],
    ("best", "run", "-o", "full"),
    ("best", "run", "-o", ".", "--overwrite"),
    ("report", "run", "-o", "a_file"),
    ("evolve", "a_file"),
    ("evolve", "full"),
    ("evolve", "run"),
    ("campaign", "a_file"),
    ("train", "genome.json", "--task", "hill", "-o", "a_file"),
]


@pytest.mark.parametrize("argv", CASES, ids=lambda argv: " ".join(map(str, argv)))
def test_bad_input_is_one_line_and_changes_nothing(world, argv, capsys, monkeypatch):
    monkeypatch.chdir(world)
    before = snapshot(world)
    status, err = call(argv, capsys)
    assert_refused(status, err)
    assert snapshot(world) == before


def test_a_folder_that_cannot_be_written(world, capsys, monkeypatch):
    """Permissions cannot be tested by chmod where the tests run as root: the check
    asks os.access, which is made to say no here."""
    monkeypatch.chdir(world)
    real = os.access
    monkeypatch.setattr(os, "access", lambda p, mode, **k: False if Path(p).resolve() ==
                        world.resolve() and mode & os.W_OK else real(p, mode, **k))
    before = snapshot(world)
    for argv in (("random", "--seed", 1, "-o", "g.json"),
                 ("export", "genome.json", "-o", "bundle"),
                 ("sim", "genome.json", "--duration", 1, "--video", "film.mp4"),
                 ("runs", "run", "--csv", "table.csv")):
        status, err = call(argv, capsys)
        assert_refused(status, err)
        assert "permission denied" in err
    assert snapshot(world) == before


#: A real run's database made to run SQL of its own through a table of the toolkit's name.
CRAFTED = {"check": ("    recorded_at REAL NOT NULL\n)",  # a CHECK that fails its writes
                     "    recorded_at REAL NOT NULL,\n    CHECK (fitness < 0.5)\n)"),
           "generated": ("    fitness REAL,",  # a generated column that forges every score
                         "    fitness REAL GENERATED ALWAYS AS (1.0) STORED,")}
#: Commands that read every evaluation (``are best`` reads the fittest few).
READERS = [("runs", "run"), ("runs", "run", "--csv", "table.csv"),
           ("select", "run", "--threshold", 0), ("report", "run", "-o", "report")]


@pytest.mark.parametrize("craft", ["check", "generated", "slow", "huge"])
def test_crafted_run_databases_are_one_line(world, tmp_path, capsys, monkeypatch, craft):
    """A run database whose table is not the toolkit's (a CHECK, a GENERATED column) is
    refused unread by every command, the driver's too; a query that runs past its time
    bound or gives more rows than the row bound (both lowered here, on a table of 20000
    rows more) is stopped, by every command that reads every evaluation; each in one
    line, nothing written."""
    import shutil

    from are_evo import sqlite_store

    shutil.copytree(world / "run", tmp_path / "run")
    path = tmp_path / "run" / "run.db"
    conn = sqlite3.connect(path)
    if craft in CRAFTED:
        conn.execute("PRAGMA writable_schema = ON")
        with conn:
            conn.execute("UPDATE sqlite_master SET sql = replace(sql, ?, ?) WHERE name = "
                         "'evaluation'", CRAFTED[craft])
    else:
        with conn:
            conn.execute("WITH RECURSIVE n(i) AS (SELECT 1 UNION ALL SELECT i + 1 FROM n "
                         "WHERE i < 20000) INSERT INTO evaluation SELECT e.id + 1000 * n.i, "
                         "parent_id, genome, fitness, status, counted, wall_time_s, "
                         "sim_time_s, worker, voxel_count, extents, wheels, limbs, sensors, "
                         "castors, descriptor, summary, error, recorded_at FROM n, "
                         "(SELECT * FROM evaluation LIMIT 1) AS e")
        monkeypatch.setattr(sqlite_store, *{"slow": ("MAX_QUERY_SECONDS", 0.0),
                                            "huge": ("MAX_ROWS", 1000)}[craft])
    conn.close()
    monkeypatch.chdir(tmp_path)
    before = snapshot(tmp_path)
    for argv in READERS + ([("best", "run", "-o", "best"), ("evolve", "run", "--resume"),
                            ("train", "run", "--task", "hill")] if craft in CRAFTED else []):
        status, err = call(argv, capsys)
        assert_refused(status, err)
        assert err.startswith("are: run/run.db: "), err
        assert {"check": "table 'evaluation' is not as this toolkit writes it",
                "generated": "table 'evaluation' is not as this toolkit writes it",
                "slow": "ran past 0 s", "huge": "gives more than 1000 rows"}[craft] in err
    assert snapshot(tmp_path) == before


def test_export_races_and_links(tmp_path, capsys, monkeypatch):
    """A folder someone fills while ``are export`` works is left as it is, and the export
    refused in one line that names it (never a staging folder); with --overwrite too,
    as it is not a bundle. A symbolic link as -o is written through, the link kept."""
    import exports.bundle as bundle_module

    (tmp_path / "genome.json").write_text(random_genome(np.random.default_rng(3)).to_json())
    monkeypatch.chdir(tmp_path)
    write_all = bundle_module._write_all

    def filled_meanwhile(job, *args):
        files = write_all(job, *args)
        Path("out").mkdir(exist_ok=True)
        Path("out/notes.txt").write_text("mine")
        return files

    monkeypatch.setattr(bundle_module, "_write_all", filled_meanwhile)
    export = ("export", "genome.json", "--formats", "bom", "--force", "-o")
    for extra in ((), ("--overwrite",)):
        status, err = call((*export, "out", *extra), capsys)
        assert_refused(status, err)
        assert "out: exists and is not empty" in err or "out: is not an export bundle" in err
        assert ".are-" not in err
        assert sorted(p.name for p in tmp_path.iterdir()) == ["genome.json", "out"]
        assert [p.name for p in Path("out").iterdir()] == ["notes.txt"]
    monkeypatch.setattr(bundle_module, "_write_all", write_all)
    Path("real").mkdir()
    Path("link").symlink_to("real")
    assert call((*export, "link"), capsys)[0] == 0
    assert Path("link").is_symlink() and Path("real/design.json").is_file()


# -- mutated valid files -------------------------------------------------------------------


def _mutations(text: str) -> st.SearchStrategy[str]:
    """Texts a little off ``text``: cut, with bytes changed, or with a JSON value replaced."""
    doc = json.loads(text)
    values = st.one_of(st.none(), st.booleans(), st.integers(-10**20, 10**20),
                       st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=8),
                       st.lists(st.integers(-20, 20), max_size=4), st.just({}))

    def replaced(key_and_value):
        key, value = key_and_value
        return json.dumps({**doc, key: value}, allow_nan=True)

    cut = st.integers(0, len(text) - 1).map(lambda k: text[:k])
    flipped = st.tuples(st.integers(0, len(text) - 1), st.characters()).map(
        lambda kc: text[:kc[0]] + kc[1] + text[kc[0] + 1:])
    return st.one_of(cut, flipped, st.tuples(st.sampled_from(sorted(doc)), values).map(replaced))


def _assert_handled(status: int, err: str) -> None:
    assert status in (0, 1, 2), err
    assert "Traceback" not in err
    if status == 2:
        assert err.count("\n") == 1, err


def _texts():
    from importlib import resources

    genome = random_genome(np.random.default_rng(8))
    catalogue = resources.files("are_design").joinpath("data/components.json").read_text()
    return {"genome": genome.to_json(), "design": decode(genome).to_json(),
            "catalogue": catalogue}


TEXTS = _texts()


@settings(max_examples=40, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_mutated_genome_and_design_files(tmp_path, capsys, data):
    kind = data.draw(st.sampled_from(["genome", "design"]))
    path = tmp_path / f"{kind}.json"
    path.write_text(data.draw(_mutations(TEXTS[kind])), errors="surrogateescape")
    _assert_handled(*call(["design" if kind == "genome" else "check", path], capsys))


@pytest.mark.slow
@settings(max_examples=15, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_mutated_catalogue_files(world, tmp_path, capsys, data):
    path = tmp_path / "catalogue.json"
    path.write_text(data.draw(_mutations(TEXTS["catalogue"])), errors="surrogateescape")
    _assert_handled(*call(["check", world / "genome.json", "--catalogue", path], capsys))


@settings(max_examples=25, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(offset=st.integers(0, 1 << 16), junk=st.binary(min_size=1, max_size=64))
def test_mutated_run_databases(world, tmp_path, capsys, offset, junk):
    original = (world / "run" / "run.db").read_bytes()
    run_dir = tmp_path / "run"
    run_dir.mkdir(exist_ok=True)
    at = offset % len(original)
    (run_dir / "run.db").write_bytes(original[:at] + junk + original[at + len(junk):])
    for wal in run_dir.glob("run.db-*"):
        wal.unlink()
    for argv in (["runs", run_dir], ["runs", run_dir, "--json", "-"],
                 ["select", run_dir, "--threshold", 0]):
        _assert_handled(*call(argv, capsys))


@settings(max_examples=40, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_mutated_run_records(world, tmp_path, data):
    """A run record a little off the one of a real run reads or is refused in one line
    (``are report`` reads it so; the figures are not drawn here)."""
    from are_evo.report import ReportError, load_run, load_run_record, record_text, run_record

    path = tmp_path / "run.run.json"
    text = record_text(run_record(load_run(world / "run")))
    path.write_text(data.draw(_mutations(text)), errors="surrogateescape")
    try:
        load_run_record(path)
    except ReportError as exc:
        assert str(exc).startswith(f"{path}: ") and "\n" not in str(exc), exc
