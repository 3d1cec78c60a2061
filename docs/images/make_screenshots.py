"""Makes the screenshots in docs/images/ from a full report, so the README shows what the main job produces.

Usage (after the README's first command wrote ``out/report/``):

    .venv/bin/python docs/images/make_screenshots.py out/report

It refuses a QUICK MODE report (its numbers are not the thesis's studies) and
a report of only some studies, then renders in headless Chromium
(``shipcrane_drake.viz.browser.screenshot``; Debian: ``apt-get install chromium``):

* ``report_top.png``: the first screen of ``report.html`` (the verdict);
* ``replay_heavy_payload.png``: the heavy task's 3D replay at t = 25 s;
* ``replay_ship_motion.png``: the ship-motion study's replay at t = 25 s.

Each PNG is written beside this script; the README names the command.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from shipcrane_drake.viz.browser import screenshot

HERE = Path(__file__).resolve().parent
REPLAYS = {"replay_heavy_payload.png": "heavy-payload", "replay_ship_motion.png": "ship-motion"}


def check_report(report: Path) -> dict:
    """The report's summary.json, if it is a full, non-quick report; else SystemExit with the reason."""
    summary_file = report / "summary.json"
    if not summary_file.is_file():
        raise SystemExit(f"{report}: no summary.json (run `shipcrane report --out {report}` first)")
    summary = json.loads(summary_file.read_text())
    if summary.get("quick"):
        raise SystemExit(f"{report}: a QUICK MODE report; the screenshots show a full one")
    if not summary.get("committed_sweeps"):
        raise SystemExit(f"{report}: a report of only some studies (--studies); the screenshots show a full one")
    return summary


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("report", type=Path, help="the folder of a full `shipcrane report`")
    parser.add_argument("--out", type=Path, default=HERE, help="where the PNGs go (default: docs/images/)")
    args = parser.parse_args(argv)
    summary = check_report(args.report)
    shots = [(args.report / "report.html", args.out / "report_top.png", "")]
    for png, scenario in REPLAYS.items():
        job = next((j for j in summary["jobs"] if j["scenario"] == scenario and j.get("replay")), None)
        if job is not None:
            shots.append((args.report / job["replay"], args.out / png, "t=25"))
    for page, png, fragment in shots:
        screenshot(page, png, width=1280, height=900, fragment=fragment)
        print(f"wrote {png} ({png.stat().st_size / 1e3:.0f} kB) from {page}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
