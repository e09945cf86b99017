"""``are report`` keeps runs of different settings apart, lists each run's configuration
and versions, and writes times in the unit of their size (issue 30, item 3)."""

import contextlib
import dataclasses
import io
from pathlib import Path

import numpy as np
import pytest
from matplotlib.collections import LineCollection
from matplotlib.colors import to_hex

from are_design import decode
from are_evo.cli import main
from are_evo.evolution import Evaluations, RunConfig, RunDatabase
from are_evo.report import (
    JobData,
    RunData,
    figure_downstream,
    figure_evolution,
    figure_time_and_score,
    method_colour,
    method_summary,
    methods_of,
)
from are_evo.report.groups import group_labels, grouped, paired_groups, paper_difference
from are_evo.report.page import configuration_table, render_index
from are_evo.report.style import format_duration, method_label

VERSIONS = {"python": "3.11.7", "numpy": "2.4.6", "mujoco": "4.1.0", "are-toolkit": "0.1.0",
            "are-toolkit commit": "186e754d15df"}


def fake_run(name: str, method: str = "mehk", *, seed: int = 0, seconds: float = 8.0,
             fitness=(0.4, 0.6, 0.5), **setting) -> RunData:
    """A run without a database: its configuration (RunConfig's defaults, changed by
    ``setting``), three evaluations, ``seconds`` of wall clock."""
    config = RunConfig(method=method, seed=seed, **{"budget": 10, "population": 4,
                                                     "duration": 30.0, **setting}).to_dict()
    n = len(fitness)
    nan = np.full(n, np.nan)
    evaluations = Evaluations(
        ids=np.arange(1, n + 1), fitness=np.array(fitness, dtype=float),
        ok=np.ones(n, dtype=bool), wall_time_s=np.full(n, 2.0), voxel_count=nan,
        extents=np.full((n, 3), np.nan),
        organs={k: nan for k in ("sensors", "wheels", "limbs", "castors")})
    return RunData(name=name, directory=Path(name), method=method, config=config,
                   versions=dict(VERSIONS), started=1000.0, status="finished", evaluated=n,
                   last_recorded=1000.0 + seconds, evaluations=evaluations, genomes={},
                   selection=None, jobs=())


def test_two_runs_of_one_method_at_different_settings_are_not_pooled():
    runs = [fake_run("a", duration=30.0, population=10), fake_run("b", duration=15.0,
                                                                  population=6)]
    rows = method_summary(runs)
    assert [(r["method"], r["replicates"]) for r in rows] == [
        ("mehk (duration 15 s, population 6)", 1), ("mehk (duration 30 s, population 10)", 1)]
    caption = figure_time_and_score(runs).caption
    assert "n = 2 replicates" not in caption
    assert "MEHK (duration 30 s, population 10): n = 1 replicates" in caption
    assert "MEHK (duration 15 s, population 6): 1 run (b)" in figure_evolution(runs).caption
    page = render_index(runs, [])
    assert ('<p class="warning">The 2 mehk runs differ in their setting (duration 15 s, 30 s; '
            "population 6, 10): they are not pooled as replicates") in page


def test_groups_are_labelled_by_the_keys_that_differ_only():
    runs = [fake_run("a", seed=1), fake_run("b", seed=2), fake_run("c", task="hill"),
            fake_run("d", "mefc", seed=3), fake_run("e", "mefc", seed=4)]
    assert group_labels(runs) == ["mehk (task explore)", "mehk (task explore)",
                                  "mehk (task hill)", "mefc", "mefc"]
    assert grouped(grouped(runs))[0].method == "mehk (task explore)"  # grouping twice: once
    assert [r.method for r in grouped(runs)][3:] == ["mefc", "mefc"]
    rows = {r["method"]: r["replicates"] for r in method_summary(runs)}
    assert rows == {"mehk (task explore)": 2, "mehk (task hill)": 1, "mefc": 2}
    # an int and a float of one value are one setting; a key a run lacks differs
    same = fake_run("f", seed=5)
    same = dataclasses.replace(same, config={**same.config, "duration": 30})
    assert group_labels([fake_run("a"), same]) == ["mehk", "mehk"]
    old = dataclasses.replace(same, config={k: v for k, v in same.config.items()
                                            if k != "timestep"})
    assert group_labels([fake_run("a"), old]) == ["mehk (timestep 0.0025 s)",
                                                  "mehk (timestep unrecorded)"]


