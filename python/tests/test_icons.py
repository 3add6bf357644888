"""Each FMU carries its icon, ``model.png`` at the root of the archive (FMI 2.0, section 2.3),
rendered by ``cargo xtask dist`` from ``packaging/icons/<model>.svg``.

Oracle: an independent PNG reader here (the PNG specification: signature, chunk CRCs, IHDR, the
zlib stream of filtered scanlines), not the renderer that wrote it.
"""

from __future__ import annotations

import struct
import zipfile
import zlib
from pathlib import Path

import pytest

SIZE = 128  # pixels; packaging/src/icon.rs


def read_png(data: bytes) -> tuple[int, int, int, int]:
    """(width, height, bit depth, colour type) of a PNG whose chunks all check, and whose image
    data inflates to exactly the scanlines the header announces."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG signature"
    pos, chunks = 8, []
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos : pos + 4])
        kind, body = data[pos + 4 : pos + 8], data[pos + 8 : pos + 8 + length]
        (crc,) = struct.unpack(">I", data[pos + 8 + length : pos + 12 + length])
        assert zlib.crc32(kind + body) == crc, f"bad CRC in {kind!r}"
        chunks.append((kind, body))
        pos += 12 + length
    assert chunks[0][0] == b"IHDR" and chunks[-1][0] == b"IEND"
    width, height, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", chunks[0][1])
    assert interlace == 0
    channels = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}[colour]
    pixels = zlib.decompress(b"".join(body for kind, body in chunks if kind == b"IDAT"))
    assert len(pixels) == height * (1 + (width * channels * depth + 7) // 8)
    return width, height, depth, colour


@pytest.mark.parametrize("fmu", ["plant_fmu", "controller_fmu"])
def test_fmu_carries_a_small_model_png(fmu: str, request: pytest.FixtureRequest, project_root: Path) -> None:
    path: Path = request.getfixturevalue(fmu)
    with zipfile.ZipFile(path) as z:
        assert "model.png" in z.namelist()
        png = z.read("model.png")
    width, height, _, _ = read_png(png)
    assert (width, height) == (SIZE, SIZE)
    assert len(png) < 16_000, "the icon should stay small"
    model = path.stem
    assert (project_root / "packaging" / "icons" / f"{model}.svg").is_file()
