"""The genome: a compositional pattern-producing network (CPPN), NEAT-style.

Four inputs (x, y, z, r of a voxel, see :func:`are_design.grid.normalised_inputs`), five
outputs (chassis, wheel, limb, sensor, castor), hidden neurons in between, links that
never form a cycle. Every hidden and output neuron applies ``act(P0_SCALE*p0*net + p1)``
to ``net``, the weighted sum of its sources; ``p0``, ``p1`` and every weight lie in
[-1, 1]. The network is evaluated feed-forward on the whole grid at once.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from are_design.errors import FormatError
from are_design.jsonio import load_json

FORMAT = "are-genome"
VERSION = 1
INPUT_NAMES = ("x", "y", "z", "r")
OUTPUT_NAMES = ("chassis", "wheel", "limb", "sensor", "castor")
ACTIVATIONS = ("sine", "sigmoid", "gaussian", "linear")
N_IN = len(INPUT_NAMES)
N_OUT = len(OUTPUT_NAMES)
FIRST_HIDDEN_ID = N_IN + N_OUT
OUTPUT_IDS = tuple(range(N_IN, FIRST_HIDDEN_ID))
MAX_HIDDEN = 256
"""The most hidden neurons a genome may have: far beyond what evolution grows (its
networks start with 0 to 5), small enough that mutating one stays cheap."""
MAX_LINKS = 4096
"""The most links a genome may have (evolution starts with 10 to 100)."""

P0_SCALE = 5.0
"""Scale of the slope parameter p0, chosen by the random-genome benchmark.

See docs/method/design-space.md ("What random genomes must give") and docs/design.md.
"""

DECISION_LEVEL = {"sine": 0.0, "sigmoid": 0.0, "gaussian": 1.0, "linear": 0.0}
"""The value that splits each activation's outputs into "high" and "low".

