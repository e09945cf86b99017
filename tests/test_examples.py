"""Every script in examples/ runs as a user runs it (a subprocess, with ``--quick`` and an
output directory) and makes the files it says it makes, valid."""

from __future__ import annotations

import json
import os
import re
import sqlite3
import subprocess
import sys
from pathlib import Path

import matplotlib.image
import mujoco
import numpy as np
import pytest
import trimesh

from are_design import Catalogue, Design, Genome, random_genome
from are_evo.downstream import TrainDatabase
from are_evo.evolution import RunDatabase

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


def run_example(name: str, out: Path, *args: str, status: int = 0,
                timeout: float = 180) -> subprocess.CompletedProcess:
    """Run ``examples/<name>.py --quick -o out ARGS`` from out's parent; check its status."""
    # the working tree's packages, as the rest of the suite imports them
    path = os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH")) if p)
    done = subprocess.run([sys.executable, str(EXAMPLES / f"{name}.py"), "--quick",
                           "-o", str(out), *args], cwd=out.parent, capture_output=True,
                          text=True, timeout=timeout, env={**os.environ, "PYTHONPATH": path})
    assert done.returncode == status, f"exit {done.returncode}\n{done.stdout}\n{done.stderr}"
    return done


def assert_png(path: Path) -> None:
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    height, width, _ = matplotlib.image.imread(path).shape
    assert height > 100 and width > 100


def assert_bundle(folder: Path) -> None:
    """An export bundle: a watertight chassis STL, an MJCF MuJoCo loads, report, preview."""
    chassis = trimesh.load(folder / "chassis.stl")
    assert isinstance(chassis, trimesh.Trimesh) and chassis.is_watertight
    assert chassis.volume > 0
    model = mujoco.MjModel.from_xml_path(str(folder / "robot.xml"))
    assert model.nbody > 1
    assert (folder / "robot.urdf").stat().st_size > 0 and (folder / "robot.usda").stat().st_size
    assert "checks" in json.loads((folder / "report.json").read_text())
    assert_png(folder / "preview.png")
    Design.from_json((folder / "design.json").read_text())
    Genome.from_json((folder / "genome.json").read_text())


def assert_run(run_dir: Path, budget: int) -> None:
    with RunDatabase.open(run_dir / "run.db", readonly=True) as database:
        assert database.run_info().status == "finished"
        counted = database.counted()
    assert counted == budget


def check_01_random_robot(tmp_path: Path) -> None:
    out = tmp_path / "out"
    stdout = run_example("01_random_robot", out, "--seed", "3").stdout
    assert_bundle(out / "robot")
    assert str(out / "robot" / "preview.png") in stdout and "printable on" in stdout


def check_02_check_printability(tmp_path: Path) -> None:
    out = tmp_path / "out"
    stdout = run_example("02_check_printability", out, "--printer", "x1c").stdout
    Design.from_json((out / "design.json").read_text())  # the design it wrote to check
    report = json.loads((out / "report.json").read_text())
    assert report["printer"] == "Bambu Lab X1C" and len(report["checks"]) >= 9
    assert (out / "report.md").read_text().startswith("# Printability")
    assert "fits printer" in stdout
    # an existing genome file works too, and a file that is neither is refused in one line
    genome = tmp_path / "genome.json"
    genome.write_text(random_genome(np.random.default_rng(5)).to_json())
    run_example("02_check_printability", tmp_path / "again", str(genome))
    done = run_example("02_check_printability", tmp_path / "bad", str(tmp_path / "genome.js"),
                       status=2)
    assert done.stderr.count("\n") == 1 and "genome.js" in done.stderr


