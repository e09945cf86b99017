"""A folder of runs at a glance (are_evo.campaign_status, ``are runs FOLDER``)."""

import shutil
import sqlite3

import pytest

from are_evo.campaign import CampaignConfig
from are_evo.campaign_status import CampaignRun, campaign_runs, campaign_status
from are_evo.cli import main
from are_evo.downstream import TrainConfig
from are_evo.evolution import RunConfig


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    """A finished one-run campaign: evolved, re-scored under hk, selected, trained."""
    from are_evo.campaign import run_campaign

    directory = tmp_path_factory.mktemp("status") / "c"
    config = CampaignConfig(replicates=1, first_seed=3, methods=("mehk",),
                            thresholds={"mehk": 0.0}, tasks=("locomotion",),
                            rescore=("hk",), rescore_top=1, rescore_seeds=2,
                            run=RunConfig(budget=2, population=2, duration=1.0),
                            train=TrainConfig(budget=2, population=2, duration=1.0))
    run_campaign(directory, config, executor="serial")
    return directory


def test_a_finished_run_shows_each_stage(campaign):
    (run,) = campaign_runs(campaign)
    assert (run.name, run.evolution, run.counted, run.budget) == ("mehk-03", "finished", 2, 2)
    assert run.rescored == (("hk", 2),)  # one design on two fresh seeds
    assert run.picks is not None and run.jobs == run.picks  # one task: a job per pick
    assert (run.training, run.jobs_done) == ("done", run.jobs)
    assert run.train_evaluations >= 2 * run.jobs
    assert run.last_recorded is not None


def test_planned_runs_not_started_are_listed_and_other_runs_follow(campaign, tmp_path):
    folder = tmp_path / "f"
    folder.mkdir()
    config = CampaignConfig(replicates=2, first_seed=6, methods=("mehk", "mefc"))
    (folder / "campaign.json").write_text(config.to_json())
    shutil.copytree(campaign / "mehk-03", folder / "extra")
    runs = campaign_runs(folder)
    assert [r.name for r in runs] == ["mehk-06", "mefc-06", "mehk-07", "mefc-07", "extra"]
    assert runs[0] == CampaignRun("mehk-06", "not started")
    assert runs[-1].evolution == "finished"
    text = campaign_status(folder)
    assert text.splitlines()[1].split() == ["mehk-06", "not", "started", "-", "-", "-", "-"]
    assert text.splitlines()[-1] == "5 runs: 1 evolved, 1 re-scored, 1 selected, 1 trained"


def test_a_run_that_says_running_without_a_driver_is_killed(campaign, tmp_path):
    shutil.copytree(campaign / "mehk-03", tmp_path / "f" / "run")
    for name, table in (("run.db", "run"), ("train.db", "train")):
        with sqlite3.connect(tmp_path / "f" / "run" / name) as conn:
            conn.execute(f"UPDATE {table} SET status = 'running'")
        conn.close()
    (run,) = campaign_runs(tmp_path / "f")
    assert (run.evolution, run.training) == ("killed", "killed")


def test_are_runs_prints_a_folder_and_refuses_a_run_s_outputs(campaign, tmp_path, capsys):
    assert main(["runs", str(campaign)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].split()[:3] == ["run", "evolution", "re-scored"]
    assert out[1].split()[:5] == ["mehk-03", "2/2", "finished", "hk", "2"]
    assert out[-1] == "1 run: 1 evolved, 1 re-scored, 1 selected, 1 trained"
    (tmp_path / "empty").mkdir()
    for argv, message in (([str(campaign), "--csv", "x.csv"], "a folder of runs, not a "
                                                             "run; leave out --csv"),
                          ([str(campaign), "--config"], "leave out --config"),
                          ([str(tmp_path / "empty")], "no run.db here or in its "
                                                      "subdirectories, and no campaign.json")):
        assert main(["runs", *argv]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and message in err, err
    assert not (tmp_path / "x.csv").exists()
