"""The Python module: shapes, dtypes, errors, and agreement with the C++ Engine for the same seed."""
import json
import math
import os
import subprocess

import numpy as np
import pytest

import interplay


def scene(t):
    """The paper's three vehicles (bench/bench_filter.cpp) at time t: ids (3,), states (3, 4)."""
    ids = np.array([1, 2, 3], dtype=np.int64)
    states = np.array([[1.75, -30.0 + 6.0 * t, math.pi / 2, 6.0],
                       [-35.0 + 7.0 * t, -1.75, 0.0, 7.0],
                       [35.0 - 7.0 * t, 1.75, math.pi, 7.0]])
    return ids, states


def run(engine, steps):
    for k in range(steps):
        engine.update(0.2 * k, *scene(0.2 * k))
    return engine


@pytest.fixture(scope="module")
def engine():
    return run(interplay.Engine("builtin:intersection4", config={"particles": 300, "seed": 2}, threads=1), 6)


def test_version_and_map():
    assert interplay.__version__.count(".") == 2
    m = interplay.load_map("builtin:intersection4")
    assert len(m) == 20
    ids = m.lane_ids()
    assert ids.dtype == np.int64 and ids.shape == (20,)
    line = m.centerline(int(ids[0]))
    assert line.dtype == np.float64 and line.ndim == 2 and line.shape[1] == 2
    with pytest.raises(interplay.InputError, match="no lane with id"):
        m.centerline(-12345)


def test_bad_maps_and_configs():
    with pytest.raises(interplay.InputError, match="nowhere"):
        interplay.Engine("builtin:nowhere")
    with pytest.raises(interplay.MapError):
        interplay.Engine("/no/such/map.osm")
    with pytest.raises(interplay.InputError, match="particels"):
        interplay.Engine(config={"particels": 10})
    with pytest.raises(interplay.InputError):
        interplay.Engine(config="{not json")
    with pytest.raises(TypeError):
        interplay.Engine(config=3)
    assert issubclass(interplay.InputError, interplay.Error)
    assert issubclass(interplay.Error, RuntimeError)


def test_intentions_shapes_and_dtypes(engine):
    its = engine.intentions()
    assert [a["id"] for a in its] == [1, 2, 3]
    for a in its:
        p = a["route_probabilities"]
        assert p.dtype == np.float64 and p.shape == (len(a["routes"]),)
        assert abs(p.sum() - 1.0) < 1e-9
        assert all(r.dtype == np.int64 for r in a["routes"])
        assert a["mean_state"].shape == (4,)
        assert abs(sum(m["probability"] for m in a["maneuvers"]) - 1.0) < 1e-9
    assert np.array_equal(engine.route_probabilities(1), its[0]["route_probabilities"])
    with pytest.raises(interplay.InputError, match="42"):
        engine.route_probabilities(42)


def test_combinations_marginalise_to_the_intentions(engine):
    its = {a["id"]: a for a in engine.intentions()}
    combos = engine.combinations()
    assert combos and abs(sum(c["probability"] for c in combos) - 1.0) < 1e-9
    for agent, it in its.items():
        marginal = np.zeros(len(it["routes"]))
        for c in combos:
            part = [q for q in c["parts"] if q["agent"] == agent]
            assert len(part) == 1
            marginal[part[0]["route"]] += c["probability"]
        assert np.allclose(marginal, it["route_probabilities"], atol=1e-9)


def test_predictions_shapes_and_metrics(engine):
    p = engine.predict(horizon_s=3.0)
    assert list(p.agent_ids) == [1, 2, 3]
    probs, points, sigmas = p.modes(1)
    m = probs.shape[0]
    assert m >= 1 and points.shape == (m, 15, 5) and sigmas.shape == (m, 15)
    assert points.dtype == np.float64
    assert np.all(np.diff(probs) <= 1e-15)
    assert abs(points[0, 0, 0] - (p.t0 + 0.2)) < 1e-9
    assert len(p.mode_routes(1)) == m
    # The most probable mode as the truth: zero error, no miss.
    truth = np.vstack([[p.t0, *engine.intentions()[0]["mean_state"]], points[0]])
    assert interplay.ml_fde(p, 1, truth, 3.0) == pytest.approx(0.0, abs=1e-9)
    assert interplay.min_ade(p, 1, truth, 3.0) == pytest.approx(0.0, abs=1e-9)
    assert interplay.min_fde(p, 1, truth, 3.0, k=6) == pytest.approx(0.0, abs=1e-9)
    assert interplay.is_miss(p, 1, truth, 3.0) is False
    assert interplay.weighted_rmse(p, 1, truth, 3.0) >= 0.0
    assert math.isfinite(interplay.mixture_nll(p, 1, truth, 3.0))
    assert interplay.ml_fde(p, 1, truth[:5], 3.0) is None  # truth too short
    assert interplay.route_kl(np.array([0.5, 0.5]), 0) == pytest.approx(math.log(2.0))
    with pytest.raises(ValueError, match=r"\(T, 5\)"):
        interplay.ml_fde(p, 1, truth[:, :3], 3.0)
    with pytest.raises(interplay.InputError, match="not in the prediction"):
        interplay.ml_fde(p, 99, truth, 3.0)
    with pytest.raises(interplay.InputError):
        engine.predict(horizon_s=0.3)


