"""The ``are`` command line: the design commands and their handling of bad input."""

import json
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from are_evo.cli import build_parser, main


def run(*argv):
    return main([str(a) for a in argv])


def test_random_mutate_design_chain(tmp_path, capsys):
    g, c, d = tmp_path / "g.json", tmp_path / "c.json", tmp_path / "d.json"
    assert run("random", "--seed", 5, "-o", g) == 0
    assert run("mutate", g, "--seed", 2, "-o", c) == 0
    assert run("design", c, "-o", d) == 0
    out = capsys.readouterr().out
    assert "voxels:" in out and "viable:" in out and "repress:" in out
    doc = json.loads(d.read_text())
    assert doc["format"] == "are-design"
    assert run("design", c, "--json") == 0
    assert json.loads(capsys.readouterr().out) == doc


def test_same_seed_same_bytes_across_processes(tmp_path):
    exe = str(Path(sys.executable).with_name("are"))  # the installed console script
    paths = [tmp_path / "a.json", tmp_path / "b.json"]
    for p in paths:
        subprocess.run([exe, "random", "--seed", "17", "-o", str(p)], check=True,
                       capture_output=True)
    assert paths[0].read_bytes() == paths[1].read_bytes()
    designs = [subprocess.run([exe, "design", str(p), "--json"], check=True,
                              capture_output=True).stdout for p in paths]
    assert designs[0] == designs[1]


def test_quickstart_evolves_then_exports_the_best(tmp_path, capsys):
    small = ("--budget", 6, "--population", 3, "--duration", 2, "--workers", 1)
    assert run("quickstart", "-o", tmp_path, *small) == 0
    out = capsys.readouterr().out
    assert "finished: 6 counted evaluations" in out
    assert "print.ini" in out and "robot.glb" in out  # the next: hint names them
    (bundle,) = (tmp_path / "best").iterdir()
    assert (bundle / "chassis.stl").stat().st_size > 0 and (bundle / "robot.urdf").exists()
    # a second call continues (here: finds the finished run) instead of refusing the folder
    assert run("quickstart", "-o", tmp_path, *small) == 0
    assert "the run is finished (6/6" in capsys.readouterr().out


def _genome_doc(tmp_path):
    path = tmp_path / "ok.json"
    run("random", "--seed", 3, "-o", path)
    return json.loads(path.read_text())


def _with_hidden(tmp_path):
    for seed in range(50):
        path = tmp_path / f"h{seed}.json"
        run("random", "--seed", seed, "-o", path)
        doc = json.loads(path.read_text())
        hidden = [n["id"] for n in doc["nodes"] if n["role"] == "hidden"]
        if hidden:
            return doc, hidden
    raise AssertionError("no genome with a hidden neuron")


def bad_documents(tmp_path):
    doc = _genome_doc(tmp_path)
    hdoc, hidden = _with_hidden(tmp_path)
    loop = {"source": hidden[0], "target": hidden[0], "weight": 0.1}
    cycle = dict(hdoc, links=[*hdoc["links"], loop])
    nan = json.dumps(dict(doc, links=[dict(doc["links"][0], weight=float("nan"))]))
    return {
        "not_json": ("{not json", "not JSON"),
        "other_format": (json.dumps(dict(doc, format="neat-genome")), "format"),
        "other_version": (json.dumps(dict(doc, version=99)), "version"),
        "nan": (nan, "not finite"),
        "cycle": (json.dumps(cycle), "cycle"),
        "unknown_node": (json.dumps(dict(doc, links=[*doc["links"], {"source": 1, "target": 77,
                                                                      "weight": 0.2}])),
                         "unknown node"),
        "list": ("[1, 2]", "JSON object"),
    }


@pytest.mark.parametrize("command", ["design", "mutate"])
def test_bad_input_one_line_exit_2_nothing_written(tmp_path, capsys, command):
    cases = bad_documents(tmp_path)
    capsys.readouterr()
    for name, (text, message) in cases.items():
        path = tmp_path / f"{name}.json"
        path.write_text(text)
        out = tmp_path / f"out_{name}.json"
        extra = ["--seed", 1, "-o", out] if command == "mutate" else ["-o", out]
        assert run(command, path, *extra) == 2, name
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and str(path) in err and message in err, (name, err)
        assert "Traceback" not in err
        assert not out.exists()


def test_missing_file(tmp_path, capsys):
    assert run("design", tmp_path / "absent.json") == 2
    err = capsys.readouterr().err
    assert "absent.json: no such file" in err and err.count("\n") == 1


