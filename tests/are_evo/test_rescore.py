"""are_evo.evolution.rescore: a run's best designs on fresh seeds, stored, resumable."""

import sqlite3

import pytest

from are_evo.evolution import DatabaseError, RunConfig, RunDatabase, episode_seed, evolve, rescore
from are_evo.evolution._rescore import rescore_seeds
from are_evo.executors import SerialExecutor

CONFIG = RunConfig(budget=4, population=2, duration=2.0, seed=3)


class Counting(SerialExecutor):
    """A serial executor that counts its calls (and can refuse every one)."""

    def __init__(self, *, refuse: bool = False) -> None:
        super().__init__()
        self.calls, self.refuse = 0, refuse

    def submit(self, fn, /, *args, **kwargs):
        assert not self.refuse, "nothing should be evaluated"
        self.calls += 1
        return super().submit(fn, *args, **kwargs)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A finished tiny run (its database is copied by each test that writes)."""
    path = tmp_path_factory.mktemp("rescore") / "run"
    evolve(path, CONFIG, executor=SerialExecutor())
    return path


@pytest.fixture
def fresh(run_dir, tmp_path):
    """A copy of the tiny run, to re-score."""
    copy = tmp_path / "run"
    copy.mkdir()
    with RunDatabase.open(run_dir / "run.db", readonly=True) as source, \
            sqlite3.connect(copy / "run.db") as target:
        source._conn.backup(target)
    return copy


def test_seeds_are_fresh_recorded_and_the_same_for_every_controller():
    taken = {episode_seed(3, i) for i in range(50)}
    seeds = rescore_seeds(3, 7, 5, taken=taken)
    assert seeds == rescore_seeds(3, 7, 5, taken=taken) and len(set(seeds)) == 5
    assert not taken & set(seeds) and all(0 <= s < 2**32 for s in seeds)
    assert rescore_seeds(3, 8, 5) != seeds and rescore_seeds(4, 7, 5) != seeds
    skipped = rescore_seeds(3, 7, 5, taken={seeds[0]})
    assert seeds[0] not in skipped and skipped[:4] == seeds[1:]


def test_rescore_stores_each_result_and_continues(fresh):
    executor = Counting()
    seen = []
    done = rescore(fresh, top=2, seeds=2, executor=executor,
                   on_record=lambda row, n, total: seen.append((row.seed_index, n, total)))
    assert executor.calls == 4 and [(n, t) for _, n, t in seen] == [(1, 4), (2, 4), (3, 4),
                                                                     (4, 4)]
    assert done.controller == "hk" and len(done.designs) == 2
    with RunDatabase.open(fresh / "run.db", readonly=True) as database:
        best = database.best(2)
        rows = database.rescores()
        used = {episode_seed(3, i) for i in database.evaluation_ids()}
    assert [d.evaluation_id for d in done.designs] == [row.id for row in best]
    assert [d.recorded for d in done.designs] == [row.fitness for row in best]
    assert {(r.evaluation_id, r.seed_index) for r in rows} == {
        (row.id, k) for row in best for k in range(2)}
    assert all(r.controller == "hk" and r.status == "ok" for r in rows)
    assert not used & {r.seed for r in rows}
    assert sorted(s for d in done.designs for s in d.scores) == sorted(r.fitness for r in rows)
    again = rescore(fresh, top=2, seeds=2, executor=Counting(refuse=True))
    assert again == done
    more = Counting()
    wider = rescore(fresh, top=2, seeds=3, executor=more)
    assert more.calls == 2 and [d.scores[:2] for d in wider.designs] == \
        [d.scores for d in done.designs]


def test_an_interrupted_rescore_ends_as_the_whole_one(fresh, run_dir, tmp_path):
    def stop_after_one(row, n, total):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        rescore(fresh, top=2, seeds=2, executor=SerialExecutor(), on_record=stop_after_one)
    with RunDatabase.open(fresh / "run.db", readonly=True) as database:
        assert len(database.rescores()) == 1
    cut = rescore(fresh, top=2, seeds=2, executor=SerialExecutor())
    whole_dir = tmp_path / "whole"
    whole_dir.mkdir()
    with RunDatabase.open(run_dir / "run.db", readonly=True) as source, \
            sqlite3.connect(whole_dir / "run.db") as target:
        source._conn.backup(target)
    assert rescore(whole_dir, top=2, seeds=2, executor=SerialExecutor()) == cut


def test_other_controllers_and_ares_fixed_network(fresh, tmp_path):
    scripted = rescore(fresh, top=1, seeds=1, controller="scripted", executor=SerialExecutor())
    fixed = rescore(fresh, top=1, seeds=1, controller="fixed", executor=SerialExecutor())
    assert (scripted.controller, fixed.controller) == ("scripted", "fixed")
    with RunDatabase.open(fresh / "run.db", readonly=True) as database:
        assert {r.controller for r in database.rescores()} == {"scripted", "fixed"}
        assert all(r.status == "ok" for r in database.rescores())
    are_run = tmp_path / "are"
    evolve(are_run, RunConfig(method="mefc-are", budget=3, population=2, duration=2.0, seed=3),
           executor=SerialExecutor())
    own = rescore(are_run, top=1, seeds=2, executor=SerialExecutor())
    with RunDatabase.open(are_run / "run.db", readonly=True) as database:
        assert own.controller == "fixed-are"
        assert [r.status for r in database.rescores("fixed-are")] == ["ok", "ok"]


@pytest.mark.parametrize(("options", "message"), [
    ({"top": 0}, "top must be a whole number of at least 1, got 0"),
    ({"seeds": 1.5}, "seeds must be a whole number of at least 1, got 1.5"),
    ({"controller": "sideways"}, "controller 'sideways': expected one of own, hk, fixed, "
                                 "scripted"),
])
def test_bad_arguments_are_refused(fresh, options, message):
    with pytest.raises(ValueError) as refused:
        rescore(fresh, executor=Counting(refuse=True), **options)
    assert str(refused.value) == message


def test_a_run_going_on_or_missing_is_refused(fresh, tmp_path):
    with RunDatabase.open(fresh / "run.db"):  # a driver holds it
        with pytest.raises(DatabaseError, match="'are evolve' is driving this run"):
            rescore(fresh, executor=Counting(refuse=True))
    with pytest.raises(DatabaseError, match="no run database here"):
        rescore(tmp_path / "nothing", executor=Counting(refuse=True))


def test_a_version_1_run_database_opens_with_an_empty_rescore_table(fresh):
    with sqlite3.connect(fresh / "run.db") as conn:
        conn.execute("DROP TABLE rescore")
        conn.execute("PRAGMA user_version = 1")
    with RunDatabase.open(fresh / "run.db", readonly=True) as database:  # migrated in memory
        assert database.rescores() == []
    with sqlite3.connect(fresh / "run.db") as conn:
        assert conn.execute("PRAGMA user_version").fetchone() == (1,)
    rescore(fresh, top=1, seeds=1, executor=SerialExecutor())  # the driver migrates in place
    with sqlite3.connect(fresh / "run.db") as conn:
        assert conn.execute("PRAGMA user_version").fetchone() == (2,)


@pytest.mark.parametrize("method", ["mehk", "mefc", "mefc-are"])
def test_replay_gives_the_recorded_score_bit_for_bit(tmp_path, method):
    from are_evo.evolution import replay

    run_dir = tmp_path / method
    evolve(run_dir, RunConfig(method=method, budget=3, population=2, duration=2.0, seed=4),
           executor=SerialExecutor())
    with RunDatabase.open(run_dir / "run.db", readonly=True) as database:
        ids = [row.id for row in database.best(3, ok_only=False)]
    for i in ids:
        recorded, again = replay(run_dir, i)
        assert again["fitness"] == recorded  # exactly, not approximately
    with pytest.raises(ValueError, match="no evaluation 999"):
        replay(run_dir, 999)


def test_a_run_of_the_former_physics_is_not_re_scored(fresh):
    import json

    with sqlite3.connect(fresh / "run.db") as conn:
        (config,) = conn.execute("SELECT config FROM run").fetchone()
        conn.execute("UPDATE run SET config = ?",
                     (json.dumps({**json.loads(config), "timestep": None}),))
    conn.close()
    from are_evo.evolution import replay

    for call in (lambda: rescore(fresh, executor=Counting(refuse=True)),
                 lambda: replay(fresh, 1)):
        with pytest.raises(ValueError, match="made on the former physics"):
            call()


def test_rescore_summary_per_controller():
    from are_evo.evolution import RescoreRow
    from are_evo.evolution._rescore_summary import rescore_summary

    rows = [RescoreRow(i, controller, k, 10 + k, fitness, "ok", 1.0)
            for i, controller, k, fitness in ((1, "hk", 0, 0.2), (1, "hk", 1, 0.4),
                                              (2, "hk", 0, 0.6), (2, "fixed", 0, 0.1))]
    fixed, hk = rescore_summary(rows, {1: 0.5, 2: None})
    assert (hk.controller, hk.designs, hk.episodes) == ("hk", 2, 3)
    assert hk.recorded == pytest.approx(0.5) and hk.rescored == pytest.approx(0.4)
    assert (fixed.designs, fixed.recorded, fixed.rescored) == (1, None, pytest.approx(0.1))


def _bundle_of(run_dir, evaluation_id, folder):
    """A bundle's two replay files for a run's evaluation, as export_best writes them
    (evaluation.json: _run.provenance; genome.json)."""
    import json

    from are_evo.evolution._run import provenance

    folder.mkdir()
    with RunDatabase.open(run_dir / "run.db", readonly=True) as database:
        info, row = database.run_info(), database.rows([evaluation_id])[evaluation_id]
        genome = database.genomes([evaluation_id])[evaluation_id]
    (folder / "evaluation.json").write_text(json.dumps(provenance(run_dir, info, row)))
    (folder / "genome.json").write_text(genome.to_json())
    return folder


@pytest.mark.parametrize("method", ["mehk", "mefc-are"])
def test_a_bundle_replays_its_recorded_score_bit_for_bit_without_its_run(tmp_path, method):
    import shutil

    from are_evo.evolution import recorded_episode, replay

    run_dir = tmp_path / method
    evolve(run_dir, RunConfig(method=method, budget=3, population=2, duration=2.0, seed=4),
           executor=SerialExecutor())
    with RunDatabase.open(run_dir / "run.db", readonly=True) as database:
        (best,) = database.best(1, ok_only=False)
    bundle = _bundle_of(run_dir, best.id, tmp_path / "bundle")
    from_run = recorded_episode(run_dir, best.id)
    shutil.rmtree(run_dir)  # the bundle alone replays
    episode = recorded_episode(bundle)
    assert (episode.evaluation_id, episode.seed, episode.params, episode.config.task) == (
        best.id, from_run.seed, from_run.params, from_run.config.task)
    recorded, again = replay(bundle)
    assert recorded == best.fitness and again["fitness"] == recorded  # exactly
    with pytest.raises(ValueError, match=f"holds evaluation {best.id}, not 999"):
        recorded_episode(bundle, 999)


def test_a_replay_is_refused_in_one_line_naming_the_file(run_dir, tmp_path):
    import json

    from are_evo.evolution import recorded_episode

    with pytest.raises(ValueError, match="a run directory: pass evaluation_id=N"):
        recorded_episode(run_dir)
    with pytest.raises(ValueError, match="neither a run directory"):
        recorded_episode(tmp_path)
    bundle = _bundle_of(run_dir, 1, tmp_path / "bundle")
    good = json.loads((bundle / "evaluation.json").read_text())
    for change, words in (({"format": "x"}, "not an evaluation record"),
                          ({"episode_seed": -1}, "episode_seed must be a whole number"),
                          ({"method": "nope"}, "unknown method"),
                          ({"controller_params": [1.0]}, "controller_params must be null"),
                          ({"timestep": None}, "former physics"),
                          ({"fitness": "high"}, "fitness must be a finite number")):
        (bundle / "evaluation.json").write_text(json.dumps({**good, **change}))
        with pytest.raises(ValueError, match=words) as caught:
            recorded_episode(bundle)
        assert "evaluation.json" in str(caught.value) and "\n" not in str(caught.value)
    (bundle / "evaluation.json").write_text(json.dumps({**good, "task": "mod:factory"}))
    with pytest.raises(ValueError, match="pass trust_task=True"):
        recorded_episode(bundle)
