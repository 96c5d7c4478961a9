import os

import imageio.v3 as iio
import numpy as np
import pytest
from navexplain.sim.gif import encode_gif, write_gif
from navexplain.sim.output import OutputError
from PIL import Image


def flat_frames(colours, size=(40, 64)):
    """One frame per colour: a flat background with a small square of the colour."""
    frames = []
    for colour in colours:
        frame = np.full((*size, 3), (30, 35, 45), dtype=np.uint8)
        frame[10:20, 10:30] = colour
        frames.append(frame)
    return frames


def durations_ms(path):
    with Image.open(path) as gif:
        values = []
        for index in range(gif.n_frames):
            gif.seek(index)
            values.append(gif.info["duration"])
        return values


def test_gif_decodes_with_the_frames_in_order_and_exact_colours(tmp_path):
    colours = [(220, 40, 38), (41, 97, 219), (247, 247, 247), (117, 56, 219)]
    frames = flat_frames(colours)
    summary = write_gif(tmp_path / "run.gif", frames, fps=5, hold_last_seconds=1.0)
    decoded = iio.imread(tmp_path / "run.gif", index=None)
    assert decoded.shape == (4, 40, 64, 3)
    assert np.array_equal(decoded, np.stack(frames))
    assert (summary.frames, summary.width, summary.height) == (4, 64, 40)
    assert summary.size_bytes == (tmp_path / "run.gif").stat().st_size


def test_frame_rate_held_last_frame_and_merged_still_frames(tmp_path):
    red, blue, green = (200, 0, 0), (0, 0, 200), (0, 160, 0)
    frames = flat_frames([red, red, blue, green, green, green])
    summary = write_gif(tmp_path / "run.gif", frames, fps=5, hold_last_seconds=2.0)
    assert summary.frames == 3
    assert durations_ms(tmp_path / "run.gif") == [400, 200, 600 + 2000]
    assert summary.duration == pytest.approx(6 * 0.2 + 2.0)
    with Image.open(tmp_path / "run.gif") as gif:
        assert gif.info["loop"] == 0


def test_many_colours_keep_the_frequent_ones_exact():
    generator = np.random.default_rng(5)
    frames = []
    for number in range(8):
        frame = np.full((120, 160, 3), (247, 247, 247), dtype=np.uint8)
        frame[:, :40] = (217, 41, 38)  # a crowded tile
        frame[:, 40:60] = (41, 97, 219)  # an endpoint tile
        frame[60:, 100:] = generator.integers(0, 256, size=(60, 60, 3))  # noise
        frame[5:8, 5 + number:100] = (117, 56, 219)  # a route line that grows
        frames.append(frame)
    data, summary = encode_gif(frames, fps=10, hold_last_seconds=0)
    decoded = iio.imread(data, index=None, extension=".gif")
    assert decoded.shape == (8, 120, 160, 3)
    flat = np.zeros((120, 160), dtype=bool)
    flat[:60] = True
    flat[:, :100] = True
    for original, back in zip(frames, decoded, strict=True):
        assert np.array_equal(original[flat], back[flat])
    error = np.abs(decoded.astype(int) - np.stack(frames).astype(int))
    assert error[:, 60:, 100:].mean() < 20  # the noise is approximated, not dropped
    assert summary.frames == 8


def test_rendered_frames_stay_within_a_small_colour_error(tmp_path):
    import pybullet as p
    from navexplain.planning import load_map
    from navexplain.sim.render import Renderer
    from navexplain.sim.scene import build_scene

    client = p.connect(p.DIRECT)
    try:
        renderer = Renderer(build_scene(client, load_map("paper")), [20, 21, 22, 17], width=240)
        shape = p.createVisualShape(p.GEOM_CYLINDER, radius=0.15, length=0.1,
                                    rgbaColor=[0.95, 0.55, 0.1, 1], physicsClientId=client)
        robot = p.createMultiBody(0, -1, shape, [0.5, 0.5, 0.05], physicsClientId=client)
        frames = []
        for k in range(10):
            x = 0.5 + k * 0.2
            p.resetBasePositionAndOrientation(robot, [x, 0.5, 0.05], [0, 0, 0, 1],
                                              physicsClientId=client)
            frames.append(renderer.capture((x, 0.5), [(0.5, 0.5), (x, 0.5)],
                                           f"The robot moves east in grid {20 + k // 5}.",
                                           f"step {k // 5 + 1} of 3"))
    finally:
        p.disconnect(client)
    write_gif(tmp_path / "run.gif", frames, fps=5)
    decoded = iio.imread(tmp_path / "run.gif", index=None)
    error = np.abs(decoded.astype(int) - np.stack(frames).astype(int))
    assert error.mean() < 0.5
    assert (error.max(axis=3) > 16).mean() < 0.001


def test_write_leaves_no_temporary_file(tmp_path):
    write_gif(tmp_path / "run.gif", flat_frames([(1, 2, 3)]))
    assert sorted(os.listdir(tmp_path)) == ["run.gif"]


def test_a_failed_write_leaves_no_partial_gif(tmp_path, monkeypatch):
    def broken_replace(source, destination):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", broken_replace)
    with pytest.raises(OutputError, match=r"cannot write .*run\.gif: the disk is full"):
        write_gif(tmp_path / "run.gif", flat_frames([(1, 2, 3), (4, 5, 6)]))
    assert os.listdir(tmp_path) == []


def test_bad_frames_fail_before_anything_is_written(tmp_path):
    target = tmp_path / "run.gif"
    write_gif(target, flat_frames([(9, 9, 9)]))
    before = target.read_bytes()
    frames = [*flat_frames([(1, 1, 1), (2, 2, 2)]), np.zeros((40, 65, 3), dtype=np.uint8)]
    with pytest.raises(ValueError, match=r"frame 2 is uint8 \(40, 65, 3\); expected uint8 "
                                         r"\(40, 64, 3\) like frame 0"):
        write_gif(target, frames)
    assert target.read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == ["run.gif"]


@pytest.mark.parametrize(("frames", "fps", "hold", "message"), [
    ([], 5, 1, "no frames to write; expected at least one"),
    ([np.zeros((4, 4), dtype=np.uint8)], 5, 1, r"frame 0 has shape \(4, 4\); expected"),
    ([np.zeros((4, 4, 3), dtype=np.float32)], 5, 1, "frame 0 is float32"),
    (flat_frames([(1, 1, 1)]), 0, 1, "fps 0 is out of range"),
    (flat_frames([(1, 1, 1)]), 5, -1, "hold_last_seconds -1 is negative"),
])
def test_encode_gif_rejects_bad_input(frames, fps, hold, message):
    with pytest.raises(ValueError, match=message):
        encode_gif(frames, fps, hold)
