import numpy as np
from PIL import Image

from instructo.perception.overlay import draw_segmentation, segmentation_image

from .synthetic import Box, brick, render, yaw_pose


def test_the_picture_marks_what_was_located_and_says_what_was_not(tmp_path):
    red, blue = brick("red", "red"), brick("blue", "blue")
    frame = render([Box(red, yaw_pose(0.45, 0.0, 0.025, 20))])
    image = segmentation_image(frame, [red], scale=2, margin=10)
    assert image.dtype == np.uint8 and image.shape[2] == 3
    assert image.shape[0] < 2 * frame.color.shape[0]  # cropped to the brick
    with_failure = segmentation_image(frame, [red, blue], scale=2, margin=10)
    assert with_failure.shape == image.shape and not np.array_equal(with_failure, image)  # blue's reason written
    path = draw_segmentation(frame, [red], tmp_path / "segmentation.png")
    expected = segmentation_image(frame, [red])  # the defaults: three times the size, 40 pixels around
    with Image.open(path) as written:
        assert np.array_equal(np.asarray(written.convert("RGB")), expected)
