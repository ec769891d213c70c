"""Training and evaluating the learned brick classifier: tools above the mission, like the sweep.

:mod:`~legocli.learning.dataset` (crops of worlds sampled as the missions sample them, rendered by
the simulator), :mod:`~legocli.learning.scenes` (stop poses and camera poses of those renders),
:mod:`~legocli.learning.train`, :mod:`~legocli.learning.workflow` (``train-classifier``'s steps),
:mod:`~legocli.learning.evaluate` (the three classifiers on unseen worlds, through the mission's
own :func:`legocli.perception.perceive`), :mod:`~legocli.learning.metrics` and the CLI commands in
:mod:`~legocli.learning.command`. The run-time side (crops, network, weights, fusion) is part of
perception: :mod:`legocli.perception.classification`.
"""
