#!/usr/bin/env python3
"""Plots an `interplay scale --json` result: ms per step (filter + prediction, medians) against the
number of particles N, one line per number of agents K (solid: the most threads measured, dashed:
1 thread), with the time step budget drawn in. Usage: plot_scale.py RESULT.json --out PLOT.png"""

import argparse
import json
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("json")
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("plot_scale.py: matplotlib is not installed (apt-get install python3-matplotlib)", file=sys.stderr)
        return 2
    try:
        with open(args.json, encoding="utf-8") as f:
            doc = json.load(f)
        results = [r for r in doc["results"] if not r.get("skipped")]
        budget = float(doc.get("budget_ms", 200.0))
    except (OSError, ValueError, KeyError, TypeError) as e:
        print(f"plot_scale.py: {args.json}: not a scale result ({e})", file=sys.stderr)
        return 1
    if not results:
        print(f"plot_scale.py: {args.json}: no measured configuration", file=sys.stderr)
        return 1
    threads = sorted({r["threads"] for r in results})
    fig, ax = plt.subplots(figsize=(8, 5.5))
    cmap = plt.get_cmap("viridis")
    ks = sorted({r["agents"] for r in results})
    for idx, k in enumerate(ks):
        color = cmap(idx / max(1, len(ks) - 1))
        for t, style in ((threads[-1], "-"), (1, "--")):
            if t != threads[-1] and (t not in threads or len(threads) == 1):
                continue
            pts = sorted((r["particles"], r["filter_ms_median"] + r["predict_ms_median"])
                         for r in results if r["agents"] == k and r["threads"] == t)
            if not pts:
                continue
            label = f"K = {k}" if t == threads[-1] else None
            ax.plot([p[0] for p in pts], [p[1] for p in pts], style, marker="o", color=color, label=label)
    ax.axhline(budget, color="red", linewidth=1.5)
    ax.text(0.99, budget * 1.08, f"budget ΔT = {budget:g} ms", color="red", ha="right", va="bottom",
            transform=ax.get_yaxis_transform(), bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.8})
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("particles N")
    ax.set_ylabel("ms per step (filter + prediction, median)")
    ax.set_title(f"interplay scale on '{doc['options']['map']}': solid {threads[-1]} thread(s)"
                 + (", dashed 1 thread" if len(threads) > 1 else ""))
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
