"""Hand-built designs for the mounting-order tests, and an independent corridor checker.

The checker does not use ``PlacedShapes`` or the overlap module: it places each catalogue
shape's box with the organ's rotation matrix, extrudes its footprint upwards, and tests
points sampled on the *built* solids (the RobotModel's meshes) against it.
"""

import json
from importlib import resources

import numpy as np

from are_design import Catalogue, Design
from are_design.grid import GRID_X, GRID_Y, GRID_Z, HEAD_COLUMN
from are_design.organs import make_organ

VOXEL = 0.0198


def corridor_boxes(organ, catalogue):
    """Robot-frame corridor boxes (lo, hi) of an organ: each shape's box, top upwards."""
    rotation = np.array(organ.rotation)
    boxes = []
    for shape in catalogue.components[organ.type].shapes:
        centre = np.array(organ.position) + rotation @ np.array(shape.centre)
        half = np.abs(rotation) @ shape.half_extents()
        lo, hi = centre - half, centre + half
        boxes.append((np.array([lo[0], lo[1], hi[2]]), np.array([hi[0], hi[1], np.inf])))
    return boxes


def organ_points(model, index, rng, n=3000):
    """Points on the surfaces of organ ``index``'s built solids, robot frame."""
    poses = model.link_poses()
    points = []
    for name in model.organs[index].links:
        for visual in model.link(name).visuals:
            pts, _ = visual.mesh.sample(n, return_index=True, seed=rng.integers(2**31))
            pts = np.vstack([pts, visual.mesh.vertices])
            pose = poses[name]
            points.append(pts @ pose[:3, :3].T + pose[:3, 3])
    return np.vstack(points)


def crossings(design, model, catalogue, *, margin=5e-4, seed=0):
    """Pairs (a, b): a point of organ b lies inside organ a's corridor, ``margin`` deep."""
    rng = np.random.default_rng(seed)
    points = [organ_points(model, k, rng) for k in range(len(design.organs))]
    pairs = set()
    for a, organ in enumerate(design.organs):
        for lo, hi in corridor_boxes(organ, catalogue):
            for b, pts in enumerate(points):
                if b != a and np.any(np.all((pts > lo + margin) & (pts < hi - margin), axis=1)):
                    pairs.add((a, b))
    return pairs


def hook_catalogue():
    """The shipped catalogue with a 'hooked' castor: its housing hangs below the connector
    (joined by a stem), so two of them facing each other each reach under the other."""
    doc = json.loads(resources.files("are_design").joinpath("data/components.json").read_text())
    doc["components"]["castor"]["links"][0]["shapes"] = [
        {"kind": "box", "centre": [0, -0.024, 0.032], "size": [0.006, 0.008, 0.006]},
        {"kind": "box", "centre": [0, -0.036, 0.045], "size": [0.018, 0.018, 0.030]},
        {"kind": "sphere", "centre": [0, -0.049, 0.045], "radius": 0.005,
         "floor_contact": True},
    ]
    return Catalogue.from_json(json.dumps(doc))


def hook_design():
    """Two hooked castors across a 4-voxel notch, offset by one voxel: each one's housing
    lies under the other's connector, so neither can be mounted first."""
    voxels = ((np.abs(GRID_X) <= 5) & (np.abs(GRID_Y) <= 5) & (GRID_Z <= -2) & ~HEAD_COLUMN
              & ~((GRID_X >= 3) & (GRID_Y >= -2) & (GRID_Y <= 1)))
    organs = (make_organ("castor", (4, -3, -2), (0, 1), VOXEL),
              make_organ("castor", (5, 2, -2), (0, -1), VOXEL))
    return Design(voxels, organs, (), VOXEL, False, "no wheel and no limb", {})


def blocked_design():
    """A wheel with a voxel above it (on a column beside its face): its corridor crosses
    the printed chassis."""
    voxels = ((np.abs(GRID_X) <= 4) & (np.abs(GRID_Y) <= 4) & (GRID_Z <= -3) & ~HEAD_COLUMN)
    for x, y, z in ((4, 0, -2), (4, 0, -1), (4, 0, 0), (5, 0, 0)):
        voxels[x + 5, y + 5, z + 5] = True
    organ = make_organ("wheel", (4, 0, -4), (1, 0), VOXEL)
    return Design(voxels, (organ,), (), VOXEL, True, "", {})
