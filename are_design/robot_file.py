"""A robot file: a design document, or a genome to decode into one.

Every command and example that takes "a genome or a design file" reads it here: a JSON
object whose ``format`` is ``are-design`` is a :class:`~are_design.design.Design`; any
other text is read as a :class:`~are_design.genome.Genome` and decoded.
"""

from __future__ import annotations

from pathlib import Path

from are_design.catalogue import Catalogue
from are_design.decode import decode
from are_design.design import Design
from are_design.errors import FormatError
from are_design.genome import Genome
from are_design.grid import DEFAULT_VOXEL_SIZE
from are_design.jsonio import bounded_text, load_json

DESIGN_FORMAT = "are-design"
"""The ``format`` field of a design document."""


def is_design_document(text: str) -> bool:
    """Whether ``text`` is a JSON object with ``"format": "are-design"`` (within the
    limits of :func:`are_design.jsonio.load_json`; text beyond them is not)."""
    if not text.lstrip().startswith("{"):
        return False
    try:
        return _is_design(load_json(text))
    except FormatError:
        return False


def _is_design(doc: object) -> bool:
    return isinstance(doc, dict) and doc.get("format") == DESIGN_FORMAT


def robot_from_json(text: str, *, voxel_size: float = DEFAULT_VOXEL_SIZE,
                    catalogue: Catalogue | None = None) -> tuple[Design, Genome | None]:
    """The design a robot file's text describes.

    The text is parsed once, by :func:`are_design.jsonio.load_json` (size and nesting
    limits); a design document is checked by :meth:`Design.from_dict
    <are_design.design.Design.from_dict>` against ``catalogue``'s rules.

    Args:
        text: a design document, or a genome document.
        voxel_size: voxel edge (m) a genome is decoded with (a design has its own).
        catalogue: the components a genome is decoded with, and a design is checked
            against (default: the shipped ones).

    Returns:
        (design, genome): the genome is None for a design document.

    Raises:
        FormatError: the text is neither document, or a design breaks a rule (the message
            says what is wrong).
        ValueError: a voxel size the decoder refuses (the message gives the range).
    """
    doc = load_json(text, allow_nan=True)  # both readers refuse a non-finite number by name
    if _is_design(doc):
        return Design.from_dict(doc, catalogue=catalogue), None
    genome = Genome.from_dict(doc)
    return decode(genome, voxel_size=voxel_size, catalogue=catalogue), genome


def load_robot(path: str | Path, *, voxel_size: float = DEFAULT_VOXEL_SIZE,
               catalogue: Catalogue | None = None) -> tuple[Design, Genome | None]:
    """Read a robot file (see :func:`robot_from_json` for the arguments and results).

    Raises:
        OSError: the file cannot be read.
        FormatError, ValueError: as :func:`robot_from_json`, or a file larger than any
            robot file (read with a bound, :func:`are_design.jsonio.bounded_text`).
    """
    return robot_from_json(bounded_text(path), voxel_size=voxel_size,
                           catalogue=catalogue)
