"""NCMA-ES: the novelty, its schedule, the archive rule, bounds, budget, the stop rules
and IPOP, replay."""

from dataclasses import replace

import numpy as np
import pytest

from are_evo.downstream._ncmaes import NCMAES, StopRules, novelty, novelty_weight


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


OFF = StopRules.off()


def _search(seed=0, rules=OFF, **options):
    """A search of 20 parameters; the stop rules off unless given."""
    return NCMAES(20, np.random.default_rng(seed), rules=rules, **options)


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


# ARE's rules, with a stagnation that fires every 3 generations: 5, 10 and 20 candidates
# (IPOP), then the search ends at its maximum population
RESTARTING = StopRules(stagnation_generations=3, stagnation_tolerance=1.0, max_population=20)


@pytest.mark.parametrize("rules", [OFF, RESTARTING])
def test_replaying_the_told_values_asks_the_same_candidates(rules):
    restarting = rules is RESTARTING

    def run(told=None):
        search = _search(population=5, budget=200 if restarting else 35, seed=11,
                         rules=rules)
        asked_all, results = [], []
        rng = np.random.default_rng(2)
        g = 0
        while not search.done:
            asked = search.ask()
            asked_all.append(asked)
            if told is None:
                result = (0.9 * rng.random(len(asked)), rng.random((len(asked), 2)))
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
    assert first.stop_rule == second.stop_rule == ("stagnation" if restarting else "budget")
    assert first.evaluations == (5 * 3 + 10 * 3 + 20 * 3 if restarting else 35)


def test_best_is_the_highest_score_and_its_parameters():
    search = _search(population=4, budget=8)
    asked = search.ask()
    search.tell([0.1, 0.7, 0.7, 0.2], np.zeros((4, 2)))
    np.testing.assert_array_equal(search.best_params, asked[1])  # ties: the first
    later = search.ask()
    record = search.tell([0.3, 0.0, 0.0, 0.0], np.zeros((4, 2)))
    assert search.best_score == 0.7 and record.best_so_far == 0.7 and record.best_score == 0.3
    assert not np.array_equal(search.best_params, later[0])


def test_cma_own_stop_restarts_and_without_ipop_keeps_the_population():
    """Flat values stop CMA-ES at once (its tolflatfitness): rule ``cma`` after every
    generation; without IPOP each restart keeps the population, and only the budget ends
    the search."""
    search = _search(population=4, budget=18)
    records = []
    while not search.done:
        asked = search.ask()
        records.append(search.tell(np.zeros(len(asked)), np.full((len(asked), 2), 0.5)))
    assert [len(r.scores) for r in records] == [4, 4, 4, 4, 2]
    assert [r.rule for r in records] == ["cma"] * 4 + ["budget"]
    assert [r.restarted for r in records] == [True] * 4 + [False]
    assert search.restarts_done == 4 and search.stop_rule == "budget"


def _run(search, scores, behaviours, generations=200):
    """Tell ``scores(g, n)`` and ``behaviours(g, n)`` until the search ends (or for
    ``generations``): the records."""
    records = []
    for g in range(generations):
        if search.done:
            break
        n = len(search.ask())
        records.append(search.tell(scores(g, n), behaviours(g, n)))
    return records


SPREAD = np.random.default_rng(5)


def spread(g, n):
    """Behaviours far from collapsing (each dimension's deviation near 0.29)."""
    return SPREAD.random((n, 2))


def test_solved_ends_the_search_when_the_target_is_reached():
    search = _search(population=4, budget=400, rules=replace(OFF, target=0.95))
    records = _run(search, lambda g, n: np.full(n, 0.95 if g == 3 else 0.5), spread)
    assert [r.rule for r in records] == [None, None, None, "solved"]
    assert search.done and search.stop_rule == "solved" and search.evaluations == 16
    assert not records[-1].restarted
    with pytest.raises(RuntimeError, match="solved"):
        search.ask()
    # just below the target: it never fires, the budget ends the search
    search = _search(population=4, budget=400, rules=replace(OFF, target=0.95))
    records = _run(search, lambda g, n: np.linspace(0.9, 0.9499, n), spread)
    assert [r.rule for r in records] == [None] * 99 + ["budget"]
    assert search.evaluations == 400


def _rising(per_generation):
    """Scores that spread over [0, 0.01) in each generation (at random: CMA-ES's own
    criteria see values that move) and rise by ``per_generation``."""
    noise = np.random.default_rng(9)
    return lambda g, n: 0.3 + per_generation * g + 0.01 * noise.random(n)


def test_stagnation_fires_after_its_window_of_still_generations():
    rules = replace(OFF, stagnation_generations=20, stagnation_tolerance=0.05, ipop=True,
                    max_population=80)
    search = _search(population=4, budget=10**6, rules=rules)
    records = _run(search, _rising(0.0), spread, generations=45)
    # the window fills at generation 19; a restart starts a new one (19 + 20)
    fired = [(r.generation, r.evaluations) for r in records if r.rule]
    assert fired == [(19, 80), (39, 80 + 20 * 8)]
    assert all(r.rule == "stagnation" and r.restarted for r in records if r.rule)
    assert [r.population for r in records][18:22] == [4, 4, 8, 8]
    # a rise of 0.076 over the window (19 x 0.004, less the noise: above 0.066) is not
    records = _run(_search(population=4, budget=10**6, rules=rules), _rising(0.004), spread,
                   generations=60)
    assert not any(r.rule for r in records)


