"""Cost of classifying one brick with the brick CNN on one core: crops and network.

Usage: ``python benchmarks/bench_cnn_inference.py [--repeats N] [--weights PATH]``. With torch
limited to one thread, times (median and 95th percentile over ``--repeats`` runs):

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
import torch

from legocli.config import CamerasConfig
from legocli.learning.scenes import T_base_camera, camera_pose
from legocli.perception.camera import CameraModel
from legocli.perception.classification.cnn import CnnClassifier
from legocli.perception.classification.crops import CameraView

CROPS = Path(__file__).resolve().parent.parent / "tests" / "data" / "crops" / "crops.npz"
TARGET_MS = 5.0


def _times_ms(fn, repeats: int) -> np.ndarray:
    fn()  # warm-up: first calls allocate
    out = np.empty(repeats)
    for k in range(repeats):
        t0 = time.perf_counter()
        fn()
        out[k] = (time.perf_counter() - t0) * 1e3
    return out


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
    torch.set_num_threads(1)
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

    rows = [
        ("height maps, per look", _times_ms(look, max(10, args.repeats // 10))),
        ("crops (top + side)", _times_ms(lambda: (upper.top_crop(centre, 0.3), lower.side_crop(centre)), args.repeats)),
        ("network, 1 brick", _times_ms(lambda: classifier.predict(top[:1], side[:1]), args.repeats)),
        (
            "network, batch of 4, per brick",
            _times_ms(lambda: classifier.predict(batch_top, batch_side), args.repeats) / 4,
        ),
    ]
    for name, t in rows:
        print(f"{name:32s} median {np.median(t):6.3f} ms   p95 {np.percentile(t, 95):6.3f} ms")
    total = np.median(rows[1][1]) + np.median(rows[2][1])
    verdict = "within" if total <= TARGET_MS else "OVER"
    print(f"one brick, crops + network: {total:.3f} ms (median) on one thread, {verdict} the {TARGET_MS:g} ms target")


if __name__ == "__main__":
    main()
