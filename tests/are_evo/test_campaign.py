"""``are campaign``: the whole protocol on tiny settings, continued and refused."""

import dataclasses
import json
import sqlite3

import pytest

from are_evo.campaign import CampaignConfig
from are_evo.cli import main
from are_evo.downstream import StopRules, TrainConfig
from are_evo.evolution import RunConfig

TINY = ("--replicates", "1", "--methods", "mehk,mefc", "--budget", "4", "--population", "2",
        "--duration", "2", "--thresholds", "mehk=0,mefc=0", "--tasks", "locomotion",
        "--train-budget", "4", "--train-population", "2", "--novelty-step", "0.5",
        "--executor", "serial")


# campaign.json version 3 as the toolkit wrote it before the campaign held a RunConfig
# and a TrainConfig: its fields flat
VERSION_3 = {"format": "are-campaign", "version": 3, "target": 0.95,
             "stagnation_generations": 20, "stagnation_tolerance": 0.05,
             "stagnation_of": "best", "collapse_std": 0.01, "ipop": True,
             "max_population": 40, "replicates": 2, "methods": ["mehk", "mefc"], "budget": 7,
             "population": 2, "duration": 300.0, "thresholds": None, "tasks": ["hill"],
             "train_budget": 10000, "train_population": 50, "novelty_step": 0.05,
             "timestep": 0.0025}
SAME_AS_VERSION_3 = CampaignConfig(
    replicates=2, tasks=("hill",), run=RunConfig(budget=7, population=2, duration=300.0),
    train=TrainConfig(max_population=40))


def test_config_round_trip_and_default_thresholds():
    config = CampaignConfig(replicates=2, run=RunConfig(duration=300.0), tasks=("hill",))
    assert CampaignConfig.from_json(config.to_json()) == config
    assert json.loads(config.to_json())["version"] == 5
    assert config.threshold("mehk") == pytest.approx(0.1)
    assert config.threshold("mefc") == pytest.approx(0.05)
    assert CampaignConfig().threshold("mehk") == 0.4
    assert [name for _, _, name in config.runs()] == ["mehk-01", "mefc-01", "mehk-02",
                                                      "mefc-02"]


def test_a_campaign_holds_the_run_and_train_configurations_each_run_takes():
    config = CampaignConfig(run=RunConfig(budget=8, population=4, tournament=2),
                            train=TrainConfig(budget=6, k=5, duration=3.0))
    assert config.run_config("mefc", 3) == RunConfig(method="mefc", seed=3, budget=8,
                                                      population=4, tournament=2)
    assert config.train_config(3) == TrainConfig(budget=6, k=5, duration=3.0, seed=3)
    doc = json.loads(config.to_json())
    assert "method" not in doc["run"] and "seed" not in doc["run"] and "seed" not in doc["train"]
    assert CampaignConfig.from_json(config.to_json()) == config
    flat = config.flat()
    assert (flat["budget"], flat["train_budget"], flat["timestep"]) == (8, 6, config.timestep)
    assert CampaignConfig.from_flat({"budget": 8, "population": 4, "train_budget": 6}) == \
        CampaignConfig(run=RunConfig(budget=8, population=4), train=TrainConfig(budget=6))


def test_a_version_3_file_reads_as_the_configuration_it_held():
    assert CampaignConfig.from_json(json.dumps(VERSION_3)) == SAME_AS_VERSION_3
    with pytest.raises(ValueError, match="version 6: this toolkit reads versions 1 to 5"):
        CampaignConfig.from_json(json.dumps({**VERSION_3, "version": 6}))
    assert SAME_AS_VERSION_3.flat() == {k: tuple(v) if isinstance(v, list) else v
                                        for k, v in VERSION_3.items()
                                        if k not in ("format", "version")} | {
        "first_seed": 1, "rescore": (), "rescore_top": 5, "rescore_seeds": 5}


