import os

import cv2
import numpy as np
import pytest
from ara_inspection_testutil import ASBIR, needs_data, write_dataset

from ara_inspection.corrosion_data import (
    KIND_HEAVY,
    KIND_RUST_FREE,
    KIND_SMALL,
    DatasetError,
    Frame,
    ImageFormatError,
    MaskCopyError,
    MaskFormatError,
    check_image,
    check_mask,
    list_images,
    load_dataset,
    read_image,
    read_mask,
    split_by_blocks,
)
from ara_inspection.synthetic_corrosion import SyntheticConfig, generate_batch


def _rgb(h=32, w=48, seed=0):
    return np.random.default_rng(seed).integers(0, 256, (h, w, 3), dtype=np.uint8)


@pytest.mark.parametrize(
    "img, err, match",
    [
        (np.zeros((0, 10, 3), np.uint8), ImageFormatError, "zero-size"),
        (np.full((20, 20), 128, np.uint8), ImageFormatError, "grayscale"),
        (np.full((20, 20, 1), 128, np.uint8), ImageFormatError, "grayscale"),
        (np.full((20, 20, 3), 128, np.uint16), ImageFormatError, "uint8"),
        (np.full((20, 20, 2), 128, np.uint8), ImageFormatError, "3 colour channels"),
        ((np.random.default_rng(0).random((20, 20, 3)) > 0.5).astype(np.uint8), MaskCopyError, "0/1"),
    ],
)
def test_bad_images_get_clear_errors(img, err, match):
    with pytest.raises(err, match=match):
        check_image(img)


def test_image_identical_to_its_mask_is_refused():
    m = np.zeros((20, 30), np.uint8)
    m[5:10, 5:10] = 255
    img = np.stack([m] * 3, axis=2)
    with pytest.raises(MaskCopyError, match="identical to its mask"):
        check_image(img, mask=m)
    # a mask stored as 0/1 and an image that is its 0/255 rendering: also a copy
    with pytest.raises(MaskCopyError):
        check_image(img, mask=(m > 0).astype(np.uint8))
    check_image(_rgb(20, 30), mask=m)  # a real photograph passes


def test_check_mask_accepts_1_and_255_and_refuses_grey_levels():
    assert check_mask(np.array([[0, 1], [1, 0]], np.uint8)).sum() == 2
    assert check_mask(np.array([[0, 255], [255, 0]], np.uint8)).sum() == 2
    assert check_mask(np.stack([np.array([[0, 255]], np.uint8)] * 3, axis=2)).sum() == 1
    with pytest.raises(MaskFormatError, match="not binary"):
        check_mask(np.array([[0, 128]], np.uint8))
    with pytest.raises(MaskFormatError, match="differs"):
        check_mask(np.zeros((4, 4), np.uint8), shape=(5, 4))


def test_read_image_file_errors(tmp_path):
    (tmp_path / "empty.png").write_bytes(b"")
    with pytest.raises(ImageFormatError, match="zero-size"):
        read_image(tmp_path / "empty.png")
    (tmp_path / "garbage.png").write_bytes(b"\x89PNG not really" * 20)
    with pytest.raises(ImageFormatError, match="not a readable"):
        read_image(tmp_path / "garbage.png")
    cv2.imwrite(str(tmp_path / "grey.png"), np.full((10, 10), 100, np.uint8))
    with pytest.raises(ImageFormatError, match="grayscale"):
        read_image(tmp_path / "grey.png")
    img = _rgb()
    cv2.imwrite(str(tmp_path / "ok.png"), img[..., ::-1])
    assert np.array_equal(read_image(tmp_path / "ok.png"), img)  # RGB order preserved


def test_loader_refuses_a_mask_copy_in_the_folder(tmp_path):
    imgs, masks = generate_batch(3, seed=1, config=SyntheticConfig(size=(64, 64)))
    root = write_dataset(tmp_path, imgs, masks)
    assert len(load_dataset(root)) == 3
    m = masks[1].astype(np.uint8)
    cv2.imwrite(str(root / "images" / "frame_0001.png"), np.stack([m] * 3, axis=2))
    with pytest.raises(MaskCopyError, match="frame_0001"):
        load_dataset(root)


