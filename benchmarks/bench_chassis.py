"""Chassis benchmark: time and soundness of the printed solid over random designs.

Run: ``python benchmarks/bench_chassis.py [--designs 200] [--seed 0]``. For random decoded
designs (the organs' faces as mounts) it prints the median and max time of
``chassis_solid`` (support, lattice mesh, one boolean for the holes, collision pieces), of
``support_cells`` and of the whole support rule; the collision box count against the voxel
count, the convex support pieces against the support cells, the largest volume error
against the analytic volume, and the share of designs whose solid passes every check
(watertight, consistent winding, one body, Euler number of the voxel grid's genus, volume
within 0.1 %, no overhang beyond 45 degrees off the bed, collision volume within 1 %).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import trimesh

from are_design import decode, random_genome
from are_design.chassis import (
    VOLUME_TOLERANCE,
    ChassisSolid,
    CollisionBox,
    chassis_solid,
    collision_volume,
    expected_euler_number,
)
from are_design.support import support_cells, underside

OVERHANG = np.cos(np.deg2rad(45.0 - 1e-6))


def overhang_area(mesh: trimesh.Trimesh) -> float:
    """Area (m^2) of faces facing down by less than 45 degrees from -z, off the bed."""
    on_bed = np.all(np.abs(mesh.triangles[:, :, 2]) < 1e-12, axis=1)
    return float(mesh.area_faces[(-mesh.face_normals[:, 2] > OVERHANG) & ~on_bed].sum())


def passes(solid: ChassisSolid, voxels: np.ndarray) -> bool:
    """Whether the solid passes every check of the chassis tests but the sampled ones."""
    mesh = solid.mesh
    union = collision_volume(solid.collision)
    return bool(mesh.is_watertight and mesh.is_winding_consistent and mesh.body_count == 1
                and mesh.euler_number == expected_euler_number(voxels)
                and abs(mesh.volume - solid.analytic_volume)
                <= VOLUME_TOLERANCE * solid.analytic_volume
                and overhang_area(mesh) == 0.0 and abs(union - mesh.volume) <= 0.01 * mesh.volume)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--designs", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    rng = np.random.default_rng(args.seed)
    designs = [decode(random_genome(rng)) for _ in range(args.designs)]
    mounts = [[(np.array(o.position), np.array(o.rotation)) for o in d.organs]
              for d in designs]
    for d, m in list(zip(designs, mounts, strict=True))[:10]:  # warm up caches and imports
        chassis_solid(d.voxels, d.voxel_size, m)

    times, support_times, rule_times, solids = [], [], [], []
    for d, m in zip(designs, mounts, strict=True):
        t = time.perf_counter()
        support_cells(d.voxels)
        support_times.append(time.perf_counter() - t)
        t = time.perf_counter()
        underside(d.voxels)
        rule_times.append(time.perf_counter() - t)
        t = time.perf_counter()
        solids.append(chassis_solid(d.voxels, d.voxel_size, m))
        times.append(time.perf_counter() - t)
    ms = np.array(times) * 1e3
    support_us = np.array(support_times) * 1e6
    rule_us = np.array(rule_times) * 1e6

    voxels = np.array([s.voxel_count for s in solids])
    boxes = np.array([sum(isinstance(p, CollisionBox) for p in s.collision) for s in solids])
    convex = np.array([len(s.collision) for s in solids]) - boxes
    cells = np.array([int(s.support.sum()) for s in solids])
    errors = np.array([abs(s.mesh.volume - s.analytic_volume) / s.analytic_volume
                       for s in solids])
    small = voxels <= 150
    ok = [passes(s, d.voxels) for s, d in zip(solids, designs, strict=True)]

    print(f"designs:            {args.designs} (seed {args.seed}), "
          f"{np.mean([len(m) for m in mounts]):.1f} mounts each on average")
    print(f"chassis_solid:      median {np.median(ms):.1f} ms, p90 {np.percentile(ms, 90):.1f} "
          f"ms, max {ms.max():.1f} ms (target: median well under 100 ms)")
    print(f"support_cells:      median {np.median(support_us):.0f} us, max "
          f"{support_us.max():.0f} us (target < 1 ms); the full rule (underside) median "
          f"{np.median(rule_us):.0f} us, max {rule_us.max():.0f} us")
    print(f"triangles:          median {np.median([len(s.mesh.faces) for s in solids]):.0f}")
    print(f"voxels:             median {np.median(voxels):.0f}, range {voxels.min()}-"
          f"{voxels.max()}")
    print(f"collision boxes:    median {np.median(boxes):.0f}, max {boxes.max()}; "
          f"boxes/voxels median {np.median(boxes / voxels):.3f}; designs with <= 150 voxels: "
          f"{small.sum()}, {voxels[small].mean():.0f} voxels -> {boxes[small].mean():.1f} boxes")
    print(f"support:            cells median {np.median(cells):.0f}, max {cells.max()}; "
          f"convex pieces {convex.sum()} for {cells.sum()} cells "
          f"({convex.sum() / max(cells.sum(), 1):.2f} per cell)")
    print(f"volume error:       max {errors.max():.1e} relative (tolerance "
          f"{VOLUME_TOLERANCE:.0e})")
    print(f"all checks pass:    {np.mean(ok):.1%} of designs")


if __name__ == "__main__":
    main()
