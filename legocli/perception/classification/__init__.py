"""Naming a detection's class (report ch. 5.2), three ways and their fusion.

* :mod:`~legocli.perception.classification.geometric`: class, pose and grasp from the geometry
  measured in the depth image, by fitting the catalogue's templates (:mod:`legocli.perception.fitting`).
* :mod:`~legocli.perception.classification.crops`, :mod:`~legocli.perception.classification.cnn`:
  the learned classifier's input crops (both cameras), and running it with the shipped weights
  (``weights/brick_cnn.pt``). Its layout is data (:mod:`~legocli.perception.classification.layout`),
  built in torch to train (:mod:`~legocli.perception.classification.network`) and in numpy to run
  (:mod:`~legocli.perception.classification.forward`, weights read by
  :mod:`~legocli.perception.classification.torchfile`): a mission never imports torch.
* :mod:`~legocli.perception.classification.fusion`: which probabilities the configured classifier
  reports (``geometry``, ``cnn``, ``fused``).

Training and evaluating the CNN are tools above the mission: :mod:`legocli.learning`.
Nothing is imported here, so importing one module never pulls in the others.
"""
