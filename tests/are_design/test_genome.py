"""The CPPN genome: random draws, mutation, evaluation, JSON."""

import json
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from are_design import FormatError, Genome, mutate, random_genome
from are_design.genome import (
    ACTIVATIONS,
    MAX_HIDDEN,
    MAX_LINKS,
    OUTPUT_IDS,
    Link,
    Neuron,
    activate,
    useful_hidden,
)
from are_design.grid import normalised_inputs
from are_design.variation import polynomial_mutation, random_network


def test_same_seed_same_bytes():
    a = random_genome(np.random.default_rng(7)).to_json()
    b = random_genome(np.random.default_rng(7)).to_json()
    assert a == b
    parent = Genome.from_json(a)
    assert mutate(parent, np.random.default_rng(3)).to_json() == \
        mutate(Genome.from_json(b), np.random.default_rng(3)).to_json()
    assert random_genome(np.random.default_rng(8)).to_json() != a


def test_mutate_leaves_the_parent_unchanged():
    parent = random_genome(np.random.default_rng(1))
    before = parent.to_json()
    children = [mutate(parent, np.random.default_rng(s)) for s in range(20)]
    assert parent.to_json() == before
    assert any(c.to_json() != before for c in children)


@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), steps=st.integers(0, 40))
def test_structure_stays_valid_through_mutation(seed, steps):
    rng = np.random.default_rng(seed)
    genome = random_genome(rng)
    for _ in range(steps):
        genome = mutate(genome, rng)
    text = genome.to_json()
    again = Genome.from_json(text)  # validates: no cycle, no dangling neuron, in range
    assert again.to_json() == text
    assert set(useful_hidden(genome.links, [n.id for n in genome.hidden])) == \
        {n.id for n in genome.hidden}
    for link in genome.links:
        assert -1 <= link.weight <= 1
    for n in genome.neurons:
        assert -1 <= n.p0 <= 1 and -1 <= n.p1 <= 1


def test_initial_ranges():
    rng = np.random.default_rng(0)
    nets = [random_network(rng) for _ in range(200)]
    assert max(len(g.hidden) for g in nets) <= 5
    assert all(len(g.links) <= 100 for g in nets)
    assert {n.activation for g in nets for n in g.neurons} == set(ACTIVATIONS)


def test_evaluation_is_vectorised_and_matches_a_point_by_point_loop():
    genome = random_genome(np.random.default_rng(11))
    inputs = normalised_inputs()
    grid = genome.evaluate(inputs)
    assert grid.shape == (5, 1331)
    for k in (0, 17, 600, 1330):
        assert np.allclose(genome.evaluate(inputs[:, k:k + 1])[:, 0], grid[:, k])
    # by hand for one neuron: an output with a single link
    links = [k for k in genome.links if k.target == OUTPUT_IDS[0]]
    if len(links) == 1 and links[0].source < 4:
        out = genome.outputs[0]
        expect = activate(out.activation, links[0].weight * inputs[links[0].source], out.p0,
                          out.p1)
        assert np.allclose(grid[0], expect)


def test_activations_follow_the_spec_formulas():
    x = np.linspace(-2, 2, 9)
    from are_design.genome import P0_SCALE
    a = P0_SCALE * 0.3
    assert np.allclose(activate("sine", x, 0.3, 0.2), np.sin(a * x + 0.2))
    assert np.allclose(activate("sigmoid", x, 0.3, 0.2), 2 / (1 + np.exp(-a * x + 0.2)) - 1)
    assert np.allclose(activate("gaussian", x, 0.3, 0.2), np.exp(-a * x**2 + 0.2))
    assert np.allclose(activate("linear", x, 0.3, 0.2), np.clip(a * x + 0.2, -3, 3) / 3)
    assert np.all(np.isfinite(activate("gaussian", np.array([1e6]), -1.0, 1.0)))


def test_polynomial_mutation_is_bounded_and_rate_controlled():
    rng = np.random.default_rng(0)
    x = rng.uniform(-1, 1, 100_000)
    y = polynomial_mutation(x, rng)
    assert np.all((y >= -1) & (y <= 1))
    changed = np.mean(y != x)
    assert 0.09 < changed < 0.11
    step = np.abs(y - x)[y != x]
    assert np.median(step) < 0.1  # eta 15: small steps
    edge = polynomial_mutation(np.ones(1000), rng, rate=1.0)
    assert np.all(edge <= 1) and np.any(edge < 1)


