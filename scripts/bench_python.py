#!/usr/bin/env python3
"""The graspd Python package in-process, timed on the shared reference inputs next to the
Python baseline's own figures from the same run (BENCHMARKS.md, "Python package").

Run by scripts/bench-python with the package's virtualenv (it passes the baseline's JSON):

    bench_python.py --grasps GRASPS.json --baseline-score SCORE.json
                    [--baseline-plan NAME=PLAN.json ...] [--budget S] [--plans N] [--out RAW.json]

Scoring: the ten reference grasps (their contacts and normals) on their own meshes with the
baseline's settings (mu 0.5, gamma 0.1, a 64-edge pyramid, soft fingers, 0.25 kg, g 9.8, gravity at
the object origin, N = 1000, sigma 5 mm, seed 0), one metric per call: graspd.score on each
object's grasps at once (rayon over the grasps) and on one grasp per call, as seconds per grasp
(medians of repeated calls, time.perf_counter); the baseline's are its `score` run's mean
seconds per grasp. Planning: graspd.plan with the report's planner (Sawyer, 1000 antipodal
candidates, ranked by robust force closure N = 1000, d_theta 1 mrad, seed 0) and with the
default (lift probability), median of --plans runs, against the baseline's `plan` run.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import sys
import time
from collections import OrderedDict

import numpy as np

import graspd

METRICS = ["gravity_resistance", "ferrari_canny", "robust_force_closure", "force_closure"]
SETTINGS = dict(mu=0.5, gamma=0.1, num_facets=64, mass=0.25, g=9.8, frame="origin", samples=1000, sigma=0.005, seed=0)


def timed(f, budget, min_reps=3, max_reps=10000):
    f()
    ts = []
    start = time.perf_counter()
    while len(ts) < min_reps or (len(ts) < max_reps and time.perf_counter() - start < budget):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def fmt_s(s):
    if s is None:
        return "—"
    if s >= 1:
        return f"{s:.2f} s"
    if s >= 1e-3:
        return f"{s * 1e3:.3g} ms"
    return f"{s * 1e6:.3g} µs"


def ratio(a, b):
    if a is None or b is None or a <= 0:
        return "—"
    r = b / a
    return f"{r:,.0f}×" if r >= 100 else f"{r:.3g}×"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grasps", required=True)
    ap.add_argument("--baseline-score", required=True)
    ap.add_argument("--baseline-plan", action="append", default=[], metavar="NAME=JSON")
    ap.add_argument("--budget", type=float, default=0.5)
    ap.add_argument("--plans", type=int, default=3)
    ap.add_argument("--out")
    a = ap.parse_args()

    ref = json.load(open(a.grasps))
    base_dir = os.path.dirname(os.path.abspath(a.grasps))
    baseline = json.load(open(a.baseline_score))
    by_mesh = OrderedDict()
    for i, g in enumerate(ref["grasps"]):
        by_mesh.setdefault(g["mesh"], []).append((i, g))

    raw = {"graspd_core": graspd.CORE_VERSION, "python": platform.python_version(), "settings": SETTINGS}
    lines = []
    out = lines.append

    # Loading.
    meshes, load = {}, {}
    for rel in by_mesh:
        path = os.path.join(base_dir, rel)
        meshes[rel] = graspd.Mesh.load(path)
        load[rel] = timed(lambda: graspd.Mesh.load(path), a.budget)
    raw["load_s"] = load

    # Scoring, one metric per call.
    batch, single, values, core = {}, {}, {}, {}
    for m in METRICS:
        per_grasp_batch = []
        per_call = []
        for rel, items in by_mesh.items():
            mesh = meshes[rel]
            c = np.array([g["contacts"] for _, g in items])
            n = np.array([g["normals"] for _, g in items])
            t = timed(lambda: graspd.score(mesh, c, [m], normals=n, **SETTINGS), a.budget)
            per_grasp_batch.append((t, len(items)))
            for k, (i, _) in enumerate(items):
                per_call.append(timed(lambda: graspd.score(mesh, c[k], [m], normals=n[k : k + 1], **SETTINGS), a.budget / 4))
                # The core's own seconds (its timing_s, setup included), one grasp alone.
                [one] = graspd.score(mesh, c[k], [m], normals=n[k : k + 1], **SETTINGS)
                core.setdefault(m, []).append(sum(one.timing_s.values()))
            for (i, _), s in zip(items, graspd.score(mesh, c, [m], normals=n, **SETTINGS)):
                values.setdefault(i, {})[m] = s.raw.get(m) if m != "gravity_resistance" else {
                    "sum": s.gravity_resistance, "norm": s.raw["gravity"]["norm"]}
        batch[m] = sum(t for t, _ in per_grasp_batch) / sum(k for _, k in per_grasp_batch)
        single[m] = statistics.median(per_call)
    raw["score_batch_s_per_grasp"] = batch
    raw["score_single_s"] = single
    raw["values"] = values
    raw["core_timing_s"] = {m: statistics.median(v) for m, v in core.items()}

    out("| metric (one per call) | graspd, each object's grasps in one call (per grasp) | graspd, one grasp per call | of which the core's own (`timing_s`) | baseline (`score`, mean per grasp) | speed-up (baseline / graspd, one grasp per call) |")
    out("|---|---|---|---|---|---|")
    names = {
        "gravity_resistance": "gravity resistance",
        "ferrari_canny": "sampled Ferrari-Canny, N = 1000",
        "robust_force_closure": "robust force closure, N = 1000",
        "force_closure": "force closure (line test + general test)",
    }
    for m in METRICS:
        b = baseline["timing_s"].get(m)
        out(f"| {names[m]} | {fmt_s(batch[m])} | {fmt_s(single[m])} | {fmt_s(raw['core_timing_s'][m])} | {fmt_s(b)} | {ratio(single[m], b)} |")
    for rel in by_mesh:
        b = baseline.get("load_mesh_s", {}).get(os.path.basename(rel))
        r = meshes[rel].report()
        out(f"| load {os.path.basename(rel)} ({r.triangles:,} triangles after repair) | — | {fmt_s(load[rel])} | — | {fmt_s(b)} | {ratio(load[rel], b)} |")
    out("")

    # Values: the deterministic metrics must agree; the Monte Carlo ones use other random streams.
    base_res = {r["index"]: r for r in baseline["results"]}
    out("| grasp | gravity resistance Σ‖f‖ graspd (N) | baseline `_sum` | ‖f‖ graspd | baseline | force closure graspd / baseline | Ferrari-Canny graspd / baseline | RFC graspd / baseline |")
    out("|---|---|---|---|---|---|---|---|")
    worst = 0.0
    for i, g in enumerate(ref["grasps"]):
        v, b = values[i], base_res.get(i, {})
        gr = v["gravity_resistance"]
        bs, bn = b.get("gravity_resistance_sum"), b.get("gravity_resistance")
        if isinstance(bs, (int, float)) and math.isfinite(bs) and math.isfinite(gr["sum"]):
            worst = max(worst, abs(gr["sum"] - bs) / bs)
        rfc = v["robust_force_closure"]["p"] if isinstance(v["robust_force_closure"], dict) else v["robust_force_closure"]
        fc = v["ferrari_canny"]
        out(f"| {g['object']} g{g['index']} | {gr['sum']:.6g} | {bs if isinstance(bs, str) else f'{bs:.6g}'} | {gr['norm']:.6g} | "
            f"{bn if isinstance(bn, str) else f'{bn:.6g}'} | {v['force_closure']} / {b.get('force_closure')} | "
            f"{fc if isinstance(fc, str) else f'{fc:.4g}'} / {b.get('ferrari_canny') if isinstance(b.get('ferrari_canny'), str) else format(b.get('ferrari_canny', float('nan')), '.4g')} | "
            f"{rfc:.3f} / {b.get('robust_force_closure', float('nan')):.3f} |")
    raw["gravity_resistance_worst_relative_difference"] = worst
    out("")
    out(f"Gravity resistance (Σ‖f‖, finite ones): largest relative difference to the baseline {worst:.2e}.")
    out("")

    # Planning.
    plans = {}
    base_plans = dict(x.split("=", 1) for x in a.baseline_plan)
    objects = os.path.join(base_dir, "objects")
    out("| plan (Sawyer, 1000 candidates, seed 0) | graspd.plan (median of %d) | graspd grasp 1: score, RFC | baseline `plan` (plan / total) | baseline's RFC | speed-up (baseline plan / graspd) |" % a.plans)
    out("|---|---|---|---|---|---|")
    for name in ("pawn", "nozzle"):
        path = os.path.join(objects, name + ".obj")
        if not os.path.isfile(path):
            continue
        mesh = graspd.Mesh.load(path)
        bp = json.load(open(base_plans[name])) if name in base_plans else None
        for label, kw in (
            ("ranked by robust force closure (the report's)", dict(metric="robust_force_closure")),
            ("ranked by lift probability (the default)", dict()),
        ):
            ts, plan = [], None
            for _ in range(a.plans):
                t = time.perf_counter()
                plan = graspd.plan(mesh, "sawyer", candidates=1000, seed=0, d_theta=0.001, **kw)
                ts.append(time.perf_counter() - t)
            t_med = statistics.median(ts)
            g = plan.grasps[0] if plan.grasps else None
            rfc = g.metric("robust_force_closure") if g else None
            plans.setdefault(name, {})[label] = {"s": ts, "score": g.score if g else None, "rfc": rfc}
            if bp is not None and "robust" in label:
                e = bp["elapsed_s"]
                base = f"{fmt_s(e['plan'])} / {fmt_s(e['total'])}"
                brfc = bp["metrics"]["robust_force_closure"]
                sp = ratio(t_med, e["plan"])
            else:
                base, brfc, sp = "—", None, "—"
            out(f"| {name}, {label} | {fmt_s(t_med)} | {g.score:.3f}, {rfc:.3f} | {base} | "
                f"{'—' if brfc is None else f'{brfc:.3f}'} | {sp} |")
    raw["plans"] = plans
    print("\n".join(lines))
    if a.out:
        with open(a.out, "w") as f:
            json.dump(raw, f, indent=1, default=str)
    return 0


if __name__ == "__main__":
    sys.exit(main())
