#!/usr/bin/env python3
"""The page of `interplay view` in a real headless Chromium (Debian's package), checked through the
DOM: vehicle boxes against the track CSV at three times, stepping with the arrow keys, a click on a
vehicle filling the panel, the model switcher, playback, zoom and fit, no console error and no
network request; a screenshot of every page, which must not be blank.

Pages: the paper's scene 1 as `interplay demo` writes it (always), and the shared
TestScenarioForScripts recording and the first minute of EP0 vehicle_tracks_000 (skipped, with a
message, without ../shared/data).

Usage: test_view_browser.py --interplay BUILD/bin/interplay --out FOLDER
"""

import argparse
import base64
import collections
import csv
import json
import math
import os
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools"))
from chromium_cdp import Chromium, find_chromium  # noqa: E402

STEP_MS = 200  # the replay step: dt_s of the presets the pages are made with
READY = "document.body && document.body.dataset.ready === '1'"

failures = []


def check(condition, what):
    print(("ok   " if condition else "FAIL ") + what)
    if not condition:
        failures.append(what)
    return condition


def read_vehicles(csv_path):
    """Per timestamp (ms): {track id: speed (m/s)} of the vehicle rows."""
    at = collections.defaultdict(dict)
    with open(csv_path, newline="") as f:
        for row in csv.DictReader(f):
            if row.get("agent_type", "car") in ("pedestrian/bicycle", "pedestrian", "bicycle"):
                continue
            at[int(row["timestamp_ms"])][int(row["track_id"])] = math.hypot(float(row["vx"]), float(row["vy"]))
    return at


def not_blank(browser, png, name):
    """Most of a blank page is one colour: the scene's part of the screenshot (left of the panel,
    between the bars) must have a drawing. The PNG is decoded by Chromium in a page of its own."""
    page = browser.new_page()
    stats = page.evaluate("""(async () => {
      const img = new Image();
      img.src = 'data:image/png;base64,%s';
      await img.decode();
      const c = document.createElement('canvas');
      c.width = img.width; c.height = img.height;
      const g = c.getContext('2d');
      g.drawImage(img, 0, 0);
      const d = g.getImageData(0, 60, img.width - 340, img.height - 140).data;
      const counts = new Map();
      for (let i = 0; i < d.length; i += 4) { const k = (d[i] << 16) | (d[i + 1] << 8) | d[i + 2]; counts.set(k, (counts.get(k) || 0) + 1); }
      return [d.length / 4, Math.max(...counts.values()), counts.size];
    })()""" % base64.b64encode(png).decode())
    page.call("Page.close")
    total, background, colours = stats
    drawn = 1.0 - background / total
    return check(drawn > 0.02 and colours > 50,
                 "%s: the screenshot is not blank (%.0f%% of the scene drawn, %d colours)" % (name, 100 * drawn, colours))


def set_time(page, t_ms, t_first_ms, frame_ms=100):
    page.evaluate("(() => { const s = document.getElementById('slider'); s.value = '%d'; s.dispatchEvent(new Event('input')); })()"
                  % round((t_ms - t_first_ms) / frame_ms))
    return int(page.evaluate("document.getElementById('time').dataset.tMs"))


def drawn_vehicles(page):
    return page.evaluate("[...document.querySelectorAll('#vehicles .vehicle')].map(v => Number(v.dataset.id))")


def drawn_modes(page):
    return page.evaluate("[...document.querySelectorAll('#predictions .mode')].map(m => [m.dataset.model, Number(m.dataset.agent), m.getAttribute('points')])")


def page_data(html_path):
    with open(html_path, encoding="utf-8") as f:
        text = f.read()
    start = text.index('<script id="view-data" type="application/json">') + len('<script id="view-data" type="application/json">')
    return text, start, text.index("</script>", start)


def click_vehicle(page, vid):
    box = page.evaluate("(() => { const r = document.querySelector('#vehicles .vehicle[data-id=\"%d\"] rect'); if (!r) return null;"
                        " const b = r.getBoundingClientRect(); return [b.x + b.width / 2, b.y + b.height / 2]; })()" % vid)
    if box is None:
        return False
    page.click(box[0], box[1])
    return page.evaluate("document.getElementById('panel-id').dataset.id") == str(vid)