def test_bad_catalogue_and_voxel_size(tmp_path, capsys):
    g = tmp_path / "g.json"
    run("random", "--seed", 1, "-o", g)
    cat = tmp_path / "cat.json"
    cat.write_text('{"format": "are-catalogue", "version": 1}')
    assert run("design", g, "--catalogue", cat) == 2
    assert "cat.json: missing field" in capsys.readouterr().err
    assert run("design", g, "--voxel-size", "0.01") == 2
    assert "too narrow" in capsys.readouterr().err
    import json
    from importlib import resources

    doc = json.loads(resources.files("are_design").joinpath("data/components.json").read_text())
    doc["components"]["wheel"]["links"][1]["mass"] = 1e-30  # no inertia a simulator takes
    cat.write_text(json.dumps(doc))
    assert run("sim", g, "--catalogue", cat, "--duration", "0.1") == 2
    err = capsys.readouterr().err
    assert err.startswith(f"are: {cat}: wheel link 1: its mass (1e-30 kg) and solids give "
                          "no valid inertia") and err.count("\n") == 1


def test_every_command_has_help():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    for name in sub.choices:
        with pytest.raises(SystemExit) as exit_info:
            parser.parse_args([name, "--help"])
        assert exit_info.value.code == 0


def test_console_script_runs_without_traceback(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "are_evo.cli", "design",
                           str(tmp_path / "none.json")], capture_output=True, text=True)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr


def _viable_and_not(tmp_path):
    import numpy as np

    from are_design import decode, random_genome
    viable = nonviable = None
    for seed in range(200):
        design = decode(random_genome(np.random.default_rng(seed)))
        if design.viable and viable is None:
            viable = tmp_path / "viable.json"
            viable.write_text(design.to_json())
        if not design.viable and nonviable is None:
            nonviable = tmp_path / "nonviable.json"
            nonviable.write_text(design.to_json())
        if viable and nonviable:
            return viable, nonviable
    raise AssertionError("no viable/non-viable pair among the seeds")


def test_export_and_check(tmp_path, capsys):
    g = tmp_path / "g.json"
    run("random", "--seed", 3, "-o", g)
    out = tmp_path / "bundle"
    assert run("export", g, "-o", out) == 0
    text = capsys.readouterr().out
    assert "robot.urdf" in text and "printable" in text
    assert (out / "genome.json").exists() and (out / "robot.usda").exists()
    assert run("export", g, "-o", out) == 2
    assert "--overwrite" in capsys.readouterr().err
    assert run("export", g, "-o", out, "--overwrite", "--formats", "stl") == 0
    assert not (out / "robot.urdf").exists()
    assert run("export", g, "-o", tmp_path / "x", "--formats", "stl,obj") == 2
    assert "unknown formats" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()

    assert run("check", g) == 0
    assert "printable on LulzBot TAZ 6" in capsys.readouterr().out
    assert run("check", out / "design.json", "--json") == 0
    assert json.loads(capsys.readouterr().out)["printable"] is True
    assert run("check", g, "--printer", "ender3") == 2
    assert "unknown printer" in capsys.readouterr().err


@pytest.mark.parametrize(("uri", "prefix"), [("package://are_robot/", "package://are_robot/"),
                                             ("file://", "file:///")])
def test_export_mesh_uri_for_ros(tmp_path, capsys, monkeypatch, uri, prefix):
    g = tmp_path / "g.json"
    run("random", "--seed", 3, "-o", g)
    monkeypatch.chdir(tmp_path)  # a relative -o: file:// still gives absolute URIs
    assert run("export", g, "-o", "are_robot", "--formats", "urdf", "--mesh-uri", uri) == 0
    meshes = [m.get("filename") for m in
              ET.parse(tmp_path / "are_robot" / "robot.urdf").getroot().iter("mesh")]
    where = {"file://": (tmp_path / "are_robot").resolve().as_uri() + "/"}.get(uri, uri)
    assert meshes and all(m.startswith(prefix) and m.startswith(where) for m in meshes)
    assert run("export", g, "-o", "other", "--mesh-uri", "package://are-robot/") == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith("are: --mesh-uri: expected package://NAME/") and "are-robot" in line
    assert not (tmp_path / "other").exists()


def test_non_viable_designs_need_force(tmp_path, capsys):
    _, nonviable = _viable_and_not(tmp_path)
    assert run("export", nonviable, "-o", tmp_path / "nv") == 2
    assert "not viable" in capsys.readouterr().err and not (tmp_path / "nv").exists()
    assert run("export", nonviable, "-o", tmp_path / "nv", "--force") == 0


