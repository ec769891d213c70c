"""Cost of classifying one brick with the brick CNN on one core: crops and network.

Usage: ``python benchmarks/bench_cnn_inference.py [--repeats N] [--weights PATH]``. Times of the
run's forward pass (numpy, exact products: :mod:`legocli.perception.classification.forward`; no
torch), median and 95th percentile over ``--repeats`` runs, wall and CPU:

* turning both images of a look into height maps (once per look, whatever the number of bricks);
* cutting the top crop (upper camera) and the side crop (lower camera) of one brick;
* the network on one brick (batch of 1) and per brick in a batch of 4 (a full area at once).

The crops come from blank camera views (cutting costs the same whatever the pixels are); the
network runs on the stored test crops. The target is at most 5 ms per brick.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from legocli.config import CamerasConfig
from legocli.learning.scenes import T_base_camera, camera_pose
from legocli.perception.camera import CameraModel
from legocli.perception.classification.cnn import CnnClassifier
from legocli.perception.classification.crops import CameraView

CROPS = Path(__file__).resolve().parent.parent / "tests" / "data" / "crops" / "crops.npz"
TARGET_MS = 5.0


def _times_ms(fn, repeats: int) -> tuple[np.ndarray, np.ndarray]:
    """Wall and CPU times (ms) of ``repeats`` calls."""
    fn()  # warm-up: first calls allocate
    wall, cpu = np.empty(repeats), np.empty(repeats)
    for k in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall[k], cpu[k] = (time.perf_counter() - t0) * 1e3, (time.process_time() - c0) * 1e3
    return wall, cpu


def _blank_view(camera, mount: str) -> CameraView:
    """A view of an empty floor 1 m in front of the camera (the pixels do not change the cost)."""
    model = CameraModel.from_config(camera)
    T_world_camera = camera_pose((0.0, 0.0, 0.0), T_base_camera(mount))
    rgb = np.zeros((camera.height_px, camera.width_px, 3), np.uint8)
    depth = np.ones((camera.height_px, camera.width_px), np.float32)
    return CameraView.from_images(rgb, depth, model, T_world_camera)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=500)
    parser.add_argument("--weights", type=Path, default=None)
    args = parser.parse_args()
    cameras = CamerasConfig()
    upper, lower = _blank_view(cameras.upper, "upper"), _blank_view(cameras.lower, "lower")
    centre = (0.92, 0.03)
    classifier = CnnClassifier.load(args.weights)
    with np.load(CROPS) as data:
        top, side = data["crops"], data["side"]
    batch_top, batch_side = np.repeat(top[:1], 4, axis=0), np.repeat(side[:1], 4, axis=0)

    def look() -> None:
        _blank_view(cameras.upper, "upper")
        _blank_view(cameras.lower, "lower")

    batch = _times_ms(lambda: classifier.predict(batch_top, batch_side), args.repeats)
    rows = [
        ("height maps, per look", _times_ms(look, max(10, args.repeats // 10))),
        ("crops (top + side)", _times_ms(lambda: (upper.top_crop(centre, 0.3), lower.side_crop(centre)), args.repeats)),
        ("network, 1 brick", _times_ms(lambda: classifier.predict(top[:1], side[:1]), args.repeats)),
        ("network, batch of 4, per brick", (batch[0] / 4, batch[1] / 4)),
    ]
    for name, (wall, cpu) in rows:
        print(
            f"{name:32s} wall median {np.median(wall):6.3f} ms  p95 {np.percentile(wall, 95):6.3f} ms"
            f"   CPU median {np.median(cpu):6.3f} ms"
        )
    total = np.median(rows[1][1][0]) + np.median(rows[2][1][0])
    verdict = "within" if total <= TARGET_MS else "OVER"
    print(f"one brick, crops + network: {total:.3f} ms (median) on one thread, {verdict} the {TARGET_MS:g} ms target")


if __name__ == "__main__":
    main()
