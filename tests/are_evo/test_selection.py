"""Selection for downstream training: sparsity, Pareto front, picks, ``are select``."""

import json
import re
import sqlite3
import time

import numpy as np
import pytest

import are_evo.downstream._selection as selection_module
from are_design import decode
from are_evo.cli import main
from are_evo.downstream._selection import (
    DESCRIPTOR_SIZE,
    Selection,
    default_threshold,
    pareto_front,
    picks,
    select_run,
    sparsity,
    write_selection,
)
from are_evo.evolution import DatabaseError, RunConfig, RunDatabase


def random_descriptors(rng, n, *, slots=200, most=8):
    """n sparse descriptors: 0..most organs on a few voxels (as organs crowd the chassis
    surface), codes 1..4, with exact duplicates among them."""
    pool = rng.choice(DESCRIPTOR_SIZE, size=slots, replace=False)
    found = []
    for _ in range(n):
        cells = rng.choice(pool, size=rng.integers(0, most + 1), replace=False)
        found.append([[int(c), int(rng.integers(1, 5))] for c in cells])
    for i in rng.choice(n, size=n // 5, replace=False):  # a fifth copy another one
        found[i] = list(found[int(rng.integers(n))])
    return found


def brute_force(descriptors, k):
    """The same score by the definition: dense vectors, every pairwise distance."""
    dense = np.zeros((len(descriptors), DESCRIPTOR_SIZE))
    for row, descriptor in enumerate(descriptors):
        for index, value in descriptor:
            dense[row, index] = value
    distance = np.sqrt(((dense[:, None, :] - dense[None, :, :]) ** 2).sum(axis=2))
    np.fill_diagonal(distance, np.inf)
    nearest = np.sort(distance, axis=1)[:, :min(k, len(descriptors) - 1)]
    return nearest.mean(axis=1)


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("k", [1, 3, 15, 200])
def test_sparsity_equals_brute_force(seed, k):
    rng = np.random.default_rng(seed)
    descriptors = random_descriptors(rng, 120, slots=30)
    expected = brute_force(descriptors, k)
    assert np.allclose(sparsity(descriptors, k=k), expected, rtol=1e-12, atol=1e-12)
    rows = rng.choice(len(descriptors), size=17, replace=False)
    assert np.allclose(sparsity(descriptors, k=k, rows=rows), expected[rows], rtol=1e-12)


def test_sparsity_of_real_values_and_in_blocks(monkeypatch):
    rng = np.random.default_rng(5)
    descriptors = [[[int(i), float(rng.normal())] for i in rng.choice(50, 4, replace=False)]
                   for _ in range(60)]
    assert np.allclose(sparsity(descriptors, k=5), brute_force(descriptors, 5), rtol=1e-9)
    codes = random_descriptors(rng, 300, slots=40)
    whole = sparsity(codes)
    monkeypatch.setattr(selection_module, "_BLOCK_ENTRIES", 7 * 300)  # blocks of 7 rows
    assert sparsity(codes).tobytes() == whole.tobytes()  # exact: integers, sorted sums
    order = rng.permutation(300)
    assert np.array_equal(sparsity([codes[i] for i in order]), whole[order])


def test_sparsity_of_few_designs():
    assert sparsity([]).shape == (0,)
    assert sparsity([[[3, 1]]]).tolist() == [0.0]  # no neighbour
    two = sparsity([[[3, 1]], [[3, 4], [10, 2]]], k=15)  # fewer than k + 1: all others
    assert np.allclose(two, [np.sqrt(9 + 4)] * 2)
    twins = sparsity([[[0, 2]], [[0, 2]], []], k=1)
    assert twins.tolist() == [0.0, 0.0, 2.0]  # a copy is a neighbour at distance 0


@pytest.mark.parametrize(("descriptors", "options", "message"), [
    ([[[1, 1]]], {"k": 0}, "k must be an integer of at least 1"),
    ([[[1, 1]]], {"k": 2.5}, "k must be an integer"),
    ([[[1331, 1]]], {}, "integer voxel index in [0, 1331)"),
    ([[[-1, 1]]], {}, "integer voxel index"),
    ([[[1.5, 1]]], {}, "integer voxel index"),
    ([[[1, float("nan")]]], {}, "finite value"),
    ([[[4, 1], [4, 2]]], {}, "voxel index 4 is listed twice"),
    ([[[1, 2, 3]]], {}, "pairs of numbers"),
    ([[1, 2]], {}, "pairs of numbers"),
    ([[[1, 1]], [[2, 1]]], {"rows": [2]}, "rows must be positions in [0, 2)"),
])
def test_sparsity_refuses(descriptors, options, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        sparsity(descriptors, **options)


def test_sparsity_of_10000_designs_takes_seconds():
    descriptors = random_descriptors(np.random.default_rng(0), 10000)
    started = time.perf_counter()
    scores = sparsity(descriptors)
    elapsed = time.perf_counter() - started
    assert scores.shape == (10000,) and np.all(np.isfinite(scores))
    assert elapsed < 10.0, f"sparsity of 10000 descriptors took {elapsed:.1f} s"


def test_pareto_front_on_hand_made_points():
    fitness = [0.9, 0.8, 0.8, 0.5, 0.5, 0.3, 0.1, 0.7]
    spars = [1.0, 2.0, 1.5, 3.0, 3.0, 2.5, 4.0, 1.9]
    #  0: fittest; 1 beats 2 (same fitness, sparser) and 7; 3 and 4 are identical (both
    #  stay, by position); 5 is dominated by 3; 6 is the sparsest
    assert pareto_front(fitness, spars).tolist() == [0, 1, 3, 4, 6]
    assert pareto_front([0.5, 0.5, 0.5], [1.0, 1.0, 1.0]).tolist() == [0, 1, 2]
    assert pareto_front([0.5, 0.5], [1.0, 2.0]).tolist() == [1]
    assert pareto_front([0.2], [0.0]).tolist() == [0]
    assert pareto_front([], []).tolist() == []
    rng = np.random.default_rng(3)
    f, s = rng.integers(0, 6, 300) / 5, rng.integers(0, 6, 300) / 5  # many ties
    front = pareto_front(f, s)
    for i in range(300):  # by the definition: no point dominates a member, others are
        dominated = np.any((f >= f[i]) & (s >= s[i]) & ((f > f[i]) | (s > s[i])))
        assert (i in front) == (not dominated)
    assert np.all(np.diff(f[front]) <= 0) and np.all(np.diff(s[front]) >= 0)


def test_pareto_front_refuses():
    with pytest.raises(ValueError, match="one value per design"):
        pareto_front([0.1, 0.2], [1.0])
    with pytest.raises(ValueError, match="finite"):
        pareto_front([0.1, float("nan")], [1.0, 2.0])


def test_picks():
    fitness = np.array([1.0, 0.9, 0.5, 0.1, 0.0])
    spars = np.array([0.0, 0.1, 0.5, 0.9, 1.0])
    front = pareto_front(fitness, spars)
    assert picks(front, fitness, spars) == {"fittest": 0, "middle": 2, "sparsest": 4}
    # arc length, not rank: the points crowd the fittest end, the middle is at (0.5, 0.5)
    fitness = np.array([1.0, 0.99, 0.98, 0.97, 0.5, 0.0])
    spars = np.array([0.0, 0.01, 0.02, 0.03, 0.5, 1.0])
    assert picks(pareto_front(fitness, spars), fitness, spars)["middle"] == 4
    assert picks([0], [0.7], [2.0]) == {"fittest": 0, "middle": 0, "sparsest": 0}
    # two designs: both ends, the middle tie goes to the fitter
    assert picks([1, 0], [0.2, 0.9], [5.0, 1.0]) == {"fittest": 1, "middle": 1,
                                                     "sparsest": 0}
    assert picks([2, 0, 1], [0.5] * 3, [1.0] * 3) == {"fittest": 2, "middle": 2,
                                                       "sparsest": 1}
    with pytest.raises(ValueError, match="front is empty"):
        picks([], [0.1], [0.1])
    with pytest.raises(ValueError, match="index into"):
        picks([3], [0.1], [0.1])


# -- runs -------------------------------------------------------------------------------


def make_run(run_dir, fitness, *, method="mehk", statuses=None, descriptors=None,
             duration=1200.0):
    """A finished run database whose evaluations have these fitness values (real random
    genomes and, unless given, their real descriptors); nothing is simulated, so the
    episode length is the paper's unless given."""
    config = RunConfig(method=method, budget=100, population=3, duration=duration, seed=4)
    ame = config.new_loop()
    database = RunDatabase.create(run_dir / "run.db", config.to_dict(), ame.state(),
                                  executor="serial", workers=1)
    ids = []
    with database:
        for n, value in enumerate(fitness):
            candidate = ame.ask()
            status = statuses[n] if statuses else "ok"
            descriptor = (descriptors[n] if descriptors else
                          [list(p) for p in decode(candidate.genome).descriptor])
            result = {"fitness": value, "status": status, "wall_time_s": 0.1,
                      "sim_time_s": 5.0, "descriptor": descriptor, "error": ""}
            database.record(candidate, result, ame.tell(candidate, result), ame.state())
            ids.append(candidate.id)
        database.set_status("finished")
    return ids


DESCRIPTORS = [[[0, 1]], [[0, 1], [5, 3]], [[7, 2]], [[0, 1]], [[100, 4], [101, 1]],
               [[0, 1], [5, 3]], [[9, 2]], [[0, 4]]]
FITNESS = [0.45, 0.9, 0.2, 0.6, 0.5, 0.41, None, 0.95]
STATUSES = ["ok", "ok", "ok", "unstable", "ok", "ok", "non-viable", "failed"]


def test_selection_as_text():
    selection = Selection(0.4, "mehk", 2, (3, 5, 9), (0.9, 0.6, 0.5), (0.1, 0.3, 0.2),
                          (3, 5), {"fittest": 3, "middle": 3, "sparsest": 5})
    assert selection.to_text() == (
        "threshold: fitness above 0.4 (mehk); 3 design(s) passed; sparsity over k = 2 "
        "neighbours among all evaluated designs\n"
        "front (2, fittest end first):\n"
        "      id  fitness sparsity\n"
        "       3   0.9000   0.1000\n"
        "       5   0.6000   0.3000\n"
        "picks:\n"
        "  fittest  evaluation 3: fitness 0.9000, sparsity 0.1000\n"
        "  middle   evaluation 3: fitness 0.9000, sparsity 0.1000\n"
        "  sparsest evaluation 5: fitness 0.6000, sparsity 0.3000\n")


def test_select_run_on_a_small_run(tmp_path):
    ids = make_run(tmp_path, FITNESS, statuses=STATUSES, descriptors=DESCRIPTORS)
    chosen = select_run(tmp_path)
    # the reference set: ok and unstable rows (0..5); candidates: ok ones above 0.4
    reference = sparsity(DESCRIPTORS[:6])
    assert (chosen.threshold, chosen.method, chosen.k) == (0.4, "mehk", 15)
    assert chosen.ids == (ids[0], ids[1], ids[4], ids[5])
    assert chosen.fitness == (0.45, 0.9, 0.5, 0.41)
    assert np.allclose(chosen.sparsity, reference[[0, 1, 4, 5]])
    assert chosen.front == (ids[1], ids[4])  # 1 is the fittest, 4 the sparsest
    assert chosen.picks == {"fittest": ids[1], "middle": ids[1], "sparsest": ids[4]}
    assert select_run(tmp_path, threshold=0.46, k=1).ids == (ids[1], ids[4])
    with pytest.raises(ValueError, match=r"no design has a fitness above 0\.95 \(5 evaluated"
                                         r" with status ok; the best fitness is 0\.9000\)"):
        select_run(tmp_path, threshold=0.95)
    for bad in (-0.1, 1.5, float("nan")):
        with pytest.raises(ValueError, match=r"threshold must be a number in \[0, 1\]"):
            select_run(tmp_path, threshold=bad)
    with pytest.raises(ValueError, match="k must be"):
        select_run(tmp_path, k=0)


def test_select_run_default_threshold_by_method_and_file(tmp_path):
    make_run(tmp_path, [0.25, 0.1, 0.3], method="mefc", descriptors=DESCRIPTORS[:3])
    chosen = select_run(tmp_path)
    assert (chosen.threshold, chosen.method, len(chosen.ids)) == (0.2, "mefc", 2)
    path = write_selection(tmp_path, chosen)
    document = json.loads(path.read_text())
    assert path == tmp_path / "selection.json"
    assert document == {
        "threshold": 0.2, "method": "mefc", "k": 15, "front": list(chosen.front),
        "picks": chosen.picks,
        "designs": [{"id": i, "fitness": f, "sparsity": s}
                    for i, f, s in zip(chosen.ids, chosen.fitness, chosen.sparsity,
                                       strict=True)]}
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".selection")]
    assert isinstance(chosen, Selection)
    with pytest.raises(AttributeError):
        chosen.k = 3


