#!/usr/bin/env python3
"""How long headless Chromium takes to show a page of `interplay view`: from the navigation to the
first drawing (the page's data-ready mark), over several fresh tabs, with the page's own clock
(performance.now() at the mark: parsing the HTML and the data, decoding, drawing) and the main
thread's busy time (DevTools' TaskDuration, less dependent on what else the machine runs) beside it.

Usage: /usr/bin/python3 tools/view_load_time.py PAGE.html [PAGE.html ...] [--runs 5]
"""

import argparse
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from chromium_cdp import Chromium  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("pages", nargs="+")
    ap.add_argument("--runs", type=int, default=5)
    args = ap.parse_args()
    with Chromium(timeout_s=60) as browser:
        print("page | MB | vehicles drawn | open to first drawing, median (min-max) of %d | in-page clock | main thread busy"
              % args.runs)
        for path in args.pages:
            wall, inpage, busy = [], [], []
            for _ in range(args.runs):
                page = browser.new_page()
                page.call("Performance.enable")
                wall.append(page.open("file://" + os.path.abspath(path), "document.body && document.body.dataset.ready === '1'"))
                inpage.append(page.evaluate("window.interplayViewReadyMs") / 1000)
                vehicles = page.evaluate("document.querySelectorAll('#vehicles .vehicle').length")
                phases = page.evaluate("window.interplayViewPhasesMs")
                metrics = {m["name"]: m["value"] for m in page.call("Performance.getMetrics")["metrics"]}
                busy.append(metrics.get("TaskDuration", float("nan")))
                page.call("Page.close")
            print("%s | %.1f | %d | %.2f s (%.2f-%.2f) | %.2f s | %.2f s" % (
                os.path.basename(path), os.path.getsize(path) / 1e6, vehicles, statistics.median(wall), min(wall), max(wall),
                statistics.median(inpage), statistics.median(busy)))
            print("  last run, ms: " + ", ".join("%s %.0f" % kv for kv in phases.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
