"""Arenas and tasks: they compile, hold a falling box quietly, are deterministic, and score
synthetic trajectories as ``docs/method/simulation.md`` says."""

from __future__ import annotations

import json
import math

import mujoco
import numpy as np
import pytest

from are_sim.arenas import (
    ARE_INNER_WALLS,
    ARE_OBSTACLE_THICKNESS,
    EMITTER,
    TERRAIN_BASE,
    WALL_THICKNESS,
    ExplorationArena,
    Extent,
)
from are_sim.tasks import TASKS, Task, Trajectory, arena_extent, get_task

PROBE_HALF = 0.05
"""Half side of the free-falling test box, m."""


def build(task: Task) -> mujoco.MjSpec:
    """The task's arena with a free box (the robot's stand-in) 2 cm above the start, in a
    spec set up as ``robot_mjspec`` sets it up (explicit inertias, radians, implicitfast)."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.option.timestep = 0.005
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    task.build(spec)
    x, y = task.start
    probe = spec.worldbody.add_body(name="probe",
                                    pos=[x, y, task.floor_height(x, y) + PROBE_HALF + 0.02],
                                    quat=[math.cos(task.yaw / 2), 0, 0, math.sin(task.yaw / 2)])
    probe.mass, probe.ipos = 0.5, [0.0, 0.0, 0.0]
    probe.inertia = [0.5 * (2 * PROBE_HALF) ** 2 / 6] * 3
    probe.explicitinertial = True
    probe.add_freejoint()
    probe.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[PROBE_HALF] * 3)
    return spec


def footprint_floor(task: Task, samples: int = 11) -> np.ndarray:
    """Floor heights (m) on a ``samples`` x ``samples`` grid over the probe's footprint at
    the start, turned by the task's yaw."""
    (x, y), c, s = task.start, math.cos(task.yaw), math.sin(task.yaw)
    u, v = np.meshgrid(*[np.linspace(-PROBE_HALF, PROBE_HALF, samples)] * 2)
    return np.array([task.floor_height(x + c * a - s * b, y + s * a + c * b)
                     for a, b in zip(u.ravel(), v.ravel(), strict=True)])


def line(start: tuple[float, float, float], end: tuple[float, float, float],
         duration: float = 240.0, samples: int = 2401) -> Trajectory:
    """A straight-line base trajectory at constant speed, sampled every control step."""
    t = np.linspace(0.0, duration, samples)
    base = np.asarray(start) + np.outer(t / duration, np.subtract(end, start))
    return Trajectory(times=t, base=base)


@pytest.mark.parametrize("name", list(TASKS))
def test_task_compiles_and_a_box_settles_at_the_start_without_warnings(name: str) -> None:
    task = get_task(name)
    model = build(task).compile()
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, nstep=round(1.0 / model.opt.timestep))
    assert all(w.number == 0 for w in data.warning)
    # A box at rest on a slope tilts with it, which moves its centre downhill by
    # PROBE_HALF sin(tilt) (3 mm on the hill's foot): the point that stays at the start is
    # the centre of its bottom face, which rests between the lowest and the highest floor
    # under its footprint (a flat face bridges a curved floor).
    box = data.body("probe")
    foot = box.xpos - box.xmat.reshape(3, 3)[:, 2] * PROBE_HALF
    assert np.allclose(foot[:2], task.start, atol=2e-3)
    floor = footprint_floor(task)
    assert floor.min() - 2e-3 <= foot[2] <= floor.max() + 2e-3
    assert arena_extent(task).contains(task.start)
    for body in task.tracked:
        assert model.body(body).id > 0


def test_push_cube_is_a_resting_free_body_with_an_emitter_site() -> None:
    task = get_task("push")
    model = build(task).compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    start = data.body(EMITTER).xpos.copy()
    mujoco.mj_step(model, data, nstep=200)
    assert task.tracked == (EMITTER,) and task.emitter == EMITTER
    assert np.allclose(start, [1.0, 0.0, 0.05])
    assert np.allclose(data.body(EMITTER).xpos, start, atol=1e-3)
    assert np.allclose(data.site(EMITTER).xpos, data.body(EMITTER).xpos)
    assert model.body(EMITTER).mass[0] == pytest.approx(0.1)
    assert model.jnt_type[model.body(EMITTER).jntadr[0]] == mujoco.mjtJoint.mjJNT_FREE


