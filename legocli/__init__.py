"""legocli: a headless batch simulator of a mobile manipulator that tidies up LEGO bricks."""

import os

# One BLAS thread, set before anything loads numpy or OpenCV (each bundles its own OpenBLAS, whose
# worker thread spins after every call): the run's matrices are small, so the workers only burned
# about 3 s of CPU on the other core per default run (1.6 s numpy's, 1.3 s OpenCV's), which a
# sweep's second worker needs. Results are the same bit for bit. A value the user set is kept.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

__version__ = "0.1.0"