Sine, sigmoid and linear are symmetric about 0. The gaussian is positive everywhere, so
0 would make it "high" at every voxel; 1 is its peak value when p1 = 0.
"""

_EXP_LIMIT = 60.0  # keeps exp() finite; tanh-like saturation happens far earlier


def activate(kind: str, net: np.ndarray, p0: float, p1: float) -> np.ndarray:
    """Apply one activation function with its two parameters.

    Args:
        kind: one of :data:`ACTIVATIONS`.
        net: neuron input, any shape.
        p0: slope parameter in [-1, 1] (multiplied by :data:`P0_SCALE`).
        p1: offset parameter in [-1, 1].

    Returns:
        array of the shape of ``net``, finite for finite input.
    """
    a = P0_SCALE * p0
    if kind == "sine":
        return np.sin(a * net + p1)
    if kind == "sigmoid":
        return 2.0 / (1.0 + np.exp(np.clip(-a * net + p1, -_EXP_LIMIT, _EXP_LIMIT))) - 1.0
    if kind == "gaussian":
        return np.exp(np.clip(-a * net * net + p1, -_EXP_LIMIT, _EXP_LIMIT))
    if kind == "linear":
        return np.clip(a * net + p1, -3.0, 3.0) / 3.0
    raise ValueError(f"unknown activation {kind!r}; use one of {', '.join(ACTIVATIONS)}")


@dataclass(frozen=True)
class Neuron:
    """A hidden or output neuron: id, activation type and its parameters p0, p1."""

    id: int
    activation: str
    p0: float
    p1: float


@dataclass(frozen=True)
class Link:
    """A weighted connection from neuron (or input) ``source`` to neuron ``target``."""

    source: int
    target: int
    weight: float


@dataclass(frozen=True)
class Genome:
    """An acyclic CPPN. Inputs have ids 0..3, outputs 4..8, hidden neurons 9 and up.

    Construct with :meth:`random`, :meth:`from_json` or :meth:`mutate`; the constructor
    itself checks the structure and raises :class:`FormatError` when it is broken.
    """

    outputs: tuple[Neuron, ...]
    hidden: tuple[Neuron, ...]
    links: tuple[Link, ...]

    def __post_init__(self) -> None:
        _check_structure(self)

    # -- evaluation ---------------------------------------------------------------------

    @cached_property
    def _order(self) -> tuple[Neuron, ...]:
        return tuple(_topological_order(self))

    def centred_outputs(self, inputs: np.ndarray) -> np.ndarray:
        """:meth:`evaluate` minus each output's :data:`DECISION_LEVEL`, shape (5, k).

        Decoding thresholds and compares these, so every activation type can say both
        "yes" and "no".
        """
        levels = np.array([DECISION_LEVEL[n.activation] for n in self.outputs])
        return self.evaluate(inputs) - levels[:, None]

    def evaluate(self, inputs: np.ndarray) -> np.ndarray:
        """Evaluate the network on many points at once.

        Args:
            inputs: float array (4, k), the rows x, y, z, r.

        Returns:
            float array (5, k), the rows chassis, wheel, limb, sensor, castor.
        """
        inputs = np.asarray(inputs, dtype=float)
        if inputs.ndim != 2 or inputs.shape[0] != N_IN:
            raise ValueError(f"inputs must have shape (4, k), got {inputs.shape}")
        values: dict[int, np.ndarray] = {i: inputs[i] for i in range(N_IN)}
        incoming: dict[int, list[Link]] = {}
        for link in self.links:
            incoming.setdefault(link.target, []).append(link)
        zero = np.zeros(inputs.shape[1])
        for neuron in self._order:
            net = zero
            for link in incoming.get(neuron.id, ()):
                net = net + link.weight * values[link.source]
            values[neuron.id] = activate(neuron.activation, net, neuron.p0, neuron.p1)
        return np.stack([values[i] for i in OUTPUT_IDS])

    # -- serialisation ------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """The versioned JSON document as a dict."""
        nodes: list[dict[str, Any]] = [
            {"id": i, "role": "input", "name": name} for i, name in enumerate(INPUT_NAMES)
        ]
        for name, neuron in zip(OUTPUT_NAMES, self.outputs, strict=True):
            nodes.append({"id": neuron.id, "role": "output", "name": name, **_params(neuron)})
        nodes += [{"id": n.id, "role": "hidden", **_params(n)} for n in self.hidden]
        return {
            "format": FORMAT,
            "version": VERSION,
            "nodes": nodes,
            "links": [
                {"source": k.source, "target": k.target, "weight": k.weight} for k in self.links
            ],
        }

    def to_json(self) -> str:
        """The genome as a versioned JSON document (floats round-trip exactly)."""
        return json.dumps(self.to_dict(), indent=1, allow_nan=False) + "\n"

    @classmethod
    def from_json(cls, text: str) -> Genome:
        """Read and validate a genome document.

        The text is read by :func:`are_design.jsonio.load_json` (size and nesting limits).

        Raises:
            FormatError: not JSON, too long or too deeply nested, wrong format or version,
                missing fields, non-finite or out-of-range numbers, unknown nodes, cycles,
                wrong input/output counts.
        """
        return cls.from_dict(load_json(text, allow_nan=True))  # from_dict names the field

    @classmethod
    def from_dict(cls, doc: Any) -> Genome:
        """Validate a parsed genome document; see :meth:`from_json`."""
        if not isinstance(doc, dict):
            raise FormatError("a genome document must be a JSON object")
        if doc.get("format") != FORMAT:
            raise FormatError(f"format is {doc.get('format')!r}, expected {FORMAT!r}")
        if doc.get("version") != VERSION:
            raise FormatError(f"unsupported genome version {doc.get('version')!r}; "
                              f"this toolkit reads version {VERSION}")
        nodes = _field(doc, "nodes", list, "genome")
        links = _field(doc, "links", list, "genome")
        inputs, outputs, hidden, seen = [], [], [], set()
        for k, node in enumerate(nodes):
            where = f"node {k}"
            if not isinstance(node, dict):
                raise FormatError(f"{where} is not an object")
            nid = _field(node, "id", int, where)
            if nid in seen:
                raise FormatError(f"duplicate node id {nid}")
            seen.add(nid)
            role = _field(node, "role", str, where)
            if role == "input":
                inputs.append((nid, _field(node, "name", str, where)))
                continue
            if role not in ("output", "hidden"):
                raise FormatError(f"{where}: unknown role {role!r}")
            activation = _field(node, "activation", str, where)
            if activation not in ACTIVATIONS:
                raise FormatError(f"{where}: unknown activation {activation!r}")
            neuron = Neuron(nid, activation, _number(node, "p0", where), _number(node, "p1", where))
            if role == "output":
                outputs.append((_field(node, "name", str, where), neuron))
            else:
                hidden.append(neuron)
        if sorted(inputs) != list(enumerate(INPUT_NAMES)):
            raise FormatError(f"expected {N_IN} inputs {INPUT_NAMES} with ids 0-{N_IN - 1}, "
                              f"got {len(inputs)}")
        outputs.sort(key=lambda item: item[1].id)
        if [name for name, _ in outputs] != list(OUTPUT_NAMES) or (
            [n.id for _, n in outputs] != list(OUTPUT_IDS)
        ):
            raise FormatError(f"expected {N_OUT} outputs {OUTPUT_NAMES} with ids "
                              f"{OUTPUT_IDS[0]}-{OUTPUT_IDS[-1]}, got {len(outputs)}")
        parsed_links = []
        for k, link in enumerate(links):
            where = f"link {k}"
            if not isinstance(link, dict):
                raise FormatError(f"{where} is not an object")
            parsed_links.append(Link(_field(link, "source", int, where),
                                     _field(link, "target", int, where),
                                     _number(link, "weight", where)))
        return cls(tuple(n for _, n in outputs), tuple(sorted(hidden, key=lambda n: n.id)),
                   tuple(parsed_links))

    # -- small helpers ------------------------------------------------------------------

    @property
    def neurons(self) -> tuple[Neuron, ...]:
        """Outputs then hidden neurons."""
        return self.outputs + self.hidden

    def next_id(self) -> int:
        """The smallest id above every node's, for a new hidden neuron."""
        return max([FIRST_HIDDEN_ID - 1, *(n.id for n in self.hidden)]) + 1