@pytest.mark.parametrize("name", ["rough", "hill"])
def test_height_field_surface_is_the_terrain(name: str) -> None:
    task = get_task(name)
    terrain = task.arena.terrain()
    model = build(task).compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    rng = np.random.default_rng(0)
    rows = rng.integers(1, len(terrain.y) - 1, 40)  # inside the walls
    cols = rng.integers(1, len(terrain.x) - 1, 40)
    geomid = np.zeros(1, np.int32)
    for j, i in zip(rows, cols, strict=True):
        x, y = terrain.x[i], terrain.y[j]
        depth = mujoco.mj_ray(model, data, np.array([x, y, 2.0]), np.array([0.0, 0.0, -1.0]),
                              None, 1, model.body("probe").id, geomid)
        floor = {model.geom("arena_terrain").id}
        if terrain.heights[j, i] == 0.0:  # level with the plane, when that is at z = 0
            floor.add(model.geom("arena_floor").id)
        assert geomid[0] in floor
        assert 2.0 - depth == pytest.approx(terrain.heights[j, i], abs=1e-7)  # float32
        assert task.arena.floor_height(x, y) == pytest.approx(terrain.heights[j, i])


def test_terrain_shapes() -> None:
    hill = get_task("hill").arena
    assert hill.floor_height(0.0, 0.0) == pytest.approx(0.5)
    assert hill.floor_height(0.6, 0.0) == pytest.approx(0.5)
    assert hill.floor_height(1.3, 0.0) == pytest.approx(0.25)
    assert hill.floor_height(2.0, 0.0) == pytest.approx(0.0)
    arena = get_task("rough").arena
    rough = arena.terrain()
    assert rough.heights.min() == 0.0
    # the flat start is the floor plane; the height field begins where the bumps do
    assert rough.x[0] <= arena.flat_length < rough.x[1] and np.all(rough.heights[:, 0] == 0.0)
    assert (rough.y[0], rough.y[-1], rough.x[-1]) == (-1.0, 1.0, arena.length)
    assert arena.floor_height(0.5, 0.3) == 0.0
    band_max = [rough.heights[:, (rough.x > a) & (rough.x <= a + 2)].max() for a in (2, 6, 10)]
    assert band_max == sorted(band_max) and band_max[-1] <= 0.04


@pytest.mark.parametrize(("name", "plane_z"), [("rough", 0.0), ("hill", -TERRAIN_BASE),
                                               ("locomotion", 0.0)])
def test_the_floor_plane_is_the_flat_floor(name: str, plane_z: float) -> None:
    """The plane is the floor wherever the height field leaves it (the rough corridor's
    flat start), and lies out of reach under a height field that covers the whole floor."""
    model = build(get_task(name)).compile()
    assert model.geom("arena_floor").pos[2] == plane_z


def test_the_rough_start_rests_on_the_plane() -> None:
    task = get_task("rough")
    model = build(task).compile()
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, nstep=400)  # 2 s: fallen and at rest
    touching = {model.geom(int(g)).name for g in data.contact.geom[:data.ncon].ravel()}
    assert touching == {"arena_floor", ""}  # the probe's geom has no name
    assert data.body("probe").xpos[2] == pytest.approx(PROBE_HALF, abs=1e-3)


def test_are_exploration_layout() -> None:
    """ARE's scene: 8 diagonal walls in pairs about 0.6 m out on each axis, 8 short walls
    off the outer walls; the diagonals are open, the pairs' gaps narrow."""
    arena = ExplorationArena()
    assert arena.layout == "are"
    walls = arena.walls()
    obstacles = [w for w in walls if w.name.startswith("arena_obstacle")]
    assert len(walls) == 4 + 16 and len(obstacles) == 16
    assert {w.thickness for w in obstacles} == {ARE_OBSTACLE_THICKNESS}
    inner, edge = obstacles[:8], obstacles[8:]
    assert {w.length for w in inner} == {0.35} and {w.length for w in edge} == {0.25}
    assert [w.centre for w in inner] == [c for c, _ in ARE_INNER_WALLS]
    assert np.allclose([abs(math.cos(w.yaw)) for w in inner], math.sqrt(0.5))
    for w in edge:  # at right angles to the nearest outer wall, 0.725 to 0.975 m out
        along = np.array([math.cos(w.yaw), math.sin(w.yaw)])
        ends = np.abs(np.asarray(w.centre) + np.outer([-0.5, 0.5], along) * w.length)
        assert np.allclose(np.sort(ends.max(axis=1)), [0.725, 0.975])
    assert all(arena.extent.contains(w.corners(), margin=1e-9).all() for w in obstacles)

    def blocked(points: np.ndarray) -> bool:  # any point inside an obstacle's footprint
        for w in obstacles:
            c, s = math.cos(w.yaw), math.sin(w.yaw)
            local = (points - np.asarray(w.centre)) @ np.array([[c, -s], [s, c]])
            if np.any((np.abs(local[:, 0]) <= w.length / 2)
                      & (np.abs(local[:, 1]) <= w.thickness / 2 + 0.05)):  # a 10 cm robot
                return True
        return False

    ray = np.linspace(0.0, 0.95, 400)[:, None]
    for sx, sy in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
        assert not blocked(ray * np.array([sx, sy]))  # from the centre to a corner
    assert blocked(ray * np.array([1.0, 0.0]))  # along an axis, the walls' tips are met