def check_03_simulate_homeokinesis(tmp_path: Path) -> None:
    out = tmp_path / "out"
    stdout = run_example("03_simulate_homeokinesis", out).stdout
    result = json.loads((out / "result.json").read_text())
    assert result["status"] == "ok" and result["controller"] == "hk"
    assert result["sim_time_s"] == pytest.approx(5.0)
    assert_png(out / "trajectory.png")
    if "video skipped" not in stdout:  # no offscreen OpenGL here: skipped, said so
        video = (out / "episode.mp4").read_bytes()
        assert video[4:8] == b"ftyp" and len(video) > 1000
        assert "(50 frames)" in stdout


def check_04_local_experiment(tmp_path: Path) -> None:
    out = tmp_path / "out"
    stdout = run_example("04_local_experiment", out).stdout
    assert_run(out / "run", 4)
    (best,) = (out / "best").iterdir()
    assert best.name.startswith("01_id") and best.name in stdout
    assert_bundle(best)
    again = run_example("04_local_experiment", out).stdout  # a finished run is resumed
    assert "resuming" in again and "4/4 counted" in again
    assert_run(out / "run", 4)


def check_06_select_and_train(tmp_path: Path) -> None:
    out = tmp_path / "out"
    stdout = run_example("06_select_and_train", out).stdout
    assert_run(out / "run", 4)
    selection = json.loads((out / "run" / "selection.json").read_text())
    assert set(selection["picks"]) == {"fittest", "middle", "sparsest"}
    with TrainDatabase.open(out / "train" / "train.db", readonly=True) as database:
        (job,) = database.jobs()
    assert (job.status, job.evaluations, job.job.task) == ("done", 4, "locomotion")
    trained = out / "train" / "trained"
    params = json.loads((trained / "fittest-locomotion.params.json").read_text())
    assert params == list(job.best_params)
    Design.from_json((trained / "fittest.design.json").read_text())
    assert_png(out / "replay.png")
    assert "are sim" in stdout


def check_07_custom_catalogue_and_printer(tmp_path: Path) -> None:
    out = tmp_path / "out"
    stdout = run_example("07_custom_catalogue_and_printer", out).stdout
    catalogue = Catalogue.load(out / "big_wheels.json")
    (wheel,) = (s for link in catalogue.components["wheel"].links for s in link.shapes
                if s.kind == "cylinder")
    assert wheel.radius == pytest.approx(0.040)
    assert_bundle(out / "robot")
    report = json.loads((out / "robot" / "report.json").read_text())
    assert report["printer"] == "Creality Ender-3"
    assert "with the big wheels" in stdout


def check_08_custom_task(tmp_path: Path) -> None:
    out = tmp_path / "out"
    stdout = run_example("08_custom_task", out).stdout
    Genome.from_json((out / "best_genome.json").read_text())
    assert_png(out / "best_path.png")
    with sqlite3.connect(out / "run" / "run.db") as db:
        config = json.loads(db.execute("SELECT config FROM run").fetchone()[0])
        (counted,) = db.execute("SELECT count(*) FROM evaluation WHERE counted = 1").fetchone()
    assert config["task"] == "08_custom_task:goal_task" and counted == 3
    run_score, replayed = re.search(r"score (\S+) in the run, (\S+) replayed", stdout).groups()
    assert run_score == replayed  # the replay of the best design gives its recorded score


CHECKS = {name.removeprefix("check_"): check for name, check in globals().items()
          if name.startswith("check_")}


def test_every_example_is_checked():
    found = {p.stem for p in EXAMPLES.glob("[0-9][0-9]_*.py")}
    assert found == set(CHECKS) | {"05_ray_experiment"}


@pytest.mark.parametrize("name", sorted(CHECKS))
def test_example(name, tmp_path):
    CHECKS[name](tmp_path)


@pytest.mark.slow
def test_05_ray_experiment(tmp_path):
    pytest.importorskip("ray")
    out = tmp_path / "out"
    stdout = run_example("05_ray_experiment", out, "--workers", "2", timeout=300).stdout
    assert "2 ray worker(s)" in stdout
    assert_run(out / "run", 4)
    (best,) = (out / "best").iterdir()
    assert_bundle(best)
