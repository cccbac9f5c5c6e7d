"""Width, height and pixel variance of an 8-bit PNG (grey, RGB, RGBA), with the
standard library only (zlib + the five PNG row filters), as an independent
reader of the plots mtdata writes: `python3 png_stats.py FILE` prints
`width height variance` (variance of all channel values, 0..255 scale)."""
import struct
import sys
import zlib


def read(path):
    width, height, _, pixels = decode(open(path, "rb").read())
    n = len(pixels)
    mean = sum(pixels) / n
    var = sum((v - mean) ** 2 for v in pixels) / n
    return width, height, var


def decode(data):
    """(width, height, values per pixel, pixel bytes) of an 8-bit PNG."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    pos, idat, width = 8, b"", None
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos : pos + 4])
        kind = data[pos + 4 : pos + 8]
        body = data[pos + 8 : pos + 8 + length]
        if kind == b"IHDR":
            width, height, depth, colour = struct.unpack(">IIBB", body[:10])
            assert depth == 8 and colour in (0, 2, 4, 6), (depth, colour)
            bpp = {0: 1, 2: 3, 4: 2, 6: 4}[colour]
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    raw = zlib.decompress(idat)
    stride = width * bpp
    prev = bytearray(stride)
    pixels = bytearray()
    for r in range(height):
        f = raw[r * (stride + 1)]
        line = bytearray(raw[r * (stride + 1) + 1 : (r + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b = prev[i]
            c = prev[i - bpp] if i >= bpp else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                line[i] = (line[i] + pred) & 255
        pixels += line
        prev = line
    return width, height, bpp, bytes(pixels)


if __name__ == "__main__":
    w, h, v = read(sys.argv[1])
    print(w, h, v)
