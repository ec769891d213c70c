"""A learned brick classifier: a small torch CNN on upper-camera crops, fused with the geometric one.

Run-time side (used by a mission): :mod:`~legocli.learning.crop` (cutting crops from a top view),
:mod:`~legocli.learning.model` (the network), :mod:`~legocli.learning.infer` (loading the shipped
weights, predicting, fusing with the geometric scores). Tool side (above the mission, like the
sweep): :mod:`~legocli.learning.dataset` (crops rendered by the simulator),
:mod:`~legocli.learning.train`, :mod:`~legocli.learning.evaluate` and the CLI commands in
:mod:`~legocli.learning.command`.
"""
