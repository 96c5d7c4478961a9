"""Animated GIFs of rendered frames: one shared palette, merged still frames, atomic write.

Palette: a GIF frame holds at most 256 colours. All frames share one palette, so a colour
never flickers between frames: the ``RESERVED_COLOURS`` most frequent colours of a sample
of the frames (the flat tiles, route, obstacles, bands: what must stay exactly right) are
kept exactly, and Pillow's median cut over the sample's other distinct colours fills the
rest (antialiased text, shading). Every pixel then maps to its nearest palette colour,
without dithering (dither noise would defeat the GIF's compression and blur the text).

Timing: GIF delays are whole centiseconds, so ``1 / fps`` is rounded to 10 ms (fps values
dividing 100, such as 4, 5, 10 or 20, are exact). Identical consecutive frames are merged
into one longer frame; the last frame is held ``hold_last_seconds`` longer. The file
loops forever.

Size: Pillow stores each frame as the rectangle that changed since the previous one, which
for a robot moving over a static map is small.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from navexplain.sim.output import atomic_write_bytes
from PIL import Image

__all__ = ["DEFAULT_FPS", "DEFAULT_HOLD_SECONDS", "RESERVED_COLOURS", "GifSummary",
           "encode_gif", "write_gif"]

#: Frames per second of simulated time a run's GIF plays at, and the last frame's hold.
DEFAULT_FPS = 5.0
DEFAULT_HOLD_SECONDS = 2.0
#: Palette entries kept for the exact most frequent colours; the rest come from median cut.
RESERVED_COLOURS = 128
#: Frames sampled for the palette, spread evenly from first to last.
_PALETTE_SAMPLES = 6


@dataclass(frozen=True)
class GifSummary:
    """What a GIF holds.

    Attributes:
        frames: frames stored (identical consecutive input frames count once).
        width: frame width in pixels.
        height: frame height in pixels.
        duration: total play time of one loop, in seconds.
        size_bytes: the encoded file's size.
    """

    frames: int
    width: int
    height: int
    duration: float
    size_bytes: int


def write_gif(path: str | Path, frames: Sequence[np.ndarray], fps: float = DEFAULT_FPS,
              hold_last_seconds: float = DEFAULT_HOLD_SECONDS) -> GifSummary:
    """Encode ``frames`` (see ``encode_gif``) and write them to ``path`` atomically.

    The file appears complete or not at all: it is encoded in memory first, then written
    through a temporary file in the same folder and renamed.

    Raises:
        ValueError: for no frames, frames of different sizes, or a bad ``fps`` / hold.
    """
    data, summary = encode_gif(frames, fps, hold_last_seconds)
    atomic_write_bytes(path, data)
    return summary


def encode_gif(frames: Sequence[np.ndarray], fps: float = DEFAULT_FPS,
               hold_last_seconds: float = DEFAULT_HOLD_SECONDS) -> tuple[bytes, GifSummary]:
    """The bytes of a looping GIF of ``frames``, and its summary.

    Args:
        frames: ``(height, width, 3)`` uint8 RGB arrays, all the same size.
        fps: frames per second (above 0, at most 100).
        hold_last_seconds: extra time the last frame stays up (0 or more).

    Raises:
        ValueError: for no frames, frames of different sizes or types, or a bad ``fps`` or
            hold.
    """
    if not 0 < fps <= 100:
        raise ValueError(f"fps {fps} is out of range; expected more than 0 and at most 100")
    if hold_last_seconds < 0:
        raise ValueError(f"hold_last_seconds {hold_last_seconds} is negative; expected 0 or more")
    frames = _checked(frames)
    mapper = _PaletteMapper(_palette(frames))
    delay = max(1, round(100 / fps))  # centiseconds
    images: list[Image.Image] = []
    durations: list[int] = []
    previous, indices = None, None
    for frame in frames:
        if previous is None:
            indices = mapper.indices(frame)
        else:
            box = _changed_box(frame, previous)
            if box is None:  # a still frame: the previous one stays up longer
                durations[-1] += delay
                continue
            # Only the changed rectangle is mapped; the rest keeps the previous indices.
            rows, columns = box
            indices = indices.copy()
            indices[rows, columns] = mapper.indices(frame[rows, columns])
        images.append(mapper.image(indices))
        durations.append(delay)
        previous = frame
    durations[-1] += round(100 * hold_last_seconds)
    buffer = io.BytesIO()
    images[0].save(buffer, format="GIF", save_all=True, append_images=images[1:],
                   duration=[10 * centiseconds for centiseconds in durations], loop=0,
                   optimize=False)
    data = buffer.getvalue()
    height, width = frames[0].shape[:2]
    return data, GifSummary(len(images), width, height, sum(durations) / 100, len(data))


def _checked(frames: Sequence[np.ndarray]) -> list[np.ndarray]:
    """The frames as uint8 arrays, all of the first one's ``(height, width, 3)`` shape."""
    frames = [np.asarray(frame) for frame in frames]
    if not frames:
        raise ValueError("no frames to write; expected at least one (height, width, 3) image")
    shape = frames[0].shape
    if len(shape) != 3 or shape[2] != 3:
        raise ValueError(f"frame 0 has shape {shape}; expected (height, width, 3) RGB")
    for number, frame in enumerate(frames):
        if frame.shape != shape or frame.dtype != np.uint8:
            raise ValueError(f"frame {number} is {frame.dtype} {frame.shape}; expected uint8 "
                             f"{shape} like frame 0")
    return frames


