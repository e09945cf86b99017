"""NCMA-ES: the novelty, its schedule, the archive rule, bounds, budget, restarts, replay."""

import numpy as np
import pytest

from are_evo.ncmaes import NCMAES, novelty, novelty_weight


def brute_novelty(behaviours, archive, k):
    """Plain loops: each behaviour's k nearest among the others and the archive."""
    out = []
    for i, b in enumerate(behaviours):
        others = [o for j, o in enumerate(behaviours) if j != i] + list(archive)
        distances = sorted(float(np.linalg.norm(b - o)) for o in others)[:k]
        out.append(sum(distances) / len(distances) if distances else 0.0)
    return np.array(out)


@pytest.mark.parametrize(("n", "m", "k"), [(50, 0, 15), (50, 200, 15), (8, 3, 15), (5, 0, 2),
                                           (1, 0, 15), (1, 4, 15), (20, 30, 1)])
def test_novelty_equals_brute_force(n, m, k):
    rng = np.random.default_rng(n * 100 + m)
    behaviours, archive = rng.random((n, 2)), rng.random((m, 2))
    np.testing.assert_allclose(novelty(behaviours, archive, k=k),
                               brute_novelty(behaviours, archive, k), rtol=1e-12, atol=1e-15)


def test_equal_behaviours_are_neighbours_at_distance_zero():
    behaviours = np.array([[0.5, 0.5], [0.5, 0.5], [1.0, 0.5]])
    np.testing.assert_allclose(novelty(behaviours, np.zeros((0, 2)), k=1), [0.0, 0.0, 0.5])
    assert novelty(np.array([[0.2, 0.2]]), [], k=15).tolist() == [0.0]  # alone: 0


@pytest.mark.parametrize(("behaviours", "archive", "k"), [
    (np.zeros(3), [], 15), (np.zeros((3, 2)), np.zeros((2, 3)), 15),
    (np.array([[np.nan, 0.0]]), [], 15), (np.zeros((3, 2)), [], 0)])
def test_novelty_refuses_bad_input(behaviours, archive, k):
    with pytest.raises(ValueError):
        novelty(behaviours, archive, k=k)


def test_the_schedule_moves_from_novelty_to_score():
    assert novelty_weight(0) == 1.0
    assert novelty_weight(10) == pytest.approx(0.5)
    assert novelty_weight(19) == pytest.approx(0.05)
    assert [novelty_weight(g) for g in (20, 21, 200)] == [0.0, 0.0, 0.0]
    assert novelty_weight(3, step=0.25) == 0.25 and novelty_weight(9, step=0.0) == 1.0
    with pytest.raises(ValueError):
        novelty_weight(-1)
    with pytest.raises(ValueError):
        novelty_weight(1, step=-0.1)


def _search(**options):
    return NCMAES(20, np.random.default_rng(options.pop("seed", 0)), **options)


def test_every_candidate_is_in_bounds_and_the_budget_is_exact():
    search = _search(population=6, budget=40)
    sizes = []
    while not search.done:
        asked = search.ask()
        assert asked.shape[1] == 20 and np.all(asked >= -1.0) and np.all(asked <= 1.0)
        sizes.append(len(asked))
        # a score that wants the corner (1, ..., 1): pushes the mean to the bounds
        search.tell(asked.mean(axis=1) + 1.0, np.clip(asked[:, :2], 0, 1))
    assert sizes == [6] * 6 + [4] and search.evaluations == 40
    with pytest.raises(RuntimeError):
        search.ask()


def test_values_mix_novelty_and_score_by_the_schedule():
    search = _search(population=4, budget=100, novelty_step=0.5)
    behaviours = np.array([[0.0, 0.0], [0.1, 0.0], [0.5, 0.5], [np.nan, np.nan]])
    scores = np.array([0.2, 0.4, 0.0, 0.0])
    records = []
    for _ in range(3):
        search.ask()
        records.append(search.tell(scores, behaviours))
    first, second, third = records
    assert first.novelty_weight == 1.0 and second.novelty_weight == 0.5
    assert third.novelty_weight == 0.0
    np.testing.assert_allclose(first.values[:3], first.novelty[:3])
    np.testing.assert_allclose(third.values, scores)
    np.testing.assert_allclose(second.values[:3], 0.5 * second.novelty[:3] + 0.5 * scores[:3])
    # a candidate without a behaviour: no novelty, value 0, never archived, no neighbour
    assert [r.values[3] for r in records] == [0.0, 0.0, 0.0]
    assert not any(r.archived[3] for r in records)
    np.testing.assert_allclose(first.novelty[:3], novelty(behaviours[:3], [], k=15))
    assert first.best_score == 0.4 and first.mean_score == pytest.approx(0.15)


