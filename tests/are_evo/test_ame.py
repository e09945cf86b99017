"""The AME loop's rules, on a fake cheap evaluator (no simulation)."""

import hashlib
import json
import zlib
from pathlib import Path

import numpy as np
import pytest

from are_design import Genome
from are_evo.evolution import AME, Candidate, RunConfig

DATA = Path(__file__).resolve().parents[1] / "data" / "ame"


def fake_result(candidate, non_viable_share=0.3):
    """A cheap deterministic result: fitness and viability hashed from the genome."""
    h = zlib.crc32(candidate.genome.to_json().encode())
    if (h % 1000) / 1000 < non_viable_share:
        return {"status": "non-viable", "fitness": None}
    return {"status": "ok", "fitness": (h // 1000 % 1000) / 1000}


def run_serial(ame, results=fake_result):
    """Ask and tell one at a time to the end; the candidates in order."""
    seen = []
    while not ame.done:
        candidate = ame.ask()
        seen.append(candidate)
        ame.tell(candidate, results(candidate))
    return seen


def ok(fitness):
    return {"status": "ok", "fitness": fitness}


NON_VIABLE = {"status": "non-viable", "fitness": None}


def test_budget_exact_non_viable_not_counted():
    ame = AME(np.random.default_rng(0), population_size=6, budget=30)
    seen = run_serial(ame)
    non_viable = sum(fake_result(c)["status"] == "non-viable" for c in seen)
    assert non_viable > 0
    assert ame.counted == 30 and ame.told == len(seen) == 30 + non_viable
    assert len(ame.population) == 6
    assert len({c.id for c in seen}) == len(seen)  # every candidate is new


def test_asynchronous_results_never_pass_the_budget():
    rng = np.random.default_rng(1)
    ame = AME(np.random.default_rng(2), population_size=5, budget=25)
    in_flight, counted, sizes = [], 0, []
    while not ame.done:
        while len(in_flight) < 4 and ame.remaining > 0:
            in_flight.append(ame.ask())
        candidate = in_flight.pop(rng.integers(len(in_flight)))  # any order of arrival
        counted += ame.tell(candidate, fake_result(candidate))
        sizes.append(len(ame.population))
    assert counted == ame.counted == 25 and not in_flight and not ame.in_flight
    assert max(sizes) == 5
    assert all(n == 5 for n in sizes[sizes.index(5):])  # once full, it stays full


def test_fifo_queue_and_non_viable_replacement():
    ame = AME(np.random.default_rng(3), population_size=5, budget=50)
    assert ame.waiting == 5
    first = [ame.ask() for _ in range(3)]
    assert [c.id for c in first] == [0, 1, 2]
    assert all(c.parent_id is None for c in first)
    ame.tell(first[0], NON_VIABLE)  # replaced by a fresh random genome at the back
    assert ame.waiting == 3
    assert [ame.ask().id for _ in range(3)] == [3, 4, 5]
    extra = ame.ask()  # the queue is empty, the population not full: a random genome
    assert (extra.id, extra.parent_id) == (6, None)


def test_children_of_a_full_population():
    ame = AME(np.random.default_rng(4), population_size=4, budget=50)
    genomes = {}
    for k in range(4):
        candidate = ame.ask()
        genomes[candidate.id] = candidate.genome
        ame.tell(candidate, ok(0.1 + k / 10))
    for _ in range(10):
        child = ame.ask()
        assert child.parent_id in genomes
        assert child.genome != genomes[child.parent_id]  # a mutated copy
        ame.tell(child, ok(0.0))  # the worst: it leaves at once, the members stay
    assert set(ame.population) == set(genomes)


def test_replace_worst():
    ame = AME(np.random.default_rng(5), population_size=3, budget=20)
    a, b, c = (ame.ask() for _ in range(3))
    for candidate, fitness in ((a, 0.5), (b, 0.2), (c, 0.9)):
        ame.tell(candidate, ok(fitness))
    d = ame.ask()
    ame.tell(d, ok(0.4))
    assert ame.population == {a.id: 0.5, c.id: 0.9, d.id: 0.4}
    e = ame.ask()
    ame.tell(e, ok(0.1))  # the newcomer is the worst: it leaves
    assert set(ame.population) == {a.id, c.id, d.id}
    f = ame.ask()
    ame.tell(f, ok(0.4))  # a tie with d at the bottom: the older (d) leaves
    assert ame.population == {a.id: 0.5, c.id: 0.9, f.id: 0.4}


def _population(fitness, seed=6):
    ame = AME(np.random.default_rng(seed), population_size=len(fitness), budget=100)
    ids = []
    for value in fitness:
        candidate = ame.ask()
        ame.tell(candidate, ok(value))
        ids.append(candidate.id)
    return ame, ids


def test_tournament_draws_distinct_members():
    ame, ids = _population([0.1, 0.7, 0.3, 0.5])
    # four distinct draws of four members always include the fittest
    assert {ame.select_parent() for _ in range(200)} == {ids[1]}
    ame, ids = _population([0.1, 0.7, 0.3, 0.5, 0.2])
    # four distinct of five leave one out: the fittest wins, or the second when the
    # fittest is left out; with repeated draws the others could win too
    assert {ame.select_parent() for _ in range(400)} == {ids[1], ids[3]}


def test_deterministic_given_the_seed():
    def trace(seed):
        return [(c.id, c.parent_id, c.genome.to_json())
                for c in run_serial(AME(np.random.default_rng(seed), population_size=4,
                                        budget=12))]

    assert trace(7) == trace(7)
    assert trace(7) != trace(8)


def test_state_round_trip_resumes_identically():
    def fresh():
        return AME(np.random.default_rng(9), population_size=4, budget=16)

    whole = fresh()
    expected = run_serial(whole)
    part = fresh()
    for _ in range(9):
        candidate = part.ask()
        part.tell(candidate, fake_result(candidate))
    state = json.loads(json.dumps(part.state()))  # what the database keeps
    genomes = {c.id: c.genome for c in expected}  # the same candidates, as recorded
    resumed = AME.from_state(state, genomes)
    assert resumed.state() == state
    rest = run_serial(resumed)
    assert [c.id for c in rest] == [c.id for c in expected[9:]]
    assert [c.genome for c in rest] == [c.genome for c in expected[9:]]
    assert resumed.state() == whole.state()


def test_in_flight_candidates_are_asked_again_first_after_a_restore():
    ame = AME(np.random.default_rng(10), population_size=4, budget=10)
    asked = [ame.ask() for _ in range(3)]
    ame.tell(asked[1], ok(0.3))
    resumed = AME.from_state(json.loads(json.dumps(ame.state())),
                             {asked[1].id: asked[1].genome})
    assert [resumed.ask().id for _ in range(3)] == [asked[0].id, asked[2].id, 3]
    assert resumed.counted == 1 and resumed.population == {asked[1].id: 0.3}


def test_tell_refuses_unknown_twice_and_nan():
    ame = AME(np.random.default_rng(11), population_size=2, budget=4)
    candidate = ame.ask()
    with pytest.raises(ValueError, match="not finite"):
        ame.tell(candidate, ok(float("nan")))
    ame.tell(candidate, ok(0.1))
    with pytest.raises(ValueError, match="told already"):
        ame.tell(candidate, ok(0.1))
    with pytest.raises(ValueError, match="was not asked"):
        ame.tell(Candidate(1, None, candidate.genome), ok(0.1))


def test_results_beyond_the_budget_do_not_count():
    ame = AME(np.random.default_rng(12), population_size=2, budget=3)
    asked = [ame.ask() for _ in range(5)]  # a scheduler that over-asks
    assert ame.remaining == -2
    assert [ame.tell(c, ok(0.5)) for c in asked] == [True, True, True, False, False]
    assert ame.done and ame.counted == 3


def sha(genome, length=64):
    return hashlib.sha256(genome.to_json().encode()).hexdigest()[:length]


def test_a_version_1_state_resumes_as_it_did():
    """state_v1.json was written by the loop of state version 1 (commit e8213ad), whose
    queue held the waiting genomes themselves; its continuation is what that loop asked."""
    recorded = json.loads((DATA / "state_v1.json").read_text())
    assert recorded["state"]["version"] == 1 and len(recorded["state"]["queue"]) == 3
    members = {int(i): Genome.from_dict(doc) for i, doc in recorded["members"].items()}
    ame = AME.from_state(recorded["state"], members)
    share = recorded["continued_fake_result_share"]
    continued = [[c.id, c.parent_id, sha(c.genome)]
                 for c in run_serial(ame, lambda c: fake_result(c, share))]
    assert continued == recorded["continued"]
    assert ame.state()["version"] == 2


def test_drawing_the_initial_genomes_when_asked_gives_those_drawn_up_front():
    """The asynchronous run of the version 1 loop (every genome drawn at the start),
    recorded in state_v1.json, asked again by today's loop: the same ids, parents and
    genomes."""
    fresh = json.loads((DATA / "state_v1.json").read_text())["fresh"]
    ame = AME(np.random.default_rng(fresh["seed"]), population_size=fresh["population"],
              budget=fresh["budget"])
    order, in_flight, asked = np.random.default_rng(fresh["order_seed"]), [], []
    while not ame.done:
        while len(in_flight) < fresh["width"] and ame.remaining > 0:
            in_flight.append(candidate := ame.ask())
            asked.append([candidate.id, candidate.parent_id, sha(candidate.genome, 16)])
        candidate = in_flight.pop(int(order.integers(len(in_flight))))
        ame.tell(candidate, fake_result(candidate))
    assert asked == fresh["asked"]


def test_the_state_counts_the_waiting_random_genomes_instead_of_holding_them():
    rng = np.random.default_rng(14)
    ame = AME(rng, population_size=10_000, budget=20_000)
    assert rng.bit_generator.state == np.random.default_rng(14).bit_generator.state
    state = ame.state()
    assert state["queue"] == [] and state["random_waiting"] == 10_000
    assert len(json.dumps(state)) < 1000
    candidate = ame.ask()
    ame.tell(candidate, NON_VIABLE)
    assert ame.waiting == 10_000 and ame.state()["random_waiting"] == 10_000
    resumed = AME.from_state(json.loads(json.dumps(ame.state())), {})
    assert resumed.waiting == 10_000 and resumed.ask().id == 1


def test_from_state_refuses_malformed_states():
    ame = AME(np.random.default_rng(13), population_size=2, budget=4)
    with pytest.raises(ValueError, match="not an AME state"):
        AME.from_state({"format": "x"}, {})
    state = ame.state()
    del state["queue"]
    with pytest.raises(ValueError, match="missing 'queue'"):
        AME.from_state(state, {})
    with pytest.raises(ValueError, match="version 3: this toolkit reads versions 1 to 2"):
        AME.from_state({**ame.state(), "version": 3}, {})
    with pytest.raises(ValueError, match="missing 'random_waiting'"):
        AME.from_state({k: v for k, v in ame.state().items() if k != "random_waiting"}, {})
    for waiting in (-1, 2.7, True):
        with pytest.raises(ValueError, match="is not a count"):
            AME.from_state({**ame.state(), "random_waiting": waiting}, {})
    candidate = ame.ask()
    ame.tell(candidate, ok(0.2))
    with pytest.raises(ValueError, match="missing"):
        AME.from_state(ame.state(), {})  # the member's genome is not given


@pytest.mark.parametrize(("options", "message"), [
    ({"method": "nope"}, "unknown method"),
    ({"budget": 5, "population": 10}, "below the population"),
    ({"population": 0}, "at least 1"),
    ({"duration": 0.0}, "positive"),
    ({"duration": float("nan")}, "positive"),
    ({"task": "swim"}, "unknown task"),
])
def test_run_config_refuses(options, message):
    with pytest.raises(ValueError, match=message):
        RunConfig(**options)


def test_run_config_round_trip():
    config = RunConfig(method="mefc", budget=20, population=5, duration=3.0, seed=4)
    assert RunConfig.from_dict(json.loads(json.dumps(config.to_dict()))) == config
    with pytest.raises(ValueError, match="unknown configuration fields"):
        RunConfig.from_dict({**config.to_dict(), "colour": "red"})
    assert config.new_loop().state() == config.new_loop().state()
