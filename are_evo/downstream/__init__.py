"""Downstream of evolution: the selection of a run's diverse good designs (fitness against
sparsity, three picks), novelty-CMA-ES, the worker that scores a controller, a training's
database and the training as one library call (:func:`train`).

The public names, listed in ``__init__.pyi``, are imported on first use (``lazy_loader``):
reading a training's database loads neither MuJoCo nor the mesh libraries.
"""

import lazy_loader

__getattr__, __dir__, __all__ = lazy_loader.attach_stub(__name__, __file__)
