"""``--config FILE.toml`` of ``are evolve``, ``train`` and ``campaign``, and ``are runs RUN
--config``: values from the file, flags over them, the printed configuration repeating a
run, the example file, and bad files refused in one line with nothing written."""

from __future__ import annotations

import sqlite3
import tomllib
from pathlib import Path

import pytest

from are_evo.campaign import CampaignConfig
from are_evo.cli import build_parser, main
from are_evo.cli.config_file import parse_args
from are_evo.cli.downstream import CAMPAIGN_FLAGS, _given
from are_evo.cli.evolution import CONFIG_FLAGS
from are_evo.downstream import TrainDatabase
from are_evo.evolution import RunConfig, RunDatabase

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "experiment.toml"
ROBOTS = ROOT / "are_design" / "data" / "robots"
TINY = {"budget": 4, "population": 2, "duration": 1, "executor": "serial"}


def run(*argv) -> int:
    return main([str(a) for a in argv])


def toml(path: Path, **values) -> Path:
    """A TOML file of scalar ``values`` (strings quoted, booleans in TOML's spelling)."""
    def text(value):
        if isinstance(value, bool):
            return "true" if value else "false"
        return f'"{value}"' if isinstance(value, str) else repr(value)

    path.write_text("".join(f"{k} = {text(v)}\n" for k, v in values.items()))
    return path


def stored_config(run_dir: Path) -> dict:
    with RunDatabase.open(run_dir / "run.db", readonly=True) as database:
        return database.run_info().config


def evaluations(run_dir: Path) -> list[tuple]:
    conn = sqlite3.connect(run_dir / "run.db")
    try:
        return conn.execute("SELECT id, parent_id, genome, fitness, status FROM evaluation "
                            "ORDER BY id").fetchall()
    finally:
        conn.close()


def test_every_run_config_field_is_a_key_of_are_evolve(tmp_path):
    assert set(RunConfig.__dataclass_fields__) <= set(CONFIG_FLAGS)
    values = {"method": "mefc", "budget": 30, "population": 6, "tournament": 3,
              "duration": 2.5, "seed": 11, "task": "hill", "profile": "are",
              "timestep": 0.01}
    assert set(values) == set(RunConfig.__dataclass_fields__)
    args = parse_args(build_parser(), ["evolve", "x", "--config",
                                       str(toml(tmp_path / "all.toml", **values))])
    assert {k: getattr(args, k) for k in values} == values


def test_evolve_takes_the_file_and_flags_override_it(tmp_path, capsys):
    config = toml(tmp_path / "run.toml", method="mefc", tournament=2, seed=5, **TINY)
    assert run("evolve", tmp_path / "a", "--config", config, "--seed", 7) == 0
    assert "mefc, population 2, 1 s episodes, seed 7" in capsys.readouterr().out
    assert stored_config(tmp_path / "a") == RunConfig(
        method="mefc", budget=4, population=2, tournament=2, duration=1.0, seed=7).to_dict()


def test_printed_configuration_repeats_the_run(tmp_path, capsys):
    first, again = tmp_path / "first", tmp_path / "again"
    assert run("evolve", first, "--method", "mefc", "--budget", 4, "--population", 2,
               "--duration", 1, "--seed", 3, "--executor", "serial") == 0
    capsys.readouterr()
    assert run("runs", first, "--config") == 0
    printed = capsys.readouterr().out
    assert printed.startswith("# ") and "are evolve NEW_DIR --config FILE" in printed
    assert tomllib.loads(printed) == stored_config(first)  # all of it, as stored
    assert set(tomllib.loads(printed)) == set(RunConfig.__dataclass_fields__)
    (tmp_path / "printed.toml").write_text(printed)
    assert run("evolve", again, "--config", tmp_path / "printed.toml",
               "--executor", "serial") == 0
    assert stored_config(again) == stored_config(first)
    assert evaluations(again) == evaluations(first)  # serial, same seed: the same run
    capsys.readouterr()
    # a resume given the same file keeps the run; another tournament is refused
    assert run("evolve", first, "--resume", "--config", tmp_path / "printed.toml") == 0
    assert "the run is finished" in capsys.readouterr().out
    other = toml(tmp_path / "other.toml", tournament=3)
    assert run("evolve", first, "--resume", "--config", other) == 2
    assert (f"are: {other}: tournament 3: the run was started with 4"
            in capsys.readouterr().err)


