"""The shapes fitted to a brick's back-projected points, shared by detection and classification.

* :mod:`~legocli.perception.fitting.footprint`: oriented rectangles (the footprint of a standing brick).
* :mod:`~legocli.perception.fitting.templates`: what the upper camera should see of each class in
  each resting pose (top-view templates rasterised from the meshes the simulator renders), and
  :mod:`~legocli.perception.fitting.template_cache`, which keeps them on disk between runs.
* :mod:`~legocli.perception.fitting.match`: how well a placed template explains a detection's samples.
* :mod:`~legocli.perception.fitting.posefit`, :mod:`~legocli.perception.fitting.hypotheses`,
  :mod:`~legocli.perception.fitting.verify`: sharpening placements with the rays that hit and
  missed, every placement of every template, and ray-cast views to settle ties.

Detection uses the templates too: a blob that is not a rectangle is kept whole when a lying or
tipped brick explains it. So this sits below both.
"""