def test_wrong_shapes_and_dtypes_are_clear_errors():
    e = interplay.Engine(config={"particles": 100}, threads=1)
    ids, states = scene(0.0)
    with pytest.raises(ValueError, match=r"states: expected shape \(n, 4\).*got \(3, 3\)"):
        e.update(0.0, ids, states[:, :3])
    with pytest.raises(ValueError, match=r"got \(2, 4\)"):
        e.update(0.0, ids, states[:2])
    with pytest.raises(TypeError, match="ids: expected an integer array"):
        e.update(0.0, ids.astype(np.float64), states)
    with pytest.raises(TypeError, match="states: expected a real-valued array"):
        e.update(0.0, ids, states.astype(str))
    with pytest.raises(ValueError, match=r"sizes: expected shape \(n, 2\)"):
        e.update(0.0, ids, states, sizes=np.ones((3, 3)))
    with pytest.raises(ValueError, match=r"ids: expected shape \(n,\)"):
        e.update(0.0, ids.reshape(3, 1), states)
    bad = states.copy()
    bad[1, 3] = -1.0
    with pytest.raises(interplay.InputError, match="agent 2"):
        e.update(0.0, ids, bad)
    with pytest.raises(interplay.InputError):
        e.time  # no update yet
    e.update(0.0, ids, states.astype(np.float32), sizes=np.full((3, 2), 2.0))  # other real dtypes convert
    e.update(0.2, np.empty(0, dtype=np.int64), np.empty((0, 4)))
    assert e.time == pytest.approx(0.2)
    with pytest.raises(interplay.InputError, match="does not increase"):
        e.update(0.2, *scene(0.2))


def test_time_budget_and_diagnostics():
    e = interplay.Engine(config={"particles": 400}, threads=1, time_budget_ms=1e-6, min_particles=60)
    run(e, 4)
    d = e.diagnostics()
    assert d["particles"] == 60 and e.particles == 60
    assert d["ms_total"] > 0.0 and d["agents"] == 3
    e.set_time_budget(0.0)
    assert e.particles == 400
    with pytest.raises(interplay.InputError):
        e.set_time_budget(-5.0)


def test_route_evidence_with_blocked_resampling():
    e = run(interplay.Engine(config={"preset": "fitted", "particles": 300, "route_evidence": True}, threads=1), 4)
    its = {a["id"]: a for a in e.intentions()}
    ev = e.diagnostics()["route_evidence"]
    assert {x["id"] for x in ev} == set(its)
    for x in ev:
        n = len(its[x["id"]]["routes"])
        for key in ("prior", "own", "block"):
            assert x[key].shape == (n,) and abs(x[key].sum() - 1.0) < 1e-9
        assert x["block_agents"] >= 1
    assert run(interplay.Engine(config={"preset": "fitted", "particles": 300}, threads=1), 4).diagnostics()["route_evidence"] == []


def test_model_option_runs_lane_cv():
    e = run(interplay.Engine("builtin:intersection4", model="lane-cv"), 4)
    assert e.model == "lane-cv" and e.particles == 0
    p = e.predict(horizon_s=2.0)
    probs, points, sigmas = p.modes(1)
    # Vehicle 1 drives north on lane 11 at 6 m/s: one mode per route, equally likely, each 6 m/s * t
    # along the lane's centreline (x = 1.75).
    assert probs.shape == (3,) and np.allclose(probs, 1.0 / 3.0) and abs(probs.sum() - 1.0) < 1e-12
    assert points.shape == (3, 10, 5) and sigmas.shape == (3, 10)
    t0_y = -30.0 + 6.0 * 0.6
    assert np.allclose(points[:, :, 1], 1.75) and np.allclose(points[:, -1, 2], t0_y + 12.0)
    assert all(r[0] == 11 for r in p.mode_routes(1))
    with pytest.raises(interplay.InputError, match="lane-cv"):
        e.intentions()
    with pytest.raises(interplay.InputError, match="unknown model"):
        interplay.Engine(model="lanecv")
    assert interplay.Engine().model == "interactive"


def test_one_thread_equals_two():
    a = run(interplay.Engine(config={"particles": 300, "seed": 9}, threads=1), 6)
    b = run(interplay.Engine(config={"particles": 300, "seed": 9}, threads=2), 6)
    for x, y in zip(a.intentions(), b.intentions()):
        assert np.array_equal(x["route_probabilities"], y["route_probabilities"])
        assert np.array_equal(x["mean_state"], y["mean_state"])


