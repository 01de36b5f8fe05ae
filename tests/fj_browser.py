"""Helpers of the browser tests (tests/app, tests/report, tests/test_tour.py): bounded
polling and the check that a screenshot shows drawn plots rather than a blank page.
The ``browser`` fixture (a real headless Chromium through Debian's chromium-driver) is in
tests/conftest.py.

Every wait is bounded: page loads 30 s, scripts 10 s, and the tests poll with deadlines
(:func:`wait_for`), never sleeping a fixed time to synchronise.
"""

from __future__ import annotations

import io
import shutil
import time

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
CHROMEDRIVER = shutil.which("chromedriver") or "/usr/bin/chromedriver"


def wait_for(predicate, timeout: float, what: str, interval: float = 0.05):
    """Poll ``predicate()`` until it returns a truthy value (returned) or ``timeout``
    seconds pass (AssertionError naming ``what``)."""
    deadline = time.monotonic() + timeout
    last = None
    while time.monotonic() < deadline:
        last = predicate()
        if last:
            return last
        time.sleep(interval)
    raise AssertionError(f"timed out after {timeout:g} s waiting for {what} (last: {last!r})")


def pixel_stats(png: bytes, box=None) -> dict:
    """Statistics of a screenshot (or of ``box`` = (left, top, right, bottom) in it):
    the share of pixels that differ from the dominant (background) colour, the number of
    distinct colours (quantised to 5 bits a channel) and of saturated (coloured) pixels."""
    import numpy as np
    from PIL import Image

    img = Image.open(io.BytesIO(png)).convert("RGB")
    if box is not None:  # clipped to the image
        left, top, right, bottom = (int(round(v)) for v in box)
        img = img.crop((max(left, 0), max(top, 0), min(right, img.width), min(bottom, img.height)))
    a = np.asarray(img).reshape(-1, 3).astype(int)
    q = a >> 3
    keys = (q[:, 0] << 10) | (q[:, 1] << 5) | q[:, 2]
    vals, counts = np.unique(keys, return_counts=True)
    bg = vals[np.argmax(counts)]
    sat = a.max(axis=1) - a.min(axis=1)
    return {
        "pixels": int(a.shape[0]),
        "non_background": float(np.mean(keys != bg)),
        "colours": int(vals.size),
        "coloured": float(np.mean(sat > 60)),
    }