def _doc(seed=2):
    return json.loads(random_genome(np.random.default_rng(seed)).to_json())


def _hidden_doc():
    for seed in range(100):
        doc = _doc(seed)
        if any(n["role"] == "hidden" for n in doc["nodes"]):
            return doc
    raise AssertionError("no genome with hidden neurons")


def _cycle(doc):
    """Close a loop: a link from the neuron a hidden neuron feeds back into it."""
    hidden = [n["id"] for n in doc["nodes"] if n["role"] == "hidden"]
    h = hidden[0]
    downstream = [k["target"] for k in doc["links"] if k["source"] == h and k["target"] in hidden]
    back = downstream[0] if downstream else h
    doc["links"].append({"source": back, "target": h, "weight": 0.5})
    return doc


BAD = {
    "format": (lambda d: d | {"format": "neat"}, "format"),
    "version": (lambda d: d | {"version": 2}, "version"),
    "missing": (lambda d: {k: v for k, v in d.items() if k != "links"}, "missing field 'links'"),
    "nan": (lambda d: d | {"links": [d["links"][0] | {"weight": float("nan")}, *d["links"][1:]]},
            "not finite"),
    "range": (lambda d: d | {"links": [d["links"][0] | {"weight": 3.0}, *d["links"][1:]]},
              "outside [-1, 1]"),
    "unknown": (lambda d: d | {"links": [*d["links"], {"source": 0, "target": 99,
                                                       "weight": 0.1}]}, "unknown node"),
    "outputs": (lambda d: d | {"nodes": [n for n in d["nodes"] if n.get("name") != "castor"]},
                "outputs"),
    "inputs": (lambda d: d | {"nodes": [n for n in d["nodes"] if n.get("name") != "r"]},
               "inputs"),
    "cycle": (_cycle, "cycle"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_loading_refuses_bad_documents(case):
    change, message = BAD[case]
    doc = change(_hidden_doc())
    with pytest.raises(FormatError, match=message.replace("[", r"\[").replace("]", r"\]")):
        Genome.from_json(json.dumps(doc))


def test_not_json():
    with pytest.raises(FormatError, match="not JSON"):
        Genome.from_json("{oops")


def _wide(hidden: int, extra_links: int = 0) -> Genome:
    """A valid genome with ``hidden`` neurons, each fed by input 0 and feeding output 0,
    plus ``extra_links`` more: from the other inputs, to the other outputs, then forward
    between hidden neurons."""
    outputs = tuple(Neuron(i, "linear", 0.5, 0.0) for i in OUTPUT_IDS)
    first = OUTPUT_IDS[-1] + 1
    neurons = tuple(Neuron(first + k, "sine", 0.5, 0.0) for k in range(hidden))
    links = [Link(0, n.id, 0.5) for n in neurons] + [Link(n.id, OUTPUT_IDS[0], 0.5)
                                                     for n in neurons]
    ids = [n.id for n in neurons]
    more = [(s, h) for s in (1, 2, 3) for h in ids] + [(h, o) for h in ids for o in OUTPUT_IDS[1:]]
    more += [(a, b) for i, a in enumerate(ids) for b in ids[i + 1:]]
    links += [Link(s, t, 0.1) for s, t in more[:extra_links]]
    return Genome(outputs, neurons, tuple(links))


def test_size_limits_are_kept_by_the_loader_and_by_mutation():
    """A genome beyond MAX_HIDDEN neurons or MAX_LINKS links is refused in one line; one at
    the limits mutates quickly into children that load again."""
    with pytest.raises(FormatError, match=f"{MAX_HIDDEN + 1} hidden neurons, more than"):
        _wide(MAX_HIDDEN + 1)
    with pytest.raises(FormatError, match=f"{MAX_LINKS + 1} links, more than the"):
        _wide(MAX_HIDDEN, MAX_LINKS + 1 - 2 * MAX_HIDDEN)
    genome = _wide(MAX_HIDDEN, MAX_LINKS - 2 * MAX_HIDDEN)
    rng = np.random.default_rng(0)
    started = time.perf_counter()
    for _ in range(30):
        genome = mutate(genome, rng)
        assert len(genome.hidden) <= MAX_HIDDEN and len(genome.links) <= MAX_LINKS
        assert Genome.from_json(genome.to_json()) == genome
    assert time.perf_counter() - started < 20