def test_the_default_threshold_is_scaled_by_the_episode_length(tmp_path):
    """Shorter episodes explore less: below 1200 s the paper's threshold shrinks in
    proportion, as the campaign's does (one function for both)."""
    from are_evo.campaign import CampaignConfig

    make_run(tmp_path, [0.05, 0.2, 0.11], descriptors=DESCRIPTORS[:3], duration=300.0)
    chosen = select_run(tmp_path)
    assert chosen.threshold == pytest.approx(0.1) and len(chosen.ids) == 2
    assert default_threshold("mefc-are", 600) == pytest.approx(0.1)
    assert default_threshold("mehk", 3600) == 0.4  # never above the paper's
    campaign = CampaignConfig(run=RunConfig(duration=300.0))
    assert campaign.threshold("mehk") == chosen.threshold


def test_select_run_refuses_what_is_not_a_run(tmp_path):
    with pytest.raises(DatabaseError, match="no run database here"):
        select_run(tmp_path)
    (tmp_path / "run.db").write_bytes(b"not a database at all" * 50)
    with pytest.raises(DatabaseError, match="corrupt or not a run database"):
        select_run(tmp_path)
    other = tmp_path / "other"
    make_run(other, [0.5, 0.6], descriptors=DESCRIPTORS[:2])
    conn = sqlite3.connect(other / "run.db")
    with conn:
        conn.execute("UPDATE evaluation SET descriptor = '[[5000, 1]]' WHERE id = 0")
    conn.close()
    with pytest.raises(DatabaseError, match="malformed descriptor"):
        select_run(other)
    conn = sqlite3.connect(other / "run.db")
    conn.execute("DROP TABLE evaluation")
    conn.close()
    with pytest.raises(DatabaseError, match="corrupt run database"):
        select_run(other)


