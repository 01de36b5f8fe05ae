"""docs/tour.md: its Python blocks run as written, and the pictures it shows exist (made
from those blocks by scripts/tour_figures.py) and are not blank."""

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TOUR = ROOT / "docs" / "tour.md"
sys.path.insert(0, str(ROOT / "scripts"))

from tour_figures import run_blocks  # noqa: E402

from fj_browser import pixel_stats  # noqa: E402


def test_tour_blocks_run_and_save_the_pictures_it_shows(tmp_path):
    saved = {p.name for p in run_blocks(tmp_path)}
    shown = re.findall(r"!\[[^\]]*\]\(img/tour/([a-z0-9_-]+\.png)\)", TOUR.read_text())
    # app.png, app-loop.png: screenshots of flexjoint app (its two tabs)
    assert set(shown) == saved | {"app.png", "app-loop.png"}
    for name in shown:
        png = (ROOT / "docs" / "img" / "tour" / name).read_bytes()
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) < 400_000, name
        stats = pixel_stats(png)
        assert stats["non_background"] > 0.03 and stats["colours"] > 20, (name, stats)
