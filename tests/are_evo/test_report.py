"""``are report``: figures from tiny hand-made runs, selections and training databases."""

import contextlib
import dataclasses
import io
import json
import re
import sqlite3
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from are_design import decode
from are_evo.cli import main
from are_evo.downstream import TrainDatabase
from are_evo.evolution import AME, METHODS, Evaluations, RunConfig, RunDatabase
from are_evo.report import (
    RECORD_FORMAT,
    RECORD_VERSION,
    ReportError,
    RunData,
    brunner_munzel,
    evolution_curve,
    figure_chassis,
    figure_downstream,
    figure_evolution,
    gallery_entries,
    gallery_page,
    load_run,
    load_run_record,
    load_runs,
    method_summary,
    record_text,
    run_record,
    save_figure,
    write_run_record,
)
from are_evo.report.data import TOP_GENOMES, JobData
from are_evo.report.page import render_index, rescore_table

FIGURES = ("time_and_score", "cross_evaluation", "organs", "chassis", "pareto", "diversity",
           "downstream", "components",
           "learning", "exploration_downstream",
           "gallery", "evolution")
TRAIN_TASKS = ("locomotion", "hill")

def make_run(run_dir: Path, method: str, seed: int, *, n: int = 14) -> dict[int, float]:
    """A run of real random genomes with synthetic scores: the counted ones' fitness by
    id, fittest first."""
    config = RunConfig(method=method, budget=10, population=4, duration=5.0, seed=seed)
    ame = config.new_loop()
    rng = np.random.default_rng(seed)
    scored = []
    with RunDatabase.create(run_dir / "run.db", config.to_dict(), ame.state(),
                            executor="serial", workers=1) as database:
        for _ in range(n):
            candidate = ame.ask()
            design = decode(candidate.genome)
            traits = design.traits
            result = {"fitness": float(rng.uniform(0.3, 0.95)) if design.viable else None,
                      "status": "ok" if design.viable else "non-viable",
                      "wall_time_s": float(rng.uniform(1, 3)), "sim_time_s": 5.0,
                      "voxel_count": traits.voxel_count, "extents": list(traits.extents),
                      "organ_counts": dict(traits.organ_counts),
                      "descriptor": [list(p) for p in design.descriptor],
                      "summary": {}, "error": "", "worker": "test:1"}
            counted = ame.tell(candidate, result)
            database.record(candidate, result, counted, ame.state())
            if counted:
                scored.append((candidate.id, result["fitness"]))
        for k, (evaluation_id, fitness) in enumerate(sorted(scored, key=lambda p: -p[1])[:2]):
            for controller in (METHODS[method], "scripted"):  # fresh seeds, lower scores
                database.record_rescore(evaluation_id, controller, 0, 1000 + k, {
                    "fitness": fitness * float(rng.uniform(0.5, 1.0)), "status": "ok",
                    "wall_time_s": 1.0, "sim_time_s": 5.0})
        database.set_status("finished")
    return dict(sorted(scored, key=lambda pair: -pair[1]))


def write_selection(run_dir: Path, method: str, fitness: dict[int, float]) -> dict[str, int]:
    """A selection.json: every design above 0.3, the three fittest as the front."""
    ids = [i for i, f in fitness.items() if f > 0.3]
    front = ids[:3]
    picks = {"fittest": front[0], "middle": front[1], "sparsest": front[2]}
    doc = {"threshold": 0.3, "method": method, "k": 15, "front": front, "picks": picks,
           "designs": [{"id": i, "fitness": fitness[i], "sparsity": 1.0 + 0.5 * k if k < 3
                        else 0.5} for k, i in enumerate(ids)]}  # the rest: dominated
    (run_dir / "selection.json").write_text(json.dumps(doc))
    return picks


def write_train(run_dir: Path, method: str, picks: dict[str, int], seed: int) -> None:
    """A train.db of the real schema with synthetic jobs and learning curves."""
    rng = np.random.default_rng(seed)
    form = TrainDatabase.FORMAT
    conn = sqlite3.connect(run_dir / "train.db")
    conn.execute("PRAGMA journal_mode = WAL")
    conn.executescript(form.schema)
    conn.execute(f"PRAGMA application_id = {form.application_id}")
    conn.execute(f"PRAGMA user_version = {form.version}")
    with conn:
        conn.execute("INSERT INTO train (id, config, versions, seed, started, ended, status) "
                     "VALUES (1, '{}', '{}', ?, 0, 1, 'done')", (seed,))
        job = 0
        for robot, evaluation_id in picks.items():
            for task in TRAIN_TASKS:
                job += 1
                curve = np.maximum.accumulate(rng.uniform(0, 0.6, 4))
                conn.execute("INSERT INTO job VALUES (?, ?, ?, ?, ?, '{}', 'done', ?, '[]', "
                             "200, 9.5, 10, '', 'budget', 3)",
                             (job, robot, evaluation_id, method, task, float(curve[-1])))
                for g, best in enumerate(curve):
                    conn.execute("INSERT INTO generation VALUES (?, ?, ?, 1.0, ?, ?, ?, 50, "
                                 "0, 0, 0, NULL)", (job, g, 50 * (g + 1), float(best),
                                                    float(best) / 2, float(best)))
    conn.close()


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    """A campaign directory with one MEHK and one MEFC run, each with selection and
    training database."""
    root = tmp_path_factory.mktemp("campaign")
    (root / "campaign.json").write_text("{}")
    for k, method in enumerate(("mehk", "mefc")):
        run_dir = root / f"{method}-01"
        ids = make_run(run_dir, method, seed=10 + k)
        picks = write_selection(run_dir, method, ids)
        write_train(run_dir, method, picks, seed=k)
    return root


