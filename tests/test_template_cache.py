"""The templates' cache file: what it gives back is what building gives, bit for bit; bad files are rebuilt."""

import numpy as np
import pytest

from legocli.perception.fitting import template_cache
from legocli.perception.fitting.templates import build_all_templates


def _same(a, b) -> bool:
    arrays = ("R_frame_brick", "t_frame_brick_m", "triangles_m")
    heights = ("top_m", "low_m", "high_m")
    scalars = ("rest", "pose", "size_long_m", "size_short_m", "top_m", "centre_uv_m", "spans_m")
    return (
        a.brick is b.brick
        and all(getattr(a, k) == getattr(b, k) for k in (*scalars, "rectangular", "turn_symmetric"))
        and all(np.array_equal(getattr(a, k), getattr(b, k)) for k in arrays)
        and all(np.array_equal(getattr(a.heights, k), getattr(b.heights, k)) for k in heights)
        and a.heights.origin_uv_m == b.heights.origin_uv_m
        and all(getattr(a, k).dtype == getattr(b, k).dtype for k in arrays)
    )


@pytest.fixture(scope="module")
def built():
    return build_all_templates()


def test_a_cached_template_is_the_built_one_bit_for_bit(tmp_path, monkeypatch, built):
    monkeypatch.setenv("LEGOCLI_CACHE_DIR", str(tmp_path))
    calls = []
    first = template_cache.load_or_build(lambda: calls.append(1) or built)
    files = list(tmp_path.glob("templates-*.npz"))
    assert calls == [1] and len(files) == 1 and first is built
    cached = template_cache.load_or_build(lambda: pytest.fail("built again despite the cache"))
    assert len(cached) == len(built) == 36
    assert all(_same(a, b) for a, b in zip(cached, built, strict=True))
    assert not list(tmp_path.glob(".templates-*"))  # no temporary file left


def test_a_damaged_file_is_rebuilt_and_off_writes_nothing(tmp_path, monkeypatch, built):
    monkeypatch.setenv("LEGOCLI_CACHE_DIR", str(tmp_path))
    path = tmp_path / f"templates-{template_cache.cache_key()}.npz"
    path.write_bytes(b"not an npz file")
    assert template_cache.load_or_build(lambda: built) is built
    assert len(template_cache.load_or_build(lambda: pytest.fail("not read back"))) == 36
    monkeypatch.setenv("LEGOCLI_CACHE_DIR", "off")
    assert template_cache.cache_folder() is None
    assert template_cache.load_or_build(lambda: built) is built


def test_an_unwritable_folder_only_costs_the_build(tmp_path, monkeypatch, built):
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    monkeypatch.setenv("LEGOCLI_CACHE_DIR", str(blocker / "cache"))
    assert template_cache.load_or_build(lambda: built) is built


def test_the_key_follows_the_code(monkeypatch, tmp_path):
    key = template_cache.cache_key()
    assert key == template_cache.cache_key() and len(key) == 24
    package = tmp_path / "legocli"
    package.mkdir()
    (package / "a.py").write_text("x = 1\n")
    monkeypatch.setattr(template_cache, "_PACKAGE", package)
    one = template_cache.cache_key()
    (package / "a.py").write_text("x = 2\n")
    assert template_cache.cache_key() != one != key
