"""Writing images and clips: captions on frames, PNG, MP4 and GIF, all atomic."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image, ImageDraw, ImageFont
from PIL.PngImagePlugin import PngInfo

from slipmj.atomic import atomic_path
from slipmj.errors import InputError, UnavailableError


def caption(frame: np.ndarray, lines: list[str]) -> np.ndarray:
    """Returns a copy of ``frame`` (H x W x 3 uint8) with ``lines`` written top left."""
    image = Image.fromarray(frame)
    draw = ImageDraw.Draw(image)
    size = max(10, frame.shape[0] // 22)
    try:
        font = ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1 has only the small bitmap font
        font = ImageFont.load_default()
    y: float = 4  # px; Pillow's stubs type textbbox's corners as floats
    for line in lines:
        box = draw.textbbox((6, y), line, font=font)
        draw.rectangle((box[0] - 3, box[1] - 2, box[2] + 3, box[3] + 2), fill=(0, 0, 0))
        draw.text((6, y), line, fill=(255, 255, 255), font=font)
        y = box[3] + 5
    return np.asarray(image)


def key(frame: np.ndarray, entries) -> np.ndarray:
    """A copy of ``frame`` with a key bottom left: a colour swatch and a text per entry of
    ``entries`` (``((r, g, b), text)``), on a dark box, in smaller type than the caption."""
    image = Image.fromarray(frame)
    draw = ImageDraw.Draw(image)
    size = max(8, frame.shape[0] // 32)
    try:
        font = ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1
        font = ImageFont.load_default()
    line = size + 3  # px per entry
    width = max(draw.textlength(text, font=font) for _, text in entries) + size + 12
    top = frame.shape[0] - 4 - line * len(entries)
    draw.rectangle((2, top - 3, 2 + width, frame.shape[0] - 2), fill=(0, 0, 0))
    for k, (rgb, text) in enumerate(entries):
        y = top + k * line
        # a light rim, so a dark swatch shows on the dark box
        draw.rectangle((6, y + 1, 6 + size - 2, y + size - 1), fill=tuple(rgb), outline=(200,) * 3)
        draw.text((6 + size + 4, y), text, fill=(255, 255, 255), font=font)
    return np.asarray(image)


def write_png(frame: np.ndarray, path, text: dict[str, str] | None = None) -> Path:
    """Writes ``frame`` as a PNG; ``text``: its text chunks (e.g. ``Title``, ``Time``,
    which a report reads to caption and order snapshots)."""
    info = None
    if text:
        info = PngInfo()
        for key, value in text.items():
            info.add_text(key, value)
    with atomic_path(path) as tmp:
        Image.fromarray(frame).save(tmp, format="PNG", pnginfo=info)
    return Path(path)


def write_clip(frames: list[np.ndarray], path, fps: float) -> Path:
    """Writes ``frames`` as an MP4 (needs imageio + imageio-ffmpeg) or a GIF (Pillow).

    Raises:
      InputError: for any other suffix.
      UnavailableError: for MP4 when imageio-ffmpeg is not installed.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".mp4", ".gif"):
        raise InputError(f"{path}: expected a .mp4 or .gif file name")
    with atomic_path(path) as tmp:
        if suffix == ".gif":
            images = [Image.fromarray(f) for f in frames]
            images[0].save(
                tmp,
                format="GIF",
                save_all=True,
                append_images=images[1:],
                duration=int(round(1000 / fps)),
                loop=0,
            )
        else:
            try:
                import imageio.v2 as imageio
                import imageio_ffmpeg  # noqa: F401  (the ffmpeg binary imageio needs)
            except ImportError as err:
                raise UnavailableError(
                    "writing MP4 needs imageio and imageio-ffmpeg "
                    "(pip install 'slipmj[video]'), or ask for a .gif"
                ) from err
            # imageio's stubs type get_writer as the common reader/writer base (some
            # releases) or as the writer (others); in write mode it is a Writer, which has
            # append_data. Typed as Any so that the verdict does not hang on the stubs.
            writer: Any = imageio.get_writer(
                tmp,
                format="FFMPEG",
                fps=fps,
                codec="libx264",
                macro_block_size=1,
                pixelformat="yuv420p",
            )
            with writer as w:
                for f in frames:
                    w.append_data(f)
    return path