def _packed(frame: np.ndarray) -> np.ndarray:
    """The 24-bit integers ``r << 16 | g << 8 | b`` of an RGB array's pixels, flattened."""
    pixels = frame.reshape(-1, 3).astype(np.uint32)
    return pixels[:, 0] << 16 | pixels[:, 1] << 8 | pixels[:, 2]


def _palette(frames: list[np.ndarray]) -> np.ndarray:
    """The ``(n <= 256, 3)`` palette of all frames: exact frequent colours, then median cut."""
    picks = np.unique(np.linspace(0, len(frames) - 1, _PALETTE_SAMPLES).round().astype(int))
    sample = np.concatenate([frames[index] for index in picks], axis=0)
    colours, counts = np.unique(_packed(sample), return_counts=True)
    if len(colours) <= 256:  # few enough to keep every one exactly
        chosen = colours
    else:
        order = np.argsort(-counts, kind="stable")
        reserved, rest = colours[order[:RESERVED_COLOURS]], colours[order[RESERVED_COLOURS:]]
        # Median cut over the distinct remaining colours, each counted once, so that small
        # antialiasing ramps (the accent text) get entries as well as large shaded areas.
        rest_rgb = np.stack([rest >> 16, rest >> 8 & 255, rest & 255], axis=1)
        cut = Image.fromarray(rest_rgb.astype(np.uint8)[None]).quantize(
            256 - RESERVED_COLOURS, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
        extra = _packed(np.asarray(cut.getpalette()[: 3 * (256 - RESERVED_COLOURS)],
                                   dtype=np.uint8))
        chosen = np.concatenate([reserved, np.setdiff1d(extra, reserved)])[:256]
    return np.stack([chosen >> 16, chosen >> 8 & 255, chosen & 255], axis=1).astype(np.uint8)


class _PaletteMapper:
    """Maps RGB frames to exact-nearest palette indices, through a 2^24-entry lookup table.

    Pillow's own palette conversion matches colours at reduced precision, which moves
    even colours that are in the palette; this one keeps palette colours exact. Each
    distinct colour is searched once (Euclidean distance in RGB) and remembered.
    """

    def __init__(self, palette: np.ndarray):
        self._palette = palette.astype(np.int32)
        self._lookup = np.zeros(1 << 24, dtype=np.uint8)
        self._known = np.zeros(1 << 24, dtype=bool)
        flat = np.concatenate([palette, np.repeat(palette[:1], 256 - len(palette), axis=0)])
        self._palette_bytes = flat.ravel().tolist()

    def indices(self, frame: np.ndarray) -> np.ndarray:
        """The ``(height, width)`` uint8 palette indices of an RGB frame (or part of one)."""
        packed = _packed(frame)
        unknown = np.unique(packed[~self._known[packed]])
        if unknown.size:
            rgb = np.stack([unknown >> 16, unknown >> 8 & 255, unknown & 255],
                           axis=1).astype(np.int32)
            distances = ((rgb[:, None, :] - self._palette[None, :, :]) ** 2).sum(axis=2)
            self._lookup[unknown] = distances.argmin(axis=1)
            self._known[unknown] = True
        return self._lookup[packed].reshape(frame.shape[:2])

    def image(self, indices: np.ndarray) -> Image.Image:
        """A ``P`` image of palette indices over the palette."""
        height, width = indices.shape
        image = Image.frombuffer("P", (width, height), np.ascontiguousarray(indices).tobytes(),
                                 "raw", "P", 0, 1)
        image.putpalette(self._palette_bytes)
        return image


def _changed_box(frame: np.ndarray, previous: np.ndarray) -> tuple[slice, slice] | None:
    """The ``(rows, columns)`` slices of the rectangle where two frames differ, or None."""
    height = frame.shape[0]
    differs = frame.reshape(height, -1) != previous.reshape(height, -1)
    rows = np.flatnonzero(differs.any(axis=1))
    if rows.size == 0:
        return None
    columns = np.flatnonzero(differs[rows[0]:rows[-1] + 1].any(axis=0)) // 3
    return slice(rows[0], rows[-1] + 1), slice(columns[0], columns[-1] + 1)