def test_check_says_not_printable_with_status_1(tmp_path, capsys):
    import numpy as np

    from are_design import decode, random_genome
    for seed in range(60):
        design = decode(random_genome(np.random.default_rng(seed)))
        if min(design.traits.extents) > 0.211:  # too big for the Prusa MK4 every way
            path = tmp_path / "big.json"
            path.write_text(design.to_json())
            assert run("check", path, "--printer", "mk4") == 1
            assert "NOT printable" in capsys.readouterr().out
            return
    raise AssertionError("no full-size design among the seeds")


def test_sim_runs_an_episode_and_its_controls_replay_on_bare_mujoco(tmp_path, capsys):
    import mujoco
    import numpy as np

    g = tmp_path / "g.json"
    run("random", "--seed", 3, "-o", g)
    scene, controls = tmp_path / "scene.xml", tmp_path / "controls.npy"
    capsys.readouterr()
    assert run("sim", g, "--task", "locomotion", "--duration", 3, "--json", "--scene-out",
               scene, "--controls-out", controls, "--trajectory-out",
               tmp_path / "path.png") == 0
    result = json.loads(capsys.readouterr().out)
    for key in ("score", "status", "sim_time_s", "wall_time_s", "physics_steps"):
        assert key in result
    assert result["status"] == "ok" and result["control_steps"] == 30
    assert (tmp_path / "path.png").stat().st_size > 0
    model = mujoco.MjModel.from_xml_path(str(scene))
    data = mujoco.MjData(model)
    recorded = np.load(controls)
    assert recorded.shape == (30, model.nu)
    substeps = round(0.1 / model.opt.timestep)
    mujoco.mj_forward(model, data)
    for ctrl in recorded:
        data.ctrl[:] = ctrl
        mujoco.mj_step(model, data, nstep=substeps)
    final = data.xpos[model.body("base").id]
    assert np.allclose(final, result["summary"]["final_position_m"], atol=1e-9)


def test_sim_refuses_bad_options(tmp_path, capsys):
    g = tmp_path / "g.json"
    run("random", "--seed", 3, "-o", g)
    capsys.readouterr()
    assert run("sim", g, "--task", "swim") == 2
    assert "unknown task" in capsys.readouterr().err
    assert run("sim", g, "--duration", 0) == 2
    assert "--duration" in capsys.readouterr().err
    bad = tmp_path / "p.json"
    bad.write_text("[1, 2, 3]")
    assert run("sim", g, "--controller", "elman", "--params", bad, "--duration", 1) == 2
    err = capsys.readouterr().err
    assert "p.json" in err and "length" in err
    bad.write_text("{oops")
    assert run("sim", g, "--controller", "elman", "--params", bad) == 2
    assert "not JSON" in capsys.readouterr().err


