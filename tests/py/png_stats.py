"""Width, height and pixel variance of an 8-bit PNG (grey, RGB, RGBA), read by
Pillow, as an independent reader of the plots and frames mtdata writes:
`python3 png_stats.py FILE` prints `width height variance` (variance of all
channel values, 0..255 scale)."""
import io
import sys

import numpy as np
from PIL import Image

# The 8-bit modes mtdata's PNGs may have, with their values per pixel; a
# palette, 16-bit or 1-bit PNG is refused, as mtdata never writes one.
CHANNELS = {"L": 1, "LA": 2, "RGB": 3, "RGBA": 4}


def read(path):
    width, height, _, pixels = decode(open(path, "rb").read())
    values = np.frombuffer(pixels, dtype=np.uint8).astype(np.float64)
    return width, height, float(values.var())


def decode(data):
    """(width, height, values per pixel, pixel bytes) of an 8-bit PNG."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    with Image.open(io.BytesIO(data)) as image:
        assert image.format == "PNG", image.format
        assert image.mode in CHANNELS, f"not an 8-bit grey/RGB/RGBA PNG: mode {image.mode}"
        width, height = image.size
        return width, height, CHANNELS[image.mode], image.tobytes()


if __name__ == "__main__":
    w, h, v = read(sys.argv[1])
    print(w, h, v)
