"""Traces of runs: MCAP files that Foxglove opens, and ``legocli replay``.

A run's ``trace.mcap`` holds JSON messages whose JSON Schemas carry Foxglove's well-known names
(:mod:`legocli.trace.schemas`), zstd-compressed, timed in simulated nanoseconds:

=============================  ===========================  ===========================================
topic                          schema                       content
=============================  ===========================  ===========================================
``/tf``                        foxglove.FrameTransforms     true poses: world -> base_link -> links,
                                                            fixed frames, world -> brick_<i>
``/scene``                     foxglove.SceneUpdate         areas, baskets, graph edges, true bricks,
                                                            brick estimates, planned paths
``/camera/<name>/image``       foxglove.CompressedImage     PNG/JPEG at every look
``/camera/<name>/calibration`` foxglove.CameraCalibration   pinhole intrinsics at every look
``/events``                    foxglove.Log                 mission events (name = event kind)
``/joint_states``              foxglove.JointStates         joint positions
``/base/pose``                 foxglove.PoseInFrame         the robot's estimate of its base pose
``/base/pose_error``           legocli.PoseError            estimate against truth (10 Hz, for plots)
``/kpi``                       legocli.Kpi                  KPIs and summary, once at the end
=============================  ===========================  ===========================================

Metadata record ``legocli``: version, config (JSON), seed, assignment, command, map path; attachments
``map.txt`` and ``world.json``. The channels are defined once (:mod:`~legocli.trace.channels`) for
the file and for the live server. Writing: :mod:`~legocli.trace.recorder` (over
:mod:`~legocli.trace.writer`); live: :mod:`~legocli.trace.live`; reading:
:mod:`~legocli.trace.reader`; ``replay``: :mod:`~legocli.trace.command`; the Foxglove layout:
:mod:`~legocli.trace.layout`.
"""
