"""``benchmarks/bench_ame_state.py``: the state's size it prints is the state's."""

import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest

from are_evo.evolution import AME

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
bench = pytest.importorskip("bench_ame_state")


def test_the_new_loops_state_is_measured_and_does_not_grow_with_the_population():
    small, large = bench.measure(3, 2), bench.measure(300, 2)
    sizes = [int(re.search(r", (\d+) bytes$", lines[0])[1]) for lines in (small, large)]
    assert sizes[0] == len(json.dumps(AME(np.random.default_rng(0), population_size=3,
                                          budget=6).state()))
    assert sizes[1] - sizes[0] == 6  # two more digits in each of three counts, no genome
    assert re.match(r"  full: state \d+ kB a commit \([\d.]+ bytes a member\)", large[1])
