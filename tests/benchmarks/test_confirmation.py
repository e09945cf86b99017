"""The confirmation driver (``benchmarks/confirmation.py``): its stages and their order,
and the endpoints it reads, without running any simulation."""

import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from are_evo.evolution import Evaluations

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
confirmation = pytest.importorskip("confirmation")


def test_stages_go_exploration_first_one_per_run(tmp_path):
    plan = confirmation.planned(("mehk", "mefc"), (6, 7))
    assert [name for *_, name in plan] == ["mehk-06", "mefc-06", "mehk-07", "mefc-07"]
    progress = confirmation.Progress(tmp_path, tmp_path)
    for stage in confirmation.EXPLORATION_STAGES:
        progress.add("mehk-06", stage)
    progress.add("mefc-06", "evolve")
    ready = [(name, stage) for _, _, name, stage in confirmation._ready(plan, progress, {})]
    # every run's exploration stages come before any run's selection and training
    assert ready == [("mefc-06", "rescore:own"), ("mehk-07", "evolve"),
                     ("mefc-07", "evolve"), ("mehk-06", "select")]
    assert [n for _, _, n, _ in confirmation._ready(plan, progress, {"mefc-06": None})] == \
        ["mehk-07", "mefc-07", "mehk-06"]  # never two commands of one run
    # the state survives a restart, and a run with no selection has nothing left
    progress.add("mehk-06", "select:none")
    again = confirmation.Progress(tmp_path, tmp_path)
    assert again.done == progress.done and again.next_stage("mehk-06") is None
    assert again.next_stage("mefc-06") == "rescore:own"


def test_a_record_of_the_first_driver_counts_as_an_evolution_done(tmp_path):
    (tmp_path / "records").mkdir()
    (tmp_path / "records" / "mehk-06.run.json").write_text("{}")
    progress = confirmation.Progress(tmp_path, tmp_path / "records")
    assert progress.next_stage("mehk-06") == "rescore:own"
    assert progress.next_stage("mefc-06") == "evolve"


def test_stage_commands_follow_the_protocol(tmp_path):
    command = confirmation.stage_command(tmp_path, "mefc-are", 9, "mefc-are-09", "rescore:hk")
    assert command[3:] == ["rescore", str(tmp_path / "mefc-are-09"), "--top", "5", "--seeds",
                           "5", "--controller", "hk", "--workers", "1", "-q"]
    train = confirmation.stage_command(tmp_path, "mehk", 9, "mehk-09", "train")
    assert train[3:] == ["train", str(tmp_path / "mehk-09"), "--task", "all", "--budget",
                         "500", "--population", "20", "--seed", "9", "--workers", "1"]
    (tmp_path / "mehk-09").mkdir()
    (tmp_path / "mehk-09" / "train.db").write_bytes(b"")
    assert confirmation.stage_command(tmp_path, "mehk", 9, "mehk-09", "train")[3:] == \
        ["train", str(tmp_path / "mehk-09"), "--resume", "--workers", "1"]
    evolve = confirmation.stage_command(tmp_path, "mehk", 9, "mehk-10", "evolve")
    assert evolve[3:] == ["evolve", str(tmp_path / "mehk-10"), "--workers", "1", "--method",
                          "mehk", "--seed", "9", "--budget", "500", "--population", "100",
                          "--duration", "1200"]


def _evaluations(fitness: np.ndarray) -> Evaluations:
    n = len(fitness)
    return Evaluations(ids=np.arange(n), fitness=fitness, ok=np.ones(n, bool),
                       wall_time_s=np.ones(n), voxel_count=np.arange(n, dtype=float),
                       extents=np.ones((n, 3)),
                       organs={k: np.zeros(n) for k in ("wheels", "limbs", "sensors",
                                                        "castors")})


def test_downstream_endpoint_is_the_mean_over_the_picks_of_finished_tasks():
    def job(task, score, status="done"):
        return SimpleNamespace(task=task, best_score=score, status=status)

    run = SimpleNamespace(jobs=[job("hill", 0.2), job("hill", 0.4), job("hill", 0.9),
                                job("push", 0.5), job("push", None, "running")])
    assert confirmation.downstream_means(run) == {"hill": pytest.approx(0.5)}


def test_the_organ_entropy_counts_combinations_in_bits():
    ev = _evaluations(np.linspace(0, 1, 8))
    ev.organs["wheels"][:] = [0, 0, 1, 1, 2, 2, 3, 3]
    run = SimpleNamespace(evaluations=ev, config={"population": 8}, selection=None)
    measures = confirmation.diversity(run)
    assert measures["entropy"] == pytest.approx(2.0)  # 4 combinations, equally often
    assert np.isnan(measures["front sparsity"]) and measures["voxels"] == 3.5