def test_pinwheel_exploration_layout() -> None:
    arena = ExplorationArena(layout="pinwheel")
    walls = arena.walls()
    obstacles = [w for w in walls if w.name.startswith("arena_obstacle")]
    assert len(walls) == 4 + 18 and len(obstacles) == 18
    assert sorted({round(w.length, 6) for w in obstacles}) == [0.25, 0.35]
    inner = [w for w in obstacles if w.length == 0.35]
    assert np.allclose([np.hypot(*w.centre) for w in inner], 0.6)
    extent = arena.extent
    assert all(extent.contains(w.corners(), margin=1e-9).all() for w in obstacles)
    # obstacles leave passages: centre lines at least 0.1 m apart (plus the thickness)
    along = [0.5 * w.length * np.array([math.cos(w.yaw), math.sin(w.yaw)]) for w in obstacles]
    lines = [np.linspace(np.subtract(w.centre, a), np.add(w.centre, a), 60)
             for w, a in zip(obstacles, along, strict=True)]
    gaps = [np.linalg.norm(a[:, None] - b[None], axis=-1).min()
            for k, a in enumerate(lines) for b in lines[k + 1:]]
    assert min(gaps) - WALL_THICKNESS > 0.12


@pytest.mark.parametrize(("options", "match"), [({"layout": "maze"}, "are, pinwheel"),
                                                ({"floor_friction": 0.0}, "floor_friction")])
def test_bad_exploration_options_raise(options: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        ExplorationArena(**options)


def test_floor_friction_reaches_the_model() -> None:
    model = build(get_task("explore", floor_friction=3.0)).compile()
    assert model.geom("arena_floor").friction[0] == 3.0


def test_building_is_deterministic() -> None:
    for name in TASKS:
        assert build(get_task(name)).to_xml() == build(get_task(name)).to_xml()
    rough = get_task("rough").arena.terrain().heights
    assert not np.array_equal(rough, get_task("rough", seed=1).arena.terrain().heights)


def test_registry_and_task_definitions() -> None:
    assert {name: TASKS[name]().duration for name in TASKS} == {
        "explore": 1200.0, "locomotion": 240.0, "rough": 240.0, "hill": 120.0, "push": 240.0}
    assert all(get_task(name).name == name for name in TASKS)
    poses = {name: (TASKS[name]().start, TASKS[name]().yaw) for name in TASKS}
    assert poses == {"explore": ((0.0, 0.0), 0.0), "locomotion": ((0.5, 0.0), 0.0),
                     "rough": ((0.5, 0.0), 0.0), "hill": ((1.4, 1.4), -3 * math.pi / 4),
                     "push": ((0.5, 0.0), 0.0)}
    assert 0 <= get_task("hill").floor_height(1.4, 1.4) < 1e-3
    assert get_task("rough").floor_height(0.5, 0.0) == 0.0
    assert [name for name in TASKS if get_task(name).emitter] == ["push"]
    assert [name for name in TASKS if get_task(name).tracked] == ["push"]
    assert get_task("rough", seed=3, duration=10.0).arena.seed == 3
    assert get_task("push", cube_distance=1.0).arena.cube_x == 1.5
    assert arena_extent(get_task("locomotion")) == Extent(0.0, 12.0, -1.0, 1.0)
    with pytest.raises(ValueError, match="explore, locomotion, rough, hill, push"):
        get_task("swim")
    with pytest.raises(TypeError):
        get_task("hill", bogus=1)


@pytest.mark.parametrize("name", ["locomotion", "rough"])
def test_corridor_score_is_forward_progress(name: str) -> None:
    task = get_task(name)
    half = task.score(line((0.5, 0, 0), (6.0, 0.3, 0)))
    assert half.score == pytest.approx(0.5)
    assert half.summary["distance_m"] == pytest.approx(5.5)
    assert half.summary["final_position"] == pytest.approx([0.5, 0.65])
    assert task.score(line((0.5, 0, 0), (0.5, 0, 0))).score == 0.0  # still
    assert task.score(line((0.5, 0, 0), (0.1, 0.5, 0))).score == 0.0  # backwards only
    assert task.score(line((0.5, 0, 0), (30.0, 0, 0))).score == 1.0  # clipped
    there_and_back = Trajectory(times=[0, 1, 2], base=[[0.5, 0, 0], [2.7, 0, 0], [1, 0, 0]])
    assert task.score(there_and_back).score == pytest.approx(0.2)


def test_explore_counts_visited_cells() -> None:
    task = get_task("explore")
    cells = [(0, 0), (3, 4), (7, 7), (7, 0), (3, 4)]
    centres = [(-1 + 0.25 * (i + 0.5), -1 + 0.25 * (j + 0.5), 0.0) for i, j in cells]
    outside = [(1.5, 0.0, 0.0)]
    corner = [(1.0, 1.0, 0.0), (-1.0, -1.0, 0.0)]  # on the edge: cells (7, 7) and (0, 0)
    base = np.array(centres + outside + corner)
    result = task.score(Trajectory(times=np.arange(len(base)) * 0.1, base=base))
    grid = np.zeros((8, 8), bool)
    grid[tuple(np.array(sorted(set(cells))).T)] = True
    assert result.summary["cells_visited"] == 4
    assert result.score == 4 / 64
    assert result.summary["visited_grid"] == grid.tolist()
    assert task.score(line((0, 0, 0), (0, 0, 0), 1200)).score == 1 / 64
    x, y = np.meshgrid(np.linspace(-0.99, 0.99, 40), np.linspace(-0.99, 0.99, 40))
    sweep = np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], axis=1)
    assert task.score(Trajectory(times=np.arange(len(sweep)), base=sweep)).score == 1.0


