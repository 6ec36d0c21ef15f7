"""Replays an INTERACTION track file through the interplay Python module and prints the route
probabilities of one vehicle (the README's Python example, as a program).

    PYTHONPATH=build/python /usr/bin/python3 python/tests/replay_interaction.py MAP.osm TRACKS.csv [SECONDS [VEHICLE]]
"""
import sys

import numpy as np

import interplay


def load_tracks(path):
    """The track CSV as a structured array (track_id, frame_id, timestamp_ms, agent_type, x, y, ...)."""
    return np.genfromtxt(path, delimiter=",", names=True, dtype=None, encoding="utf-8")


def replay(map_path, tracks_path, seconds=10.0, particles=1000, vehicle=None, verbose=False):
    """Runs the filter every 0.2 s over the first `seconds` of the recording; returns the route
    probabilities of every vehicle tracked at the end, {track_id: array}."""
    tracks = load_tracks(tracks_path)
    cars = tracks[tracks["agent_type"] == "car"]
    engine = interplay.Engine(interplay.load_map(map_path), config={"particles": particles})
    t0 = cars["timestamp_ms"].min()
    if vehicle is None:  # the first car of the recording
        vehicle = int(cars["track_id"][cars["timestamp_ms"] == t0][0])
    for t_ms in range(int(t0), int(t0 + seconds * 1000) + 1, 200):
        now = cars[cars["timestamp_ms"] == t_ms]
        states = np.column_stack([now["x"], now["y"], now["psi_rad"], np.hypot(now["vx"], now["vy"])])
        engine.update((t_ms - t0) / 1000.0, now["track_id"].astype(np.int64), states,
                      sizes=np.column_stack([now["length"], now["width"]]))
        if verbose and vehicle in [a["id"] for a in engine.intentions()]:
            print(f"t = {(t_ms - t0) / 1000.0:4.1f} s  vehicle {vehicle}: {np.round(engine.route_probabilities(vehicle), 3)}")
    return {a["id"]: a["route_probabilities"] for a in engine.intentions()}


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    replay(sys.argv[1], sys.argv[2], seconds=float(sys.argv[3]) if len(sys.argv) > 3 else 10.0,
           vehicle=int(sys.argv[4]) if len(sys.argv) > 4 else None, verbose=True)
