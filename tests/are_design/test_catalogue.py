"""The catalogue imports no mesh library: decoding a genome (which checks the voxel
size against :meth:`~are_design.catalogue.Catalogue.voxel_size_range`) loads neither
manifold3d nor trimesh; the mount holes and the placed shapes it needs are numpy only."""

import pytest

from are_design.catalogue import default_catalogue
from are_design.mount_holes import MountHoles


def test_decoding_imports_no_mesh_library(loaded_after):
    code = ("import numpy as np\n"
            "from are_design import decode, random_genome\n"
            "decode(random_genome(np.random.default_rng(1)))")
    assert loaded_after(code, ("manifold3d", "trimesh", "mujoco", "are_design.chassis")) == []


def test_the_smallest_voxel_is_the_mount_holes():
    smallest, largest = default_catalogue().voxel_size_range()
    assert smallest == pytest.approx(MountHoles().smallest_voxel) == pytest.approx(0.0184)
    assert largest == pytest.approx(0.90909, rel=1e-4)
