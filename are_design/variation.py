"""Random initialisation and mutation of CPPN genomes (ARE's ranges and rates)."""

from __future__ import annotations

import numpy as np

from are_design.genome import (
    ACTIVATIONS,
    FIRST_HIDDEN_ID,
    MAX_HIDDEN,
    MAX_LINKS,
    N_IN,
    OUTPUT_IDS,
    Genome,
    Link,
    Neuron,
    reachable,
    useful_hidden,
)

HIDDEN_RANGE = (0, 5)
LINK_RANGE = (10, 100)
PARAMETER_RATE = 0.1
STRUCTURE_RATE = 0.1
ETA = 15.0


def polynomial_mutation(values: np.ndarray, rng: np.random.Generator, *,
                        rate: float = PARAMETER_RATE, eta: float = ETA, low: float = -1.0,
                        high: float = 1.0) -> np.ndarray:
    """Deb's bounded polynomial mutation, each element with probability ``rate``.

    Args:
        values: float array in [low, high].
        rng: random source (two draws per element, whether mutated or not).
        rate: per-element mutation probability.
        eta: distribution index (larger: smaller steps).
        low, high: bounds.

    Returns:
        a new array, within the bounds.
    """
    x = np.asarray(values, dtype=float)
    chosen = rng.random(x.shape) < rate
    u = rng.random(x.shape)
    span = high - low
    d1 = (x - low) / span
    d2 = (high - x) / span
    power = 1.0 / (eta + 1.0)
    lower = u < 0.5
    v_lo = 2 * u + (1 - 2 * u) * (1 - d1) ** (eta + 1)
    v_hi = 2 * (1 - u) + 2 * (u - 0.5) * (1 - d2) ** (eta + 1)
    delta = np.where(lower, np.abs(v_lo) ** power - 1, 1 - np.abs(v_hi) ** power)
    return np.where(chosen, np.clip(x + delta * span, low, high), x)


def _random_neuron(nid: int, rng: np.random.Generator) -> Neuron:
    kind = ACTIVATIONS[int(rng.integers(len(ACTIVATIONS)))]
    p0, p1 = rng.uniform(-1.0, 1.0, 2)
    return Neuron(nid, kind, float(p0), float(p1))


MAX_DRAWS = 1000


def random_genome(rng: np.random.Generator) -> Genome:
    """A random genome: 0-5 hidden neurons, 10-100 links, pruned of dangling neurons.

    Args:
        rng: the source of every random choice.

    Networks are drawn with :func:`random_network` until one passes
    :func:`are_design.decode.draws_a_shape` (at most :data:`MAX_DRAWS` draws; about 1.6
    on average, see the decode benchmark).
    """
    from are_design.decode import draws_a_shape

    for _ in range(MAX_DRAWS):
        genome = random_network(rng)
        if draws_a_shape(genome):
            break
    return genome


def random_network(rng: np.random.Generator) -> Genome:
    """One random CPPN: 0-5 hidden neurons, 10-100 forward links, dangling ones pruned."""
    n_hidden = int(rng.integers(HIDDEN_RANGE[0], HIDDEN_RANGE[1] + 1))
    n_links = int(rng.integers(LINK_RANGE[0], LINK_RANGE[1] + 1))
    outputs = tuple(_random_neuron(i, rng) for i in OUTPUT_IDS)
    hidden = [_random_neuron(FIRST_HIDDEN_ID + k, rng) for k in range(n_hidden)]
    # Links go forward in the order inputs < hidden (by id) < outputs: never a cycle.
    hidden_ids = [n.id for n in hidden]
    pairs = [(s, t) for s in range(N_IN) for t in hidden_ids + list(OUTPUT_IDS)]
    pairs += [(s, t) for s in hidden_ids for t in hidden_ids if t > s]
    pairs += [(s, t) for s in hidden_ids for t in OUTPUT_IDS]
    chosen = rng.choice(len(pairs), size=min(n_links, len(pairs)), replace=False)
    weights = rng.uniform(-1.0, 1.0, len(chosen))
    links = [Link(pairs[i][0], pairs[i][1], float(w))
             for i, w in zip(sorted(chosen), weights, strict=True)]
    return _pruned(outputs, hidden, links)


