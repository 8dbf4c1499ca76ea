#!/usr/bin/env python3
"""The L1 wrench-space metrics of graspd's bench_wrench next to scipy's Qhull and the
Dex-Net-style method, on the same primitive wrenches (BENCHMARKS.md, "Exact wrench-space
metrics").

    target/release/examples/bench_wrench --no-bnb --wrenches /tmp/w64.json > /tmp/g64.json
    target/release/examples/bench_wrench --no-bnb --num-facets 8 --wrenches /tmp/w8.json > /tmp/g8.json
    ../shared/baseline/run --help >/dev/null   # creates the baseline's venv (numpy, scipy, cvxpy)
    /tmp/graspd-baseline-venv/bin/python scripts/bench-wrench.py /tmp/w64.json /tmp/g64.json [--dexnet]

Qhull: scipy.spatial.ConvexHull of the 6 x n wrenches; its L1 epsilon is the least facet
offset (-equations[:, -1], when every offset is negative: the origin inside) and its volume
hull.volume. Dex-Net's method (`ferrari_canny_L1` in dexnet/grasping/quality.py): the same
hull, then one QP per facet for the facet's point nearest the origin (min ||V a||², a >= 0,
sum a = 1), the least of those norms; solved here by cvxpy with Clarabel, the baseline's QP
stack (Dex-Net uses cvxopt). Times are medians of wall-clock repetitions (time.perf_counter).
"""
import json
import statistics
import sys
import time

import numpy as np
from scipy.spatial import ConvexHull


def timed(f, budget=0.3, min_reps=3, max_reps=1000):
    f()
    ts = []
    start = time.perf_counter()
    while len(ts) < min_reps or (len(ts) < max_reps and time.perf_counter() - start < budget):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def qhull_metrics(w):
    hull = ConvexHull(w)
    offsets = -hull.equations[:, -1]
    eps = float(offsets.min()) if (offsets > 0).all() else 0.0
    return eps, float(hull.volume), len(hull.simplices)


def dexnet_l1(w):
    import cvxpy as cp
    hull = ConvexHull(w)
    if not (hull.equations[:, -1] < 0).all():
        return 0.0
    best = np.inf
    for simplex in hull.simplices:
        v = w[simplex].T
        a = cp.Variable(v.shape[1])
        prob = cp.Problem(cp.Minimize(cp.sum_squares(v @ a)), [a >= 0, cp.sum(a) == 1])
        prob.solve(solver=cp.CLARABEL)
        best = min(best, float(np.sqrt(max(prob.value, 0.0))))
    return best


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    dexnet = "--dexnet" in sys.argv
    dumps = json.load(open(args[0]))
    ours = {r["grasp"]: r for r in json.load(open(args[1]))}
    print("| grasp | L1 epsilon graspd | L1 epsilon Qhull | volume graspd | volume Qhull | facets | graspd L1 | Qhull (epsilon + volume) | graspd volume |"
          + (" Dex-Net-style L1 | Dex-Net-style value |" if dexnet else ""))
    print("|---" * (9 + (2 if dexnet else 0)) + "|")
    for d in dumps:
        w = np.asarray(d["wrenches"], dtype=float)
        eps, vol, nf = qhull_metrics(w)
        t_q = timed(lambda: qhull_metrics(w))
        r = ours[d["grasp"]]
        row = [d["grasp"], f"{r['ferrari_canny_l1']['value']:.6e}", f"{eps:.6e}",
               f"{r['wrench_volume']['value']:.6e}", f"{vol:.6e}", str(nf),
               f"{r['ferrari_canny_l1']['timing']['median_s'] * 1e6:.0f} µs",
               f"{t_q * 1e3:.1f} ms", f"{r['wrench_volume']['timing']['median_s'] * 1e3:.1f} ms"]
        if dexnet:
            t0 = time.perf_counter()
            v = dexnet_l1(w)
            row += [f"{time.perf_counter() - t0:.2f} s", f"{v:.6e}"]
        print("| " + " | ".join(row) + " |", flush=True)


if __name__ == "__main__":
    main()
