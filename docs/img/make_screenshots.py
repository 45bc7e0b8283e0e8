"""Regenerate the README's screenshots (1400 px wide) of a passing report, a failing report and
a campaign index, from the bundled samples, in headless Chromium.

    PYTHONPATH=. python docs/img/make_screenshots.py

Needs ``chromium`` and ``pngquant`` (Debian packages). Each PNG is cut to the top of the page
and quantised to stay under 150 KB.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "report"))
from chromium import load_page  # noqa: E402

SAMPLES = ROOT / "logs_sample"
OUT = Path(__file__).resolve().parent
LIMIT = 150_000


def _dctval(*argv: str) -> None:
    subprocess.run([sys.executable, "-m", "dctval", *argv], check=False, cwd=ROOT)


def _shoot(page: Path, name: str, height: int) -> Path:
    result = load_page(page, max_height=height)
    if result.errors:
        raise SystemExit(f"{page}: console errors {result.errors}")
    raw = OUT / f".{name}.raw.png"
    raw.write_bytes(result.png)
    target = OUT / f"{name}.png"
    for colors in (64, 48, 32, 24, 16):
        subprocess.run(["pngquant", "--force", "--strip", "--speed", "1", str(colors),
                        "--output", str(target), str(raw)], check=True)
        if target.stat().st_size < LIMIT:
            break
    raw.unlink()
    print(f"{target.relative_to(ROOT)}: {target.stat().st_size / 1e3:.0f} kB")
    return target


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        _dctval("compare", str(SAMPLES / "launch_road_b.blf"), "-o", str(tmp / "pass"))
        _dctval("compare", str(SAMPLES / "launch_road_b.blf"), "--scenario", "slope-10",
                "-o", str(tmp / "fail"))
        logs = tmp / "campaign"
        (logs / "dayA").mkdir(parents=True)
        (logs / "dayB").mkdir()
        for name in ("launch_road_b", "launch_wet", "launch_slope_10"):
            for suffix in (".blf", ".scenario.toml"):
                shutil.copy(SAMPLES / f"{name}{suffix}", logs / "dayA" / f"{name}{suffix}")
        shutil.copy(SAMPLES / "launch_road_b.blf", logs / "dayB" / "launch_road_b.blf")
        (logs / "dayB" / "launch_road_b.scenario.toml").write_text(
            '# driven on road B, but logged as the 10 % slope: a failing entry\n'
            '[scenario]\nnames = ["slope-10"]\n', encoding="utf-8")
        _dctval("report", str(logs), "-o", str(tmp / "campaign_out"), "--jobs", "2")
        _shoot(tmp / "pass" / "report.html", "report_pass", 1500)
        _shoot(tmp / "fail" / "report.html", "report_fail", 1500)
        _shoot(tmp / "campaign_out" / "index.html", "campaign_index", 420)


if __name__ == "__main__":
    main()
