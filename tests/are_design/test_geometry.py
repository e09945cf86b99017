"""The geometry the robot's formats share (are_design.geometry, are_design.servos) and the
offscreen rendering default (are_design.offscreen)."""

from __future__ import annotations

import os
import subprocess
import sys

import mujoco
import numpy as np
import pytest
from hypothesis import example, given
from hypothesis import strategies as st
from scipy.spatial import ConvexHull
from scipy.spatial.transform import Rotation

from are_design.geometry import convex_hull, quaternion, rotation_between
from are_design.offscreen import DEFAULT_BACKEND, choose_backend
from are_design.robot_model import ConvexPiece, ModelError

unit_vectors = st.lists(st.floats(-1, 1), min_size=3, max_size=3).map(np.array).filter(
    lambda v: np.linalg.norm(v) > 0.1).map(lambda v: v / np.linalg.norm(v))


@given(unit_vectors, unit_vectors)
@example(np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, -1.0]))  # opposite
@example(np.array([0.0, 1.0, 1.0]) / np.sqrt(2),  # nearly opposite: 1 + cos = 9.3e-10
         np.array([4.31583728e-05, -0.707106781, -0.707106781]) / np.linalg.norm(
             [4.31583728e-05, -0.707106781, -0.707106781]))
def test_rotation_between_takes_one_direction_onto_another(a: np.ndarray,
                                                           b: np.ndarray) -> None:
    rotation = rotation_between(a, b)
    assert np.allclose(rotation @ a, b, atol=1e-9)
    assert np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-9)
    assert np.isclose(np.linalg.det(rotation), 1.0)


def _mujoco_quaternion(rotation: np.ndarray) -> np.ndarray:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rotation, float).ravel())
    return quat


def _rotations() -> list[np.ndarray]:
    """Random rotations, every rotation between signed axes (each branch of the
    conversion, half turns included), and slightly non-orthonormal matrices."""
    rng = np.random.default_rng(0)
    axes = [sign * axis for axis in np.eye(3) for sign in (1.0, -1.0)]
    found = list(Rotation.random(2000, random_state=1).as_matrix())
    found += [rotation_between(a, b) for a in axes for b in axes]
    found += [r + rng.normal(scale=1e-6, size=(3, 3)) for r in found[:500]]
    return [*found, np.zeros((3, 3)), -np.eye(3)]  # not rotations: the same answer still


def test_quaternion_is_mujocos() -> None:
    """The numpy conversion gives MuJoCo's mju_mat2Quat (the same arithmetic, in the same
    order: equal to the last bit on the MuJoCo this was written against)."""
    for rotation in _rotations():
        np.testing.assert_allclose(quaternion(rotation), _mujoco_quaternion(rotation),
                                   rtol=0, atol=1e-15, err_msg=str(rotation))


@given(st.lists(st.tuples(*[st.integers(-3, 3)] * 3), min_size=4, max_size=20, unique=True))
def test_convex_hull_is_a_closed_outward_solid_each_call_its_own(corners: list) -> None:
    points = np.array(corners, float) * 0.01
    piece = ConvexPiece(points)
    if np.linalg.matrix_rank(points[1:] - points[0]) < 3:
        with pytest.raises(ModelError, match=r"^piece 1: convex piece is flat"):
            convex_hull(piece, "piece 1")
        return
    first, again = convex_hull(piece, "piece 1"), convex_hull(ConvexPiece(points.copy()), "x")
    assert first.is_watertight and first.is_winding_consistent
    assert first.volume == pytest.approx(ConvexHull(points).volume, rel=1e-9)  # outward: > 0
    assert np.array_equal(first.faces, again.faces) and first.faces.flags.writeable
    assert not np.shares_memory(first.faces, again.faces)  # the cache is not handed out
    assert np.array_equal(first.vertices, again.vertices)


def test_convex_hull_refuses_too_few_points() -> None:
    with pytest.raises(ModelError, match=r"^base collision 2: .*at least 4 points"):
        convex_hull(ConvexPiece(np.zeros((3, 3))), "base collision 2")


def _run(code: str, **env: str | None) -> str:
    environ = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY")}
    environ.update({k: v for k, v in env.items() if v is not None})
    done = subprocess.run([sys.executable, "-c", code], env=environ, capture_output=True,
                          text=True, check=True)
    return done.stdout.strip()


def test_the_shared_geometry_loads_no_mujoco() -> None:
    """What the URDF and USD writers share with the MJCF builder needs no simulator."""
    code = ("import sys, are_design.geometry, are_design.servos, are_design.offscreen; "
            "print('mujoco' in sys.modules)")
    assert _run(code) == "False"


@pytest.mark.parametrize(("module", "chosen"), [
    ("are_design.mjspec", "None"),  # the MuJoCo builder chooses nothing
    ("are_design.offscreen", DEFAULT_BACKEND),
    ("are_sim", DEFAULT_BACKEND),
    ("exports", DEFAULT_BACKEND),
])
def test_headless_imports_choose_egl(module: str, chosen: str) -> None:
    code = f"import os, {module}; print(os.environ.get('MUJOCO_GL'))"
    assert _run(code) == chosen


@pytest.mark.parametrize(("environ", "expected"), [
    ({}, {"MUJOCO_GL": DEFAULT_BACKEND}),
    ({"DISPLAY": ":0"}, {"DISPLAY": ":0"}),  # a display: MuJoCo's own default
    ({"DISPLAY": ""}, {"DISPLAY": "", "MUJOCO_GL": DEFAULT_BACKEND}),
    ({"MUJOCO_GL": "osmesa"}, {"MUJOCO_GL": "osmesa"}),  # the user's choice wins
    ({"MUJOCO_GL": "glfw", "DISPLAY": ":1"}, {"MUJOCO_GL": "glfw", "DISPLAY": ":1"}),
])
def test_choose_backend(environ: dict[str, str], expected: dict[str, str]) -> None:
    assert choose_backend(environ) == expected.get("MUJOCO_GL")
    assert environ == expected


def test_a_users_backend_survives_the_imports() -> None:
    code = "import os, are_sim, exports; print(os.environ.get('MUJOCO_GL'))"
    assert _run(code, MUJOCO_GL="osmesa") == "osmesa"
    assert _run(code, DISPLAY=":0") == "None"