def test_the_example_file_runs_with_a_tiny_budget(tmp_path, capsys, monkeypatch):
    """The run of docs/guide/evolution.md's config-file section, its printed output as
    the page shows it, and the page's copy of the example file."""
    page = (ROOT / "docs" / "guide" / "evolution.md").read_text()
    section = page[page.index("## Running an experiment from a config file"):]
    example = tomllib.loads(EXAMPLE.read_text())
    assert tomllib.loads(section.split("```toml\n")[1].split("```")[0]) == example
    shown = section.split("cat tiny.toml\n")[1].split("$ are evolve runs/tiny-again")[0]
    monkeypatch.chdir(tmp_path)
    assert run("evolve", "runs/tiny", "--config", EXAMPLE, "--budget", 4, "--population", 2,
               "--duration", 1, "--executor", "serial") == 0
    assert "finished: 4 counted evaluations" in capsys.readouterr().out
    kept = {k: v for k, v in example.items() if k in RunConfig.__dataclass_fields__}
    assert stored_config(Path("runs/tiny")) == {**kept, "budget": 4, "population": 2,
                                                "duration": 1.0}
    assert run("runs", "runs/tiny", "--config") == 0
    assert capsys.readouterr().out == shown


def test_train_takes_the_file(tmp_path, capsys):
    robot = tmp_path / "car.json"
    robot.write_text((ROBOTS / "car.design.json").read_text())
    config = toml(tmp_path / "train.toml", task="locomotion", budget=4, population=2,
                  duration=1, seed=2, novelty_step=0.5, executor="serial",
                  output=str(tmp_path / "out"))
    assert run("train", robot, "--config", config, "--seed", 9) == 0
    with TrainDatabase.open(tmp_path / "out" / "train.db", readonly=True) as database:
        stored = database.config()
    assert {k: stored[k] for k in ("budget", "population", "duration", "seed",
                                   "novelty_step")} == {
        "budget": 4, "population": 2, "duration": 1.0, "seed": 9, "novelty_step": 0.5}
    assert stored["tasks"] == ["locomotion"]


def test_campaign_takes_arrays_and_tables(tmp_path):
    path = tmp_path / "campaign.toml"
    path.write_text('methods = ["mefc", "mehk"]\ntasks = ["hill", "push"]\n'
                    'thresholds = {mefc = 0.1, mehk = 0.3}\nreplicates = 2\n'
                    'train_budget = 8\nworkers = 2\n')
    args = parse_args(build_parser(), ["campaign", str(tmp_path / "c"), "--config", str(path),
                                       "--replicates", "3"])
    assert args.workers == 2 and args.replicates == 3  # the flag wins
    assert CampaignConfig.parse_flat(_given(args, CAMPAIGN_FLAGS)) == {
        "replicates": 3, "methods": ("mefc", "mehk"), "tasks": ("hill", "push"),
        "thresholds": {"mefc": 0.1, "mehk": 0.3}, "train_budget": 8}


def test_a_switch_in_the_file(tmp_path):
    path = toml(tmp_path / "r.toml", resume=True, trust_task=False)
    args = parse_args(build_parser(), ["evolve", "x", "--config", str(path)])
    assert args.resume is True and args.trust_task is False
    assert parse_args(build_parser(), ["evolve", "x"]).resume is False


# -- bad files: one line naming the file and the key, exit 2, nothing written -------------