def test_hill_score_is_the_rise_after_the_first_second() -> None:
    task = get_task("hill")
    t = np.arange(0.0, 120.05, 0.1)
    base = np.tile([1.4, 1.4, 0.05], (len(t), 1))
    base[t < 1.0, 2] += 1.0  # a bounce in the first second does not count
    base[:, 2] += np.clip(t - 10, 0, 50) * 0.0055  # climbs 0.275 m from t = 10 s to 60 s
    base[0, 2] = 0.05
    result = task.score(Trajectory(times=t, base=base))
    assert result.score == pytest.approx(0.5)
    assert result.summary["height_m"] == pytest.approx(0.275)
    base[:, 2] += 10.0 * (t >= 1.0)
    assert task.score(Trajectory(times=t, base=base)).score == 1.0
    base[1:, 2] -= 20.0  # falls: below the start
    assert task.score(Trajectory(times=t, base=base)).score == 0.0
    early = Trajectory(times=[0.0, 0.5], base=[[1.4, 1.4, 0], [1.4, 1.4, 1]])
    assert task.score(early).score == 0.0  # no sample after the first second


def test_push_score_is_the_cube_displacement() -> None:
    task = get_task("push")
    robot = line((0.5, 0, 0), (3.3, 0, 0))
    cube = line((1.0, 0, 0.05), (3.2, 0, 0.05)).base
    result = task.score(Trajectory(times=robot.times, base=robot.base, objects={EMITTER: cube}))
    assert result.score == pytest.approx(0.2)
    assert result.summary["object_distance_m"] == pytest.approx(2.2)
    assert result.summary["object_final_position"] == pytest.approx([3.2 / 12, 0.5])
    still = np.tile([1.0, 0.0, 0.05], (len(robot.times), 1))
    moving_robot = Trajectory(times=robot.times, base=robot.base, objects={EMITTER: still})
    assert task.score(moving_robot).score == 0.0
    with pytest.raises(ValueError, match=EMITTER):
        task.score(robot)


def test_scores_are_clipped_and_summaries_are_json() -> None:
    rng = np.random.default_rng(1)
    for name in TASKS:
        task = get_task(name)
        for _ in range(5):
            walk = np.cumsum(rng.normal(0, 2.0, (50, 3)), axis=0)
            result = task.score(Trajectory(times=np.arange(50.0), base=walk,
                                           objects={b: walk[::-1] for b in task.tracked}))
            assert 0.0 <= result.score <= 1.0
            assert all(0 <= v <= 1 for v in result.summary["final_position"])
            json.dumps(result.summary)


def test_trajectory_validation() -> None:
    with pytest.raises(ValueError, match="times"):
        Trajectory(times=[], base=np.zeros((0, 3)))
    with pytest.raises(ValueError, match="base"):
        Trajectory(times=[0.0, 1.0], base=np.zeros((2, 2)))
    with pytest.raises(ValueError, match="cube"):
        Trajectory(times=[0.0], base=np.zeros((1, 3)), objects={"cube": np.zeros((2, 3))})
    with pytest.raises(ValueError, match="non-finite"):
        Trajectory(times=[0.0], base=[[np.nan, 0, 0]])
