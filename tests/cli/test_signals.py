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
