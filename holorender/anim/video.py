"""Videos of frames: H.264 ``.mp4`` (through imageio-ffmpeg, whose wheel brings ffmpeg) or a
looping ``.gif``, written atomically; transparent frames are put on white."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from PIL import Image

from ..core.atomic import atomic_path
from ..core.config import Number, checked
from ..errors import InputError
from ..renderer.film import composite_background, exr_display, read_exr

VIDEO_TYPES = (".mp4", ".gif")
DEFAULT_FPS = 30.0
VIDEO_BACKGROUND = 1.0  # transparent frames are put on white in videos (MP4 and GIF have no alpha)


def check_video_path(path) -> Path:
    """``path`` as a Path if a video can be written there (.mp4 or .gif, folder exists)."""
    path = Path(path)
    if path.suffix.lower() not in VIDEO_TYPES:
        raise InputError(f"{path}: unknown video type '{path.suffix}' (expected .mp4 or .gif)")
    if not path.parent.is_dir():
        raise InputError(f"{path}: folder '{path.parent}' does not exist")
    if not os.access(path.parent, os.W_OK | os.X_OK):
        raise InputError(f"{path}: folder '{path.parent}' is not writable")
    if path.is_dir():
        raise InputError(f"{path}: is a folder, not a video file")
    return path


FPS = Number(positive=True, at_most=1000, what="a number in (0, 1000]")


def check_fps(fps, name: str = "fps") -> float:
    """``fps`` as a float, or an :class:`InputError` that names it ``name``."""
    return checked(FPS, fps, name)


def video_frame(path: Path, exposure: float = 0.0) -> np.ndarray:
    """A frame file as uint8 RGB ``(H, W, 3)``: EXR through the PNG conversion (sRGB,
    ``exposure``, its overlay layer over it), transparency put on white."""
    if path.suffix.lower() == ".exr":
        layers = read_exr(path)
        rgb = layers["rgb"]
        if "alpha" in layers:
            rgb = composite_background(rgb, layers["alpha"], np.full(3, VIDEO_BACKGROUND))
        return exr_display({"rgb": rgb, "overlay": layers.get("overlay")}, exposure)
    with Image.open(path) as image:
        if image.mode in ("RGBA", "LA", "P"):
            rgba = np.asarray(image.convert("RGBA"), dtype=np.float32)
            a = rgba[..., 3:4] / 255
            rgb = rgba[..., :3] * a + 255 * VIDEO_BACKGROUND * (1 - a)
            return np.round(rgb).astype(np.uint8)
        return np.asarray(image.convert("RGB"))


def _even(frame: np.ndarray) -> np.ndarray:
    """Pad to even width and height by repeating the last row / column: H.264 in yuv420p
    needs even sizes, and padding keeps the pixels unscaled."""
    h, w = frame.shape[:2]
    return np.pad(frame, ((0, h % 2), (0, w % 2), (0, 0)), mode="edge")


def write_video(frames, path, fps: float = DEFAULT_FPS, exposure: float = 0.0,
                quality: float = 8.0) -> Path:
    """Write ``frames`` (frame files, or uint8 ``(H, W, 3)`` arrays) as ``path``: ``.mp4``
    (H.264, yuv420p, through imageio-ffmpeg; odd sizes padded to even) or ``.gif`` (looping
    forever; GIF delays are whole hundredths of a second, so ``fps`` is rounded to one).
    Written to a temporary file in the same folder and renamed, so a failed or interrupted
    write leaves no partial video under ``path``."""
    path = check_video_path(path)
    fps = check_fps(fps)
    frames = list(frames)
    if not frames:
        raise InputError(f"{path}: no frames to write")

    def images():
        for f in frames:
            yield f if isinstance(f, np.ndarray) else video_frame(Path(f), exposure)

    with atomic_path(path, suffix=path.suffix) as tmp:  # ffmpeg tells the format by the name
        if path.suffix.lower() == ".mp4":
            import imageio.v2 as iio  # its ffmpeg plugin: only for an .mp4
            writer = iio.get_writer(tmp, format="FFMPEG", mode="I", fps=fps, codec="libx264",
                                    quality=quality, pixelformat="yuv420p", macro_block_size=1,
                                    ffmpeg_log_level="error")
            try:
                for image in images():
                    writer.append_data(_even(image))
            finally:
                writer.close()
        else:
            pictures = [Image.fromarray(image) for image in images()]
            pictures[0].save(tmp, format="GIF", save_all=True, append_images=pictures[1:],
                             duration=max(10, round(1000 / fps / 10) * 10), loop=0,
                             disposal=1, optimize=False)
    return path