def test_loader_folder_errors(tmp_path):
    with pytest.raises(DatasetError, match="images/ and masks/"):
        load_dataset(tmp_path)
    imgs, masks = generate_batch(2, seed=2, config=SyntheticConfig(size=(64, 64)))
    root = write_dataset(tmp_path, imgs, masks)
    (root / "masks" / "frame_0001.png").unlink()
    with pytest.raises(DatasetError, match="no mask"):
        load_dataset(root)


def _fake_frames(tmp_path, fractions):
    """Frames whose masks have the given rust fractions (images are random colour)."""
    imgs, masks = [], []
    for i, f in enumerate(fractions):
        m = np.zeros((32, 32), bool)
        m.flat[: int(round(f * 1024))] = True
        imgs.append(_rgb(32, 32, i))
        masks.append(m)
    return load_dataset(write_dataset(tmp_path, imgs, masks))


def test_split_is_contiguous_with_guard_frames_and_covers_every_kind(tmp_path):
    fr = [0.0] * 16 + [0.02] * 16 + [0.4] * 16 + [0.03] * 16
    frames = _fake_frames(tmp_path, fr)
    sp = split_by_blocks(frames, n_blocks=8, guard=2)
    kinds = {b.kind for b in sp.val_blocks}
    assert kinds == {KIND_RUST_FREE, KIND_SMALL, KIND_HEAVY}
    for b in sp.val_blocks:  # every validation block is a contiguous range
        assert set(range(b.start, b.stop)) <= set(sp.val)
    assert not set(sp.train) & set(sp.val)
    for i in sp.train:  # no training frame within `guard` frames of a validation frame
        assert all(abs(i - v) > 2 for v in sp.val)
    assert sorted(sp.train + sp.val + sp.dropped) == list(range(len(frames)))


def test_split_refuses_bad_blocks(tmp_path):
    frames = _fake_frames(tmp_path, [0.0, 0.1, 0.2, 0.0])
    with pytest.raises(DatasetError):
        split_by_blocks(frames, n_blocks=8)
    with pytest.raises(DatasetError, match="out of range"):
        split_by_blocks(frames, n_blocks=2, val_blocks=[5])


@needs_data
def test_real_data_loads_and_splits_by_blocks(tmp_path):
    files = list_images(ASBIR / "images")
    assert len(files) == 148 and [f.name for f in files] == sorted(f.name for f in files)
    masks = [read_mask(ASBIR / "masks" / f.name, shape=(480, 640)) for f in files]
    frames = [
        Frame(name=f.name, index=i, image=np.zeros((1, 1, 3), np.uint8), mask=m)
        for i, (f, m) in enumerate(zip(files, masks))
    ]
    rust = np.mean([f.rust_fraction for f in frames])
    assert 0.02 < rust < 0.1  # "about 5 % of the pixels"
    assert sum(not m.any() for m in masks) == 53  # "53 masks are empty"
    sp = split_by_blocks(frames)
    assert {b.kind for b in sp.val_blocks} == {KIND_RUST_FREE, KIND_SMALL, KIND_HEAVY}
    assert len(sp.train) > 80
    # the loader itself on a few real frames (images decoded and checked against their masks)
    (tmp_path / "images").mkdir()
    (tmp_path / "masks").mkdir()
    for f in files[110:113]:
        os.symlink(f, tmp_path / "images" / f.name)
        os.symlink(ASBIR / "masks" / f.name, tmp_path / "masks" / f.name)
    loaded = load_dataset(tmp_path, size=(320, 256))
    assert [fr.image.shape for fr in loaded] == [(256, 320, 3)] * 3 and all(fr.mask.any() for fr in loaded)
