"""Evolution, runs, downstream training, reports and the command line of the ARE toolkit.

The public names, listed in ``__init__.pyi``, are imported on first use (``lazy_loader``),
so that ``are`` and its worker processes load only the modules a command needs (the
report alone pulls in matplotlib and scipy.stats, a run's database neither MuJoCo nor the
mesh libraries).
"""

import lazy_loader

__getattr__, __dir__, __all__ = lazy_loader.attach_stub(__name__, __file__)