def test_groups_of_one_method_are_ordered_by_value_and_coloured_apart():
    runs = [fake_run("a", duration=120.0), fake_run("b", duration=15.0), fake_run("c", "mefc")]
    methods = methods_of(grouped(runs))
    assert methods == ["mehk (duration 15 s)", "mehk (duration 120 s)", "mefc"]
    colours = [method_colour(m, methods) for m in methods]
    assert colours[0] == method_colour("mehk", ["mehk"]) and len(set(colours)) == 3
    assert method_label(methods[0]) == "MEHK (duration 15 s)"


def test_one_setting_per_method_keeps_the_method_s_name():
    runs = [fake_run("a", seed=1), fake_run("b", seed=2), fake_run("c", "mefc", seed=3),
            fake_run("d", "mefc", seed=4, fitness=(0.1, 0.2, 0.3))]
    rows = method_summary(runs)
    assert [(r["method"], r["replicates"]) for r in rows] == [("mehk", 2), ("mefc", 2)]
    caption = figure_time_and_score(runs).caption
    assert "MEHK: n = 2 replicates" in caption
    assert "Best score, MEHK vs MEFC, Brunner-Munzel: p = " in caption
    assert "class=\"warning\"" not in render_index(runs, [])


def test_methods_at_different_settings_are_not_tested_against_each_other():
    runs = [fake_run("a", seed=1), fake_run("b", seed=2, fitness=(0.7, 0.1, 0.2)),
            fake_run("c", "mefc", duration=15.0), fake_run("d", "mefc", duration=15.0, seed=4,
                                                              fitness=(0.1, 0.2, 0.3))]
    pairs, why = paired_groups(grouped(runs))
    assert pairs == [] and why == ("MEHK and MEFC were run at different settings: duration "
                                   "30 s against 15 s")
    caption = figure_time_and_score(runs).caption
    assert "Brunner-Munzel: p" not in caption
    assert f"Best score: no Brunner-Munzel test; {why}." in caption
    # split on both sides: each setting of MEHK against the MEFC run of the same setting
    both = [*runs, fake_run("e", duration=15.0), fake_run("f", "mefc", duration=30.0)]
    assert paired_groups(grouped(both)) == ([("mehk (duration 15 s)", "mefc (duration 15 s)"),
                                            ("mehk (duration 30 s)", "mefc (duration 30 s)")],
                                           None)
    assert figure_time_and_score(both).caption.count("Brunner-Munzel: ") == 2


def with_jobs(run: RunData, scores) -> RunData:
    """A run with a finished training job on ``hill`` per score."""
    return dataclasses.replace(run, jobs=tuple(
        JobData(id=k, robot="fittest", evaluation_id=1, method=run.method, task="hill",
                status="done", best_score=score, evaluations=10, wall_time_s=1.0,
                curve=np.array([[10.0, score]])) for k, score in enumerate(scores, 1)))


def test_downstream_scores_are_tested_only_between_groups_of_one_setting():
    runs = [with_jobs(fake_run("a"), (0.5, 0.6, 0.7)),
            with_jobs(fake_run("b", "mefc", duration=15.0), (0.1, 0.2, 0.3))]
    caption = figure_downstream(runs).caption
    assert ("hill: MEHK n = 3 median 0.6, MEFC n = 3 median 0.2; n/a (MEHK and MEFC were "
            "run at different settings: duration 30 s against 15 s)") in caption
    runs.append(with_jobs(fake_run("c", "mefc", duration=30.0), (0.3, 0.55, 0.65)))
    caption = figure_downstream(runs).caption
    assert "MEFC (duration 30 s) n = 3 median 0.55" in caption
    assert "; p = " in caption and "(MEHK vs MEFC (duration 30 s))" not in caption