def test_a_family_tests_only_arms_with_two_runs_each():
    one = {"mehk": {"P": [0.5]}, "mefc": {"P": [0.3]}, "mefc-are": {"P": []}}
    assert confirmation._family("H1", one, ("P",)) == ([
        "H1: 0 of 2 hypotheses testable so far (a test needs two runs of each arm)"], {})
    two = {"mehk": {"P": [0.5, 0.6]}, "mefc": {"P": [0.3, 0.2]}, "mefc-are": {"P": [0.4]}}
    (head, line), verdicts = confirmation._family("H1", two, ("P",))
    assert head.startswith("H1: 1 of 2") and line.startswith("  P, mehk against mefc (2 "
                                                             "against 2 runs)")
    assert line.endswith("exact permutation p = 0.3333, Holm 0.3333 over 1: not confirmed")
    assert verdicts == {("P", "mefc"): "not confirmed"}


def test_a_median_of_zero_has_no_ratio():
    zero = {"mehk": {"push": [0.1, 0.2, 0.3]}, "mefc": {"push": [0.0, 0.0, 0.1]},
            "mefc-are": {}}
    (_, line), _ = confirmation._family("H2", zero, ("push",))
    assert "medians 0.200 against 0.000 (ratio -)" in line


def test_h1_is_p_s_verdict_and_h2_needs_every_task_confirmed():
    tasks = ("locomotion", "hill")
    explored = {("P", "mefc"): "confirmed", ("S", "mefc"): "not confirmed",
                ("S", "mefc-are"): "confirmed"}
    trained = {("locomotion", "mefc"): "confirmed", ("hill", "mefc"): "confirmed",
               ("locomotion", "mefc-are"): "confirmed", ("hill", "mefc-are"): "reversed"}
    assert confirmation._hypotheses(explored, trained, tasks) == [
        "H1, mehk against mefc: confirmed (P's verdict)",
        "H1, mehk against mefc-are: not testable yet (P is not)",
        "H2, mehk against mefc: confirmed (D confirmed on locomotion, hill)",
        "H2, mehk against mefc-are: not confirmed (D confirmed on locomotion; reversed on "
        "hill)"]
    del trained["hill", "mefc"]
    assert confirmation._hypotheses(explored, trained, tasks)[2] == \
        "H2, mehk against mefc: not testable yet (D testable on 1 of 2 tasks)"


def test_the_reading_of_records_that_are_not_there_is_one_line(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr("sys.argv", ["confirmation.py", "--reading", "--records",
                                     str(tmp_path / "none")])
    with pytest.raises(SystemExit) as stopped:
        confirmation.main()
    assert stopped.value.code == 2
    err = capsys.readouterr().err
    assert err == f"confirmation.py: {tmp_path / 'none'}: no such directory or run record\n"


def test_a_reading_before_every_run_is_in_says_it_is_interim():
    assert confirmation._interim({"mehk": 2, "mefc": 10, "mefc-are": 1}) == [
        "interim: runs so far mehk 2, mefc 10, mefc-are 1, of the protocol's 10 per arm; the "
        "verdicts are the protocol's once every arm has them all"]
    assert confirmation._interim(dict.fromkeys(confirmation.ARMS, 10)) == []


def test_the_paper_s_diversity_statements_are_read_against_each_mefc_arm():
    measures = {"mehk": [{"entropy": 2.0, "voxel IQR": 50.0}, {"entropy": 3.0,
                                                               "voxel IQR": 70.0}],
                "mefc": [{"entropy": 2.5, "voxel IQR": 90.0}],
                "mefc-are": [{"entropy": 1.0, "voxel IQR": 60.0}]}
    components, chassis = confirmation.statements(measures)
    assert components.endswith("(entropy, medians over runs: mehk 2.5, mefc 2.5, mefc-are 1): "
                               "even against mefc, holds against mefc-are")
    assert chassis.endswith("(voxel IQR, medians over runs: mehk 60, mefc 90, mefc-are 60): "
                            "holds against mefc, even against mefc-are")
    assert confirmation.statements({"mefc": measures["mefc"]}) == []
    (only,) = confirmation.statements({"mehk": measures["mehk"]})[:1]
    assert only.endswith("no MEFC run yet")
