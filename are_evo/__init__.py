"""Evolution, downstream training, campaigns, reports and the command line of the ARE
toolkit.

Two subsystems with short public lists: :mod:`are_evo.evolution` (the loop, the worker,
a run's database, :func:`~are_evo.evolution.evolve`) and :mod:`are_evo.downstream`
(selection, novelty-CMA-ES, a training's database, :func:`~are_evo.downstream.train`);
above them :mod:`are_evo.campaign` (evolve, select, train per replicate),
:mod:`are_evo.report` and the command line (:mod:`are_evo.cli`); below them
:mod:`are_evo.executors` (where evaluations run). Each is imported on first use
(``lazy_loader``), so that ``are`` and its worker processes load only what a command needs.
"""

import lazy_loader

__getattr__, __dir__, __all__ = lazy_loader.attach_stub(__name__, __file__)