def test_mehk_is_tested_against_each_mefc_arm():
    runs = [with_jobs(fake_run("a", seed=1), (0.5, 0.6, 0.7)),
            with_jobs(fake_run("b", seed=2, fitness=(0.7, 0.1, 0.2)), (0.55, 0.65, 0.75)),
            with_jobs(fake_run("c", "mefc", seed=1), (0.1, 0.2, 0.6)),
            with_jobs(fake_run("d", "mefc", seed=2, fitness=(0.1, 0.2, 0.3)), (0.15, 0.2, 0.4)),
            with_jobs(fake_run("e", "mefc-are", seed=1, duration=15.0), (0.2, 0.3, 0.1)),
            with_jobs(fake_run("f", "mefc-are", seed=2, duration=15.0), (0.25, 0.3, 0.55))]
    assert paired_groups(grouped(runs)) == ([("mehk", "mefc")], "MEHK and MEFC-ARE were run "
                                            "at different settings: duration 30 s against 15 s")
    same = [*runs[:4], *(dataclasses.replace(r, config={**r.config, "duration": 30.0})
                         for r in runs[4:])]
    assert paired_groups(grouped(same)) == ([("mehk", "mefc"), ("mehk", "mefc-are")], None)
    time_and_score = figure_time_and_score(same)
    assert time_and_score.caption.count("Brunner-Munzel: p = ") == 2
    assert "Best score, MEHK vs MEFC-ARE, Brunner-Munzel: p = " in time_and_score.caption
    downstream = figure_downstream(same)
    assert downstream.caption.count("(MEHK vs MEFC)") == 1
    assert downstream.caption.count("(MEHK vs MEFC-ARE)") == 1
    title = downstream.figure.axes[0].get_title().splitlines()
    assert title[:2] == ["hill", "Brunner-Munzel"]
    assert [line.startswith("p = ") for line in title[2:]] == [True, True]
    assert [line.split(" (")[1] for line in title[2:]] == ["MEHK vs MEFC)", "MEHK vs MEFC-ARE)"]
    lines = {to_hex(c.get_color()[0]) for c in downstream.figure.axes[0].collections
             if isinstance(c, LineCollection)}  # the violins' bars in their method's colour
    assert lines == {method_colour(m, methods_of(grouped(same))) for m in
                     ("mehk", "mefc", "mefc-are")}


def test_the_paper_s_numbers_come_with_a_caveat_off_its_setting():
    paper = dict(duration=1200.0, budget=10000, population=100, tournament=4)
    at_paper = [fake_run("a", **paper), fake_run("b", "mefc", **paper)]
    assert paper_difference(at_paper) == ""
    caption = figure_time_and_score(at_paper).caption
    assert caption.endswith("The paper: median 0.8 (MEHK) vs 0.45 (MEFC), about 40 h per run.")
    small = [fake_run("a", duration=30.0, population=10), fake_run("b", duration=15.0,
                                                                   population=6)]
    assert paper_difference(small) == "duration 15 s, 30 s; budget 10; population 6, 10"
    caption = figure_time_and_score(small).caption
    assert ("at its setting (duration 1200 s, budget 10000, population 100, tournament 4, "
            "task explore); these runs' setting differs: duration 15 s, 30 s; budget 10; "
            "population 6, 10. Their numbers are not the paper's to compare with.") in caption


