#!/usr/bin/python3
"""Plot the results of `interplay reproduce`.

Reads DIR/reproduce.json (written by `interplay reproduce`) and writes, for every scene:

  OUT/<scene>_routes.png  route probabilities of the subject vehicle over time, one subplot per
                          model that estimates routes (mean line, +-std band, y in [0, 1]);
  OUT/<scene>_error.png   weighted position error against prediction horizon, one line per model
                          with +-std error bars.

The paths written are printed one per line. Existing PNGs are not overwritten unless --force is
given. Errors (unreadable file, invalid JSON, no "scenes", malformed scene, unwritable output)
are reported as one line on stderr with exit code 2.

Only the standard library, matplotlib (Agg backend) and numpy (a dependency of matplotlib) are
used. Values may be null where undefined; they are plotted as gaps.
"""

import argparse
import json
import math
import os
import re
import sys
import textwrap

PROG = "plot_reproduce"

# Fixed colours for the usual route names, so a route looks the same in every subplot and every
# scene; other route names get the remaining colours in order of first appearance.
ROUTE_COLOURS = {"left": "tab:blue", "straight": "tab:green", "right": "tab:red"}
# Fixed colours for the known models (same idea, for the error plots).
MODEL_COLOURS = {"interactive": "tab:blue", "map-based": "tab:orange", "lane-cv": "tab:purple", "ctrv": "tab:green", "cv": "tab:red"}
SPARE_COLOURS = ["tab:purple", "tab:brown", "tab:pink", "tab:gray", "tab:olive", "tab:cyan",
                 "tab:orange", "tab:blue", "tab:green", "tab:red"]


class UsageError(Exception):
    """A problem with the input or output that ends the program with exit code 2."""


def fail(message):
    print(f"{PROG}: {message}", file=sys.stderr)
    sys.exit(2)


def number(value):
    """A float from a JSON value; None, non-numbers and booleans become NaN."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return math.nan
    return float(value)


def series(obj, key):
    """The list obj[key] as floats (NaN where undefined), or [] when absent or not a list."""
    if not isinstance(obj, dict):
        return []
    values = obj.get(key)
    if not isinstance(values, list):
        return []
    return [number(v) for v in values]


def safe_name(scene):
    """A file-name-safe version of a scene name (no path separators or odd characters)."""
    name = re.sub(r"[^A-Za-z0-9._-]", "_", scene).strip(".")
    return name or "scene"


class Palette:
    """Assigns stable colours: fixed ones for known names, spare ones in order of first request."""

    def __init__(self, fixed):
        self.colours = dict(fixed)
        self.spare = [c for c in SPARE_COLOURS if c not in fixed.values()] + SPARE_COLOURS
        self.next_spare = 0

    def __call__(self, name):
        if name not in self.colours:
            self.colours[name] = self.spare[self.next_spare % len(self.spare)]
            self.next_spare += 1
        return self.colours[name]


def load(path):
    try:
        with open(path, "r", encoding="utf-8") as f:
            text = f.read()
    except OSError as e:
        raise UsageError(f"cannot read {path}: {e.strerror or e}")
    except UnicodeDecodeError as e:
        raise UsageError(f"cannot read {path}: not UTF-8 text ({e.reason})")
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as e:
        raise UsageError(f"invalid JSON in {path}: {e.msg} at line {e.lineno} column {e.colno}")
    if not isinstance(doc, dict) or "scenes" not in doc:
        raise UsageError(f"{path} has no \"scenes\" (is it a reproduce.json?)")
    scenes = doc["scenes"]
    if not isinstance(scenes, dict):
        raise UsageError(f"{path}: \"scenes\" must be an object")
    for name, scene in scenes.items():
        if not isinstance(scene, dict):
            raise UsageError(f"{path}: scene \"{name}\" must be an object")
        if not isinstance(scene.get("models"), dict):
            raise UsageError(f"{path}: scene \"{name}\" has no \"models\" object")
    return doc


def scene_routes(scene):
    """The scene's routes in their listed order, then any others the models report."""
    routes = [r for r in scene.get("routes", []) if isinstance(r, str)] \
        if isinstance(scene.get("routes"), list) else []
    for model in scene["models"].values():
        rp = model.get("route_probability") if isinstance(model, dict) else None
        if isinstance(rp, dict):
            routes += [r for r in rp if r not in routes]
    return routes