def test_agrees_with_the_cpp_engine():
    exe = os.environ.get("INTERPLAY_API_REFERENCE")
    if not exe or not os.path.exists(exe):
        pytest.skip("INTERPLAY_API_REFERENCE (the interplay_api_reference program) not set")
    ref = json.loads(subprocess.run([exe, "7", "12"], check=True, capture_output=True, text=True).stdout)
    e = run(interplay.Engine(config={"preset": "paper", "seed": 7}), 12)
    for r, a in zip(ref["intentions"], e.intentions()):
        assert r["id"] == a["id"]
        assert np.array_equal(np.array(r["route_probabilities"]), a["route_probabilities"])
        assert np.array_equal(np.array(r["mean_state"]), a["mean_state"])
    p = e.predict(horizon_s=3.0)
    for agent, modes in ref["predictions"].items():
        probs, points, _ = p.modes(int(agent))
        assert np.array_equal(probs, np.array([m["probability"] for m in modes]))
        assert np.array_equal(points[:, -1, 1], np.array([m["x"] for m in modes]))
        assert np.array_equal(points[:, -1, 2], np.array([m["y"] for m in modes]))


def test_replays_an_interaction_track_file():
    data = os.environ.get("INTERPLAY_SHARED_DATA") or os.environ.get("INTERPLAY_SHARED_DATA_DIR", "")
    osm = os.path.join(data, "interaction/maps/original/DR_USA_Intersection_EP0.osm")
    csv = os.path.join(data, "interaction/tracks/DR_USA_Intersection_EP0/vehicle_tracks_000.csv")
    if not (os.path.exists(osm) and os.path.exists(csv)):
        pytest.skip(f"shared data not found at {data!r} (set INTERPLAY_SHARED_DATA)")
    import replay_interaction
    probs = replay_interaction.replay(osm, csv, seconds=3.0, particles=200)
    assert probs, "no vehicle tracked"
    for p in probs.values():
        assert abs(p.sum() - 1.0) < 1e-9 or p.size == 0


INFLUENCES = {"free", "vehicle_dynamics", "speed_limit", "curvature", "stop_line", "preceding",
              "conflict_after", "conflict_before"}


def test_explanations_and_influences(engine):
    # Every mode explains each of its points; the filter's influences are probability shares.
    p = engine.predict(horizon_s=2.0)
    probs, points, _ = p.modes(1)
    ex = p.explanations(1)
    assert len(ex) == probs.shape[0]
    for mode in ex:
        assert len(mode["steps"]) == points.shape[1]
        for step in mode["steps"]:
            assert step["influence"] in INFLUENCES
            assert math.isfinite(step["accel"])
            assert step["other"] is None or step["other"] in (2, 3)
    for a in engine.intentions():
        shares = a["influences"]
        assert shares and all(s["influence"] in INFLUENCES for s in shares)
        assert abs(sum(s["share"] for s in shares) - 1.0) < 1e-9


def test_fitted_preset_splits_modes_into_variants():
    e = run(interplay.Engine("builtin:intersection4", config={"preset": "fitted", "particles": 300}, threads=1), 6)
    p = e.predict(horizon_s=3.0)
    probs, _, _ = p.modes(1)
    variants = [m["variant"] for m in p.explanations(1)]
    assert set(variants) <= {"nominal", "slow", "fast", "slower", "faster", "slowest", "fastest", "waits"}
    assert variants[0] == "nominal"
    assert abs(probs.sum() - 1.0) < 1e-9


def test_busy_scene_beyond_the_joint_filter_uses_the_lane_cv_fallback():
    """100 vehicles at once: the first 64 in the joint filter, the others predicted by lane-cv and
    flagged; nothing throws (docs/reliability.md, "Busy scenes")."""
    m = interplay.load_map("builtin:grid")
    lanes = m.lane_ids()
    assert len(lanes) >= 100
    starts = []
    for lane in lanes[:100]:
        line = m.centerline(int(lane))
        k = len(line) // 2
        d = line[min(k + 1, len(line) - 1)] - line[max(k - 1, 0)]
        starts.append((line[k][0], line[k][1], math.atan2(d[1], d[0])))
    ids = np.arange(1, 101, dtype=np.int64)
    engine = interplay.Engine("builtin:grid", config={"particles": 64, "seed": 4}, threads=1)
    for k in range(3):
        t = 0.2 * k
        states = np.array([[x + 8.0 * t * math.cos(h), y + 8.0 * t * math.sin(h), h, 8.0] for x, y, h in starts])
        engine.update(t, ids, states)
    d = engine.diagnostics()
    assert d["agents"] == 64 and d["fallback_agents"] == 36 and d["fallback_total"] == 36
    assert len(engine.intentions()) == 64
    p = engine.predict(horizon_s=2.0, max_combinations=4)
    assert len(p.agent_ids) == 100
    assert list(p.fallback_ids) == list(range(65, 101))
    assert p.is_fallback(65) and not p.is_fallback(64)
    probs, points, _ = p.modes(80)
    assert points.shape[0] == probs.shape[0] >= 1 and np.all(np.isfinite(points))
