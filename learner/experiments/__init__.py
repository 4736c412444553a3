"""Reproductions of the paper's section III-B: Table I and Figures 4-9, `parlance experiment NAME`.

Simulated teachers (:mod:`learner.teacher`) speak words drawn from a speech database
(``speech.source.DatabaseSource``); the measure is the paper's, q(ξ*), the normalised likelihood
of the taught task after every iteration, mean and standard error over runs with different
start and goal states.

- :mod:`~learner.experiments.specs`: what each experiment runs (curves as
  ``learner.simulation.RunConfig``) and what the paper reports for it.
- :mod:`~learner.experiments.runner`: runs every curve x run through joblib (any backend: loky
  processes by default, Dask or Ray on a cluster), with seeds that make a run a function of
  (seed, run index, configuration) so that curves are compared on the same start and goal.
- :mod:`~learner.experiments.report`: curves.csv, table.csv, the PNG plot and summary.md.
- :mod:`~learner.experiments.cli`: the ``experiment`` subcommand (``register(sub)``).

This is the imperative shell around the learner: the only part of ``learner`` that writes files.
"""
