"""Faults become one line (issue 31 item 7): a full disk during `are export` and `are
evolve` (RLIMIT_FSIZE in a subprocess, or an OSError(ENOSPC) that names no file), a
read-only target folder, a non-UTF-8 path, a newline in a file name: each `are: ...` one
line on stderr naming the file or folder being written, exit status 2, no traceback, no
staging folder named or left behind."""

from __future__ import annotations

import contextlib
import errno
import os
import resource
import subprocess
import sys
from pathlib import Path

import pytest

from are_evo.cli import main

ROOT = Path(__file__).resolve().parents[2]


def call(argv, capsys) -> tuple[int, str, str]:
    """Run ``are ARGV`` in process: (exit status, stdout, stderr)."""
    status = main([a if isinstance(a, str) else os.fsdecode(a) for a in argv])
    out, err = capsys.readouterr()
    return status, out, err


def one_line(err: str) -> str:
    """The one error line (asserted so)."""
    assert err.startswith("are: ") and err.count("\n") == 1, err
    assert "Traceback" not in err and ".are-" not in err, err
    return err


def are_limited(argv: list, cwd: Path, limit: int) -> subprocess.CompletedProcess:
    """``are ARGV`` in a subprocess whose files may not grow beyond ``limit`` bytes (a
    full disk as the process sees it: writes fail with EFBIG)."""
    def limited() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "are_evo.cli", *map(str, argv)], cwd=cwd,
                          env=env, capture_output=True, text=True, timeout=300,
                          preexec_fn=limited)


@pytest.fixture
def genome(tmp_path, capsys):
    path = tmp_path / "g.json"
    assert main(["random", "--seed", "3", "-o", str(path)]) == 0
    capsys.readouterr()
    return path


@pytest.mark.parametrize("limit", [5_000, 20_000, 100_000])
def test_a_full_disk_during_export_is_one_line_naming_the_bundle(genome, tmp_path, limit):
    done = are_limited(["export", genome, "-o", "out"], tmp_path, limit)
    assert done.returncode == 2, done.stderr
    assert one_line(done.stderr).startswith("are: out")  # the bundle, or a file of it
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g.json"]  # nothing left


def test_a_full_disk_during_evolve_is_one_line_and_the_run_resumes(tmp_path):
    argv = ["evolve", "run", "--budget", 12, "--population", 2, "--duration", 1,
            "--executor", "serial"]
    done = are_limited(argv, tmp_path, 120_000)
    assert done.returncode == 2, done.stderr
    assert one_line(done.stderr) == ("are: run: disk I/O error (files may not grow beyond "
                                     "120000 bytes here: ulimit -f)\n")
    again = are_limited([*argv[:2], "--resume", "--executor", "serial"], tmp_path, 2**30)
    assert again.returncode == 0, again.stderr  # every committed evaluation kept
    assert "finished: 12 counted evaluations" in again.stdout


def test_an_oserror_naming_no_file_names_the_target(genome, tmp_path, capsys, monkeypatch):
    def full(self, *args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")  # no file name

    monkeypatch.setattr(Path, "write_text", full)
    out = tmp_path / "out"
    status, _, err = call(["export", str(genome), "-o", str(out)], capsys)
    assert status == 2 and one_line(err) == f"are: {out}: No space left on device\n"
    assert not out.exists()


def test_a_read_only_target_folder_is_one_line(genome, tmp_path, capsys, monkeypatch):
    import exports.files

    def read_only(self, parent):
        raise OSError(errno.EROFS, "Read-only file system", str(parent))

    monkeypatch.setattr(exports.files.Staging, "__init__", read_only)
    status, _, err = call(["export", str(genome), "-o", str(tmp_path / "out")], capsys)
    assert status == 2 and str(tmp_path) in one_line(err) and "Read-only file system" in err


@contextlib.contextmanager
def mounted_tmpfs(where: Path, *options: str):
    """A tmpfs mounted at ``where`` with ``options`` (``ro``, ``size=64k``), unmounted
    after; the test is skipped where mounting is not allowed (not root, a container
    without the capability)."""
    where.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", ",".join(("mode=0777", *options)),
                           "are-test", str(where)], capture_output=True, text=True)
    if done.returncode:
        pytest.skip(f"cannot mount a tmpfs here: {done.stderr.strip()}")
    try:
        yield where
    finally:
        subprocess.run(["umount", "-l", str(where)], check=True)