def title_lines(name, scene, seeds, width_in):
    lines = [name]
    description = scene.get("description")
    if isinstance(description, str) and description:
        lines += textwrap.wrap(description, max(40, int(13 * width_in)))
    if isinstance(seeds, int) and not isinstance(seeds, bool):
        lines.append(f"mean \u00b1 std over {seeds} seed{'s' if seeds != 1 else ''}")
    return "\n".join(lines)


def empty_note(ax, text):
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, color="0.4")
    ax.set_xticks([])
    ax.set_yticks([])


def plot_routes(plt, np, name, scene, seeds, route_colour):
    subject = scene.get("subject", 0)
    vehicle = f"V{subject}" if isinstance(subject, int) and not isinstance(subject, bool) else "subject"
    routes = scene_routes(scene)
    models = [(m, d) for m, d in scene["models"].items()
              if isinstance(d, dict) and isinstance(d.get("route_probability"), dict)]

    ncols = min(max(len(models), 1), 3)
    nrows = max(1, math.ceil(len(models) / ncols))
    width_in = 4.6 * ncols + 1.4
    fig, axes = plt.subplots(nrows, ncols, figsize=(width_in, 3.4 * nrows + 1.4),
                             sharex=True, sharey=True, squeeze=False)
    flat = list(axes.flat)
    if not models:
        empty_note(flat[0], "no model in this scene estimates route probabilities")
    handles = {}
    for ax, (model, data) in zip(flat, models):
        times = series(data, "times_s")
        probabilities = data["route_probability"]
        for route in routes:
            entry = probabilities.get(route)
            mean = series(entry, "mean")
            std = series(entry, "std")
            n = min(len(times), len(mean))
            if n == 0:
                continue
            t = np.array(times[:n])
            m = np.array(mean[:n])
            s = np.array((std + [math.nan] * n)[:n])
            colour = route_colour(route)
            (line,) = ax.plot(t, m, color=colour, lw=1.8, label=route)
            handles.setdefault(route, line)
            lo = np.clip(m - s, 0.0, 1.0)
            hi = np.clip(m + s, 0.0, 1.0)
            ok = np.isfinite(lo) & np.isfinite(hi)
            if ok.any():
                ax.fill_between(t, lo, hi, where=ok, color=colour, alpha=0.2, lw=0)
        ax.set_title(model)
        ax.set_ylim(0.0, 1.0)
        ax.set_xlabel("time [s]")
        ax.grid(True, alpha=0.3)
    for ax in flat[len(models):]:
        if models:
            ax.set_visible(False)
    for row in axes:
        row[0].set_ylabel(f"P(route of {vehicle})")
    if handles:
        ordered = [r for r in routes if r in handles]
        fig.legend([handles[r] for r in ordered], ordered, title="route", loc="center right",
                   frameon=True)
    fig.suptitle(f"{vehicle} route probabilities \u2014 " + title_lines(name, scene, seeds, width_in),
                 fontsize=10)
    fig.tight_layout(rect=(0, 0, 1 - 1.2 / width_in if handles else 1, 1))
    return fig


def error_series(data):
    """(horizons, means, stds) sorted by horizon from a model's weighted_error_m."""
    errors = data.get("weighted_error_m") if isinstance(data, dict) else None
    if not isinstance(errors, dict):
        return None
    points = []
    for key, value in errors.items():
        try:
            horizon = float(key)
        except ValueError:
            continue
        if isinstance(value, dict):
            points.append((horizon, number(value.get("mean")), number(value.get("std"))))
        else:
            points.append((horizon, number(value), math.nan))
    if not points:
        return None
    points.sort()
    return [p[0] for p in points], [p[1] for p in points], [p[2] for p in points]