BAD = [
    ("evolve", "budget = 10\nbudget = 20\n", "not valid TOML"),
    ("evolve", "budget = \n", "not valid TOML: Invalid value (at line 1, column 10)"),
    ("evolve", "method = 'mehk'\n\npopulation == 4\n", "not valid TOML: Invalid value (at line 3"),
    ("evolve", "tournement = 3\n", "unknown key 'tournement'; did you mean tournament?"),
    ("train", "novelty-step = 0.1\n", "unknown key 'novelty-step'; did you mean novelty_step?"),
    ("campaign", "train-budget = 9\n", "unknown key 'train-budget'; did you mean train_budget?"),
    ("evolve", "frobnicate = 1\n", "unknown key 'frobnicate'; valid keys: address, budget,"),
    ("evolve", "config = 'other.toml'\n", "unknown key 'config'"),
    ("evolve", "run_dir = 'elsewhere'\n", "unknown key 'run_dir'"),
    ("evolve", "[evolve]\nbudget = 4\n", "unknown key 'evolve'"),
    ("evolve", "budget = 1.5\n", "budget: expected a whole number from 1 to"),
    ("evolve", "budget = 'forty'\n", "budget: expected a whole number from 1 to"),
    ("evolve", "budget = [40]\n", "budget: expected a number, got an array [40]"),
    ("evolve", "budget = true\n", "budget: expected a number, got true/false True"),
    ("evolve", "budget = 0\n", "budget: expected a whole number from 1"),
    ("evolve", "seed = -1\n", "seed: expected a whole number from 0"),
    ("evolve", "duration = inf\n", "duration: expected simulated seconds above 0"),
    ("evolve", "duration = nan\n", "duration: expected simulated seconds above 0"),
    ("evolve", "tournament = 0\n", "tournament: expected a whole number from 1"),
    ("evolve", "method = 'nosuch'\n", "method: expected one of mehk, mefc, mefc-are, got 'nosuch'"),
    ("evolve", "method = 3\n", "method: expected a string, got an integer 3"),
    ("evolve", "task = [1, 2]\n", "task: expected a string, got an array [1, 2]"),
    ("evolve", "resume = 'yes'\n", "resume: expected true or false, got a string 'yes'"),
    ("evolve", "profile = 'nosuch'\n", "profile: expected one of"),
    ("evolve", "when = 1979-05-27\n", "unknown key 'when'"),
    ("evolve", "budget = 1979-05-27\n", "budget: expected a number, got a date or time"),
    ("train", "budget = 0\n", "budget: expected a whole number from 1"),
    ("train", "output = 5\n", "output: expected a string, got an integer 5"),
    ("train", "novelty_step = 2\n", "novelty_step: expected a weight step from 0"),
    ("campaign", "thresholds = {mehk = [1]}\n", "thresholds: expected a string, got a table"),
    ("campaign", "replicates = 0\n", "replicates: expected a whole number from 1"),
    ("campaign", "methods = ['mehk', 'nosuch']\n",
     "methods: expected distinct names among mehk, mefc, mefc-are, got 'mehk,nosuch'"),
    ("campaign", "rescore = 'own,best'\n", "rescore: expected distinct names among own"),
    ("campaign", "tasks = 'swim'\n", "tasks: expected locomotion, rough, hill, push"),
    ("campaign", "thresholds = {mehk = 2}\n", "thresholds: expected values in [0, 1], got "
                                              "'mehk=2'"),
    ("train", "task = 'fly'\n", "task: expected locomotion, rough, hill, push"),
]
"""(command, file, message): refused while the file is read, the message after
``are: bad.toml: ``."""
MERGED = [
    ("evolve", "executor = 'serial'\nworkers = 2\n", "workers 2: the serial executor runs one"),
    ("evolve", "budget = 3\npopulation = 4\n", "budget 3 is below the population 4"),
    ("campaign", "methods = 'mehk,mefc'\nthresholds = {mehk = 0.2}\n",
     "thresholds mehk=0.2: give one value"),
]
"""(command, file, message): values each fine, refused together as the flags would be, and
said of the file, which gave them all."""


