"""Per-call cost of the Python module on the paper's configuration (the scene of bench/bench_api.cpp:
3 vehicles, built-in intersection4, N = 1000, `paper` preset, 2 threads). Prints the median over
repetitions of: one update (numpy in) plus reading the intentions (N = 1000, and N = 10 where the
module's own cost stands out), the reading alone, and a 5 s prediction with every mode's arrays. Compare with build/bin/interplay_bench_api.

    PYTHONPATH=build/python /usr/bin/python3 python/bench_api.py [REPETITIONS]
"""
import math
import statistics
import sys
import time

import numpy as np

import interplay


def scene(t):
    ids = np.array([1, 2, 3], dtype=np.int64)
    states = np.array([[1.75, -30.0 + 6.0 * t, math.pi / 2, 6.0],
                       [-35.0 + 7.0 * t, -1.75, 0.0, 7.0],
                       [35.0 - 7.0 * t, 1.75, math.pi, 7.0]])
    return ids, states


def fresh(particles=1000):
    e = interplay.Engine("builtin:intersection4", config={"preset": "paper", "threads": 2, "particles": particles})
    for k in range(10):
        e.update(0.2 * k, *scene(0.2 * k))
    return e, 2.0


def step_times(e, t):
    """Median wall time (us) of 15 updates plus reading the intentions, from t = 2.0 to 5.0 s as
    BM_ApiStep_* does."""
    steps = []
    for _ in range(15):
        ids, states = scene(t)
        start = time.perf_counter()
        e.update(t, ids, states)
        e.intentions()
        steps.append((time.perf_counter() - start) * 1e6)
        t += 0.2
    return statistics.median(steps)


def timed(fn, calls):
    start = time.perf_counter()
    for _ in range(calls):
        fn()
    return (time.perf_counter() - start) / calls * 1e6  # microseconds per call


def main(repetitions):
    results = {"step": [], "step_n10": [], "read": [], "predict": []}
    for _ in range(repetitions):
        e, t = fresh()  # as the C++ benchmarks: after 10 updates, t = 2.0 s

        def predict():
            p = e.predict(horizon_s=5.0)
            for a in p.agent_ids:
                p.modes(int(a))
        results["predict"].append(timed(predict, 20))
        results["read"].append(timed(e.intentions, 2000))
        results["step"].append(step_times(e, t))
        # N = 10: the step is cheap, the module's own cost (independent of N) stands out.
        results["step_n10"].append(step_times(*fresh(10)))
    for name, values in results.items():
        print(f"{name:9s} median {statistics.median(values):10.1f} us  (over {repetitions} repetitions)")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 7)
