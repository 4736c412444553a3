"""Small PNGs for the results committed in docs/results."""

from __future__ import annotations

from pathlib import Path


def shrink_png(path: Path) -> None:
    """Re-save a plot with a 256-colour palette: a third of the size, the same picture to the eye."""
    from PIL import Image

    with Image.open(path) as image:
        small = image.convert("RGB").quantize(colors=256, method=Image.Quantize.MEDIANCUT)
    small.save(path, optimize=True)