def check_page(browser, html, csv_path, name, out_dir, shot_at=None):
    at = read_vehicles(csv_path)
    times = sorted(at)
    t_first = times[0]
    page = browser.new_page()
    url = "file://" + os.path.abspath(html)
    seconds = page.open(url, READY)
    print("     %s: %.2f s to open and draw (%.1f MB)" % (name, seconds, os.path.getsize(html) / 1e6))
    check(page.evaluate("document.getElementById('title').textContent").strip() != "", name + ": the page has a title")
    check(page.evaluate("document.querySelectorAll('#map .lane').length") > 0, name + ": the map's lanes are drawn")

    # Vehicle boxes at three times against the CSV.
    for q in (0.25, 0.5, 0.75):
        t = times[int(q * (len(times) - 1))]
        shown = set_time(page, t, t_first)
        ids = drawn_vehicles(page)
        check(shown == t and sorted(ids) == sorted(at[t]),
              "%s: at %.1f s the page draws %d vehicles %s, the CSV has %d %s" % (name, t / 1000, len(ids), sorted(ids), len(at[t]), sorted(at[t])))

    # One step with the keyboard, forward and back.
    t = set_time(page, times[len(times) // 2], t_first)
    page.key("ArrowRight")
    after = int(page.evaluate("document.getElementById('time').dataset.tMs"))
    check(after == t + STEP_MS, "%s: -> goes from %d ms to %d ms (one step is %d ms)" % (name, t, after, STEP_MS))
    page.key("ArrowLeft")
    check(int(page.evaluate("document.getElementById('time').dataset.tMs")) == t, name + ": <- goes back one step")

    # A click on a vehicle fills the panel: its id, its speed, route probabilities summing to 1.
    chosen = None
    for tt in [times[int(q * (len(times) - 1))] for q in (0.5, 0.3, 0.7, 0.2, 0.8)]:
        set_time(page, tt, t_first)
        for vid in sorted(at[tt]):
            if not click_vehicle(page, vid):
                continue
            probs = page.evaluate("[...document.querySelectorAll('#routes .route-prob')].map(e => Number(e.dataset.p))")
            if probs:
                chosen = (tt, vid, probs)
                break
        if chosen:
            break
    if check(chosen is not None, name + ": clicking a vehicle shows its route probabilities"):
        tt, vid, probs = chosen
        check(abs(sum(probs) - 1.0) < 0.005, "%s: vehicle %d's route probabilities %s sum to 1" % (name, vid, probs))
        speed = page.evaluate("document.getElementById('panel-speed').textContent")
        check(("speed %.1f m/s" % at[tt][vid]) in speed, "%s: the panel's '%s' is the CSV's speed %.2f m/s" % (name, speed, at[tt][vid]))
        check(page.evaluate("document.getElementById('errors').tBodies[0].rows.length") >= 2, name + ": the panel has errors per model")
        check(page.evaluate("document.getElementById('explanation').hidden") is True,
              name + ": without influences in the data, the panel hides their section")

    # The model switcher changes the drawn modes.
    models = page.evaluate("[...document.getElementById('model').options].map(o => o.textContent)")
    check(len(models) >= 2, name + ": the switcher offers the page's models %s" % models)
    drawn = {}
    for i, m in enumerate(models):
        page.evaluate("(() => { const s = document.getElementById('model'); s.value = '%d'; s.dispatchEvent(new Event('change')); })()" % i)
        drawn[m] = drawn_modes(page)
        check(drawn[m] and all(d[0] == m for d in drawn[m]), "%s: %s draws %d modes, all its own" % (name, m, len(drawn[m])))
    # Scene models may agree where nothing interacts; a map-free model never draws the same.
    for a in models[1:]:
        differs = sorted(d[1:] for d in drawn[a]) != sorted(d[1:] for d in drawn[models[0]])
        if a in ("ctrv", "cv"):
            check(differs, "%s: switching from %s to %s changes the drawn modes" % (name, models[0], a))
        else:
            print("     %s: %s and %s draw %s modes here" % (name, models[0], a, "different" if differs else "the same"))
    for m in models:
        if m in ("ctrv", "cv"):
            agents = [d[1] for d in drawn[m]]
            check(len(agents) == len(set(agents)), name + ": " + m + " draws one mode per vehicle")
    page.evaluate("(() => { const s = document.getElementById('model'); s.value = '0'; s.dispatchEvent(new Event('change')); })()")

    # Playback at x4 with the space bar.
    set_time(page, times[0], t_first)
    box = page.evaluate("(() => { const b = document.querySelector('#speeds button[data-speed=\"4\"]').getBoundingClientRect(); return [b.x + b.width / 2, b.y + b.height / 2]; })()")
    page.click(box[0], box[1])
    check(page.evaluate("document.querySelector('#speeds button[data-speed=\"4\"]').classList.contains('on')"), name + ": x4 is chosen")
    page.key(" ")
    browser.pump(0.8)
    page.key(" ")
    advanced = int(page.evaluate("document.getElementById('time').dataset.tMs")) - times[0]
    check(advanced > 0, "%s: space plays and pauses (%.1f s of scene in 0.8 s at x4)" % (name, advanced / 1000))

    # Zoom with the wheel, then fit.
    before = page.evaluate("document.getElementById('world').getAttribute('transform')")
    page.wheel(500, 400, -300)
    zoomed = page.evaluate("document.getElementById('world').getAttribute('transform')")
    fit = page.evaluate("(() => { const b = document.getElementById('fit').getBoundingClientRect(); return [b.x + b.width / 2, b.y + b.height / 2]; })()")
    page.click(fit[0], fit[1])
    check(zoomed != before and page.evaluate("document.getElementById('world').getAttribute('transform')") == before,
          name + ": the wheel zooms and fit restores the view")

    # The screenshot: a chosen moment, with a vehicle selected.
    t_shot, v_shot, zoom = shot_at or ((chosen[0], chosen[1], 0) if chosen else (times[len(times) // 2], None, 0))
    set_time(page, t_shot, t_first)
    if v_shot is not None and not click_vehicle(page, v_shot) and chosen:
        set_time(page, chosen[0], t_first)
        click_vehicle(page, chosen[1])
    if zoom:  # towards the selected vehicle
        box = page.evaluate("(() => { const r = document.querySelector('#vehicles .vehicle.selected rect'); if (!r) return [500, 400];"
                            " const b = r.getBoundingClientRect(); return [b.x + b.width / 2, b.y + b.height / 2 - 60]; })()")
        page.wheel(box[0], box[1], -zoom)
    png = page.screenshot(os.path.join(out_dir, name + ".png"))
    print("     screenshot: " + os.path.join(out_dir, name + ".png"))
    not_blank(browser, png, name)

    errors = [p for p in page.events("Runtime.exceptionThrown")]
    errors += [p for p in page.events("Runtime.consoleAPICalled") if p.get("type") in ("error", "assert")]
    errors += [p for p in page.events("Log.entryAdded") if p.get("entry", {}).get("level") == "error"]
    check(not errors, name + ": no console error" + ("" if not errors else ": " + json.dumps(errors)[:800]))
    requests = [p["request"]["url"] for p in page.events("Network.requestWillBeSent")]
    check(requests and all(r == url or r.startswith("data:") for r in requests),
          name + ": the page loads nothing but itself %s" % sorted(set(requests))[:5])
    return chosen


def check_influences(browser, html, out_dir, chosen):
    """Page data with per-step influences of the action model (docs/view.md): the panel shows them."""
    text, start, end = page_data(html)
    data = json.loads(text[start:end])
    data["influence_kinds"] = ["free", "preceding", "conflict_yield"]
    for m in data["models"]:
        for p in m["predictions"]:
            for a in p["agents"]:
                for mode in a["modes"]:
                    n = len(mode["sigma_cm"])
                    mode["explanation"] = [[2, 99, -15]] + [[1 if k % 2 else 0, 7 if k % 2 else None, 3] for k in range(1, n)]
    path = os.path.join(out_dir, "with_influences.html")
    with open(path, "w", encoding="utf-8") as f:
        f.write(text[:start] + json.dumps(data, separators=(",", ":")).replace("</", "<\\/") + text[end:])
    page = browser.new_page()
    page.open("file://" + path, READY)
    tt, vid, _ = chosen
    t_first = json.loads(page.evaluate("document.getElementById('view-data').textContent"))["t_first_ms"]
    set_time(page, tt, t_first)
    click_vehicle(page, vid)
    shown = page.evaluate("document.getElementById('explanation').hidden") is False
    now = page.evaluate("document.getElementById('explanation-now').textContent")
    check(shown and "conflict_yield (vehicle 99)" in now and "-1.5 m/s" in now,
          "influences in the data: the panel says what binds the action ('%s')" % now)
    check(page.evaluate("document.querySelectorAll('#explanation-strip rect').length") > 1, "influences: one strip cell per step")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--interplay", required=True)
    ap.add_argument("--out", required=True, help="folder for the pages and screenshots")
    ap.add_argument("--shared", default=os.environ.get("INTERPLAY_SHARED_DATA",
                                                       os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "shared", "data")))
    args = ap.parse_args()
    if not find_chromium():
        print("FAIL chromium not found: run tools/setup.sh (Debian's chromium), or set INTERPLAY_CHROMIUM")
        return 1
    os.makedirs(args.out, exist_ok=True)
    t0 = time.monotonic()

    demo = os.path.join(args.out, "demo")
    r = subprocess.run([args.interplay, "demo", "--out", demo, "--force"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    check(r.returncode == 0, "interplay demo writes scene 1's page" + ("" if r.returncode == 0 else ": " + r.stderr[-400:]))
    pages = [(os.path.join(demo, "scene1.html"), os.path.join(demo, "scene1_tracks.csv"), "view_scene1", (18400, 0, 500))]
    tsfs = os.path.join(args.shared, "interaction", "tracks", "TestScenarioForScripts", "vehicle_tracks_000.csv")
    if os.path.exists(tsfs):
        html = os.path.join(args.out, "TestScenarioForScripts.html")
        r = subprocess.run([args.interplay, "view", "--map", os.path.join(args.shared, "interaction", "maps", "lanelet2_written", "TestScenarioForScripts.osm"),
                            "--tracks", tsfs, "--out", html, "--force", "--every", "0.2", "--no-progress"],
                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        check(r.returncode == 0, "interplay view writes the TestScenarioForScripts page" + ("" if r.returncode == 0 else ": " + r.stderr[-400:]))
        pages.append((html, tsfs, "view_TestScenarioForScripts", None))
        # A minute of real traffic at an intersection (the README's screenshot).
        ep0 = os.path.join(args.shared, "interaction", "tracks", "DR_USA_Intersection_EP0", "vehicle_tracks_000.csv")
        html = os.path.join(args.out, "EP0_000_60s.html")
        r = subprocess.run([args.interplay, "view", "--map", os.path.join(args.shared, "interaction", "maps", "original", "DR_USA_Intersection_EP0.osm"),
                            "--tracks", ep0, "--to", "60", "--out", html, "--force", "--no-progress"],
                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        check(r.returncode == 0, "interplay view writes a minute of EP0" + ("" if r.returncode == 0 else ": " + r.stderr[-400:]))
        windowed = os.path.join(args.out, "EP0_000_60s.csv")
        with open(ep0) as f, open(windowed, "w") as w:  # the CSV rows of the replayed minute
            for i, line in enumerate(f):
                if i == 0 or int(line.split(",")[2]) <= 60000:
                    w.write(line)
        pages.append((html, windowed, "view_EP0_000", (30100, 8, 0)))
    else:
        print("skip TestScenarioForScripts and EP0: no shared data at %s (set INTERPLAY_SHARED_DATA)" % args.shared)
    print("     pages made in %.1f s" % (time.monotonic() - t0))

    t1 = time.monotonic()
    with Chromium() as browser:
        first = None
        for html, tracks, name, shot in pages:
            if os.path.exists(html):
                chosen = check_page(browser, html, tracks, name, args.out, shot)
                first = first or (html, chosen)
        if first and first[1]:
            check_influences(browser, first[0], args.out, first[1])
    print("     browser checks in %.1f s" % (time.monotonic() - t1))
    print("view.browser: %d failed" % len(failures))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