@pytest.mark.parametrize(("command", "text", "message"), BAD + MERGED,
                         ids=[f"{c}: {t.strip()}" for c, t, _ in BAD + MERGED])
def test_bad_config_files_are_refused(tmp_path, capsys, monkeypatch, command, text, message):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad.toml").write_text(text)
    target = {"evolve": ["run"], "train": ["robot.json", "-o", "out", "--task", "hill"],
              "campaign": ["camp"]}[command]
    before = sorted(tmp_path.rglob("*"))
    status = run(command, *target, "--config", "bad.toml")
    err = capsys.readouterr().err
    assert status == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith(f"are: bad.toml: {message}"), err
    assert sorted(tmp_path.rglob("*")) == before


@pytest.mark.parametrize(("command", "text", "flags", "message"), [
    ("evolve", "budget = 3\n", ["--population", "4"], "are: evolve: budget 3 is below the "
                                                      "population 4"),
    ("evolve", "executor = 'serial'\n", ["--workers", "2"],
     "are: --workers 2: part.toml gives executor serial; the serial executor runs one"),
    ("evolve", "workers = 2\n", ["--executor", "serial"],
     "are: --executor serial: part.toml gives workers 2; the serial executor runs one"),
    ("campaign", "methods = 'mehk,mefc'\n", ["--thresholds", "mehk=0.2"],
     "are: campaign: thresholds mehk=0.2: give one value in [0, 1] for each method "
     "(mehk, mefc)"),
])
def test_values_refused_together_from_a_file_and_a_flag(tmp_path, capsys, monkeypatch,
                                                        command, text, flags, message):
    """Where the file gave only some of the values refused together, the refusal is the
    command's, not the file's."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "part.toml").write_text(text)
    assert run(command, "out", "--config", "part.toml", *flags) == 2
    err = capsys.readouterr().err
    assert err.startswith(message) and err.count("\n") == 1, err
    assert not (tmp_path / "out").exists()


def test_a_kept_value_from_a_file_is_said_of_the_file(tmp_path, capsys):
    """A resumed run keeps its configuration: a value that differs is named by the file's
    key when the file gave it, by the flag when the command line did."""
    run_dir = tmp_path / "run"
    assert run("evolve", run_dir, "--budget", 2, "--population", 2, "--duration", 1,
               "--executor", "serial") == 0
    capsys.readouterr()
    before = (run_dir / "run.db").read_bytes()
    config = toml(tmp_path / "more.toml", population=3)
    assert run("evolve", run_dir, "--resume", "--config", config) == 2
    assert capsys.readouterr().err == (f"are: {config}: population 3: the run was started "
                                       "with 2, and a resumed run keeps its configuration\n")
    assert run("evolve", run_dir, "--resume", "--population", 3) == 2
    assert capsys.readouterr().err.startswith("are: --population 3: the run was started")
    # a flag typed with the file's value is the command line's
    assert run("evolve", run_dir, "--resume", "--config", config, "--population", 3) == 2
    assert capsys.readouterr().err.startswith("are: --population 3: the run was started")
    assert (run_dir / "run.db").read_bytes() == before


@pytest.mark.parametrize("path", ["missing.toml", "."])
def test_a_config_file_that_cannot_be_read(tmp_path, capsys, monkeypatch, path):
    monkeypatch.chdir(tmp_path)
    assert run("evolve", "run", "--config", path) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"are: {path}: ") and err.count("\n") == 1
    assert not (tmp_path / "run").exists()


def test_runs_config_alone(tmp_path, capsys):
    assert run("runs", tmp_path, "--config") == 2
    assert "no run database here" in capsys.readouterr().err
    assert run("runs", tmp_path, "--config", "--plot", tmp_path / "c.png") == 2
    assert "--config: prints the run's configuration alone" in capsys.readouterr().err