def test_the_configuration_table_lists_each_run_with_its_versions():
    old = fake_run("c", "mefc", seed=7)
    old = dataclasses.replace(old, versions={"numpy": "1.26.4"})
    runs = [fake_run("a", seed=1, duration=30.0), fake_run("b", seed=2, duration=15.0), old]
    columns, rows = configuration_table(runs)
    assert columns[:8] == ["run", "group", "method", "seed", "duration", "population",
                           "budget", "tournament"]
    assert columns[-5:] == ["are-toolkit", "are-toolkit commit", "mujoco", "numpy", "python"]
    assert [row[:5] for row in rows] == [["a", "mehk (duration 30 s)", "mehk", "1", "30 s"],
                                        ["b", "mehk (duration 15 s)", "mehk", "2", "15 s"],
                                        ["c", "mefc", "mefc", "7", "30 s"]]
    assert rows[0][-5:] == ["0.1.0", "186e754d15df", "4.1.0", "2.4.6", "3.11.7"]
    assert rows[2][-5:] == ["-", "-", "-", "1.26.4", "-"]
    page = render_index(runs, [])
    assert "<h2>Configuration and versions</h2>" in page
    assert page.count("<td>186e754d15df</td>") == 2 and "<td>0.0025 s</td>" in page


@pytest.mark.parametrize(("seconds", "text"), [
    (8.0, "8 s"), (0.5, "0.5 s"), (119.0, "119 s"), (150.0, "2.5 min"), (5400.0, "90 min"),
    (7200.0, "2 h"), (40 * 3600.0, "40 h"), (None, "-")])
def test_times_are_written_in_the_unit_of_their_size(seconds, text):
    assert format_duration(seconds) == text


def test_eight_seconds_of_wall_clock_print_as_seconds():
    runs = [fake_run("a", seconds=8.0)]
    page = render_index(runs, [])
    assert "<td>8 s</td>" in page and "0.00222" not in page and "(h)" not in page
    assert "<td>6 s</td>" in page  # CPU time: three evaluations of 2 s
    assert "median time 8 s" in figure_time_and_score(runs).caption
    assert "median time 2.5 min" in figure_time_and_score([fake_run("b", seconds=150)]).caption


def make_run(run_dir: Path, seed: int, *, duration: float, population: int) -> None:
    """A small run of real random genomes with synthetic scores."""
    config = RunConfig(method="mehk", budget=10, population=population, duration=duration,
                       seed=seed)
    ame = config.new_loop()
    rng = np.random.default_rng(seed)
    with RunDatabase.create(run_dir / "run.db", config.to_dict(), ame.state(),
                            executor="serial", workers=1) as database:
        for _ in range(12):
            candidate = ame.ask()
            design = decode(candidate.genome)
            traits = design.traits
            result = {"fitness": float(rng.uniform(0.3, 0.95)) if design.viable else None,
                      "status": "ok" if design.viable else "non-viable",
                      "wall_time_s": 1.0, "sim_time_s": duration,
                      "voxel_count": traits.voxel_count, "extents": list(traits.extents),
                      "organ_counts": dict(traits.organ_counts),
                      "descriptor": [list(p) for p in design.descriptor],
                      "summary": {}, "error": "", "worker": "test:1"}
            database.record(candidate, result, ame.tell(candidate, result), ame.state())
        database.set_status("finished")


def test_are_report_names_the_groups_of_two_runs_at_different_settings(tmp_path):
    make_run(tmp_path / "runs" / "long", 1, duration=30.0, population=10)
    make_run(tmp_path / "runs" / "short", 2, duration=15.0, population=6)
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        status = main(["report", str(tmp_path / "runs"), "-o", str(tmp_path / "out"),
                       "--gallery", "0"])
    assert status == 0
    assert printed.getvalue().splitlines()[0] == (
        "read 2 run(s): 1 mehk (duration 15 s, population 6), "
        "1 mehk (duration 30 s, population 10)")
    page = (tmp_path / "out" / "index.html").read_text()
    assert "2 replicates" not in page and "n = 2" not in page
    assert page.count("<td>mehk (duration 30 s, population 10)</td>") == 2  # summary, table
    assert "they are not pooled as replicates" in page