def test_a_version_4_file_reads_with_seeds_from_1_and_no_re_scoring():
    config = CampaignConfig(replicates=2, tasks=("hill",))
    doc = json.loads(config.to_json())
    for key in ("first_seed", "rescore", "rescore_top", "rescore_seeds"):
        del doc[key]
    assert CampaignConfig.from_json(json.dumps({**doc, "version": 4})) == config


def test_the_first_seed_seeds_and_names_the_runs_and_the_re_scorings_are_counted():
    config = CampaignConfig(replicates=2, first_seed=6, methods=("mehk", "mefc-are"),
                            rescore=("own", "hk", "scripted"), rescore_top=5,
                            rescore_seeds=5)
    assert config.runs() == [("mehk", 6, "mehk-06"), ("mefc-are", 6, "mefc-are-06"),
                             ("mehk", 7, "mehk-07"), ("mefc-are", 7, "mefc-are-07")]
    assert config.run_config("mehk", 6).seed == 6 and config.train_config(7).seed == 7
    assert config.rescore_episodes("mehk") == 50  # its own controller is hk
    assert config.rescore_episodes("mefc-are") == 75  # its own is fixed-are
    assert CampaignConfig.from_json(config.to_json()) == config
    assert CampaignConfig.parse_flat({"rescore": "own, scripted"}) == {
        "rescore": ("own", "scripted")}
    assert CampaignConfig.parse_flat({"rescore": "none"}) == {"rescore": ()}


@pytest.mark.parametrize("bad", [{"replicates": 0}, {"methods": ("mehk", "mehk")},
                                 {"first_seed": -1}, {"first_seed": 2**63 - 1},
                                 {"rescore": ("best",)}, {"rescore": ("hk", "hk")},
                                 {"rescore_top": 0}, {"rescore_seeds": 1.5},
                                 {"methods": ("ppo",)}, {"tasks": ("explore",)},
                                 {"thresholds": {"mehk": 0.4}}, {"duration": -1.0},
                                 {"budget": 4}, {"nonsense": 1}])
def test_config_refuses(bad):
    with pytest.raises(ValueError):
        CampaignConfig.from_flat(bad)


def test_config_refuses_two_physics_and_other_types():
    with pytest.raises(ValueError, match="a campaign runs one physics"):
        CampaignConfig(train=TrainConfig(timestep=0.005))
    with pytest.raises(ValueError, match="run must be a RunConfig"):
        CampaignConfig(run=TrainConfig())


@pytest.mark.slow
def test_tiny_campaign_runs_every_step_then_continues_as_a_no_op(tmp_path, capsys):
    directory = tmp_path / "campaign"
    assert main(["campaign", str(directory), *TINY]) == 0
    for name, method in (("mehk-01", "mehk"), ("mefc-01", "mefc")):
        run = directory / name
        with sqlite3.connect(run / "run.db") as db:
            (counted,) = db.execute("SELECT count(*) FROM evaluation WHERE counted = 1"
                                    ).fetchone()
            config = json.loads(db.execute("SELECT config FROM run").fetchone()[0])
        assert counted == 4 and config["method"] == method and config["seed"] == 1
        selection = json.loads((run / "selection.json").read_text())
        assert selection["threshold"] == 0 and set(selection["picks"]) == {
            "fittest", "middle", "sparsest"}
        with sqlite3.connect(run / "train.db") as db:
            jobs = db.execute("SELECT task, status, evaluations FROM job").fetchall()
            stored = json.loads(db.execute("SELECT config FROM train").fetchone()[0])
        assert jobs and all(j == ("locomotion", "done", 4) for j in jobs)
        assert stored["novelty_step"] == 0.5 and stored["population"] == 2
    stamp = {p: p.stat().st_mtime_ns for p in directory.rglob("*.db")}
    capsys.readouterr()
    assert main(["campaign", str(directory), *TINY]) == 0  # everything done: nothing redone
    assert "all 2 runs evolved, selected and trained" in capsys.readouterr().out
    with sqlite3.connect(directory / "mehk-01" / "run.db") as db:
        assert db.execute("SELECT count(*) FROM evaluation WHERE counted = 1").fetchone() == (4,)
    assert set(stamp) == set(directory.rglob("*.db"))


