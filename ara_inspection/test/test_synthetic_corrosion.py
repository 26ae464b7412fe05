import numpy as np
import pytest

from ara_inspection.synthetic_corrosion import SyntheticConfig, SyntheticConfigError, generate_batch


def test_same_seed_same_images_different_seed_different():
    a = generate_batch(3, seed=5, config=SyntheticConfig(size=(96, 64)))
    b = generate_batch(3, seed=5, config=SyntheticConfig(size=(96, 64)))
    c = generate_batch(3, seed=6, config=SyntheticConfig(size=(96, 64)))
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert not np.array_equal(a[0], c[0])


def test_shapes_and_rust_looks_like_rust():
    imgs, masks = generate_batch(24, seed=0, config=SyntheticConfig(size=(128, 96)))
    assert imgs.shape == (24, 96, 128, 3) and imgs.dtype == np.uint8
    assert masks.shape == (24, 96, 128) and masks.dtype == bool
    frac = masks.mean(axis=(1, 2))
    assert (frac == 0).any(), "some frames are rust-free"
    assert (frac > 0).sum() >= 12
    # rust is redder (R - B larger) and darker than the healthy steel of the same frames
    rust = imgs[masks].astype(float)
    healthy = imgs[~masks].astype(float)
    assert (rust[:, 0] - rust[:, 2]).mean() > 20
    assert rust.mean() < healthy.mean()


def test_rust_free_config_has_no_rust():
    _, masks = generate_batch(5, seed=1, config=SyntheticConfig(size=(64, 64), rust_free_prob=1.0))
    assert not masks.any()


@pytest.mark.parametrize("bad", [dict(size=(8, 64)), dict(max_patches=-1), dict(rust_free_prob=1.5)])
def test_bad_config(bad):
    with pytest.raises(SyntheticConfigError):
        generate_batch(1, config=SyntheticConfig(**bad))
