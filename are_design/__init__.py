"""Design pipeline of the ARE toolkit: CPPN genome -> repress rules -> ``Design``.

Pure functions and frozen data; imports nothing from the other packages.

The public names, listed in ``__init__.pyi``, are imported on first use (``lazy_loader``),
so that importing one light module (``are_design.print_profiles``) does not load the mesh
libraries.
"""

import lazy_loader

__getattr__, __dir__, __all__ = lazy_loader.attach_stub(__name__, __file__)
