"""Finding and measuring bricks in the upper camera's top view (report ch. 5.1).

:mod:`~legocli.perception.detection.segment` cuts the thresholded image into one blob per brick;
:mod:`~legocli.perception.detection.localize` back-projects each blob's pixels with their depth,
fits its footprint (:mod:`legocli.perception.fitting.footprint`) and returns a
:class:`~legocli.perception.detection.localize.Detection`: centre, yaw, sizes, height, profiles
and the samples the classifiers fit templates to.
"""
