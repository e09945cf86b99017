"""are rescore: a run's best designs on fresh seeds, from the command line."""

import shutil

import pytest

from are_evo.cli import main
from are_evo.evolution import RunConfig, RunDatabase, episode_seed, evolve


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    path = tmp_path_factory.mktemp("rescore-cli") / "run"
    evolve(path, RunConfig(budget=4, population=2, duration=2.0, seed=3), executor="serial")
    return path


@pytest.fixture
def run_dir(finished, tmp_path):
    copy = tmp_path / "run"
    shutil.copytree(finished, copy)
    return copy


def test_rescore_prints_stores_and_continues(run_dir, capsys):
    assert main(["rescore", str(run_dir), "--top", "2", "--seeds", "2",
                 "--executor", "serial"]) == 0
    out = capsys.readouterr().out
    assert out.count("are rescore: ") == 4 and "are rescore: 4/4 episodes" in out
    assert "hk: mean of 2 designs x 2 seeds" in out
    with RunDatabase.open(run_dir / "run.db", readonly=True) as database:
        rows = database.rescores()
        used = {episode_seed(3, i) for i in database.evaluation_ids()}
    assert len(rows) == 4 and not used & {r.seed for r in rows}  # fresh, and recorded
    assert main(["rescore", str(run_dir), "--top", "2", "--seeds", "2",
                 "--executor", "serial"]) == 0
    again = capsys.readouterr().out
    assert "are rescore: " not in again  # nothing run twice
    assert again.splitlines()[-1] == out.splitlines()[-1]
    assert main(["runs", str(run_dir)]) == 0
    assert "rescored:  hk: 2 designs, 4 episodes on fresh seeds" in capsys.readouterr().out


@pytest.mark.parametrize(("argv", "message"), [
    (["--top", "0"], "are: --top: expected a whole number from 1 to"),
    (["--seeds", "x"], "are: --seeds: expected a whole number"),
    (["--controller", "sideways"], "are: --controller: invalid choice: 'sideways'"),
])
def test_bad_options_are_one_line(run_dir, capsys, argv, message):
    assert main(["rescore", str(run_dir), *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith(message) and err.count("\n") == 1, err


def test_a_missing_or_driven_run_is_one_line(run_dir, tmp_path, capsys):
    assert main(["rescore", str(tmp_path / "nothing")]) == 2
    assert capsys.readouterr().err == f"are: {tmp_path / 'nothing' / 'run.db'}: no run " \
                                      "database here\n"
    with RunDatabase.open(run_dir / "run.db"):
        assert main(["rescore", str(run_dir), "--executor", "serial"]) == 2
    err = capsys.readouterr().err
    assert "'are evolve' is driving this run" in err and err.count("\n") == 1