def test_select_reads_a_running_run(tmp_path):
    config = RunConfig(budget=100, population=3, duration=5.0, seed=1)
    ame = config.new_loop()
    with RunDatabase.create(tmp_path / "run.db", config.to_dict(), ame.state(),
                            executor="serial", workers=1) as driver:  # holds the lock
        candidate = ame.ask()
        result = {"fitness": 0.7, "status": "ok", "wall_time_s": 0.1, "sim_time_s": 5.0,
                  "descriptor": [[3, 1]], "error": ""}
        driver.record(candidate, result, ame.tell(candidate, result), ame.state())
        chosen = select_run(tmp_path)
    assert chosen.ids == chosen.front == (candidate.id,)
    assert chosen.sparsity == (0.0,)


def test_select_and_export_selects_writes_exports_and_prunes(tmp_path):
    """The library call behind ``are select``: the selection, its file, the picks'
    bundles; an earlier selection's pick folders go, other folders stay."""
    from are_evo.bundle_folders import prune_stale
    from are_evo.downstream import select_and_export
    from are_evo.downstream._export import PICK_FOLDER
    from are_evo.evolution._run import BEST_FOLDER

    run_dir, out = tmp_path / "run", tmp_path / "picks"
    make_run(run_dir, [0.5, 0.3, 0.9, 0.45, 0.7, 0.6])
    seen, exported = [], []
    done = select_and_export(run_dir, on_select=lambda s, p: seen.append((s, p)))
    assert done.bundles == {} and not out.exists()
    assert seen == [(done.selection, run_dir / "selection.json")] and done.path.exists()
    done = select_and_export(run_dir, out, on_export=lambda *a: exported.append(a[:2]))
    assert exported == list(done.selection.picks.items()) and done.removed == ()
    assert sorted(p.name for p in out.iterdir()) == sorted(
        f"{name}_id{i}" for name, i in done.selection.picks.items())
    with pytest.raises(ValueError, match="pass overwrite=True"):
        select_and_export(run_dir, out)
    (out / "fittest_id999").mkdir()
    (out / "01_id5").mkdir()  # export_best's: another export's folder, kept
    again = select_and_export(run_dir, out, overwrite=True)
    assert again.removed == (out / "fittest_id999",) and (out / "01_id5").is_dir()
    assert prune_stale(out, BEST_FOLDER, set()) == [out / "01_id5"]
    assert PICK_FOLDER.fullmatch("middle_id3") and not PICK_FOLDER.fullmatch("01_id3")


