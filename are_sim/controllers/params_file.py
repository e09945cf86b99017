"""An Elman controller's parameter file: what ``are train`` writes for each job
(``TRAIN_DIR/trained/<robot>-<task>.params.json``) and ``are sim --controller elman
--params FILE`` reads."""

from __future__ import annotations

import numpy as np

from are_design.errors import FormatError
from are_design.jsonio import load_json


def parameter_vector(text: str) -> np.ndarray:
    """The parameters of a parameter file's text: a JSON list of finite numbers (or an
    object ``{"params": [...]}``).

    Raises:
        FormatError: anything else (or JSON beyond :func:`are_design.jsonio.load_json`'s
            limits).
    """
    values = load_json(text)
    if isinstance(values, dict):
        values = values.get("params")
    try:
        vector = np.asarray(values, dtype=float) if isinstance(values, list) else None
    except (TypeError, ValueError):
        vector = None
    if vector is None or vector.ndim != 1 or not np.all(np.isfinite(vector)):
        raise FormatError("expected a JSON list of finite numbers (or {\"params\": [...]})")
    return vector
