"""What the tests of are_evo share: a roller that drives along x, and its body alone (the
training tests); a running copy of a run's database (the status tests)."""

import shutil
import sqlite3

import numpy as np
import pytest

from are_design import Design
from are_design.grid import BASE_RING, HEAD_COLUMN, N
from are_design.organs import make_organ

S = 0.0198


def roller() -> Design:
    """A two-layer slab around the head with a wheel at each corner of the +-y faces:
    it rolls along x, the corridor's axis."""
    voxels = np.zeros((N, N, N), dtype=bool)
    voxels[2:9, 2:9, 0:2] = True
    voxels &= ~HEAD_COLUMN
    voxels |= BASE_RING
    organs = tuple(make_organ("wheel", (sx * 3, sy * 3, -4), (0, sy), S)
                   for sx in (1, -1) for sy in (1, -1))
    return Design(voxels, organs, (), S, True, "", {})


@pytest.fixture(scope="module")
def design_json():
    """The roller's design document."""
    return roller().to_json()


@pytest.fixture(scope="module")
def bare_design_json():
    """The roller's body without its wheels: nothing to train."""
    return Design(roller().voxels, (), (), S, False, "no wheel and no limb", {}).to_json()


@pytest.fixture
def running_copy():
    """A function that makes a copy of a finished run's database that says it is running
    with a larger ``budget``, with one counted result per time of ``times`` recorded then
    (copies of its first counted result added where it has fewer)."""
    def make(run_db, copy, *, budget, times):
        shutil.copy(run_db, copy)
        with sqlite3.connect(copy) as conn:
            conn.execute("UPDATE run SET status = 'running', "
                         "config = json_set(config, '$.budget', ?)", (budget,))
            ids = [i for (i,) in conn.execute("SELECT id FROM evaluation WHERE counted = 1 "
                                              "ORDER BY id")]
            conn.execute("CREATE TEMP TABLE extra AS SELECT * FROM evaluation WHERE id = ?",
                         (ids[0],))
            top = conn.execute("SELECT max(id) FROM evaluation").fetchone()[0]
            for new in range(top + 1, top + 1 + len(times) - len(ids)):
                conn.execute("UPDATE extra SET id = ?", (new,))
                conn.execute("INSERT INTO evaluation SELECT * FROM extra")
                ids.append(new)
            assert len(ids) == len(times)
            conn.executemany("UPDATE evaluation SET recorded_at = ? WHERE id = ?",
                             zip(times, ids, strict=True))
        conn.close()
        return copy

    return make
