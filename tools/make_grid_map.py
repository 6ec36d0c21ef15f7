#!/usr/bin/env python3
"""Writes the built-in map `grid` (engine/map/maps/grid.json): G x G unsignalized 4-way intersections,
each laid out like `intersection4` (east-west priority, north-south yielding at a yield line),
spaced D metres apart, joined by two-lane roads, with entry/exit roads at the border.

Usage: python3 tools/make_grid_map.py > engine/map/maps/grid.json
Lane ids: road segments 10000 + 1000 * direction + 10 * road + segment (direction 1 east, 2 north,
3 west, 4 south); connectors 1000 * (intersection + 1) + the intersection4 connector id (e.g. 1113 = intersection 0,
from the south, straight; intersection n = column * G + row)."""

import json

G = 3        # intersections per side
D = 100.0    # spacing (m)
B = 8.0      # half size of the box (approach lanes end here)
H = 1.75     # half lane width
W = 3.5


def seg_id(direction, road, k):
    return 10000 + 1000 * direction + 10 * road + k


def con_id(n, local):
    return 1000 * (n + 1) + local


def arc(center, radius, a0, a1):
    return {"arc": {"center": center, "radius": radius, "from_deg": a0, "to_deg": a1}}


def main():
    lanes = []
    rules = []
    X = [i * D for i in range(G)]
    lo, hi = -D, (G - 1) * D + D  # where the border roads begin and end
    # Road segments. Segment k of a road runs between stations k-1 and k (stations are the
    # intersections; -1 and G the border).
    def stations(k):
        a = lo if k == 0 else X[k - 1] + B
        b = hi if k == G else X[k] - B
        return a, b

    for road in range(G):
        c = X[road]
        for k in range(G + 1):
            a, b = stations(k)
            # eastbound (direction 1) at y = c - H; westbound (3) at y = c + H, running b -> a
            lanes.append({"id": seg_id(1, road, k), "centerline": [[a, c - H], [b, c - H]], "width_m": W})
            lanes.append({"id": seg_id(3, road, G - k), "centerline": [[b, c + H], [a, c + H]], "width_m": W})
            # northbound (2) at x = c + H; southbound (4) at x = c - H
            lanes.append({"id": seg_id(2, road, k), "centerline": [[c + H, a], [c + H, b]], "width_m": W})
            lanes.append({"id": seg_id(4, road, G - k), "centerline": [[c - H, b], [c - H, a]], "width_m": W})
    by_id = {l["id"]: l for l in lanes}
    for l in lanes:
        l["successors"] = []

    for i in range(G):          # column (x)
        for j in range(G):      # row (y)
            n = i * G + j
            cx, cy = X[i], X[j]

            def P(x, y):
                return [cx + x, cy + y]

            # approaches into this intersection and exits out of it
            s_in = seg_id(2, i, j)          # northbound, segment j ends at y = cy - B
            n_out = seg_id(2, i, j + 1)
            e_in = seg_id(3, j, G - (i + 1))  # westbound segment starting east of this box
            w_out = seg_id(3, j, G - i)
            n_in = seg_id(4, i, G - (j + 1))
            s_out = seg_id(4, i, G - j)
            w_in = seg_id(1, j, i)
            e_out = seg_id(1, j, i + 1)
            cons = {
                # from the south (x = +H, heading north)
                112: (e_out, [{"line": [P(H, -B), P(H, -6.5)]}, arc(P(6.5, -6.5), 4.75, 180, 90), {"line": [P(6.5, -H), P(B, -H)]}]),
                113: (n_out, [P(H, -B), P(H, B)]),
                114: (w_out, [{"line": [P(H, -B), P(H, -6.5)]}, arc(P(-6.5, -6.5), 8.25, 0, 90), {"line": [P(-6.5, H), P(-B, H)]}]),
                # from the east (y = +H, heading west)
                123: (n_out, [{"line": [P(B, H), P(6.5, H)]}, arc(P(6.5, 6.5), 4.75, -90, -180), {"line": [P(H, 6.5), P(H, B)]}]),
                124: (w_out, [P(B, H), P(-B, H)]),
                121: (s_out, [{"line": [P(B, H), P(6.5, H)]}, arc(P(6.5, -6.5), 8.25, 90, 180), {"line": [P(-H, -6.5), P(-H, -B)]}]),
                # from the north (x = -H, heading south)
                134: (w_out, [{"line": [P(-H, B), P(-H, 6.5)]}, arc(P(-6.5, 6.5), 4.75, 0, -90), {"line": [P(-6.5, H), P(-B, H)]}]),
                131: (s_out, [P(-H, B), P(-H, -B)]),
                132: (e_out, [{"line": [P(-H, B), P(-H, 6.5)]}, arc(P(6.5, 6.5), 8.25, 180, 270), {"line": [P(6.5, -H), P(B, -H)]}]),
                # from the west (y = -H, heading east)
                141: (s_out, [{"line": [P(-B, -H), P(-6.5, -H)]}, arc(P(-6.5, -6.5), 4.75, 90, 0), {"line": [P(-H, -6.5), P(-H, -B)]}]),
                142: (e_out, [P(-B, -H), P(B, -H)]),
                143: (n_out, [{"line": [P(-B, -H), P(-6.5, -H)]}, arc(P(-6.5, 6.5), 8.25, -90, 0), {"line": [P(H, 6.5), P(H, B)]}]),
            }
            approach = {1: s_in, 2: e_in, 3: n_in, 4: w_in}
            for local, (succ, path) in cons.items():
                cid = con_id(n, local)
                lanes.append({"id": cid, "successors": [succ], "centerline": path, "width_m": W})
                by_id[approach[local // 10 % 10]]["successors"].append(cid)
            major = [e_in, w_in] + [con_id(n, x) for x in (121, 123, 124, 141, 142, 143)]
            rules.append({"id": 90000 + 10 * n + 1, "type": "right_of_way", "priority": major, "yield": [s_in],
                          "stop_lines": {str(s_in): "end"}})
            rules.append({"id": 90000 + 10 * n + 3, "type": "right_of_way", "priority": major, "yield": [n_in],
                          "stop_lines": {str(n_in): "end"}})

    doc = {
        "format": "interplay-map",
        "version": 1,
        "name": "grid",
        "description": (f"{G} x {G} unsignalized 4-way intersections {D:g} m apart (each like intersection4: "
                        "east-west priority, north-south yielding), two-lane roads, for scaling studies. "
                        "Generated by tools/make_grid_map.py."),
        "default_speed_limit_mps": 13.889,
        "default_right_of_way": "first_come_first_served",
        "lanes": lanes,
        "rules": rules,
    }
    out = json.dumps(doc, separators=(",", ": "))
    # one lane per line, so that diffs stay readable
    out = out.replace("{\"id\": ", "\n    {\"id\": ")
    print(out)


if __name__ == "__main__":
    main()
