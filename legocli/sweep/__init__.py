"""Sweeps: many seeds of one assignment, run in worker processes, aggregated into one table.

Modules: :mod:`~legocli.sweep.job` (what a worker gets and returns), :mod:`~legocli.sweep.episode`
(the real per-seed function), :mod:`~legocli.sweep.fakes` (a fake one for tests and benchmarks),
:mod:`~legocli.sweep.spec` (what runs: the cells of a ``--grid`` times the seeds),
:mod:`~legocli.sweep.core` (the scheduling loop: timeouts, resume, Ctrl-C),
:mod:`~legocli.sweep.executor_base` (the executors' interface), :mod:`~legocli.sweep.executors`
(local process pool; dask and ray in their own modules, optional extras),
:mod:`~legocli.sweep.aggregate` (pure statistics), :mod:`~legocli.sweep.plot` (sweep.png),
:mod:`~legocli.sweep.command` (the ``legocli sweep`` click command). Nothing heavy is imported
here, so ``legocli --help`` stays fast.
"""