class _Links(HTMLParser):
    def __init__(self):
        super().__init__()
        self.links = []

    def handle_starttag(self, tag, attrs):
        self.links += [v for k, v in attrs if k in ("src", "href")]


@pytest.fixture(scope="module")
def report(campaign, tmp_path_factory):
    """``are report CAMPAIGN``: its exit status, output directory and standard output."""
    out = tmp_path_factory.mktemp("report")
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        status = main(["report", str(campaign), "-o", str(out), "--gallery", "3"])
    return status, out, printed.getvalue()


def test_every_figure_and_an_index_whose_links_exist(report):
    status, out, _ = report
    assert status == 0
    for name in FIGURES:
        assert (out / f"{name}.png").read_bytes()[:4] == b"\x89PNG"
        assert b"<svg" in (out / f"{name}.svg").read_bytes()[:4096]
    page = (out / "index.html").read_text()
    parser = _Links()
    parser.feed(page)
    assert len(parser.links) >= 3 * len(FIGURES)
    for link in parser.links:
        assert "://" not in link and not link.startswith("/")
        assert (out / link).is_file(), link
    assert "<script" not in page and "<link" not in page
    # the numbers: n per method, the test on each downstream panel, the summary table
    assert "MEHK: n = 1 replicates" in page and "MEFC: n = 1 replicates" in page
    assert page.count("Brunner-Munzel") >= len(TRAIN_TASKS)
    assert "hk: MEHK n = 1 median" in page and "scripted: MEHK n = 1 median" in page
    assert "median best exploration score" in page
    assert '<section id="evolution">' in page and "counted evaluations" in page
    assert "MEHK: 1 run (mehk-01), 10 counted evaluations, final best" in page
    assert not list(out.glob(".*"))  # no temporary file left behind


def test_the_command_prints_each_file(report):
    _, out, printed = report
    lines = printed.splitlines()
    assert lines[0] == "read 2 run(s): 1 mehk, 1 mefc"  # the campaign expanded to its runs
    written = {Path(line.removeprefix("wrote ")).name for line in lines[1:]}
    assert written == {f"{n}.{e}" for n in FIGURES for e in ("png", "svg")} | {
        "index.html", "gallery.html"}
    assert all(Path(line.removeprefix("wrote ")).parent == out for line in lines[1:])


def test_campaign_expands_to_its_runs(campaign):
    runs = load_runs([campaign])
    assert [(r.name, r.method) for r in runs] == [("mefc-01", "mefc"), ("mehk-01", "mehk")]
    assert all(r.selection.source == "selection.json" for r in runs)
    assert {j.task for r in runs for j in r.jobs} == set(TRAIN_TASKS)
    assert all(len(j.curve) == 4 for r in runs for j in r.jobs)
    # a run named twice, directly and through its campaign, is read once
    assert len(load_runs([campaign / "mehk-01", campaign])) == 2


def test_reading_a_train_db_imports_no_simulator(campaign, loaded_after):
    """The report reads train.db through the training database module, which imports
    neither the simulator nor MuJoCo (as run.db's readers do not)."""
    code = ("from are_evo.report.data import load_run\n"
            "from are_evo.downstream._train_database import TrainDatabase\n"
            f"assert len(load_run({str(campaign / 'mehk-01')!r}).jobs) == 6\n"
            f"with TrainDatabase.open({str(campaign / 'mehk-01' / 'train.db')!r}, "
            "readonly=True) as database:\n"
            "    assert len(database.jobs()) == 6")
    assert loaded_after(code, ("mujoco", "are_sim", "numba")) == []


def test_run_data_from_a_database_is_what_load_run_reads_of_it(campaign):
    """One constructor for ``are report`` (load_run) and ``are runs --plot``: the same
    run, without the training jobs; the fittest designs' genomes, the picks' only with the
    selection."""
    run_dir = campaign / "mehk-01"
    loaded = load_run(run_dir)
    with RunDatabase.open(run_dir / "run.db", readonly=True) as database:
        bare = RunData.from_database(database, run_dir)
        picked = RunData.from_database(database, run_dir, selection=loaded.selection)
        top = {row.id for row in database.best(TOP_GENOMES)}
    assert (bare.name, bare.selection, bare.jobs) == ("mehk-01", None, ())
    assert set(bare.genomes) == top and loaded.best_id in top and loaded.jobs
    assert picked.genomes.keys() == loaded.genomes.keys() > {loaded.best_id}
    for name in ("directory", "method", "config", "started", "status", "evaluated",
                 "last_recorded", "best_id", "best_score"):
        assert getattr(bare, name) == getattr(loaded, name), name
    assert np.array_equal(bare.evaluations.fitness, loaded.evaluations.fitness)