def test_a_read_only_file_system_is_one_line_and_nothing_written(genome, tmp_path, capsys):
    with mounted_tmpfs(tmp_path / "ro", "ro") as ro:
        for argv in (["export", str(genome), "-o", str(ro / "out")],
                     ["random", "--seed", "1", "-o", str(ro / "g.json")],
                     ["evolve", str(ro / "run"), "--budget", "2", "--population", "2",
                      "--duration", "1", "--executor", "serial"]):
            status, _, err = call(argv, capsys)
            assert status == 2 and str(ro) in one_line(err), err
            assert err.endswith(f"cannot write in {ro} (read-only file system)\n"), err
        assert list(ro.iterdir()) == []


@pytest.mark.parametrize("size", ["24k", "200k"])
def test_a_really_full_disk_is_one_line_and_leaves_nothing(genome, tmp_path, size):
    """A tmpfs of ``size`` that fills up during the export or the run (ENOSPC, not a
    file-size limit)."""
    with mounted_tmpfs(tmp_path / "small", f"size={size}") as small:
        done = are_limited(["export", genome, "-o", small / "out"], tmp_path, 2**40)
        assert done.returncode == 2 and one_line(done.stderr).startswith(f"are: {small}/out")
        assert "No space left on device" in done.stderr
        assert list(small.iterdir()) == []  # no bundle, no staging folder, no temporary
        argv = ["evolve", small / "run", "--budget", 40, "--population", 2, "--duration",
                1, "--executor", "serial"]
        done = are_limited(argv, tmp_path, 2**40)
        assert done.returncode == 2, done.stdout
        assert one_line(done.stderr).startswith(f"are: {small}/run"), done.stderr
        assert "full" in done.stderr or "No space left" in done.stderr or \
            "no space left" in done.stderr, done.stderr
        assert list(small.iterdir()) in ([], [small / "run"])
        if (small / "run").exists():  # the run had begun: what it committed resumes
            assert (small / "run" / "run.db").is_file()


def test_a_non_utf8_path_works_or_is_one_line(tmp_path):
    """Its bytes printed as they are (stdout), escaped in an error line (stderr), even
    where the streams refuse what is not UTF-8."""
    odd = os.fsencode(tmp_path) + b"/\xff\xfe"
    env = {**os.environ, "PYTHONPATH": str(ROOT), "PYTHONIOENCODING": "utf-8:strict"}

    def are(*argv: bytes) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "are_evo.cli", *argv], env=env,
                              capture_output=True, timeout=120)

    done = are(b"random", b"--seed", b"1", b"-o", odd + b".json")
    assert done.returncode == 0 and done.stdout.startswith(b"wrote " + odd + b".json: ")
    assert os.path.exists(odd + b".json")
    done = are(b"design", odd + b"missing.json")
    assert done.returncode == 2 and done.stdout == b""
    assert one_line(done.stderr.decode()).endswith("\\udcff\\udcfemissing.json: no such file\n")


def test_a_newline_in_a_file_name_is_escaped_in_the_one_line(genome, tmp_path, capsys):
    status, _, err = call(["design", str(tmp_path / "no\nsuch.json")], capsys)
    assert status == 2 and one_line(err).endswith("no\\nsuch.json: no such file\n")
    status, _, err = call(["export", str(genome), "-o", str(genome / "a\nb")], capsys)
    assert status == 2 and "a\\nb" in one_line(err)
