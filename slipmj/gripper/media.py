"""Writing images and clips: captions and keys in bands beside a frame, PNG, MP4 and GIF,
all atomic."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image, ImageDraw, ImageFont
from PIL.PngImagePlugin import PngInfo

from slipmj.atomic import atomic_path
from slipmj.errors import InputError, UnavailableError


def _font(size: int):
    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1 has only the small bitmap font
        return ImageFont.load_default()


def caption_size(height: int) -> int:
    """Type size of a frame's caption (px) for a frame ``height`` px tall."""
    return max(9, height // 26)


def key_size(height: int) -> int:
    """Type size of a frame's key (px): smaller than the caption."""
    return max(8, height // 36)


def _wrap(draw, text: str, font, width: float) -> list[str]:
    """``text`` in lines that fit ``width`` px, broken at spaces (runs of spaces kept)."""
    lines, line = [], ""
    for word in re.findall(r"\S+\s*", text):
        if line and draw.textlength((line + word).rstrip(), font=font) > width:
            lines.append(line.rstrip())
            line = word
        else:
            line += word
    return [*lines, line.rstrip()] if line.strip() else lines


def _key_rows(draw, entries, font, size: int, width: int) -> list[list[tuple]]:
    """The key's entries flowed into rows that fit ``width`` px: each entry a swatch and
    its text, side by side."""
    rows: list[list[tuple]] = [[]]
    x = 6.0
    for rgb, text in entries:
        w = size + 4 + draw.textlength(text, font=font) + 14
        if rows[-1] and x + w > width:
            rows.append([])
            x = 6.0
        rows[-1].append((rgb, text, x))
        x += w
    return rows


def band_heights(width: int, height: int, lines: list[str], entries) -> tuple[int, int]:
    """Heights (px) of the caption band above a frame and the key band below it, for a
    frame ``width`` x ``height`` px in all (:func:`banded`)."""
    draw = ImageDraw.Draw(Image.new("RGB", (max(width, 1), 1)))
    cs, ks = caption_size(height), key_size(height)
    cap = [w for line in lines for w in _wrap(draw, line, _font(cs), width - 12)]
    top = 4 + len(cap) * (cs + 4) if cap else 0
    rows = _key_rows(draw, entries, _font(ks), ks, width) if entries else []
    bottom = 4 + len(rows) * (ks + 4) if rows else 0
    return top, bottom


def banded(image: np.ndarray, lines: list[str], entries, top: int, bottom: int) -> np.ndarray:
    """``image`` with ``lines`` in a dark band ``top`` px tall above it and the key
    ``entries`` (``((r, g, b), text)``, a swatch and a text each) in one ``bottom`` px
    tall below it (:func:`band_heights`), so neither covers the picture; lines that do
    not fit their band are left out."""
    h, width = image.shape[:2]
    height = top + h + bottom
    frame = Image.new("RGB", (width, height), (12, 12, 16))
    frame.paste(Image.fromarray(image), (0, top))
    draw = ImageDraw.Draw(frame)
    cs, ks = caption_size(height), key_size(height)
    font = _font(cs)
    y = 3
    for line in lines:
        for part in _wrap(draw, line, font, width - 12):
            if y + cs > top:
                break
            draw.text((6, y), part, fill=(255, 255, 255), font=font)
            y += cs + 4
    font = _font(ks)
    y = height - bottom + 3
    for row in _key_rows(draw, entries, font, ks, width) if entries else []:
        if y + ks > height:
            break
        for rgb, text, x in row:
            # a light rim, so a dark swatch shows on the dark band
            draw.rectangle((x, y + 1, x + ks - 2, y + ks - 1), fill=tuple(rgb), outline=(200,) * 3)
            draw.text((x + ks + 4, y), text, fill=(235, 235, 235), font=font)
        y += ks + 4
    return np.asarray(frame)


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
