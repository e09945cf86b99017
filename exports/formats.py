"""The names of a bundle's formats (:data:`exports.bundle.REGISTRY`, in its order), without
the writers: what ``are export --help`` shows loads no mesh library nor MuJoCo
(``tests/exports/test_bundle.py`` holds the two equal)."""

from __future__ import annotations

__all__ = ["FORMAT_NAMES"]

FORMAT_NAMES = ("stl", "urdf", "usd", "mjcf", "bom", "blueprint", "assembly")
"""What a bundle can hold (:data:`exports.bundle.FORMATS`)."""