def test_the_archive_rule():
    """Novelty above 0.9 always enters; the others with probability 0.4 (the coin of
    each, drawn from the generator in the candidates' order)."""
    search = _search(population=40, budget=10**6)
    rng = np.random.default_rng(7)
    entered, chances = 0, 0
    for g in range(30):
        search.ask()
        behaviours = rng.random((40, 2)) * 0.2  # close together: novelty well below 0.9
        behaviours[0] = [5.0 * (g + 1), 0.0]  # far from everyone: novelty above 0.9
        before = len(search.archive)
        record = search.tell(np.zeros(40), behaviours)
        assert record.novelty[0] > 0.9 and record.archived[0]
        assert np.all(record.novelty[1:] <= 0.9)
        entered += int(record.archived[1:].sum())
        chances += 39
        np.testing.assert_array_equal(search.archive[before:], behaviours[record.archived])
        assert record.archive_size == len(search.archive)
    assert abs(entered / chances - 0.4) < 0.05  # 1170 coins: sd 0.014


def test_the_coins_come_from_the_generator():
    """Same seed and same results: same archive; another seed: another one."""
    def archive(seed):
        search = _search(population=10, budget=30, seed=seed)
        rng = np.random.default_rng(1)
        while not search.done:
            asked = search.ask()
            search.tell(np.zeros(len(asked)), rng.random((len(asked), 2)) * 0.1)
        return search.archive

    np.testing.assert_array_equal(archive(3), archive(3))
    assert archive(3).tolist() != archive(4).tolist()


def test_replaying_the_told_values_asks_the_same_candidates():
    def run(told=None):
        search = _search(population=5, budget=35, seed=11)
        asked_all, results = [], []
        rng = np.random.default_rng(2)
        g = 0
        while not search.done:
            asked = search.ask()
            asked_all.append(asked)
            if told is None:
                result = (rng.random(len(asked)), rng.random((len(asked), 2)))
            else:
                result = told[g]
            results.append(result)
            search.tell(*result)
            g += 1
        return asked_all, results, search

    asked, told, first = run()
    again, _, second = run(told)
    for a, b in zip(asked, again, strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(first.best_params, second.best_params)
    assert first.best_score == second.best_score


def test_best_is_the_highest_score_and_its_parameters():
    search = _search(population=4, budget=8)
    asked = search.ask()
    search.tell([0.1, 0.7, 0.7, 0.2], np.zeros((4, 2)))
    np.testing.assert_array_equal(search.best_params, asked[1])  # ties: the first
    later = search.ask()
    record = search.tell([0.3, 0.0, 0.0, 0.0], np.zeros((4, 2)))
    assert search.best_score == 0.7 and record.best_so_far == 0.7 and record.best_score == 0.3
    assert not np.array_equal(search.best_params, later[0])


def test_ipop_doubles_the_population_at_each_restart_then_keeps_it():
    """Flat values stop CMA-ES at once (its tolflatfitness), so each generation restarts."""
    search = _search(population=4, budget=4 + 8 + 16 + 16 + 16, restarts=2)
    sizes = []
    while not search.done:
        asked = search.ask()
        sizes.append(len(asked))
        record = search.tell(np.zeros(len(asked)), np.full((len(asked), 2), 0.5))
        assert record.population == len(asked)
        assert record.restarted == (not search.done)
    assert sizes == [4, 8, 16, 16, 16] and search.restarts_done == 2


def test_ask_and_tell_must_alternate_and_match():
    search = _search(population=4, budget=20)
    with pytest.raises(RuntimeError):
        search.tell(np.zeros(4), np.zeros((4, 2)))
    search.ask()
    with pytest.raises(RuntimeError):
        search.ask()
    with pytest.raises(ValueError):
        search.tell(np.zeros(3), np.zeros((3, 2)))
    with pytest.raises(ValueError):
        search.tell([0.0, 0.0, np.nan, 0.0], np.zeros((4, 2)))
    with pytest.raises(ValueError):
        search.tell(np.zeros(4), [[0, 0], [0, np.nan], [0, 0], [0, 0]])


@pytest.mark.parametrize("options", [{"population": 1}, {"budget": 0}, {"k": 0},
                                     {"restarts": -1}, {"novelty_step": -1.0},
                                     {"sigma0": 0.0}, {"bounds": (1.0, -1.0)}])
def test_bad_options_are_refused(options):
    with pytest.raises(ValueError):
        _search(**options)


def test_rng_must_be_a_generator():
    with pytest.raises(TypeError):
        NCMAES(4, 0)