def test_pruning_removes_only_bundles_the_toolkit_wrote(tmp_path):
    """A folder named as an earlier export's that holds anything else, or is a link, is
    left as it is; the bundle a link points to is untouched too."""
    from are_design import random_genome
    from are_evo.bundle_folders import prune_stale
    from are_evo.evolution._run import BEST_FOLDER
    from exports.bundle import export_bundle

    design = decode(random_genome(np.random.default_rng(3)))
    out = tmp_path / "best"
    for name in ("01_id4", "03_id6"):
        export_bundle(design, out / name, formats=["bom"])
    (out / "02_id5").mkdir()
    (out / "02_id5" / "notes.txt").write_text("mine")
    (out / "03_id6" / "notes.txt").write_text("mine")
    elsewhere = export_bundle(design, tmp_path / "elsewhere", formats=["bom"]).directory
    (out / "04_id7").symlink_to(elsewhere)
    assert prune_stale(out, BEST_FOLDER, set()) == [out / "01_id4"]
    assert sorted(p.name for p in out.iterdir()) == ["02_id5", "03_id6", "04_id7"]
    assert (out / "03_id6" / "notes.txt").read_text() == "mine"
    assert (elsewhere / "design.json").is_file()


# -- the command line -------------------------------------------------------------------


def test_are_select_prints_writes_and_exports(tmp_path, capsys):
    run_dir, out = tmp_path / "run", tmp_path / "picks"
    ids = make_run(run_dir, [0.5, 0.3, 0.9, 0.45, 0.7, 0.6])
    assert main(["select", str(run_dir), "-o", str(out)]) == 0
    text = capsys.readouterr().out
    document = json.loads((run_dir / "selection.json").read_text())
    assert "threshold: fitness above 0.4 (mehk); 5 design(s) passed" in text
    assert f"fittest  evaluation {ids[2]}: fitness 0.9000" in text
    assert document["picks"]["fittest"] == ids[2] and document["front"][0] == ids[2]
    assert len(document["designs"]) == 5
    folders = sorted(p.name for p in out.iterdir())
    assert folders == sorted(f"{name}_id{i}" for name, i in document["picks"].items())
    for folder in out.iterdir():
        assert (folder / "robot.urdf").exists() and (folder / "genome.json").exists()
    assert main(["select", str(run_dir), "-o", str(out)]) == 2
    assert "--overwrite" in capsys.readouterr().err
    (out / "fittest_id999").mkdir()  # a pick of an earlier selection: removed
    (out / "notes").mkdir()  # the user's: kept
    assert main(["select", str(run_dir), "-o", str(out), "--overwrite", "-k", "2"]) == 0
    document = json.loads((run_dir / "selection.json").read_text())
    assert document["k"] == 2
    assert sorted(p.name for p in out.iterdir()) == sorted(
        ["notes", *(f"{name}_id{i}" for name, i in document["picks"].items())])
    assert "removed" in capsys.readouterr().out


