"""A folder of runs at a glance (are_evo.campaign_status, ``are runs FOLDER``)."""

import os
import shutil
import sqlite3

import pytest

from are_evo.campaign import CampaignConfig
from are_evo.campaign_status import CampaignRun, campaign_runs, campaign_status
from are_evo.cli import main
from are_evo.downstream import TrainConfig
from are_evo.evolution import RunConfig
from are_evo.sqlite_store import take_lock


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


def test_a_running_evolution_shows_its_time_left(campaign, tmp_path, running_copy):
    """6 counted results 10 s apart: 4 more of a budget of 10 take 40 s; at the budget,
    nothing is left to say."""
    run = tmp_path / "f" / "run"
    shutil.copytree(campaign / "mehk-03", run)
    running_copy(campaign / "mehk-03" / "run.db", run / "run.db", budget=10,
                 times=[1000, 1010, 1020, 1030, 1040, 1050])
    lock = take_lock(run / "run.db", "test driver")
    try:
        (state,) = campaign_runs(tmp_path / "f")
        row = campaign_status(tmp_path / "f").splitlines()[1]
    finally:
        os.close(lock)
    assert (state.evolution, state.seconds_left) == ("running", pytest.approx(40.0))
    assert row.split()[:5] == ["run", "6/10", "running,", "40", "s"]
    running_copy(campaign / "mehk-03" / "run.db", run / "run.db", budget=6,
                 times=[1000, 1010, 1020, 1030, 1040, 1050])
    lock = take_lock(run / "run.db", "test driver")
    try:
        (state,) = campaign_runs(tmp_path / "f")
    finally:
        os.close(lock)
    assert (state.evolution, state.counted, state.seconds_left) == ("running", 6, None)


def test_are_runs_prints_a_folder_and_refuses_a_run_s_outputs(campaign, tmp_path, capsys):
    assert main(["runs", str(campaign)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].split()[:3] == ["run", "evolution", "re-scored"]
    assert out[1].split()[:5] == ["mehk-03", "2/2", "finished", "hk", "2"]
    assert out[-1] == "1 run: 1 evolved, 1 re-scored, 1 selected, 1 trained"
    (tmp_path / "empty").mkdir()
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "campaign.json").write_text('{"format": "are-campaign"}')
    for argv, message in (([str(campaign), "--csv", "x.csv"], "a folder of runs, not a run "
                                                             "(are runs prints a line per "
                                                             "run of it); leave out --csv"),
                          ([str(campaign), "--config"], "leave out --config"),
                          ([str(campaign), "-n", "3"], "leave out --top"),
                          ([str(tmp_path / "bad")], "bad/campaign.json: campaign file "
                                                    "version None"),
                          ([str(tmp_path / "empty")], "empty/run.db: no run database here")):
        assert main(["runs", *argv]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and message in err, err
    assert not (tmp_path / "x.csv").exists()


def test_an_unreadable_run_is_shown_among_the_others(campaign, tmp_path):
    folder = tmp_path / "f"
    shutil.copytree(campaign / "mehk-03", folder / "good")
    (folder / "bad").mkdir()
    (folder / "bad" / "run.db").write_bytes(b"not a database")
    (folder / "odd\x1b[31m").mkdir()
    shutil.copy(campaign / "mehk-03" / "run.db", folder / "odd\x1b[31m" / "run.db")
    runs = campaign_runs(folder)
    assert [(r.name, r.evolution) for r in runs] == [
        ("bad", "unreadable"), ("good", "finished"), ("odd\x1b[31m", "finished")]
    assert "bad/run.db" in runs[0].error
    lines = campaign_status(folder).splitlines()
    assert "\x1b" not in "".join(lines)
    assert len({line.index("2/2") for line in lines if "2/2" in line}) == 1  # aligned
    assert lines[-2].startswith("bad: unreadable: ") and "bad/run.db" in lines[-2]


def test_the_plan_of_campaign_json_is_read_without_building_the_configuration(tmp_path):
    import json

    from are_evo.campaign import stored_run_plan

    config = CampaignConfig(replicates=2, first_seed=6, methods=("mefc-are",))
    (tmp_path / "campaign.json").write_text(config.to_json())
    assert stored_run_plan(tmp_path) == config.runs() == [
        ("mefc-are", 6, "mefc-are-06"), ("mefc-are", 7, "mefc-are-07")]
    doc = json.loads(config.to_json())
    del doc["first_seed"]
    (tmp_path / "campaign.json").write_text(json.dumps({**doc, "version": 4}))
    assert [name for *_, name in stored_run_plan(tmp_path)] == ["mefc-are-01", "mefc-are-02"]
    for change, message in (({"methods": "mehk"}, "methods must be a list"),
                            ({"methods": ["mehk", "x"]}, "methods mehk,x: expected distinct"),
                            ({"replicates": 0}, "replicates must be a whole number"),
                            ({"first_seed": -1}, "first_seed must be a whole number"),
                            ({"format": "other"}, "not a campaign file")):
        (tmp_path / "campaign.json").write_text(json.dumps({**doc, **change}))
        with pytest.raises(ValueError, match=f"campaign.json: {message}"):
            stored_run_plan(tmp_path)
    del doc["replicates"]
    (tmp_path / "campaign.json").write_text(json.dumps(doc))
    with pytest.raises(ValueError, match=r"campaign.json: malformed campaign file \(no "
                                         r"'replicates'\)"):
        stored_run_plan(tmp_path)
