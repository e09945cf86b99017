"""Morpho-evolution: the asynchronous loop (ask/tell), the worker that scores a design, a
run's database and the run as one library call (:func:`evolve`).

The public names, listed in ``__init__.pyi``, are imported on first use (``lazy_loader``):
reading a run's database loads neither MuJoCo nor the mesh libraries.
"""

import lazy_loader

__getattr__, __dir__, __all__ = lazy_loader.attach_stub(__name__, __file__)