def test_the_stop_rules_are_are_s_and_a_version_1_file_reads_without_them():
    config = CampaignConfig(replicates=2, train=TrainConfig(target=None, max_population=40))
    assert CampaignConfig.from_json(config.to_json()) == config
    assert StopRules.of(config.train) == StopRules(target=None, max_population=40)
    assert CampaignConfig().train.stop_rules() == StopRules().stop_rules()
    doc = {k: v for k, v in VERSION_3.items() if k not in StopRules().stop_rules()}
    old = CampaignConfig.from_json(json.dumps({**doc, "version": 1}))
    assert old == dataclasses.replace(SAME_AS_VERSION_3, train=TrainConfig(
        **StopRules.off().stop_rules()))
    # a version-2 file without them: ARE's rules
    assert CampaignConfig.from_json(json.dumps({**doc, "version": 2})) == \
        dataclasses.replace(SAME_AS_VERSION_3, train=TrainConfig())


def test_a_campaign_written_before_the_physics_step_was_recorded_is_not_continued(
        tmp_path, capsys):
    """A campaign.json without ``timestep`` (version 2) reads with None; ``are campaign``
    refuses to add runs on today's physics to it, in one line, and writes nothing."""
    doc = {**VERSION_3, "replicates": 1}
    del doc["timestep"]
    old = CampaignConfig.from_json(json.dumps({**doc, "version": 2}))
    assert old.timestep is None and old == dataclasses.replace(
        SAME_AS_VERSION_3, replicates=1, run=dataclasses.replace(SAME_AS_VERSION_3.run,
                                                                 timestep=None),
        train=dataclasses.replace(SAME_AS_VERSION_3.train, timestep=None))
    directory = tmp_path / "c"
    directory.mkdir()
    (directory / "campaign.json").write_text(json.dumps({**doc, "version": 2}))
    assert main(["campaign", str(directory), "--executor", "serial"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "before the toolkit recorded its physics step" in err
    assert sorted(p.name for p in directory.iterdir()) == ["campaign.json"]


def test_continued_campaign_keeps_its_stop_rules(tmp_path, capsys):
    directory = tmp_path / "c"
    directory.mkdir()
    (directory / "campaign.json").write_text(CampaignConfig(replicates=1).to_json())
    for argv, message in ((["--target", "off"], "--target off: the campaign was started "
                                                "with 0.95"),
                          (["--train-max-population", "40"], "--train-max-population 40: "
                                                             "the campaign was started with 80")):
        assert main(["campaign", str(directory), *argv]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and message in err


def test_continued_campaign_keeps_its_configuration(tmp_path, capsys):
    directory = tmp_path / "c"
    directory.mkdir()
    (directory / "campaign.json").write_text(CampaignConfig.from_flat(
        {"replicates": 1, "budget": 4, "population": 2}).to_json())
    assert main(["campaign", str(directory), "--budget", "5"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--budget 5: the campaign was started with 4" in err
    for argv, message in ((["--methods", "mehk"], "--methods mehk: the campaign was "
                                                  "started with mehk,mefc, and"),
                          (["--rescore", "hk"], "--rescore hk: the campaign was started with "
                                                "none, and")):  # as the options write them
        assert main(["campaign", str(directory), *argv]) == 2
        assert message in capsys.readouterr().err


@pytest.mark.parametrize("argv, message", [
    (["--thresholds", "mehk"], "expected METHOD=VALUE pairs"),
    (["--thresholds", "mehk=1.5,mefc=0"], "--thresholds: expected values in [0, 1], got "
                                          "'mehk=1.5,mefc=0'"),
    (["--thresholds", "mehk=0.4,mehk=0.2,mefc=0"], "expected one value per method"),
    (["--thresholds", "mehk=0.5"], "thresholds mehk=0.5: give one value in [0, 1] for each"),
    (["--methods", "mehk,xx"], "--methods: expected distinct names among mehk, mefc, "
                               "mefc-are, got 'mehk,xx'"),
    (["--methods", "mehk,mehk"], "--methods: expected distinct names"),
    (["--tasks", "swim"], "--tasks: expected locomotion, rough, hill, push, a "
                          "comma-separated list of them, or all, got 'swim'"),
    (["--rescore", "own,best"], "--rescore: expected distinct names among own, hk, fixed, "
                                "scripted, got 'own,best'"),
    (["--first-seed", "-1"], "--first-seed: expected a whole number"),
    (["--workers", "0"], "--workers: expected a whole number from 1"),
])
def test_bad_options_exit_2_with_one_line(tmp_path, capsys, argv, message):
    assert main(["campaign", str(tmp_path / "c"), *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err
    assert not (tmp_path / "c").exists()


def test_run_campaign_from_python_reports_each_step_and_continues(tmp_path):
    from are_evo.campaign import run_campaign
    from are_evo.downstream import TrainProgress
    from are_evo.evolution import RunProgress

    config = CampaignConfig(replicates=1, methods=("mefc",), thresholds={"mefc": 0.0},
                            tasks=("locomotion",),
                            run=RunConfig(budget=2, population=2, duration=1.0),
                            train=TrainConfig(budget=2, population=2, duration=1.0))
    steps, records = [], []
    done = run_campaign(tmp_path / "c", config, executor="serial", on_step=steps.append,
                        on_record=records.append)
    assert [s.phase for s in steps] == ["evolve", "evolved", "selected", "train", "trained"]
    assert {type(r) for r in records} == {RunProgress, TrainProgress}
    [trained] = done
    assert trained.run_dir == tmp_path / "c" / "mefc-01" and trained.replicate == 1
    assert trained.summary.counted == 2 and trained.jobs == 3 and len(trained.results) == 3
    assert trained.train_config == config.train_config(1)
    assert CampaignConfig.from_json((tmp_path / "c" / "campaign.json").read_text()) == config
    steps.clear()
    again = run_campaign(tmp_path / "c", executor="serial", on_step=steps.append)
    assert [s.phase for s in steps] == ["evolve", "evolved", "train", "trained"]  # kept picks
    assert again[0].results == trained.results
    with pytest.raises(ValueError, match="a continued campaign keeps its configuration; "
                                         "given replicates 2"):
        run_campaign(tmp_path / "c", dataclasses.replace(config, replicates=2),
                     executor="serial")


def test_a_campaign_re_scores_each_run_once_evolved_and_keeps_what_it_recorded(tmp_path):
    from are_evo.campaign import run_campaign
    from are_evo.evolution import RunDatabase

    config = CampaignConfig(replicates=1, first_seed=6, methods=("mehk",),
                            thresholds={"mehk": 0.0}, tasks=("locomotion",),
                            rescore=("own", "hk", "scripted"), rescore_top=2, rescore_seeds=1,
                            run=RunConfig(budget=3, population=2, duration=1.0),
                            train=TrainConfig(budget=2, population=2, duration=1.0))
    steps, episodes = [], []
    run_campaign(tmp_path / "c", config, executor="serial", on_step=steps.append,
                 on_rescore=lambda row, done, total: episodes.append((row.controller, done,
                                                                      total)))
    assert [(s.phase, s.controller) for s in steps][:8] == [
        ("evolve", None), ("evolved", None), ("rescore", "own"), ("rescored", "own"),
        ("rescore", "hk"), ("rescored", "hk"), ("rescore", "scripted"),
        ("rescored", "scripted")]
    assert [s.rescoring.controller for s in steps if s.phase == "rescored"] == [
        "hk", "hk", "scripted"]  # MEHK's own is hk: its second re-scoring is the first's
    assert episodes == [("hk", 1, 2), ("hk", 2, 2), ("scripted", 1, 2), ("scripted", 2, 2)]
    with RunDatabase.open(tmp_path / "c" / "mehk-06" / "run.db", readonly=True) as database:
        rows = database.rescores()
    assert sorted((r.controller, r.seed_index) for r in rows) == [
        ("hk", 0), ("hk", 0), ("scripted", 0), ("scripted", 0)]
    episodes.clear()
    run_campaign(tmp_path / "c", executor="serial",
                 on_rescore=lambda *episode: episodes.append(episode))
    assert episodes == []  # everything recorded is kept, nothing run again


def test_parse_flat_reads_the_texts_of_the_list_fields():
    assert CampaignConfig.parse_flat({"methods": " mefc, mehk,", "tasks": "push,hill",
                                      "thresholds": "mehk=0.3, mefc = 0.1",
                                      "budget": 5}) == {
        "methods": ("mefc", "mehk"), "tasks": ("push", "hill"),
        "thresholds": {"mehk": 0.3, "mefc": 0.1}, "budget": 5}
    assert CampaignConfig.parse_flat({"tasks": ("hill",)}) == {"tasks": ("hill",)}
    assert CampaignConfig.parse_flat({"rescore": " none ", "tasks": " all"}) == {
        "rescore": (), "tasks": ("locomotion", "rough", "hill", "push")}
    for text, problem in (("x", "METHOD=VALUE pairs"), ("mehk=0.4,mefc", "METHOD=VALUE"),
                          ("mehk=a", "METHOD=VALUE"), ("mehk=-0.1", r"values in \[0, 1\]"),
                          ("mehk=nan", "values in"), ("mehk=0,mehk=1", "one value per method")):
        with pytest.raises(ValueError, match=f"^argument thresholds={text}: expected {problem}"):
            CampaignConfig.parse_flat({"thresholds": text})
    with pytest.raises(ValueError, match=r"^argument tasks=fly: expected"):
        CampaignConfig.parse_flat({"tasks": "fly"})
    for name, text in (("methods", "mehk,fly"), ("methods", ""), ("rescore", "hk,hk"),
                       ("rescore", "none,hk")):
        with pytest.raises(ValueError, match=f"^{name} .*: expected distinct names among "):
            CampaignConfig.parse_flat({name: text})


def test_for_directory_makes_a_new_configuration_or_checks_the_stored_one(tmp_path):
    from are_evo.evolution import KeptConfigError

    config = CampaignConfig.for_directory(tmp_path, {"replicates": 2, "train_budget": 7})
    assert config == CampaignConfig.from_flat({"replicates": 2, "train_budget": 7})
    with pytest.raises(ValueError, match=r"^argument config: replicates must be"):
        CampaignConfig.for_directory(tmp_path, {"replicates": 0})
    (tmp_path / "campaign.json").write_text(config.to_json())
    assert CampaignConfig.for_directory(tmp_path, {"replicates": 2}) is None
    with pytest.raises(KeptConfigError) as refused:
        CampaignConfig.for_directory(tmp_path, {"replicates": 2, "train_budget": 8})
    assert (refused.value.field, refused.value.stored) == ("train_budget", 7)
    assert "a continued campaign keeps its configuration" in str(refused.value)
    (tmp_path / "campaign.json").write_text("{")
    with pytest.raises(ValueError, match=r"campaign\.json: not JSON"):
        CampaignConfig.for_directory(tmp_path, {})


def test_a_campaign_s_workers_are_capped_at_what_a_run_or_a_training_can_use(
        tmp_path, monkeypatch):
    from are_evo import campaign

    asked = []

    class Stop(Exception):
        pass

    def capture(executor, workers, address):
        asked.append(workers)
        raise Stop

    monkeypatch.setattr(campaign, "opened_executor", capture)
    config = CampaignConfig(replicates=1, tasks=("hill", "push"),
                            run=RunConfig(budget=7, population=2),
                            train=TrainConfig(population=4, max_population=8))
    for workers, expected in ((100_000, 3 * 2 * 8), (5, 5), (None, None)):
        with pytest.raises(Stop):
            campaign.run_campaign(tmp_path / f"c{workers}", config, executor="process",
                                  workers=workers)
        assert asked[-1] == expected  # 3 picks x 2 tasks x IPOP's 8, above the budget 7
