"""The only package that imports pybullet: scene, robot, cameras, grasp constraint, stepping.

pybullet's C module prints ``pybullet build time: ...`` when it is first imported, on every run and in
every sweep worker, even with ``--quiet``. Every module of this package imports pybullet after this
file ran, so importing it here once, with the native output silenced, keeps the banner out of every
output; later ``import pybullet`` statements find the loaded module.
"""

import sys

from legocli.sim.quiet import native_output_silenced

if "pybullet" not in sys.modules:
    with native_output_silenced():
        import pybullet  # noqa: F401 - loaded once, quietly, for the modules of this package
