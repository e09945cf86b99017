"""An Elman parameter file read (:mod:`are_sim.controllers.params_file`)."""

from __future__ import annotations

import numpy as np
import pytest

from are_design.errors import FormatError
from are_sim.controllers.params_file import parameter_vector


def test_a_list_or_an_object_with_params():
    assert np.array_equal(parameter_vector("[1, 2.5, -3]"), [1.0, 2.5, -3.0])
    assert np.array_equal(parameter_vector('{"params": [0.5]}'), [0.5])


@pytest.mark.parametrize("text", ['["a", "b"]', "[[1, 2]]", "[1, NaN]", '{"p": [1]}', "3",
                                  "not json"])
def test_anything_else_is_refused(text):
    with pytest.raises(FormatError):
        parameter_vector(text)