def test_view_without_a_display_says_so(tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    g = tmp_path / "g.json"
    run("random", "--seed", 3, "-o", g)
    capsys.readouterr()
    assert run("view", g, "--controller", "fixed") == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith("are: no display here") and "are sim ROBOT --video" in line
    # the options are checked before the display
    assert run("view", g, "--task", "nowhere") == 2
    assert "--task" in capsys.readouterr().err
    assert run("view", g, "--params", tmp_path / "none.json") == 2
    assert "none.json: no such file" in capsys.readouterr().err
    for bad in (("--controller", "pid"), ("--duration", "0"), ("--seed", "-1")):
        assert run("view", g, *bad) == 2
        assert bad[0] in capsys.readouterr().err


def test_view_runs_the_episode_live_in_the_viewer(tmp_path, capsys, monkeypatch):
    """With a display, `are view` shows each control step (a fake viewer window here)."""
    import mujoco.viewer

    opened = []

    class Window:  # MuJoCo's passive viewer handle, closed by the user after 4 syncs
        cam = type("Camera", (), {})()
        synced = 0

        def __init__(self, model, data):
            opened.append(self)

        def lock(self):
            import contextlib

            return contextlib.nullcontext()

        def is_running(self):
            return self.synced < 4

        def sync(self):
            self.synced += 1

        def close(self):
            pass

    monkeypatch.setenv("DISPLAY", ":99")
    monkeypatch.setattr(mujoco.viewer, "launch_passive", Window)
    g = tmp_path / "g.json"
    run("random", "--seed", 3, "-o", g)
    capsys.readouterr()
    assert run("view", g, "--duration", "0.2", "--controller", "fixed") == 0
    out = capsys.readouterr().out
    assert "explore with fixed: score" in out and "2 control steps" in out
    assert opened[0].synced == 4  # two steps, then the window kept on until closed
    assert run("view", g, "--duration", "1") == 0
    assert "the viewer was closed after 4 control steps" in capsys.readouterr().out
    elman = tmp_path / "p.json"
    elman.write_text("[1, 2, 3]")
    assert run("view", g, "--controller", "elman", "--params", elman) == 2
    assert "p.json" in capsys.readouterr().err and len(opened) == 2  # refused before a window


def test_sim_films_an_episode(tmp_path, capsys):
    g = tmp_path / "g.json"
    run("random", "--seed", 3, "-o", g)
    video = tmp_path / "episode.mp4"
    assert run("sim", g, "--duration", 1, "--video", video) == 0, capsys.readouterr().err
    data = video.read_bytes()
    assert len(data) > 1000 and data[4:8] == b"ftyp"  # an MP4 container


def test_video_without_mujoco_gl_set(tmp_path):
    """`are sim --video` picks EGL itself (mujoco must not be imported before that)."""
    exe = str(Path(sys.executable).with_name("are"))
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY")}
    genome, video = tmp_path / "g.json", tmp_path / "v.mp4"
    subprocess.run([exe, "random", "--seed", "3", "-o", str(genome)], check=True, env=env,
                   capture_output=True)
    done = subprocess.run([exe, "sim", str(genome), "--duration", "1", "--video", str(video)],
                          env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert video.stat().st_size > 1000


def test_version_names_the_distribution_and_the_checkout(capsys):
    from are_evo.version import commit, version

    assert main(["--version"]) == 0
    line = capsys.readouterr().out.strip()
    assert line.startswith(f"are-toolkit {version()}")
    assert (f"(commit {commit()})" in line) == (commit() is not None)


def test_every_run_database_records_the_build(tmp_path):
    from are_evo.version import commit, package_versions

    versions = package_versions()
    assert {"python", "numpy", "mujoco", "are-toolkit"} <= set(versions)
    assert versions.get("are-toolkit commit") == commit()


def test_verbosity_sets_the_toolkit_loggers(capsys):
    import logging

    from are_evo.cli import configure_logging
    from are_evo.executors import Dispatcher, SerialExecutor

    def boom():
        raise RuntimeError("no")

    try:
        for flags, shown in (({}, False), ({"verbose": 1}, True), ({"quiet": True}, False)):
            configure_logging(**flags)
            dispatcher = Dispatcher(SerialExecutor(), str)
            dispatcher.submit(1, boom)
            assert dispatcher.finished() == [(1, "RuntimeError: no")]
            err = capsys.readouterr().err
            assert ("are: INFO: are_evo.executors: call 1 failed: RuntimeError: no" in err) \
                == shown
        configure_logging(verbose=2)
        assert logging.getLogger("are_sim").level == logging.DEBUG
    finally:
        configure_logging()


def test_library_refusals_name_arguments_and_the_cli_says_its_options():
    """The library says which argument to pass; the command line maps it to its option."""
    from are_evo.cli.common import library_error

    run_untrusted = ("run.db: the run's task 'pkg.mod:make' is code (a Python module); "
                     "resuming imports it: pass task='pkg.mod:make' again in the "
                     "configuration, or trust_task=True, if you trust it")
    assert str(library_error(ValueError(run_untrusted))).endswith(
        "resuming imports it: pass --task pkg.mod:make again, or --trust-task, if you "
        "trust it")
    assert str(library_error(ValueError("out: exists and is not empty; pass overwrite=True "
                                        "to replace it"))).endswith("pass --overwrite to "
                                                                    "replace it")
    assert "pass --resume" in str(library_error("r: holds a run: pass resume=True to go on"))
    assert "leave out --slice for" in str(library_error("pass use_slicer=False for the"))


def test_sim_with_the_fixed_are_network(tmp_path, capsys):
    """are sim --controller fixed-are takes the run's weight and bias from --params, and
    refuses a file that holds anything else, in one line."""
    car = Path(__file__).resolve().parents[2] / "are_design/data/robots/car.design.json"
    good, bad = tmp_path / "wb.json", tmp_path / "w.json"
    good.write_text("[0.1, -0.05]")
    bad.write_text("[0.1]")
    assert run("sim", car, "--controller", "fixed-are", "--params", good,
               "--duration", "1") == 0
    assert "explore with fixed-are: score" in capsys.readouterr().out
    assert run("sim", car, "--controller", "fixed-are", "--params", bad,
               "--duration", "1") == 2
    assert "w.json: params of fixed-are are its (weight, bias)" in capsys.readouterr().err