def test_without_training_the_figures_are_left_out_with_a_reason(tmp_path, capsys):
    run_dir = tmp_path / "mehk-01"
    make_run(run_dir, "mehk", seed=3, n=10)
    out = tmp_path / "out"
    assert main(["report", str(run_dir), "-o", str(out), "--gallery", "0"]) == 0
    page = (out / "index.html").read_text()
    training = ("downstream", "components", "learning", "exploration_downstream")
    for name in (*training, "gallery"):
        assert not (out / f"{name}.png").exists() and not (out / f"{name}.svg").exists()
    assert page.count("Left out: no run has a train.db.") == len(training)
    assert "Left out: a gallery of 0 robots was asked for." in page
    assert not (out / "gallery.html").exists() and "gallery.html" not in page
    assert (out / "time_and_score.png").exists() and (out / "pareto.svg").exists()


def test_selection_is_computed_without_selection_json(tmp_path):
    run_dir = tmp_path / "mefc-01"
    make_run(run_dir, "mefc", seed=4, n=10)
    run = load_run(run_dir)
    assert run.selection is not None and run.selection.source == "computed"
    assert set(run.selection.picks) == {"fittest", "middle", "sparsest"}
    assert run.selection.fitness.min() > 0.2  # MEFC's threshold


def test_gallery_shows_each_best_then_the_picks(campaign):
    runs = load_runs([campaign])
    entries = gallery_entries(runs, 10)
    assert [e.labels[0] for e in entries[:2]] == ["best", "best"]
    assert entries[0].labels == ("best", "fittest")  # the fittest pick is the best design
    assert len(entries) == 2 * 3  # 2 bests (= fittest), 2 middles, 2 sparsests
    assert set(entries[0].downstream) == set(TRAIN_TASKS)
    assert len(gallery_entries(runs, 3)) == 3


def test_the_gallery_in_3d_is_a_page_of_its_own_linked_from_the_index(report, campaign):
    """gallery.html: the gallery's robots (as robot.glb, inline), one list entry each,
    nothing fetched; index.html links it from the gallery's section."""
    _, out, _ = report
    page = (out / "gallery.html").read_text()
    entries = gallery_entries(load_runs([campaign]), 3)
    assert page.count('<script type="application/octet-stream"') == len(entries) == 3
    assert page.count("<option ") == 3 and f"{entries[0].run} #{entries[0].evaluation_id}" in page
    assert "://" not in page and '<a href="index.html#gallery">' in page
    index = (out / "index.html").read_text()
    gallery = index[index.index('<section id="gallery">'):]
    assert '<a href="gallery.html">These robots in 3D</a>' in gallery[:gallery.index("</section>")]
    assert gallery_page(load_runs([campaign]), n=0) is None


def test_chromium_draws_the_gallery_offline(report, chromium):
    _, out, _ = report
    dom = chromium(out / "gallery.html", "--dump-dom")
    assert re.search(r'<body[^>]*data-drawn="\d+ triangles"', dom), dom[:300]