def _pruned(outputs: tuple[Neuron, ...], hidden: list[Neuron], links: list[Link]) -> Genome:
    """Drop hidden neurons (and their links) that no input feeds or that reach no output."""
    while True:
        keep = useful_hidden(links, [n.id for n in hidden])
        if len(keep) == len(hidden):
            return Genome(outputs, tuple(hidden), tuple(links))
        hidden = [n for n in hidden if n.id in keep]
        alive = keep | set(range(N_IN)) | set(OUTPUT_IDS)
        links = [k for k in links if k.source in alive and k.target in alive]


def _mutated_neuron(n: Neuron, p0: float, p1: float) -> Neuron:
    return Neuron(n.id, n.activation, float(p0), float(p1))


def mutate(genome: Genome, rng: np.random.Generator) -> Genome:
    """A mutated copy of ``genome`` (the parent is unchanged): parameters, then structure.

    Every weight and activation parameter is mutated with probability 0.1 (bounded
    polynomial mutation, eta 15, in [-1, 1]); then, each with probability 0.1, a link is
    added, a link removed, a neuron added by splitting a link, a hidden neuron removed. A
    change that would take the child beyond :data:`~are_design.genome.MAX_HIDDEN` hidden
    neurons or :data:`~are_design.genome.MAX_LINKS` links is not made, so that every child
    loads.

    Args:
        genome: the parent.
        rng: the source of every random choice.
    """
    neurons = genome.neurons
    weights = polynomial_mutation(np.array([k.weight for k in genome.links]), rng)
    p0 = polynomial_mutation(np.array([n.p0 for n in neurons]), rng)
    p1 = polynomial_mutation(np.array([n.p1 for n in neurons]), rng)
    changed = [_mutated_neuron(n, a, b) for n, a, b in zip(neurons, p0, p1, strict=True)]
    outputs = tuple(changed[: len(genome.outputs)])
    hidden = changed[len(genome.outputs):]
    links = [Link(k.source, k.target, float(w)) for k, w in zip(genome.links, weights, strict=True)]

    # a draw is made whether or not a limit stops the change: the stream stays the same
    if rng.random() < STRUCTURE_RATE and len(links) < MAX_LINKS:
        links = _add_link(hidden, links, rng)
    if rng.random() < STRUCTURE_RATE and links:
        del links[int(rng.integers(len(links)))]
    if rng.random() < STRUCTURE_RATE and links and len(hidden) < MAX_HIDDEN \
            and len(links) < MAX_LINKS:
        split = links.pop(int(rng.integers(len(links))))
        new = _random_neuron(genome.next_id(), rng)
        hidden.append(new)
        links += [Link(split.source, new.id, 1.0), Link(new.id, split.target, split.weight)]
    if rng.random() < STRUCTURE_RATE and hidden:
        gone = hidden.pop(int(rng.integers(len(hidden)))).id
        links = [k for k in links if gone not in (k.source, k.target)]
    return _pruned(outputs, hidden, links)


def _add_link(hidden: list[Neuron], links: list[Link], rng: np.random.Generator) -> list[Link]:
    """Add one random link that is new and creates no cycle (if there is one)."""
    hidden_ids = [n.id for n in hidden]
    existing = {(k.source, k.target) for k in links}
    forward: dict[int, list[int]] = {}
    for k in links:
        forward.setdefault(k.source, []).append(k.target)
    targets = [*hidden_ids, *OUTPUT_IDS]
    downstream = {t: reachable([t], forward) for t in targets}  # once per target, not pair

    candidates = [
        (s, t)
        for s in [*range(N_IN), *hidden_ids]
        for t in targets
        if s != t and (s, t) not in existing and s not in downstream[t]
    ]
    if not candidates:
        return links
    s, t = candidates[int(rng.integers(len(candidates)))]
    return [*links, Link(s, t, float(rng.uniform(-1.0, 1.0)))]
