"""SIGTERM and SIGHUP take Ctrl-C's path: the command saves what it did, says so in one
line and exits 143 (129 for SIGHUP), with no traceback."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import pytest

from are_evo.evolution import DatabaseError, RunDatabase


def _started(run_dir, timeout: float = 120.0) -> None:
    """Wait until the run has recorded an evaluation."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if (run_dir / "run.db").is_file():
            try:
                with RunDatabase.open(run_dir / "run.db", readonly=True) as database:
                    if database.summary().evaluated:
                        return
            except DatabaseError:  # being created
                pass
        time.sleep(0.2)
    raise AssertionError("the run recorded nothing")


@pytest.mark.parametrize(("signum", "status"), [(signal.SIGTERM, 143), (signal.SIGHUP, 129)])
def test_a_signal_stops_a_run_as_ctrl_c_does(tmp_path, signum, status):
    run_dir = tmp_path / "run"
    process = subprocess.Popen(
        [sys.executable, "-m", "are_evo.cli", "evolve", str(run_dir), "--budget", "400",
         "--population", "4", "--duration", "2", "--workers", "1"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _started(run_dir)
        process.send_signal(signum)
        out, err = process.communicate(timeout=120)
    finally:
        process.kill()
    assert process.returncode == status, err
    assert "Traceback" not in err and "interrupted at" in out + err, out + err
    with RunDatabase.open(run_dir / "run.db", readonly=True) as database:
        assert database.run_info().status == "interrupted" and database.counted() >= 1


def test_ctrl_c_in_any_command_is_one_line(monkeypatch, capsys, tmp_path):
    """A command with nothing to save stops on Ctrl-C with one line and 130, no traceback."""
    import are_evo.cli.design as design
    from are_evo.cli import main

    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(design, "cmd_genome", interrupted)
    assert main(["random", "--seed", "1", "-o", str(tmp_path / "g.json")]) == 130
    assert capsys.readouterr().err == "are: interrupted\n"


def _appeared(folder, pattern: str, process, timeout: float = 120.0):
    """Wait until a file matching ``pattern`` appears in ``folder`` while ``process`` runs."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and process.poll() is None:
        found = sorted(folder.glob(pattern))
        if found:
            return found
        time.sleep(0.02)
    raise AssertionError(f"no {pattern} in {folder} while the command ran")


def test_a_signal_during_an_export_leaves_neither_bundle_nor_staging(tmp_path):
    """SIGTERM while the bundle is being built: its staging folder is removed, no target is
    made, one line, 143; a second export into the same place then works."""
    genome = tmp_path / "genome.json"
    subprocess.run([sys.executable, "-m", "are_evo.cli", "random", "--seed", "3", "-o",
                    str(genome)], check=True, capture_output=True)
    out = tmp_path / "out" / "robot"
    out.parent.mkdir()
    command = [sys.executable, "-m", "are_evo.cli", "export", str(genome), "-o", str(out)]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True)
    try:
        _appeared(out.parent, ".are-*", process)  # the staging folder: work has begun
        process.send_signal(signal.SIGTERM)
        _, err = process.communicate(timeout=120)
    finally:
        process.kill()
    assert process.returncode == 143, err
    assert "Traceback" not in err and err.count("\n") == 1, err
    assert list(out.parent.iterdir()) == []  # no bundle, no staging folder
    done = subprocess.run(command, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert (out / "robot.glb").is_file() and (out / "print.ini").is_file()