def test_no_run_db_is_one_line_and_exit_2(tmp_path, capsys):
    (tmp_path / "empty" / "sub").mkdir(parents=True)
    out = tmp_path / "out"
    assert main(["report", str(tmp_path / "empty"), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err == (f"are: {tmp_path / 'empty'}: no run.db here or in its subdirectories, "
                   "and no run record (*.run.json)\n")
    assert not out.exists()
    assert main(["report", str(tmp_path / "missing"), "-o", str(out)]) == 2
    assert "no such directory" in capsys.readouterr().err


def test_corrupt_files_are_one_line_and_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "run.db").write_bytes(b"not a database at all" * 100)
    out = tmp_path / "out"
    assert main(["report", str(bad), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"are: {bad / 'run.db'}: ") and err.count("\n") == 1
    run_dir = tmp_path / "run"
    make_run(run_dir, "mehk", seed=5, n=6)
    (run_dir / "selection.json").write_text('{"threshold": 0.4}')
    assert main(["report", str(run_dir), "-o", str(out)]) == 2
    assert "selection.json: not a selection document" in capsys.readouterr().err
    (run_dir / "selection.json").unlink()
    (run_dir / "train.db").write_bytes(b"garbage" * 1000)
    assert main(["report", str(run_dir), "-o", str(out)]) == 2
    assert "train.db: corrupt or not a training database" in capsys.readouterr().err
    assert main(["report", str(run_dir), "-o", str(out), "--gallery", "-1"]) == 2
    assert not out.exists()


def test_brunner_munzel_and_its_undefined_cases():
    from scipy.stats import brunnermunzel

    a, b = [0.1, 0.4, 0.35, 0.8], [0.2, 0.6, 0.9, 0.7]
    p, text = brunner_munzel(a, b)
    assert p == pytest.approx(brunnermunzel(a, b).pvalue) and text == f"p = {p:.3g}"
    assert brunner_munzel([0.5], [0.1, 0.2]) == (None, "n/a (n = 1 vs 2; the test needs 2 "
                                                       "per method)")
    assert brunner_munzel([0.3, 0.3], [0.3, 0.3]) == (None, "n/a (all scores identical)")
    p, text = brunner_munzel([0.1, 0.1], [0.9, 0.9])
    assert p is None and text.startswith("n/a (")


def test_downstream_panels_say_na_when_too_few(campaign):
    runs = load_runs([campaign])
    fig = figure_downstream(runs)
    assert fig.figure is not None
    # one job per (method, task, pick): 3 per method and task, so the test is defined
    assert fig.caption.count("p = ") + fig.caption.count("n/a") == len(TRAIN_TASKS)
    only_mehk = figure_downstream([r for r in runs if r.method == "mehk"])
    assert only_mehk.caption.count("n/a (only MEHK)") == len(TRAIN_TASKS)


def test_same_seed_same_bytes(campaign, tmp_path):
    runs = load_runs([campaign])
    paths = []
    for k in range(2):
        fig = figure_chassis(runs, rng=np.random.default_rng(7))
        paths.append(save_figure(fig.figure, tmp_path / f"c{k}"))
    for first, second in zip(*paths, strict=True):
        assert first.read_bytes() == second.read_bytes()


def test_unknown_pick_is_refused(tmp_path):
    run_dir = tmp_path / "run"
    ids = make_run(run_dir, "mehk", seed=6, n=8)
    write_selection(run_dir, "mehk", ids)
    doc = json.loads((run_dir / "selection.json").read_text())
    doc["picks"]["middle"] = 9999
    (run_dir / "selection.json").write_text(json.dumps(doc))
    with pytest.raises(ReportError, match="pick middle is evaluation 9999"):
        load_run(run_dir)


def test_a_run_without_evaluations_gives_a_page_of_reasons(tmp_path, capsys):
    config = RunConfig(budget=10, population=4, duration=5.0)
    RunDatabase.create(tmp_path / "run" / "run.db", config.to_dict(),
                       config.new_loop().state(), executor="serial", workers=1).close()
    out = tmp_path / "out"
    assert main(["report", str(tmp_path / "run"), "-o", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["index.html"]
    page = (out / "index.html").read_text()
    assert page.count('class="missing">Left out: ') == len(FIGURES)
    assert "<img" not in page


# -- names from the data: drawn as they are, never as mathtext ---------------------------


def test_run_names_with_mathtext_specials_are_drawn_as_they_are(tmp_path):
    """``x$^$`` made matplotlib parse mathtext (and fail); ``run$1`` and ``a_b^c`` are
    names a user may give; all are drawn literally."""
    from are_evo.report import figure_gallery, figure_pareto, write_report

    names = ("run$1", "a_b^c", "x$^$", r"y$\frac$")
    for k, name in enumerate(names):
        method = ("mehk", "mefc")[k % 2]
        run_dir = tmp_path / "campaign" / name
        picks = write_selection(run_dir, method, make_run(run_dir, method, seed=20 + k))
        write_train(run_dir, method, picks, seed=k)
    runs = load_runs([tmp_path / "campaign"])
    assert sorted(r.name for r in runs) == sorted(names)
    written = write_report(runs, tmp_path / "out", gallery=4, rng=np.random.default_rng(1))
    assert sorted(p.name for p in written) == sorted(
        [f"{f}.{s}" for f in FIGURES for s in ("png", "svg")] + ["gallery.html", "index.html"])
    assert "x$^$ #" in (tmp_path / "out" / "gallery.html").read_text()  # HTML: no escapes
    titles = [ax.get_title() for ax in figure_pareto(runs).figure.axes if ax.get_visible()]
    assert sorted(titles) == sorted(f"{name.replace('$', chr(92) + '$')} "
                                    f"({r.method.upper()})" for name, r in
                                    zip([r.name for r in runs], runs, strict=True))
    for ax in figure_gallery(runs, n=4).figure.axes:
        if ax.get_visible():  # matplotlib shows the name, with each \$ as $
            text = ax.title
            shown, math = text._preprocess_math(text.get_text())
            assert math is False and shown.split(" #")[0] in names
    page = (tmp_path / "out" / "index.html").read_text()
    assert "x$^$" in page and "\\$" not in page  # the captions are HTML: no escapes


def test_a_pick_name_from_a_hand_edited_selection_is_refused(tmp_path):
    run_dir = tmp_path / "run"
    ids = make_run(run_dir, "mehk", seed=6, n=8)
    write_selection(run_dir, "mehk", ids)
    doc = json.loads((run_dir / "selection.json").read_text())
    up = "../"  # spelt so, so that no file here names a path above the repository
    doc["picks"][f"{up}{up}x"] = doc["picks"].pop("middle")
    (run_dir / "selection.json").write_text(json.dumps(doc))
    with pytest.raises(ReportError, match=r"not a selection document .*unknown pick name "
                                          r"'\.\./\.\./x'"):
        load_run(run_dir)


# -- the evolution curve ---------------------------------------------------------------


def _evaluations(fitness, ok, ids=None):
    n = len(fitness)
    nan = np.full(n, np.nan)
    return Evaluations(ids=np.arange(1, n + 1) if ids is None else np.array(ids),
                       fitness=np.array(fitness, dtype=float), ok=np.array(ok, dtype=bool),
                       wall_time_s=np.ones(n), voxel_count=nan, extents=np.full((n, 3), np.nan),
                       organs={k: nan for k in ("sensors", "wheels", "limbs", "castors")})


def test_evaluations_of_several_runs_concatenate_field_by_field():
    first, second = _evaluations([0.5, 0.2], [True, False]), _evaluations([0.9], [True], ids=[7])
    both = Evaluations.concatenate([first, second])
    assert both.ids.tolist() == [1, 2, 7] and both.fitness.tolist() == [0.5, 0.2, 0.9]
    assert both.ok.tolist() == [True, False, True] and both.extents.shape == (3, 3)
    assert set(both.organs) == set(first.organs) and len(both.organs["castors"]) == 3
    with pytest.raises(ValueError, match="at least one"):
        Evaluations.concatenate([])
    fewer = _evaluations([0.1], [True])
    fewer.organs.pop("castors")
    with pytest.raises(ValueError, match="other organ columns"):
        Evaluations.concatenate([first, fewer])


def test_evolution_curve_on_a_hand_made_sequence():
    ev = _evaluations([0.5, 0.2, 0.9, 0.2, 0.1, 0.7], [True, True, False, True, True, True])
    curve = evolution_curve(ev, population=3)
    assert curve.evaluations.tolist() == [1, 2, 3, 4, 5, 6]
    # best so far: ok episodes only (the unstable 0.9 is no best), monotone
    assert curve.best.tolist() == [0.5, 0.5, 0.5, 0.5, 0.5, 0.7]
    assert (np.diff(curve.best) >= 0).all()
    # the population (size 3): {.5} {.2 .5} {.2 .5 .9}; then .2 joins and the older .2
    # leaves; .1 joins and leaves at once; .7 joins and the last .2 leaves: {.5 .7 .9}
    assert curve.median == pytest.approx([0.5, 0.35, 0.5, 0.5, 0.5, 0.7])
    none_ok = evolution_curve(_evaluations([0.3, 0.4], [False, False]), population=2)
    assert np.isnan(none_ok.best).all() and none_ok.median == pytest.approx([0.3, 0.35])
    with pytest.raises(ValueError, match="population must be at least 1"):
        evolution_curve(ev, population=0)


def test_evolution_curve_follows_the_loop_s_population():
    """Replayed from the results alone, the median is that of :class:`AME`'s population
    after each counted result (ties included)."""
    rng = np.random.default_rng(2)
    ame = AME(np.random.default_rng(0), population_size=5, budget=40)
    ids, fitness, medians = [], [], []
    while not ame.done:
        candidate = ame.ask()
        f = float(rng.integers(0, 6)) / 10  # many equal fitnesses
        assert ame.tell(candidate, {"status": "ok", "fitness": f})
        ids.append(candidate.id)
        fitness.append(f)
        medians.append(float(np.median(list(ame.population.values()))))
    curve = evolution_curve(_evaluations(fitness, [True] * len(ids), ids), population=5)
    assert curve.median == pytest.approx(medians)
    assert curve.best == pytest.approx(np.maximum.accumulate(fitness))


def test_evolution_figure_gives_the_median_and_band_of_several_runs(campaign):
    runs = load_runs([campaign])
    as_one = [dataclasses.replace(r, method="mehk") for r in runs]  # two MEHK runs
    fig = figure_evolution(as_one)
    assert fig.figure is not None
    median = np.median([r.best_score for r in runs])
    assert f"MEHK: 2 runs, 10 counted evaluations each, median final best {median:.3g}" \
        in fig.caption
    ax = fig.figure.axes[0]
    assert ax.get_xlabel() == "counted evaluations"
    assert len(ax.collections) == 1  # the interquartile band
    assert figure_evolution([]).figure is None


# -- run records -----------------------------------------------------------------------


def assert_same_run(record: RunData, run: RunData) -> None:
    """A run read back from its record is the run as load_run read it: every array equal
    (NaN equal to NaN, the same dtypes), the genomes' documents, the selection, the
    training jobs, the report's summary."""
    for name in ("name", "method", "config", "versions", "started", "status", "evaluated",
                 "last_recorded", "best_id", "best_score", "hours", "cpu_hours"):
        assert getattr(record, name) == getattr(run, name), name
    assert len(record.jobs) == len(run.jobs)
    for mine, stored in zip(record.jobs, run.jobs, strict=True):
        for field in dataclasses.fields(JobData):
            a, b = getattr(mine, field.name), getattr(stored, field.name)
            if field.name == "curve":
                assert a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True)
            else:
                assert a == b, field.name
    ours, theirs = record.evaluations, run.evaluations
    for field in dataclasses.fields(Evaluations):
        a, b = getattr(ours, field.name), getattr(theirs, field.name)
        for key in (a if isinstance(a, dict) else {None: a}):
            x, y = (a[key], b[key]) if key else (a, b)
            assert x.dtype == y.dtype and x.shape == y.shape, (field.name, key)
            assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), (field.name, key)
        if isinstance(a, dict):
            assert list(a) == list(b)
    assert {i: g.to_dict() for i, g in record.genomes.items()} == \
        {i: g.to_dict() for i, g in run.genomes.items()}
    if run.selection is None:
        assert record.selection is None
    else:
        for name in ("threshold", "front", "picks", "source"):
            assert getattr(record.selection, name) == getattr(run.selection, name), name
        for name in ("ids", "fitness", "sparsity"):
            assert np.array_equal(getattr(record.selection, name),
                                  getattr(run.selection, name)), name
    assert method_summary([record]) == method_summary([run])


@pytest.fixture(scope="module")
def real_run(tmp_path_factory):
    """A small real run (4 counted evaluations of 1 s episodes): its run directory."""
    from are_evo.evolution import evolve

    run_dir = tmp_path_factory.mktemp("real") / "mehk-real"
    evolve(run_dir, RunConfig(budget=4, population=4, duration=1.0, seed=3),
           executor="serial")
    return run_dir


def test_a_real_run_s_record_reads_back_what_its_database_holds(real_run, tmp_path):
    run = load_run(real_run)
    path = write_run_record(run, tmp_path / "records" / "mehk-real.run.json")
    assert path == tmp_path / "records" / "mehk-real.run.json"
    assert [p.name for p in path.parent.iterdir()] == [path.name]  # no temporary file left
    record = load_run_record(path)
    assert record.directory == path
    assert_same_run(record, run)
    with RunDatabase.open(real_run / "run.db", readonly=True) as database:
        stored = database.counted_evaluations()
        info = database.run_info()
    assert len(record.evaluations) == len(stored) > 0
    assert np.array_equal(record.evaluations.voxel_count, stored.voxel_count, equal_nan=True)
    assert record.versions == info.versions and "are-toolkit" in record.versions
    doc = json.loads(path.read_text())
    assert (doc["format"], doc["version"]) == (RECORD_FORMAT, RECORD_VERSION) == \
        (RECORD_FORMAT, 3)
    assert doc["jobs"] == []  # no train.db
    assert path.read_text() == record_text(run_record(run))  # the same text again


def test_a_record_keeps_the_rescores_and_reads_versions_1_and_2(real_run, tmp_path):
    """A run's re-evaluations travel in its record; a version 2 record (before training
    jobs were recorded) reads with no jobs, a version 1 (before re-scoring) with no
    re-scores."""
    import shutil

    from are_evo.evolution import rescore

    copy = tmp_path / "mehk-real"
    shutil.copytree(real_run, copy)
    rescore(copy, top=2, seeds=2, executor="serial")
    run = load_run(copy)
    assert len(run.rescores) == 4
    path = write_run_record(run, tmp_path / "mehk-real.run.json")
    assert load_run_record(path).rescores == run.rescores
    (row,) = rescore_table([run])
    assert (row["controller"], row["designs"], row["episodes"]) == ("hk", 2, 4)
    assert row["rescored"] == pytest.approx(np.mean([r.fitness for r in run.rescores]))
    assert "<h2>Re-scored designs</h2>" in render_index([run], [])
    assert "Re-scored" not in render_index([load_run(real_run)], [])
    doc = json.loads(path.read_text())
    doc["version"] = 2
    del doc["jobs"]  # version 2: before the training jobs were recorded
    old = tmp_path / "old.run.json"
    old.write_text(json.dumps(doc))
    assert load_run_record(old).rescores == run.rescores and load_run_record(old).jobs == ()
    doc["version"] = 1
    del doc["rescores"]
    old.write_text(json.dumps(doc))
    assert load_run_record(old).rescores == ()


def test_a_record_keeps_the_selection_and_the_picks_genomes(campaign, tmp_path):
    run = load_run(campaign / "mehk-01")
    assert run.selection is not None and run.jobs  # a train.db: its jobs travel too
    record = load_run_record(write_run_record(run, tmp_path / "mehk-01.run.json"))
    assert {j.status for j in record.jobs} == {"done"} and all(len(j.curve) for j in record.jobs)
    with RunDatabase.open(campaign / "mehk-01" / "run.db", readonly=True) as database:
        top = {row.id for row in database.best(TOP_GENOMES)}
    assert set(record.genomes) == set(run.selection.picks.values()) | top
    assert run.best_id in top and len(top) == min(TOP_GENOMES, int(run.evaluations.ok.sum()))
    assert_same_run(record, run)
    assert load_run_record(tmp_path / "mehk-01.run.json", name="other").name == "other"


def test_nan_is_written_as_null_and_read_back_as_nan(campaign, tmp_path):
    run = load_run(campaign / "mefc-01", training=False)
    ev = run.evaluations
    holes = dataclasses.replace(ev, voxel_count=np.where(ev.ids % 2 == 0, np.nan, ev.voxel_count),
                                extents=np.where((ev.ids % 3 == 0)[:, None], np.nan, ev.extents),
                                organs={**ev.organs, "wheels": np.full(len(ev), np.nan)})
    run = dataclasses.replace(run, evaluations=holes)
    path = write_run_record(run, tmp_path / "holes.run.json")
    doc = json.loads(path.read_text())
    assert doc["evaluations"]["organs"]["wheels"] == [None] * len(ev)
    assert None in doc["evaluations"]["voxel_count"] and "NaN" not in path.read_text()
    assert_same_run(load_run_record(path), run)


@pytest.fixture(scope="module")
def records(campaign, tmp_path_factory):
    """A directory holding the records of the campaign's two runs (and nothing else)."""
    root = tmp_path_factory.mktemp("records")
    for run_dir in sorted(campaign.iterdir()):
        if run_dir.is_dir():
            write_run_record(load_run(run_dir), root / f"{run_dir.name}.run.json")
    return root


def test_report_from_a_directory_of_records(campaign, records, tmp_path, capsys):
    out = tmp_path / "report"
    assert main(["report", str(records), "-o", str(out), "--gallery", "2"]) == 0
    printed = capsys.readouterr().out
    assert printed.splitlines()[0] == "read 2 run(s): 1 mehk, 1 mefc"
    for name in FIGURES:  # the training figures too: a record holds the training jobs
        assert (out / f"{name}.png").read_bytes()[:4] == b"\x89PNG", name
        assert b"<svg" in (out / f"{name}.svg").read_bytes()[:4096], name
    page = (out / "index.html").read_text()
    assert "Left out" not in page
    assert figure_downstream(load_runs([records])).caption == \
        figure_downstream(load_runs([campaign])).caption
    assert "<td>mehk-01</td>" in page and "<td>selection.json</td>" in page
    assert "MEHK: 1 run (mehk-01), 10 counted evaluations, final best" in page


def test_records_and_run_directories_mix_and_a_run_counts_once(campaign, records, tmp_path):
    from_dirs = {r.name: r for r in load_runs([campaign])}
    mixed = load_runs([records, campaign / "mehk-01"])  # mehk-01: its record and its run
    assert sorted(r.name for r in mixed) == ["mefc-01", "mehk-01"]
    assert {r.name: r.directory.is_dir() for r in mixed} == {"mefc-01": False, "mehk-01": True}
    assert [r.name for r in load_runs([records / "mefc-01.run.json"])] == ["mefc-01"]
    for run in load_runs([records]):
        assert_same_run(run, from_dirs[run.name])
    # another run of the same name, in another folder: told apart by that folder
    doc = run_record(load_run_record(records / "mehk-01.run.json"))
    doc["started"] += 1.0
    (tmp_path / "elsewhere").mkdir()
    (tmp_path / "elsewhere" / "mehk-01.run.json").write_text(record_text(doc))
    names = [r.name for r in load_runs([records, tmp_path / "elsewhere"])]
    assert names == ["mefc-01", f"{records.name}/mehk-01", "elsewhere/mehk-01"]
    # the same record twice, under two names: one run
    (tmp_path / "copy.json").write_bytes((records / "mehk-01.run.json").read_bytes())
    assert len(load_runs([records, tmp_path / "copy.json"])) == 2


def _broken(doc: dict, change) -> str:
    doc = json.loads(json.dumps(doc))
    change(doc)
    return json.dumps(doc)


def test_broken_records_are_one_line_errors(records, tmp_path, capsys):
    good = json.loads((records / "mehk-01.run.json").read_text())
    best = load_run_record(records / "mehk-01.run.json").best_id
    cases = {
        "not JSON {": "not a run record (not JSON",
        "[1, 2]": "not a run record (a JSON list, expected an object)",
        _broken(good, lambda d: d.update(format="are-genome")):
            "format is 'are-genome', expected 'are-run-record'",
        _broken(good, lambda d: d.update(version=4)): "unsupported run record version 4",
        _broken(good, lambda d: d.pop("jobs")): "not a complete run record: missing jobs",
        _broken(good, lambda d: d.update(jobs={})): "jobs: expected an array",
        _broken(good, lambda d: d["jobs"][0].pop("task")): "jobs[0]: expected an object of id,",
        _broken(good, lambda d: d["jobs"][0].update(best_score="high")):
            "jobs[0]: expected whole numbers",
        _broken(good, lambda d: d["jobs"][0]["curve"].append([1])):
            "jobs[0]: expected whole numbers",
        _broken(good, lambda d: d.update(version=True)): "unsupported run record version True",
        _broken(good, lambda d: d.pop("rescores")): "not a complete run record: missing "
                                                     "rescores",
        _broken(good, lambda d: d.update(rescores={})): "rescores: expected an array",
        _broken(good, lambda d: d.update(rescores=[{"evaluation_id": 1}])):
            "rescores[0]: expected an object of evaluation_id, controller, seed_index",
        _broken(good, lambda d: [d.pop(key) for key in ("evaluations", "config")]):
            "not a complete run record: missing config, evaluations",
        _broken(good, lambda d: d["evaluations"].pop("ok")): "evaluations: missing ok",
        _broken(good, lambda d: d["evaluations"]["fitness"].pop()):
            "evaluations: arrays of unequal lengths (ids 10, fitness 9, ok 10",
        _broken(good, lambda d: d["evaluations"]["extents"].append([1, 2, 3])):
            "arrays of unequal lengths (ids 10, fitness 10, ok 10, wall_time_s 10, "
            "voxel_count 10, extents 11",
        _broken(good, lambda d: d["evaluations"]["extents"][0].pop()):
            "evaluations.extents: expected an array of [x, y, z]",
        _broken(good, lambda d: d["evaluations"]["ids"].__setitem__(3, "4")):
            "evaluations.ids[3]: expected a whole number, got '4'",
        _broken(good, lambda d: d["evaluations"]["ids"].reverse()):
            "evaluations.ids: not in increasing order",
        _broken(good, lambda d: d["evaluations"]["ok"].__setitem__(0, 1)):
            "evaluations.ok[0]: expected true or false, got 1",
        _broken(good, lambda d: d["evaluations"]["organs"].pop("limbs")):
            "evaluations.organs: expected an object of wheels, limbs, sensors, castors",
        _broken(good, lambda d: d["config"].update(population="4")):
            "config.population: expected a whole number of at least 1, got '4'",
        _broken(good, lambda d: d.update(started="yesterday")):
            "started: expected a number (Unix time), got 'yesterday'",
        _broken(good, lambda d: d.update(genomes=[g for g in d["genomes"]
                                                  if g["id"] != best])):
            f"genomes: no genome of evaluation {best}, the best design",
        _broken(good, lambda d: d["genomes"][0]["genome"].update(version=99)):
            "genomes: the genome of evaluation",
        _broken(good, lambda d: d["selection"]["picks"].update(middle=9999)):
            "selection: pick middle is evaluation 9999, which is not among the record's "
            "genomes",
        _broken(good, lambda d: d["selection"].pop("designs")):
            "selection: not a selection document",
    }
    for k, (text, message) in enumerate(cases.items()):
        path = tmp_path / f"bad-{k}.json"
        path.write_text(text)
        with pytest.raises(ReportError) as caught:
            load_run_record(path)
        assert str(caught.value).startswith(f"{path}: "), caught.value
        assert message in str(caught.value) and "\n" not in str(caught.value), caught.value
    out = tmp_path / "out"
    for k in (0, 2, 6):
        assert main(["report", str(tmp_path / f"bad-{k}.json"), "-o", str(out)]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"are: {tmp_path / f'bad-{k}.json'}: ") and err.count("\n") == 1
    (tmp_path / "notes.txt").write_text("x")
    assert main(["report", str(tmp_path / "notes.txt"), "-o", str(out)]) == 2
    assert "expected a run or campaign directory or a run record (.json)" in \
        capsys.readouterr().err
    assert not out.exists()


def test_the_exact_permutation_test_and_holm():
    """p of the exact test by hand (3 against 2: 10 splits), against scipy's own exact
    enumeration of |difference of means| on a 6 against 5 design, and Holm's step-down."""
    from scipy import stats

    from are_evo.report import holm, permutation_test

    # splits of {1, 2, 3, 4, 5} into 3 | 2 whose |mean difference| >= that of (3,4,5 | 1,2):
    # only that split and its mirror (1,2,3 | 4,5 is 2.5 away, as far) -> 2 of 10
    assert permutation_test([3, 4, 5], [1, 2]) == pytest.approx(0.2)
    assert permutation_test([1, 1], [1, 1, 1]) == 1.0
    rng = np.random.default_rng(0)
    a, b = rng.normal(0.5, 0.1, 6), rng.normal(0.4, 0.1, 5)
    exact = stats.permutation_test((a, b), lambda x, y: abs(np.mean(x) - np.mean(y)),
                                   permutation_type="independent", n_resamples=np.inf,
                                   alternative="greater").pvalue
    assert permutation_test(a, b) == pytest.approx(exact)
    with pytest.raises(ValueError, match="both samples need a value"):
        permutation_test([], [1.0])
    with pytest.raises(ValueError, match="more than 2000000 to enumerate"):
        permutation_test(range(15), range(15))
    assert holm([0.01, 0.04, 0.03, 0.005]) == pytest.approx([0.03, 0.06, 0.06, 0.02])
    assert holm([0.5, 0.9]) == pytest.approx([1.0, 1.0])