@pytest.mark.parametrize(("argv", "message"), [
    (["--threshold", "1.5"], "--threshold: expected a number from 0 to 1, got '1.5'"),
    (["--threshold", "-0.1"], "--threshold: expected a number from 0 to 1, got '-0.1'"),
    (["-k", "0"], "-k: expected a whole number from 1 to 1000000000, got '0'"),
    (["--threshold", "0.99"], "no design has a fitness above 0.99"),
    (["--printer", "nope"], "--printer:"),
    (["-o", "FILE"], "is a file, expected a directory"),
    (["-o", "PICKS", "--voxel-size", "-1"], "--voxel-size:"),
])
def test_are_select_refuses_bad_input(tmp_path, capsys, argv, message):
    run_dir = tmp_path / "run"
    make_run(run_dir, [0.5, 0.6], descriptors=DESCRIPTORS[:2])
    (tmp_path / "FILE").write_text("x")
    argv = [str(tmp_path / a) if a in ("FILE", "PICKS") else a for a in argv]
    assert main(["select", str(run_dir), *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("are: ") and message in err and err.count("\n") == 1
    assert not (run_dir / "selection.json").exists()  # nothing written
    assert not (tmp_path / "PICKS").exists()


def test_are_select_refuses_a_missing_or_corrupt_run(tmp_path, capsys):
    assert main(["select", str(tmp_path)]) == 2
    assert f"are: {tmp_path / 'run.db'}: no run database here" in capsys.readouterr().err
    (tmp_path / "run.db").write_text("garbage " * 100)
    assert main(["select", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "corrupt or not a run database" in err and err.count("\n") == 1
    assert not (tmp_path / "selection.json").exists()
