"""The repository stands on its own: no file refers to a path outside it.

A user's clone has nothing beside it, so a test, module or page that reads or cites a
folder beside the repository (the workspace's shared specification, or any path above
the repository) works only in the workspace it was written in. This walks every text
file of the checkout and resolves each relative path it mentions.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SKIPPED_DIRS = {".git", ".venv", "venv", "__pycache__", ".pytest_cache", ".ruff_cache",
                ".hypothesis", "site", "build", "dist", "node_modules"}
"""Folders that are not the project's files (caches, environments, build outputs)."""
RELATIVE_PATH = re.compile(r"(?<![\w.])((?:\.\./)+)([\w.\-]+(?:/[\w.\-]+)*)?")
"""A path that climbs: one or more ``../`` and what follows them."""
SHARED = "shar" + "ed"  # spelt in two, so that this file does not name what it looks for
WORKSPACE_NAMES = re.compile(rf"{SHARED}/(?:spec|reference|hooks)\b|/work/(?:{SHARED}|main)\b")
"""Names of the workspace this project was written in, which no user has."""
FILE_PARENTS = re.compile(r"__file__.*?\.parents\[(\d+)\]")
"""``Path(__file__)...parents[k]`` in Python: the (k + 1)-th folder above the file."""


def project_files() -> list[Path]:
    """Every file of the checkout outside caches and environments, as paths under ROOT."""
    files = []
    for path in ROOT.rglob("*"):
        rel = path.relative_to(ROOT)
        # rel == .git: a linked worktree's .git is a file, git's pointer to the checkout
        if path.is_file() and not SKIPPED_DIRS.intersection(rel.parts[:-1]) \
                and rel != Path(".git") \
                and not any(p.endswith(".egg-info") for p in rel.parts):
            files.append(rel)
    return sorted(files)


def outside_references(rel: Path, text: str) -> list[str]:
    """What ``text`` (the file ``rel``) mentions that lies outside the repository."""
    found = [m.group(0) for m in WORKSPACE_NAMES.finditer(text)]
    for match in RELATIVE_PATH.finditer(text):
        if match.group(1).count("../") > len(rel.parts) - 1:  # above ROOT from rel's folder
            found.append(match.group(0))
        elif match.group(2) and not (ROOT / rel.parent / match.group(0)).exists():
            found.append(match.group(0))  # a path beside the repository's own files
    if rel.suffix == ".py":
        found += [m.group(0) for m in FILE_PARENTS.finditer(text)
                  if int(m.group(1)) >= len(rel.parts)]
    return found


def test_no_file_refers_outside_the_repository() -> None:
    offenders = {}
    for rel in project_files():
        try:
            text = (ROOT / rel).read_text(encoding="utf-8")
        except (UnicodeDecodeError, OSError):
            continue  # binary data (pictures, compressed traces) cites nothing
        if rel == Path(__file__).relative_to(ROOT):
            continue  # this file names the patterns it looks for
        refs = outside_references(rel, text)
        if refs:
            offenders[str(rel)] = sorted(set(refs))
    assert not offenders, f"files that refer outside the repository: {offenders}"


@pytest.mark.parametrize(("rel", "text", "bad"), [
    ("docs/simulation.md", f"See `../{SHARED}/spec/simulation.md`.", True),
    ("docs/guide/index.md", "[home](../index.md)", False),
    ("docs/arenas.md", f"[tasks](../{SHARED}/tasks.md)", True),
    ("docs/index.md", "[out](../../elsewhere.md)", True),
    ("README.md", "see ../notes.txt", True),
    ("tests/are_sim/test_x.py", 'Path(__file__).resolve().parents[3] / "data"', True),
    ("tests/are_sim/test_x.py", 'Path(__file__).resolve().parents[1] / "data"', False),
    ("are_sim/x.py", f'"""As {SHARED}/reference/homeokinesis records."""', True),
])
def test_outside_references_are_found(rel: str, text: str, bad: bool) -> None:
    assert bool(outside_references(Path(rel), text)) is bad
