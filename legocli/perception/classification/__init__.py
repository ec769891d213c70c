"""Naming a detection's class (report ch. 5.2), three ways and their fusion.

* :mod:`~legocli.perception.classification.geometric`: class, pose and grasp from the geometry
  measured in the depth image, by fitting the catalogue's templates (:mod:`legocli.perception.fitting`).
* :mod:`~legocli.perception.classification.crops`, :mod:`~legocli.perception.classification.layout`,
  :mod:`~legocli.perception.classification.network`, :mod:`~legocli.perception.classification.cnn`:
  the learned classifier's input crops (both cameras), its layout, its torch network (for
  training), and running it with the shipped weights (``weights/brick_cnn.pt``, read by
  :mod:`~legocli.perception.classification.torchfile`) in numpy
  (:mod:`~legocli.perception.classification.forward`, exact products: the same bits everywhere).
* :mod:`~legocli.perception.classification.fusion`: which probabilities the configured classifier
  reports (``geometry``, ``cnn``, ``fused``).

Training and evaluating the CNN are tools above the mission: :mod:`legocli.learning`.
Nothing is imported here; a run never imports torch (only training does).
"""
