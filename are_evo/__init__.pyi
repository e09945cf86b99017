"""The subpackages and modules re-exported by are_evo, for type checkers; ``__init__.py``
loads them lazily."""

from . import campaign, downstream, evolution, executors, report

__all__ = ["campaign", "downstream", "evolution", "executors", "report"]
