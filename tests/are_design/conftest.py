"""Fixtures shared by the design tests."""

import pytest

from are_design import Catalogue


@pytest.fixture(scope="session")
def catalogue() -> Catalogue:
    return Catalogue.default()
