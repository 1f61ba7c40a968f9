"""The coat page draws offline: headless Chromium renders it (screenshot with many coloured
pixels) and the page's script reports the triangles drawn (``document.title`` in the DOM)."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from planner.coat import GunParameters, Surface, coat_statistics, predict, straight_stroke
from planner.io.coat_html import coat_html, write_coat_html

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


@pytest.fixture(scope="module")
def page(tmp_path_factory) -> Path:
    surf = Surface.panel([0, 0, 0], [0, 0, 1.0], [1.0, 0, 0], (0.6, 0.4), 0.01)
    traj = straight_stroke([-0.25, 0.0, 0.2], [1.0, 0, 0], [0, 0, -1.0], 0.5, 0.2)
    res = predict(traj, surf, GunParameters())
    stats = coat_statistics(surf, res.thickness, (35e-6, 40e-6))
    path = tmp_path_factory.mktemp("html") / "coat.html"
    write_coat_html(path, surf, res.thickness, [traj.position], stats, np.array([0, 0, -1.0]))
    return path


def test_page_is_self_contained(page) -> None:
    text = page.read_text()
    assert "<canvas" in text and "coat-data" in text
    assert not re.search(r"(src|href)\s*=\s*[\"']?(https?:)?//", text)  # nothing to fetch


def test_escapes_script_end_in_the_data() -> None:
    surf = Surface.panel([0, 0, 0], [0, 0, 1.0], [1.0, 0, 0], (0.1, 0.1), 0.05)
    text = coat_html(surf, np.zeros(9), [], {}, np.array([0, 0, -1.0]), title="t")
    assert text.count("</script>") == 2


def _run(args: list[str], tmp: Path) -> subprocess.CompletedProcess:
    cmd = [CHROMIUM, *FLAGS, f"--user-data-dir={tmp / 'profile'}", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=False)


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (.ci/run installs it)")
def test_chromium_draws_the_page(page, tmp_path) -> None:
    import matplotlib.image as mpimg

    shot = tmp_path / "shot.png"
    _run([f"--screenshot={shot}", "--window-size=800,600", page.as_uri()], tmp_path)
    assert shot.is_file(), "chromium wrote no screenshot"
    img = mpimg.imread(shot)[..., :3]
    coloured = np.abs(img - 1.0).sum(axis=-1) > 0.1  # not the white background
    assert coloured.mean() > 0.05
    dom = _run(["--dump-dom", "--virtual-time-budget=5000", page.as_uri()], tmp_path).stdout
    m = re.search(r"<title>coat drawn: (\d+) triangles</title>", dom)
    assert m is not None, "the page's script did not finish drawing"
    assert int(m.group(1)) > 1000  # the panel's 4800 triangles face the viewer
