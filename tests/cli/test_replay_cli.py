"""`are sim` and `are view` replay a recorded evaluation of a run (`--id N`) or of an
exported bundle (its evaluation.json) exactly: the recorded score, bit for bit
(issue 30 item 2); `--profile`, the film's options and the duration's refusal."""

import json

import pytest

from are_evo.cli import main
from are_evo.evolution import RunConfig, RunDatabase, evolve
from are_evo.executors import SerialExecutor


def run(*argv):
    return main([str(a) for a in argv])


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A finished tiny MEFC-ARE run (its episodes need the run's shared weights too)."""
    path = tmp_path_factory.mktemp("replay") / "run"
    evolve(path, RunConfig(method="mefc-are", budget=3, population=2, duration=2.0, seed=5),
           executor=SerialExecutor())
    return path


def _recorded(run_dir):
    with RunDatabase.open(run_dir / "run.db", readonly=True) as database:
        return {row.id: row.fitness for row in database.best(3, ok_only=False)}


def test_sim_replays_every_evaluation_of_a_run_bit_for_bit(run_dir, capsys):
    for i, fitness in _recorded(run_dir).items():
        assert run("sim", run_dir, "--id", i, "--json") == 0
        out, err = capsys.readouterr()
        assert json.loads(out)["score"] == fitness  # exactly, not approximately
        assert err == (f"evaluation {i} of {run_dir}: recorded fitness {fitness!r}, replayed "
                       f"{fitness!r} (the same)\n")


def test_sim_replays_an_exported_bundle_without_its_run(run_dir, tmp_path, capsys):
    assert run("best", run_dir, "-n", 1, "-o", tmp_path / "best") == 0
    (bundle,) = (tmp_path / "best").iterdir()
    evaluation = json.loads((bundle / "evaluation.json").read_text())
    capsys.readouterr()
    for source in (bundle, bundle / "evaluation.json"):
        assert run("sim", source) == 0
        out = capsys.readouterr().out
        assert f"recorded fitness {evaluation['fitness']!r}, replayed " \
               f"{evaluation['fitness']!r} (the same)" in out


def test_a_replay_refuses_in_one_line(run_dir, tmp_path, capsys):
    genome = tmp_path / "g.json"
    run("random", "--seed", 1, "-o", genome)
    capsys.readouterr()
    for argv, words in (
            ((run_dir,), f"are: {run_dir}: a run directory: pass --id N, the evaluation"),
            ((run_dir, "--id", 99), "no evaluation 99"),
            ((run_dir, "--id", 1, "--seed", 4, "--duration", 3, "--profile", "are"),
             "are: --duration, --seed, --profile: a replay runs the evaluation as it was "
             "recorded; leave them out"),
            ((genome, "--id", 1), "are: --id: replays an evaluation of a run directory"),
            ((tmp_path,), "neither a run directory (with run.db) nor an exported bundle")):
        assert run("sim", *argv) == 2
        err = capsys.readouterr().err
        assert words in err and err.count("\n") == 1, err


def test_view_replays_a_run_evaluation_live(run_dir, capsys, monkeypatch):
    import mujoco.viewer

    class Window:  # MuJoCo's passive viewer handle, closed at once after the episode
        cam = type("Camera", (), {})()

        def __init__(self, model, data):
            pass

        def lock(self):
            import contextlib

            return contextlib.nullcontext()

        def is_running(self):
            return True

        def sync(self):
            pass

        def close(self):
            pass

    monkeypatch.setenv("DISPLAY", ":99")
    monkeypatch.setattr(mujoco.viewer, "launch_passive", Window)
    monkeypatch.setattr("are_sim.render.LiveViewer.wait", lambda self: None)
    (i, fitness), *_ = _recorded(run_dir).items()
    assert run("view", run_dir, "--id", i) == 0
    assert f"recorded fitness {fitness!r}, replayed {fitness!r} (the same)" in \
        capsys.readouterr().out


def test_sim_takes_a_profile(tmp_path, capsys):
    from are_design import build, load_robot
    from are_sim import get_task, run_episode

    genome = tmp_path / "g.json"
    run("random", "--seed", 3, "-o", genome)
    capsys.readouterr()
    design, _ = load_robot(genome)
    for profile in ("toolkit", "are"):
        assert run("sim", genome, "--duration", 1, "--profile", profile, "--json") == 0
        score = json.loads(capsys.readouterr().out)["score"]
        assert score == run_episode(build(design), get_task("explore"), "hk", 1.0, 0,
                                    profile=profile).score
    assert run("sim", genome, "--profile", "nope") == 2
    assert "--profile: invalid choice" in capsys.readouterr().err


def test_sim_films_at_the_frame_rate_and_size_asked(tmp_path, capsys, monkeypatch):
    import are_sim.render

    made = []

    class Recorder:  # the library's VideoRecorder checks and writes; here its keywords
        def __init__(self, path, model, **options):
            made.append(options)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def __call__(self, model, data):
            pass

    monkeypatch.setattr(are_sim.render, "VideoRecorder", Recorder)
    genome = tmp_path / "g.json"
    run("random", "--seed", 3, "-o", genome)
    video = tmp_path / "v.mp4"
    assert run("sim", genome, "--duration", 1, "--video", video) == 0
    assert run("sim", genome, "--duration", 1, "--video", video, "--video-fps", 25,
               "--video-size", "320x200", "--video-distance", 2, "--video-azimuth", 90,
               "--video-elevation", -60) == 0
    assert [(m["fps"], m["width"], m["height"]) for m in made] == [(10, 640, 480),
                                                                  (25.0, 320, 200)]
    assert [(m["distance"], m["azimuth"], m["elevation"]) for m in made] == [
        (1.2, 135.0, -30.0), (2.0, 90.0, -60.0)]
    capsys.readouterr()
    for option, value in (("--video-size", "320"), ("--video-size", "8x8"),
                          ("--video-fps", "0"), ("--video-distance", "0"),
                          ("--video-elevation", "-91")):
        assert run("sim", genome, "--video", video, option, value) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"are: {option}: expected") and err.count("\n") == 1, err


def test_a_duration_below_one_control_period_is_the_durations_refusal(tmp_path, capsys):
    genome = tmp_path / "g.json"
    run("random", "--seed", 3, "-o", genome)
    capsys.readouterr()
    assert run("sim", genome, "--duration", "0.01") == 2
    assert capsys.readouterr().err == (
        "are: --duration: duration 0.01 s is shorter than one control period (0.1 s): the "
        "episode would have no control step\n")


def test_the_film_options_default_to_the_recorders_defaults():
    import argparse
    import inspect

    from are_evo.cli import build_parser
    from are_sim.render import VideoRecorder

    sub = next(a for a in build_parser(full=("sim",))._actions
               if isinstance(a, argparse._SubParsersAction))
    sim = sub.choices["sim"]
    library = {k: v.default for k, v in inspect.signature(VideoRecorder).parameters.items()}
    assert sim.get_default("video_size") == (library["width"], library["height"])
    for name in ("fps", "distance", "azimuth", "elevation"):
        assert sim.get_default(f"video_{name}") == library[name], name
