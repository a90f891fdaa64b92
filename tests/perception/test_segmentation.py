import numpy as np
import pytest

from instructo.perception import NAMED_COLORS, ColorWindow
from instructo.perception.segmentation import color_mask, regions


def image_with(patches: dict[tuple[int, int], tuple[float, float, float]], size: int = 40) -> np.ndarray:
    """A grey image with 8 x 8 patches of the given RGB at the given top-left corners."""
    image = np.full((size, size, 3), 110, np.uint8)
    for (row, col), rgb in patches.items():
        image[row : row + 8, col : col + 8] = np.asarray(rgb) * 255
    return image


def test_each_brick_color_is_found_and_only_its_own_patch():
    names = list(NAMED_COLORS)[:6]
    image = image_with({(2, 2 + 6 * i): NAMED_COLORS[n] for i, n in enumerate(names)}, size=60)
    for i, name in enumerate(names):
        mask = color_mask(image, NAMED_COLORS[name], ColorWindow())
        _, cols = np.nonzero(mask)
        assert mask.sum() > 0 and set(cols // 6) <= {i, i + 1}, name


def test_shading_keeps_the_hue_so_dark_and_bright_faces_count():
    red = np.asarray(NAMED_COLORS["red"])
    image = image_with({(4, 4): tuple(red * 0.45), (4, 20): tuple(np.minimum(red + 0.1, 1.0))})
    assert len(regions(color_mask(image, NAMED_COLORS["red"], ColorWindow()), 10)) == 2


def test_hues_near_360_wrap_around_to_red():
    image = image_with({(4, 4): (0.85, 0.1, 0.2)})  # hue about 353 degrees
    assert color_mask(image, NAMED_COLORS["red"], ColorWindow()).sum() == 60  # the opening rounds 4 corners


def test_regions_are_largest_first_and_specks_are_dropped():
    mask = np.zeros((30, 30), bool)
    mask[1:9, 1:9] = True
    mask[12:26, 12:26] = True
    mask[28, 28] = True
    found = regions(mask, 5)
    assert [r.area for r in found] == [196, 64]
    assert found[0].bbox == (12, 12, 14, 14) and found[0].centroid == pytest.approx((18.5, 18.5))


def test_a_grey_color_cannot_be_segmented_by_hue():
    with pytest.raises(ValueError, match="too unsaturated"):
        color_mask(image_with({}), (0.5, 0.5, 0.5), ColorWindow())