def test_stagnation_of_the_mean_or_of_the_best():
    rising = _rising(0.01)

    def scores(g, n):  # the best stays near 0.9, the mean rises by 0.01 per generation
        s = rising(g, n) - 0.2
        s[0] = 0.9 + s[1] / 1000
        return s

    for of, fired in (("best", [19]), ("mean", [])):
        search = _search(population=4, budget=10**6, rules=replace(
            OFF, stagnation_generations=20, stagnation_of=of, ipop=True))
        records = _run(search, scores, spread, generations=30)
        assert [r.generation for r in records if r.rule] == fired, of
        assert all(r.rule == "stagnation" for r in records if r.rule)


def test_collapse_fires_only_when_every_dimension_has_collapsed():
    def collapsed(g, n):  # deviation 0.005 in x and y
        return 0.5 + 0.005 * np.tile([[1.0, 1.0], [-1.0, -1.0]], (n // 2, 1))

    def half(g, n):  # x collapsed, y spread
        b = spread(g, n)
        b[:, 0] = 0.5
        return b

    def lone(g, n):  # one behaviour only: no spread to measure
        b = np.full((n, 2), np.nan)
        b[0] = 0.5
        return b

    search = _search(population=4, budget=400, rules=replace(OFF, collapse_std=0.01,
                                                             ipop=True, max_population=80))
    [first, *_] = _run(search, _rising(0.0), collapsed, generations=1)
    assert first.rule == "collapse" and first.restarted and search.population == 8
    for behaviours in (half, lone, spread):
        records = _run(_search(population=4, budget=400,
                               rules=replace(OFF, collapse_std=0.01)),
                       _rising(0.0), behaviours, generations=30)
        assert "collapse" not in [r.rule for r in records], behaviours.__name__
    # a deviation just above the threshold is not a collapse
    records = _run(_search(population=4, budget=400, rules=replace(OFF, collapse_std=0.0049)),
                   _rising(0.0), collapsed, generations=30)
    assert "collapse" not in [r.rule for r in records]


@pytest.mark.parametrize(("population", "most", "sizes"), [
    (4, 16, [4, 8, 16]), (4, 12, [4, 8, 12]), (50, 80, [50, 80]), (100, 80, [100])])
def test_ipop_doubles_the_population_up_to_its_maximum_then_ends(population, most, sizes):
    """A collapse after every generation: each restart doubles the population (a doubling
    past the maximum gives it), and a collapse at the maximum ends the search."""
    search = _search(population=population, budget=10**6, rules=replace(
        OFF, collapse_std=0.01, ipop=True, max_population=most))
    records = _run(search, _rising(0.0), lambda g, n: np.full((n, 2), 0.5))
    assert [r.population for r in records] == sizes
    assert [r.restarted for r in records] == [True] * (len(sizes) - 1) + [False]
    assert all(r.rule == "collapse" for r in records)
    assert search.stop_rule == "collapse" and search.evaluations == sum(sizes)
    assert search.restarts_done == len(sizes) - 1


def test_are_rules_are_the_defaults():
    search = NCMAES(20, np.random.default_rng(0))
    assert search.rules == StopRules() == StopRules(
        target=0.95, stagnation_generations=20, stagnation_tolerance=0.05,
        stagnation_of="best", collapse_std=0.01, ipop=True, max_population=80)
    assert StopRules.off() == StopRules(target=None, stagnation_generations=0,
                                        collapse_std=None, ipop=False)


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


@pytest.mark.parametrize("options", [
    {"population": 1}, {"budget": 0}, {"k": 0}, {"novelty_step": -1.0}, {"sigma0": 0.0},
    {"bounds": (1.0, -1.0)}])
def test_bad_options_are_refused(options):
    with pytest.raises(ValueError):
        _search(**options)


@pytest.mark.parametrize("rules", [
    {"target": float("nan")}, {"target": "high"}, {"stagnation_generations": 1},
    {"stagnation_generations": -1}, {"stagnation_tolerance": -0.1},
    {"stagnation_of": "worst"}, {"collapse_std": -0.01}, {"collapse_std": float("inf")},
    {"ipop": 1}, {"max_population": 1}])
def test_bad_rules_are_refused(rules):
    with pytest.raises(ValueError):
        replace(OFF, **rules)


@pytest.mark.parametrize(("rules", "hint"), [
    ({"target": 0.9}, r"StopRules\(\*\*rules\)"), (None, r"StopRules\.off\(\)"),
    ("off", r"StopRules\(\) \(ARE's\), StopRules\.off\(\)"),
    (StopRules, r"StopRules\(\) \(an instance")])
def test_rules_must_be_stop_rules(rules, hint):
    with pytest.raises(ValueError, match=f"rules must be a StopRules .*; pass {hint}"):
        _search(rules=rules)


def test_the_rules_are_no_keyword_options_of_their_own():
    with pytest.raises(TypeError, match="target"):
        NCMAES(20, np.random.default_rng(0), target=0.9)


def test_a_configuration_that_extends_the_rules_gives_them_alone():
    from are_evo.downstream import TrainConfig

    config = TrainConfig(budget=7, target=None, max_population=40)
    assert type(StopRules.of(config)) is StopRules
    assert StopRules.of(config) == StopRules(target=None, max_population=40)
    assert StopRules.of(config).stop_rules() == config.stop_rules()
    assert _search(rules=config).rules == StopRules(target=None, max_population=40)


def test_rng_must_be_a_generator():
    with pytest.raises(TypeError):
        NCMAES(4, 0)