def _params(neuron: Neuron) -> dict[str, Any]:
    return {"activation": neuron.activation, "p0": neuron.p0, "p1": neuron.p1}


def _field(obj: dict, key: str, kind: type, where: str) -> Any:
    if key not in obj:
        raise FormatError(f"{where}: missing field {key!r}")
    value = obj[key]
    if kind is int and (isinstance(value, bool) or not isinstance(value, int)):
        raise FormatError(f"{where}: {key!r} must be an integer, got {value!r}")
    if kind is not int and not isinstance(value, kind):
        raise FormatError(f"{where}: {key!r} must be of type {kind.__name__}")
    return value


def _number(obj: dict, key: str, where: str) -> float:
    value = obj.get(key)
    if key not in obj:
        raise FormatError(f"{where}: missing field {key!r}")
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise FormatError(f"{where}: {key!r} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise FormatError(f"{where}: {key!r} is not finite ({value})")
    if not -1.0 <= value <= 1.0:
        raise FormatError(f"{where}: {key!r} = {value} lies outside [-1, 1]")
    return value


def _topological_order(genome: Genome) -> list[Neuron]:
    """Neurons in feed-forward order (Kahn's algorithm, ties by id).

    Raises:
        FormatError: the links form a cycle.
    """
    by_id = {n.id: n for n in genome.neurons}
    indegree = dict.fromkeys(by_id, 0)
    targets: dict[int, list[int]] = {}
    for link in genome.links:
        if link.source in by_id:
            indegree[link.target] += 1
        targets.setdefault(link.source, []).append(link.target)
    ready = sorted(i for i, d in indegree.items() if d == 0)
    order: list[Neuron] = []
    while ready:
        nid = ready.pop(0)
        order.append(by_id[nid])
        for t in targets.get(nid, ()):
            indegree[t] -= 1
            if indegree[t] == 0:
                ready.append(t)
        ready.sort()
    if len(order) != len(by_id):
        stuck = sorted(set(by_id) - {n.id for n in order})
        raise FormatError(f"the links form a cycle through neurons {stuck}")
    return order


def _check_structure(genome: Genome) -> None:
    """Raise FormatError unless the genome is a well-formed acyclic CPPN within the size
    limits."""
    if tuple(n.id for n in genome.outputs) != OUTPUT_IDS:
        raise FormatError(f"outputs must have ids {OUTPUT_IDS}")
    for what, count, most in (("hidden neurons", len(genome.hidden), MAX_HIDDEN),
                              ("links", len(genome.links), MAX_LINKS)):
        if count > most:
            raise FormatError(f"{count} {what}, more than the {most} a genome may have")
    hidden_ids = [n.id for n in genome.hidden]
    if len(set(hidden_ids)) != len(hidden_ids) or any(i < FIRST_HIDDEN_ID for i in hidden_ids):
        raise FormatError(f"hidden neuron ids must be unique and >= {FIRST_HIDDEN_ID}")
    for n in genome.neurons:
        if n.activation not in ACTIVATIONS:
            raise FormatError(f"neuron {n.id}: unknown activation {n.activation!r}")
    sources = set(range(N_IN)) | set(hidden_ids)
    targets = set(OUTPUT_IDS) | set(hidden_ids)
    pairs = set()
    for link in genome.links:
        name = f"link {link.source} -> {link.target}"
        if link.source not in sources:
            kind = "an output" if link.source in OUTPUT_IDS else "an unknown node"
            raise FormatError(f"{name}: source {link.source} is {kind}")
        if link.target not in targets:
            kind = "an input" if link.target < N_IN else "an unknown node"
            raise FormatError(f"{name}: target {link.target} is {kind}")
        if (link.source, link.target) in pairs:
            raise FormatError(f"{name}: duplicate link")
        pairs.add((link.source, link.target))
    _topological_order(genome)
    dangling = sorted(set(hidden_ids) - useful_hidden(genome.links, hidden_ids))
    if dangling:
        raise FormatError(f"hidden neurons {dangling} are dangling (no input or no path to an "
                          "output)")


def useful_hidden(links: tuple[Link, ...] | list[Link], hidden_ids: list[int]) -> set[int]:
    """Hidden neurons that are fed by an input and reach an output, through ``links``."""
    forward: dict[int, list[int]] = {}
    backward: dict[int, list[int]] = {}
    for link in links:
        forward.setdefault(link.source, []).append(link.target)
        backward.setdefault(link.target, []).append(link.source)
    fed = reachable(range(N_IN), forward)
    feeds = reachable(OUTPUT_IDS, backward)
    return set(hidden_ids) & fed & feeds


def reachable(start, edges: dict[int, list[int]]) -> set[int]:
    """Every node reachable from ``start`` (an iterable of ids) along ``edges``."""
    seen = set(start)
    stack = list(seen)
    while stack:
        for nxt in edges.get(stack.pop(), ()):
            if nxt not in seen:
                seen.add(nxt)
                stack.append(nxt)
    return seen