def plot_error(plt, np, name, scene, seeds, model_colour):
    models = [(m, error_series(d)) for m, d in scene["models"].items()]
    models = [(m, e) for m, e in models if e is not None]
    width_in = 7.5
    fig, ax = plt.subplots(figsize=(width_in, 5.0))
    if not models:
        empty_note(ax, "no model in this scene reports a weighted error")
    # Shift the models slightly sideways so that their error bars do not hide each other.
    all_h = sorted({h for _, e in models for h in e[0]})
    step = min((b - a for a, b in zip(all_h, all_h[1:])), default=1.0) or 1.0
    spread = 0.12 * step
    for i, (model, (horizons, mean, std)) in enumerate(models):
        offset = (i - (len(models) - 1) / 2) * spread / max(len(models) - 1, 1)
        h = np.array(horizons) + offset
        m = np.array(mean)
        s = np.array(std)
        s = np.where(np.isfinite(s), s, 0.0)
        ax.errorbar(h, m, yerr=s, color=model_colour(model), marker="o", ms=4, lw=1.6,
                    capsize=3, label=model)
    if models:
        ax.set_xlabel("prediction horizon [s]")
        ax.set_ylabel("weighted error [m]")
        ax.set_xticks(all_h)
        ax.set_ylim(bottom=0.0)
        ax.grid(True, alpha=0.3)
        ax.legend(title="model", loc="upper left")
    ax.set_title("weighted error vs horizon \u2014 " + title_lines(name, scene, seeds, width_in),
                 fontsize=10)
    fig.tight_layout()
    return fig


def targets(doc, out):
    """[(scene name, routes path, error path)], refusing names that collide after sanitising."""
    result, seen = [], {}
    for name in doc["scenes"]:
        base = safe_name(name)
        if base in seen:
            raise UsageError(f"scenes \"{seen[base]}\" and \"{name}\" would write the same files "
                             f"({base}_*.png)")
        seen[base] = name
        result.append((name, os.path.join(out, base + "_routes.png"),
                       os.path.join(out, base + "_error.png")))
    return result


def save(fig, path, force):
    try:
        with open(path, "wb" if force else "xb") as f:
            fig.savefig(f, format="png", dpi=110)
    except FileExistsError:
        raise UsageError(f"{path} exists (use --force to overwrite)")
    except OSError as e:
        raise UsageError(f"cannot write {path}: {e.strerror or e}")


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Plot route probabilities and weighted errors from `interplay reproduce`. "
                    "Writes OUT/<scene>_routes.png and OUT/<scene>_error.png for every scene "
                    "and prints the paths written.")
    parser.add_argument("json", metavar="REPRODUCE_JSON", help="the reproduce.json to plot")
    parser.add_argument("--out", metavar="DIR",
                        help="directory for the PNGs (created if missing; default: the JSON's directory)")
    parser.add_argument("--force", action="store_true", help="overwrite existing PNGs")
    args = parser.parse_args(argv)

    try:
        doc = load(args.json)
        out = args.out if args.out is not None else (os.path.dirname(args.json) or ".")
        jobs = targets(doc, out)
        if not jobs:
            print(f"{PROG}: warning: {args.json} has no scenes; nothing to plot", file=sys.stderr)
        if not args.force:  # refuse before writing anything, so no partial set is left behind
            for _, routes_png, error_png in jobs:
                for path in (routes_png, error_png):
                    if os.path.lexists(path):
                        raise UsageError(f"{path} exists (use --force to overwrite)")
        try:
            os.makedirs(out, exist_ok=True)
        except OSError as e:
            raise UsageError(f"cannot create output directory {out}: {e.strerror or e}")

        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        import numpy as np

        seeds = doc.get("seeds")
        route_colour = Palette(ROUTE_COLOURS)
        model_colour = Palette(MODEL_COLOURS)
        for name, routes_png, error_png in jobs:
            scene = doc["scenes"][name]
            for path, plot, colours in ((routes_png, plot_routes, route_colour),
                                        (error_png, plot_error, model_colour)):
                fig = plot(plt, np, name, scene, seeds, colours)
                try:
                    save(fig, path, args.force)
                finally:
                    plt.close(fig)
                print(path, flush=True)
    except UsageError as e:
        fail(str(e))
    return 0


if __name__ == "__main__":
    sys.exit(main())
