#!/usr/bin/env python3
"""Render scripts/bench-baseline's measurements as markdown (stdlib only).

    bench_table.py --graspd GRASPD.json --score SCORE.json [--timings TIMINGS.json]
                   [--criterion CRITERION_DIR] [--meta META.json]
                   [--plan PLAN.json [--baseline-plan OBJECT=FILE]... [--baseline-rescore OBJECT=FILE]...]

GRASPD.json   output of `cargo run --release -p graspd-core --example bench_table` (per-grasp medians;
              crates/graspd-core/benches/bench_table.rs)
SCORE.json    output of `../shared/baseline/run score --grasps ... --json` (mean s per grasp)
TIMINGS.json  timings.json of `../shared/baseline/run time [--quick] --out DIR` (per-op medians)
PLAN.json     output of `cargo run --release -p graspd-core --example bench_plan` (planner, approach search,
              samplers; crates/graspd-core/benches/bench_plan.rs);
              with --baseline-plan OBJECT=FILE (the baseline's `plan --json`) and --baseline-rescore
              OBJECT=FILE (the baseline's `score --json` of graspd's planned grasps)
CRITERION_DIR target/criterion of `cargo bench -p graspd-core --features bench --bench metrics` (adds criterion's medians;
              crates/graspd-core/benches/metrics.rs)
META.json     {"machine": ..., "commands": [...], ...} written by scripts/bench-baseline
"""

import argparse
import json
import os
import statistics
import sys

# Targets (seconds) for one grasp of the reference data on the 2-core machine.
TARGETS = [
    ("gravity resistance", "gravity_resistance", "all", 10e-6, "gravity_resistance", None),
    ("gravity resistance including setup (grasp map + ForceProblem::new)", "setup_gravity_resistance", "all",
     10e-6, "gravity_resistance", "informational: the baseline's call builds its QP each time"),
    ("sampled Ferrari-Canny, N = 1000", "ferrari_canny", "all", 2e-3, "ferrari_canny", None),
    # Issue 12 set exact Ferrari-Canny's target at 1 ms as the median over the ten grasps
    # (BENCHMARKS.md, "Exact wrench-space metrics"); this table checks the mean against it.
    ("exact Ferrari-Canny (tol 1e-3)", "ferrari_canny_exact", "all", 1e-3, "ferrari_canny",
     "baseline has no exact Ferrari-Canny: ratio to its sampled N = 1000"),
    ("robust force closure N = 1000, contacts mode, pawn", "robust_force_closure", "pawn", 1e-3,
     "robust_force_closure", None),
    ("robust force closure N = 1000, pose mode, pawn", "robust_force_closure_pose", "pawn", 2e-3,
     "robust_force_closure", "baseline has no pose mode (the report skipped it): ratio to its contacts mode"),
]
LOAD_TARGET = 60e-3


def fmt_t(s):
    if s is None:
        return "—"
    if isinstance(s, str):
        return s
    if s < 1e-3:
        return "%.3g µs" % (s * 1e6)
    if s < 1.0:
        return "%.3g ms" % (s * 1e3)
    return "%.3g s" % s


def fmt_ratio(r):
    return "%.2f×" % r if r < 10 else "%s×" % format(int(float("%.3g" % r)), ",")


def fmt_x(b, g):
    if b is None or g is None or g <= 0:
        return "—"
    r = b / g
    if r >= 100:
        return "%s×" % format(int(float("%.3g" % r)), ",")
    return "%.3g×" % r


def med(ts):
    return statistics.median(ts) if ts else None


def mean(ts):
    return statistics.fmean(ts) if ts else None


class Data:
    def __init__(self, graspd, score, timings):
        self.g = graspd
        self.s = score
        self.t = timings
        # Pair grasps by position (both tools read the same file in the same order).
        if len(graspd["grasps"]) != len(score["results"]):
            sys.exit("bench_table.py: graspd timed %d grasps, the baseline %d"
                     % (len(graspd["grasps"]), len(score["results"])))

    def gsel(self, obj):
        return [g for g in self.g["grasps"] if obj == "all" or g["object"] == obj]

    def bsel(self, obj):
        return [r for r in self.s["results"] if obj == "all" or r.get("object") == obj]

    def g_one(self, obj, idx, op, key="timing"):
        for g in self.g["grasps"]:
            if g["object"] == obj and g["input_index"] == idx and op in g.get(key, {}):
                return g[key][op]["median_s"]
        return None

    def b_one(self, obj, idx, op):
        for r in self.s["results"]:
            if r.get("object") == obj and r.get("input_index") == idx:
                return r["timing_s"].get(op)
        return None

    def g_mean(self, obj, op, key="timing"):
        return mean([g[key][op]["median_s"] for g in self.gsel(obj) if op in g.get(key, {})])

    def g_max(self, obj, op):
        v = [g["timing"][op]["median_s"] for g in self.gsel(obj) if op in g["timing"]]
        return max(v) if v else None

    def g_median(self, obj, op):
        return med([g["timing"][op]["median_s"] for g in self.gsel(obj) if op in g["timing"]])

    def b_mean(self, obj, op):
        return mean([r["timing_s"][op] for r in self.bsel(obj) if op in r["timing_s"]])


def table(rows, header=("operation", "graspd", "baseline", "speed-up (baseline/graspd)", "notes")):
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in rows:
        out.append("| " + " | ".join(r) + " |")
    return out


def row(name, g, b, note="", g1=None):
    cells = [name, fmt_t(g), fmt_t(b), fmt_x(b, g), note]
    if g1 is not False:
        cells.insert(2, fmt_t(g1))
    return cells


def score_section(d):
    L = []
    hdr = ("operation", "graspd", "graspd, 1 thread", "baseline", "speed-up (baseline/graspd)", "notes")
    rows = []
    n_all = len(d.g["grasps"])
    rows.append(row("gravity resistance (solve on a prepared ForceProblem)", d.g_mean("all", "gravity_resistance"),
                    d.b_mean("all", "gravity_resistance"),
                    "baseline: cvxpy QP built and solved per call (grasp map included)"))
    rows.append(row("setup (grasp map + ForceProblem::new)", d.g_mean("all", "setup"), None,
                    "baseline: see get_grasp_map below"))
    rows.append(row("setup + gravity resistance", d.g_mean("all", "setup_gravity_resistance"),
                    d.b_mean("all", "gravity_resistance"), "like for like with the baseline's call"))
    rows.append(row("sampled Ferrari-Canny, N = 1000", d.g_mean("all", "ferrari_canny"),
                    d.b_mean("all", "ferrari_canny"), "baseline: parametrized cvxpy QP, built once per grasp",
                    d.g_mean("all", "ferrari_canny", "timing_1thread")))
    rows.append(row("exact Ferrari-Canny, tol 1e-3", d.g_mean("all", "ferrari_canny_exact"),
                    d.b_mean("all", "ferrari_canny"),
                    "baseline has none: ratio to its sampled N = 1000 (single-threaded in graspd)"))
    for obj in ["all", "pawn", "nozzle"]:
        what = "all %d grasps" % n_all if obj == "all" else "%s (%d grasps)" % (obj, len(d.gsel(obj)))
        rows.append(row("robust force closure N = 1000, contacts mode, %s" % what,
                        d.g_mean(obj, "robust_force_closure"), d.b_mean(obj, "robust_force_closure"),
                        "snap to surface + re-read normals; baseline: batched closest-point query",
                        d.g_mean(obj, "robust_force_closure", "timing_1thread")))
    for obj in ["pawn", "nozzle"]:
        rows.append(row("robust force closure N = 1000, pose mode, %s (%d grasps)" % (obj, len(d.gsel(obj))),
                        d.g_mean(obj, "robust_force_closure_pose"), d.b_mean(obj, "robust_force_closure"),
                        "fingers closed again per sample; baseline has no pose mode: ratio to its contacts mode",
                        d.g_mean(obj, "robust_force_closure_pose", "timing_1thread")))
    rows.append(row("force closure (two-contact line test)", d.g_mean("all", "force_closure"),
                    d.b_mean("all", "force_closure"), ""))
    for name, lm in d.g["load_mesh"].items():
        b = d.s.get("load_mesh_s", {}).get(name)
        rows.append(row("load %s (%.2f MB, %s triangles after repair)" % (name, lm["bytes"] / 1e6,
                                                                         format(lm["triangles"], ",")),
                        lm["timing"]["median_s"], b,
                        "graspd: parse + weld + repair + BVH, median of %d; baseline: trimesh.load_mesh + "
                        "fix_normals, one call" % lm["timing"]["n"]))
    L += table(rows, hdr)
    L.append("")
    L.append("One grasp (graspd: median of repetitions; baseline: its single call in the score run):")
    L.append("")
    rows = []
    for obj, idx in [("pawn", 3), ("nozzle", 1)]:
        for op, bop, label in [("gravity_resistance", "gravity_resistance", "gravity resistance"),
                               ("setup_gravity_resistance", "gravity_resistance", "setup + gravity resistance"),
                               ("ferrari_canny", "ferrari_canny", "sampled Ferrari-Canny N = 1000"),
                               ("ferrari_canny_exact", "ferrari_canny", "exact Ferrari-Canny (vs sampled)"),
                               ("robust_force_closure", "robust_force_closure", "RFC contacts N = 1000"),
                               ("robust_force_closure_pose", "robust_force_closure",
                                "RFC pose N = 1000 (vs contacts)")]:
            rows.append(row("%s g%d: %s" % (obj, idx, label), d.g_one(obj, idx, op), d.b_one(obj, idx, bop), "",
                            d.g_one(obj, idx, op, "timing_1thread")))
    L += table(rows, hdr)
    return L


# timings.json keys of `run time` -> (graspd value function, note)
def time_map(d):
    pawn_fc = med([g["timing"]["ferrari_canny"]["median_s"] for g in d.g["grasps"][:2]])
    pairs = [(d.g_one("pawn", 3, "ferrari_canny"), d.g_one("nozzle", 1, "ferrari_canny"))]
    return {
        "get_grasp_map": (d.g_median("all", "setup"), "graspd: grasp map + SVD + fast-path precomputation"),
        "contact_forces_exist_naive[CLARABEL] gravity wrench": (
            d.g_median("all", "setup_gravity_resistance"), "graspd: setup + solve"),
        "contact_forces_exist_parametrized[CLARABEL] (ContactForceQP.solve)": (
            d.g_median("all", "gravity_resistance"), "graspd: one solve on a prepared ForceProblem"),
        "gravity_resistance (naive QP, CLARABEL)": (d.g_median("all", "setup_gravity_resistance"),
                                                    "graspd: setup + gravity resistance"),
        "ferrari_canny N=1000 (naive: 1000 x contact_forces_exist, CLARABEL)": (
            med([x for x in pairs[0] if x is not None]), "pawn g3, nozzle g1"),
        "ferrari_canny N=1000 (parametrized QP, CLARABEL)": (pawn_fc, "pawn g1, g2"),
        "robust_fc N=1000 default reading, per-sample loop [pawn]": (
            d.g_one("pawn", 3, "robust_force_closure"), "pawn g3"),
        "robust_fc N=1000 default reading, per-sample loop [nozzle]": (
            d.g_one("nozzle", 1, "robust_force_closure"), "nozzle g1"),
        "robust_fc N=1000 default reading, batched [pawn]": (
            d.g_median("pawn", "robust_force_closure"), "median over the 5 pawn grasps"),
        "robust_fc N=1000 default reading, batched [nozzle]": (
            d.g_median("nozzle", "robust_force_closure"), "median over the 5 nozzle grasps"),
    }


def plan_time_map(gp):
    """`time` rows that graspd's planner benchmark (bench_plan) answers."""
    out = {}
    if not gp:
        return out
    for obj, o in gp["objects"].items():
        lab = TIME_SEARCH_INPUT.get(obj)
        for srch in o["approach_search"]["reference_grasps"]["searches"]:
            if srch["label"] == lab:
                out["approach_angle_search 3142 angles [%s]" % lab] = (
                    srch["timing"]["median_s"],
                    "graspd: %d ring angles checked with the full gripper and the table (see Planner)"
                    % (srch["checked"] or 0))
        g = o["plan"]["timing"]["median_s"]
        note = "graspd: whole plan, adaptive, median of %d (see Planner)" % o["plan"]["timing"]["n"]
        out["full_plan 1000 candidates, per-sample-loop RFC [%s] (EXTRAPOLATED)" % obj] = (g, note)
        out["full_plan 1000 candidates, batched RFC [%s] (EXTRAPOLATED from 20)" % obj] = (g, note)
    return out


def time_section(d, gp=None):
    T = d.t["timings"]
    gm = time_map(d)
    gm.update(plan_time_map(gp))
    rows = []
    for k, v in T.items():
        b = v.get("median_s", v.get("estimated_total_s", v.get("total_s")))
        note = []
        if v.get("extrapolated"):
            note.append("baseline measured on %s samples, scaled to 1000" % v.get("measured_samples"))
        if "EXTRAPOLATED" in k:
            note.append("baseline extrapolated")
        g, gnote = gm.get(k, (None, "no graspd equivalent"))
        if gnote:
            note.insert(0, gnote)
        rows.append([k.replace("|", "/"), fmt_t(g), fmt_t(b), fmt_x(b, g), "; ".join(note)])
    return table(rows)


def targets_section(d):
    rows = []
    for label, op, obj, target, bop, note in TARGETS:
        g = d.g_mean(obj, op)
        worst = d.g_max(obj, op)
        b = d.b_mean(obj, bop)
        if g is None:
            met = "—"
        elif worst <= target:
            met = "yes"
        elif g <= target:
            met = "mean yes, worst grasp no"
        else:
            met = "no (%s over)" % fmt_ratio(g / target)
        rows.append([label, fmt_t(target), fmt_t(g), fmt_t(worst), fmt_t(b), fmt_x(b, g), met, note or ""])
    lm = d.g["load_mesh"].get("pawn.obj")
    if lm:
        g = lm["timing"]["median_s"]
        b = d.s.get("load_mesh_s", {}).get("pawn.obj")
        rows.append(["load pawn.obj (3.5 MB) with welding and BVH", fmt_t(LOAD_TARGET), fmt_t(g), fmt_t(g),
                     fmt_t(b), fmt_x(b, g), "yes" if g <= LOAD_TARGET else "no (%s over)" % fmt_ratio(g / LOAD_TARGET),
                     "median of %d loads" % lm["timing"]["n"]])
    hdr = ("target", "limit", "graspd (mean per grasp)", "graspd (worst grasp)", "baseline (mean per grasp)",
           "speed-up", "met", "notes")
    return table(rows, hdr)


def values_section(d):
    rows = []
    for g, r in zip(d.g["grasps"], d.s["results"]):
        v = g["values"]

        def f(x, fmt):
            return x if isinstance(x, str) else fmt % x

        rows.append(["%s g%d" % (g["object"], g["input_index"]),
                     f(v["gravity_resistance_norm"], "%.3f"), f(r.get("gravity_resistance"), "%.3f"),
                     f(v["ferrari_canny"], "%.4g"), f(v["ferrari_canny_exact"], "%.4g"),
                     f(r.get("ferrari_canny"), "%.4g"),
                     "%.3f" % v["robust_force_closure"], f(r.get("robust_force_closure"), "%.3f"),
                     "%.3f" % v["robust_force_closure_pose"]])
    hdr = ("grasp", "GR ‖f‖ graspd", "GR ‖f‖ baseline", "FC graspd", "FC exact graspd", "FC baseline",
           "RFC graspd", "RFC baseline", "RFC pose graspd")
    return table(rows, hdr)


# ---------------------------------------------------------------------------------------------
# Planner and samplers (crates/graspd-core/benches/bench_plan.rs, the baseline's `plan --json`)
# ---------------------------------------------------------------------------------------------
PLAN_TARGET = {"pawn": 300e-3}       # whole plan on the pawn, 2 cores
SEARCH_TARGET = 5e-3                 # one approach search, 3142 angles, full gripper geometry
REPORT_RFC = {"pawn": 0.49, "nozzle": 0.40}   # the report's best custom grasps (Fig. 1-6)
TIME_SEARCH_INPUT = {"pawn": "pawn g3", "nozzle": "nozzle g1"}  # the baseline's `time` inputs


def met_cell(g, target):
    if target is None or g is None:
        return "—", "—"
    return fmt_t(target), ("yes" if g <= target else "no (%s over)" % fmt_ratio(g / target))


def fnum(x, f="%.3f"):
    if x is None:
        return "—"
    if isinstance(x, str):
        return x
    return f % x


def ci(c):
    return "—" if not c else "[%.3f, %.3f]" % tuple(c)


def b_time_key(timings, prefix, obj):
    if not timings:
        return None
    for k, v in timings["timings"].items():
        if k.startswith(prefix) and "[%s" % obj in k:
            return k, v
    return None


def objects_in_order(gp):
    order = ["pawn", "nozzle"]
    return sorted(gp["objects"].items(), key=lambda kv: (order.index(kv[0]) if kv[0] in order else 99, kv[0]))


def ranking(plan):
    """The plan's ranking metric and its full sample count, as the planner JSON names them."""
    metric = plan.get("metric", "robust_force_closure")
    n = plan.get("samples_per_candidate", 1000)
    return "%s N = %d" % ({"lift_probability": "lift probability", "robust_force_closure": "RFC"}.get(metric, metric), n)


def planner_section(gp, bplans, brescore, timings):
    """The Planner tables: times, RFC of the planned grasps, the adaptive check."""
    L = []
    # Summary of the planner targets.
    rows = []
    objs = objects_in_order(gp)
    for obj, o in objs:
        if obj in PLAN_TARGET:
            g = o["plan"]["timing"]["median_s"]
            rows.append(["whole plan on the %s (1000 candidates, %s, d_theta 0.001, 2 cores)" % (obj, ranking(o["plan"])),
                         fmt_t(PLAN_TARGET[obj]), fmt_t(g), met_cell(g, PLAN_TARGET[obj])[1],
                         "median of %d; runs %s" % (o["plan"]["timing"]["n"],
                                                   ", ".join(fmt_t(x) for x in o["plan"]["runs_s"]))])
    for obj, o in objs:
        lab = TIME_SEARCH_INPUT.get(obj)
        for srch in o["approach_search"]["reference_grasps"]["searches"]:
            if srch["label"] == lab:
                g = srch["timing"]["median_s"]
                rows.append(["one approach search, %s contacts (the baseline's `time` input)" % lab,
                             fmt_t(SEARCH_TARGET), fmt_t(g), met_cell(g, SEARCH_TARGET)[1],
                             "1 thread %s" % fmt_t(srch["timing_1thread"]["median_s"])])
    allsearch = [(obj, srch) for obj, o in objs for key in ("reference_grasps", "planned_grasps")
                 for srch in o["approach_search"][key]["searches"]]
    if allsearch:
        ts = sorted(srch["timing"]["median_s"] for _, srch in allsearch)
        over = [srch for _, srch in allsearch if srch["timing"]["median_s"] > SEARCH_TARGET]
        rows.append(["one approach search, all %d contact pairs timed (reference + planned, both objects)"
                     % len(ts), fmt_t(SEARCH_TARGET), "median %s, worst %s" % (fmt_t(statistics.median(ts)),
                                                                             fmt_t(ts[-1])),
                     "%d of %d within" % (len(ts) - len(over), len(ts)), ""])
    for obj, o in objs:
        want = REPORT_RFC.get(obj)
        r = o["plan"]["rfc"]
        if want is not None and r.get("top1") is not None:
            rows.append(["robust force closure of the best planned grasp, %s" % obj, ">= %.2f" % want,
                         "%.3f %s" % (r["top1"], ci(r.get("top1_ci95"))), "yes" if r["top1"] >= want else "no",
                         "the report's best custom %s grasp" % obj])
    for obj, o in objs:
        chk = o.get("adaptive_check")
        if chk:
            rows.append(["adaptive top-5 scores within the full-sample run's 95 %% intervals, %s" % obj, "all 5",
                         "%d of %d" % (sum(1 for x in chk["rows"] if x["within_ci"]), len(chk["rows"])),
                         "yes" if chk["all_within_ci"] else "no",
                         "same candidates: %s" % ("yes" if chk["same_candidates"] else "no")])
    L += table(rows, ("target", "limit", "graspd", "met", "notes"))
    L.append("")
    rows = []
    hdr = ("operation", "graspd", "baseline", "speed-up (baseline/graspd)", "target", "met", "notes")
    T = timings
    for obj, o in objects_in_order(gp):
        b = bplans.get(obj)
        be = b["elapsed_s"] if b else {}
        p, pf = o["plan"], o.get("plan_full")
        st = p["stats"]
        g = p["timing"]["median_s"]
        tgt, met = met_cell(g, PLAN_TARGET.get(obj))
        n = p.get("samples_per_candidate", 1000)
        rows.append(["%s: whole plan, 1000 candidates, %s, adaptive (graspd default)" % (obj, ranking(p)), fmt_t(g),
                     fmt_t(be.get("plan")), fmt_x(be.get("plan"), g), tgt, met,
                     "graspd: median of %d plans (%s), %s Monte Carlo samples (%.1f %% of %d x %d), %d approach "
                     "searches, 5 grasps scored with all metrics; baseline: `plan`, batched RFC, 1 run, best "
                     "grasp only" % (p["timing"]["n"], ", ".join(fmt_t(x) for x in p["runs_s"]),
                                     format(st["samples_used"], ","), 100.0 * st["samples_used"] / max(1, n * st["scored"]),
                                     n, st["scored"], st["approach_searched"])])
        if pf:
            gf = pf["timing"]["median_s"]
            tgt, met = met_cell(gf, PLAN_TARGET.get(obj))
            rows.append(["%s: whole plan, adaptive off (every candidate N = %d)" % (obj, p.get("samples_per_candidate", 1000)), fmt_t(gf),
                         fmt_t(be.get("plan")), fmt_x(be.get("plan"), gf), tgt, met,
                         "graspd: 1 run, %d approach searches" % pf["stats"]["approach_searched"]])
        loop = b_time_key(T, "full_plan 1000 candidates, per-sample-loop RFC", obj)
        if loop:
            bl = loop[1].get("estimated_total_s")
            rows.append(["%s: whole plan vs the baseline's per-sample-loop RFC (as the report describes it)" % obj,
                         fmt_t(g), fmt_t(bl), fmt_x(bl, g), "—", "—",
                         "baseline EXTRAPOLATED by `time --quick` from %s candidates (%s each): pool + 1000 x "
                         "per candidate + one search" % (loop[1].get("measured_candidates"),
                                                         fmt_t(loop[1]["per_candidate"]["mean_s"]))])
        rows.append(["%s: sampling 1000 candidates" % obj, fmt_t(st["sample_s"]), fmt_t(be.get("pool_sampling")),
                     fmt_x(be.get("pool_sampling"), st["sample_s"]), "—", "—",
                     "graspd: antipodal, %s draws; baseline: 5000-point pool, pairs drawn from it"
                     % format(st["attempts"], ",")])
        if b:
            rows.append(["%s: scoring, per candidate (%s)" % (obj, ranking(p)),
                         fmt_t(st["score_s"] / max(1, st["scored"])), fmt_t(be.get("per_candidate_mean")),
                         fmt_x(be.get("per_candidate_mean"), st["score_s"] / max(1, st["scored"])), "—", "—",
                         "graspd: adaptive scoring phase / 1000%s; baseline: batched RFC, mean"
                         % (", full-sample %s" % fmt_t(pf["stats"]["score_s"] / max(1, pf["stats"]["scored"]))
                            if pf else "")])
        a = o["approach_search"]
        ref = {s["label"]: s for s in a["reference_grasps"]["searches"]}
        lab = TIME_SEARCH_INPUT.get(obj)
        one = ref.get(lab)
        bt = b_time_key(T, "approach_angle_search", obj)
        if one:
            gs = one["timing"]["median_s"]
            bs = bt[1]["median_s"] if bt and ("[%s]" % lab) in bt[0] else None
            tgt, met = met_cell(gs, SEARCH_TARGET)
            rows.append(["%s: one approach search, %s contacts" % (obj, lab), fmt_t(gs), fmt_t(bs), fmt_x(bs, gs),
                         tgt, met,
                         "graspd: %s of 6283 ring angles checked with the full gripper (2 fingers, palm, 5 cm "
                         "approach path, table), %.0f %% free, median of %d, 1 thread %s; baseline (`time "
                         "--quick`): 3142 angles, 2 finger segments%s"
                         % (one["checked"], 100 * (one["valid_fraction"] or 0), one["timing"]["n"],
                            fmt_t(one["timing_1thread"]["median_s"]),
                            ", %.0f %% free" % (100 * bt[1]["valid_fraction"]) if bs and "valid_fraction" in bt[1]
                            else "")])
        for key, what, bkey in (("reference_grasps", "the %d reference grasps' contacts", None),
                                ("planned_grasps", "the %d planned grasps' contacts", "approach_search")):
            r = a[key]
            n = len(r["searches"])
            gs = r["median_s"]
            bs = be.get(bkey) if bkey else None
            tgt, met = met_cell(gs, SEARCH_TARGET)
            wmet = met_cell(r["max_s"], SEARCH_TARGET)[1]
            nf = sum(1 for s in r["searches"] if not s["found"])
            rows.append(["%s: one approach search, median over %s" % (obj, what % n), fmt_t(gs), fmt_t(bs),
                         fmt_x(bs, gs), tgt, "%s; worst %s" % (met, wmet),
                         "worst %s, 1 thread %s%s%s"
                         % (fmt_t(r["max_s"]), fmt_t(r["median_s_1thread"]),
                            "; %d of %d with no free approach" % (nf, n) if nf else "",
                            "; baseline: the search of its chosen pair in `plan`" if bs is not None else "")])
    L += table(rows, hdr)
    L.append("")

    # Robust force closure of the planned grasps.
    L.append("Robust force closure of the planned grasps (N = 1000, sigma 5 mm, contacts mode; 95 % Wilson "
             "interval), against the report's best custom grasps and the baseline's planner:")
    L.append("")
    rows = []
    for obj, o in objects_in_order(gp):
        r = o["plan"]["rfc"]
        want = REPORT_RFC.get(obj)
        top1 = r.get("top1")
        met = "—" if want is None or top1 is None else ("yes" if top1 >= want else "no")
        b = bplans.get(obj)
        bres = brescore.get(obj)
        b_of_g = None
        if bres and bres.get("results"):
            b_of_g = [x.get("robust_force_closure") for x in bres["results"]]
        bg = o.get("baseline_grasp_in_graspd") or {}
        pose = bg.get("baseline_pose_full_gripper")
        if b is None:
            bcol = "—"
        else:
            bcol = "%s (pose %s)" % (fnum(b["metrics"].get("robust_force_closure")),
                                     "none: no free approach" if b.get("pose") is None else
                                     "found, %.1f°" % (b.get("approach_angle_deg") or 0))
        gview = "—"
        if bg and "graspd_rfc" in bg:
            gview = "RFC %.3f %s; graspd approach search: %s%s" % (
                bg["graspd_rfc"], ci(bg.get("graspd_rfc_ci95")),
                "free (%.0f %% of angles)" % (100 * bg["graspd_valid_fraction"]) if bg["graspd_approach_found"]
                else "none free",
                "; its tip pose with the full gripper: %s" % ("collides (%s)" % describe_collision(pose["collision"])
                                                              if pose["collides"] else "free")
                if pose else "")
        rows.append([obj, "%s %s" % (fnum(top1), ci(r.get("top1_ci95"))),
                     ", ".join(fnum(x) for x in r.get("top5", [])), fnum(want, "%.2f"), met,
                     ", ".join(fnum(x) for x in b_of_g) if b_of_g else "—", bcol, gview])
    L += table(rows, ("object", "graspd top 1 [95 % CI]", "graspd top 5", "report's best custom grasp",
                      "top 1 reaches it", "baseline's RFC of graspd's top 5 (its `score`)",
                      "baseline planner's grasp: its RFC", "baseline planner's grasp in graspd"))
    L.append("")

    # Candidates before the approach search.
    rows = []
    for obj, o in objects_in_order(gp):
        c = o.get("candidates_full_sample")
        if not c:
            continue
        rows.append([obj, str(c["candidates"]), str(c["in_force_closure"]), fnum(c["best_score"]),
                     ", ".join(fnum(x) for x in c["top10_scores"][:5]), "%.2f" % c["target"],
                     str(c["reaching_target"]), "%d (of the best %d searched)" % (
                         c["reaching_target_with_free_approach"], c["searched"]),
                     fnum(c["best_with_free_approach"])])
    if rows:
        L.append("The same 1000 candidates (seed 0, antipodal), every one scored with N = 1000, searched best first "
                 "with the full gripper geometry:")
        L.append("")
        L += table(rows, ("object", "candidates", "in force closure (RFC > 0)", "best RFC", "best 5 RFC",
                          "report's best", "candidates reaching it", "... with a collision-free approach",
                          "best RFC with a collision-free approach"))
        L.append("")

    # Adaptive vs full sample.
    rows = []
    for obj, o in objects_in_order(gp):
        chk = o.get("adaptive_check")
        if not chk:
            continue
        st = o["plan"]["stats"]
        partial = [r for r in chk["rows"] if not r["adaptive_score_is_full_sample"]]
        notes = []
        for r in chk["rows"]:
            if not r["same_candidate"]:
                notes.append("#%d: candidate %s (score %.4f%s, RFC %.3f) vs %s (%.3f %s)" % (
                    r["rank"], r["adaptive_candidate"], r["adaptive_score"],
                    "" if r["adaptive_score_is_full_sample"] else " partial", r["adaptive_rfc"],
                    r["full_candidate"], r["full_score"] or 0, ci(r["full_ci95"])))
        rows.append([obj, "yes" if chk["same_candidates"] else "no",
                     "yes" if chk["all_within_ci"] else "no",
                     "yes" if chk["all_rfc_within_ci"] else "no",
                     "%d of %d" % (len(chk["rows"]) - len(partial), len(chk["rows"])),
                     "%s (%.1f %%)" % (format(st["samples_used"], ","),
                                       100.0 * st["samples_used"] / max(1, 1000 * st["scored"])),
                     "; ".join(notes)])
    if rows:
        L.append("Adaptive Monte Carlo against the full-sample run (`adaptive: false`), rank by rank:")
        L.append("")
        L += table(rows, ("object", "same top-5 candidates", "adaptive scores within the full run's 95 % CI",
                          "returned grasps' RFC (N = 1000) within the full run's CI",
                          "ranking scores that are full-sample values", "Monte Carlo samples used",
                          "differences"))
        L.append("")

    # The report's sampler in the same planner.
    rows = []
    for obj, o in objects_in_order(gp):
        u = o.get("plan_uniform_pairs")
        if not u:
            continue
        for name, pl in (("antipodal (default)", o["plan"]), ("uniform pairs (the report's)", u)):
            st = pl["stats"]
            rows.append([obj, name, fmt_t(pl["timing"]["median_s"]), fnum(pl["rfc"].get("top1")),
                         fnum(pl["rfc"].get("top5_mean")), str(st["in_force_closure"]),
                         "%d / %d" % (st["approach_searched"], st["all_approaches_collide"])])
    if rows:
        L.append("graspd's planner with either sampler (adaptive, 1 run for uniform pairs):")
        L.append("")
        L += table(rows, ("object", "sampler", "whole plan", "top 1 RFC", "mean top-5 RFC",
                          "candidates in force closure (scored > 0)", "approach searches / with none free"))
        L.append("")
    return L


def describe_collision(c):
    if not c:
        return "?"
    if isinstance(c, dict):
        return ", ".join("%s %s" % (k, v) for k, v in c.items() if not isinstance(v, (list, dict)))
    return str(c)


def samplers_section(gp):
    rows = []
    for s in gp["samplers"]:
        ext = s.get("extents") or []
        rows.append([s["object"], " x ".join("%.3g" % (100 * e) for e in ext) + " cm" if ext else "—",
                     s["sampler"].replace("_", " "), "%d / %d" % (s["kept"], s["wanted"]),
                     format(s["attempts"], ","), "%.3g %%" % (100 * s["kept_fraction"]),
                     "%d (%.0f %%)" % (s["in_force_closure"], 100 * s["force_closure_fraction_of_kept"]),
                     fmt_t(s["timing"]["median_s"]), format(int(round(s["candidates_per_s"], 0)), ","),
                     format(int(round(s["force_closure_candidates_per_s"], 0)), ",")])
    return table(rows, ("object", "extents", "sampler", "kept / wanted", "draws", "fraction kept",
                        "kept in force closure (line test)", "time (median)", "candidates / s",
                        "force-closure candidates / s"))


def criterion_section(cdir, since=0.0):
    rows = []
    for group in sorted(os.listdir(cdir)):
        gdir = os.path.join(cdir, group)
        if not os.path.isdir(gdir) or group == "report":
            continue
        for bench in sorted(os.listdir(gdir)):
            est = os.path.join(gdir, bench, "new", "estimates.json")
            if not os.path.isfile(est) or os.path.getmtime(est) < since:
                continue
            e = json.load(open(est))
            m = e["median"]
            rows.append([group, bench, fmt_t(m["point_estimate"] * 1e-9),
                         "%s – %s" % (fmt_t(m["confidence_interval"]["lower_bound"] * 1e-9),
                                      fmt_t(m["confidence_interval"]["upper_bound"] * 1e-9))])
    return table(rows, ("group", "benchmark", "median", "95 % CI of the median"))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--graspd")
    p.add_argument("--score")
    p.add_argument("--timings")
    p.add_argument("--criterion")
    p.add_argument("--meta")
    p.add_argument("--plan", help="output of crates/graspd-core/benches/bench_plan.rs")
    p.add_argument("--baseline-plan", action="append", metavar="OBJECT=FILE",
                   help="the baseline's `plan --json` for OBJECT (repeatable)")
    p.add_argument("--baseline-rescore", action="append", metavar="OBJECT=FILE",
                   help="the baseline's `score --json` of graspd's planned grasps of OBJECT (repeatable)")
    p.add_argument("--since", type=float, default=0.0, help="ignore criterion results older than this epoch")
    a = p.parse_args()
    L = []
    if a.meta:
        m = json.load(open(a.meta))
        L += ["- machine: %s" % m.get("machine", "?"), "- date: %s" % m.get("date", "?")]
        for k in ("load_before", "load_after", "busiest_processes_at_start", "rustc", "python"):
            if m.get(k):
                L.append("- %s: %s" % (k.replace("_", " "), m[k]))
        try:
            before = float(m.get("load_before", "").split(",")[0])
        except ValueError:
            before = 0.0
        if before > 0.5:
            L.append("- **note**: the 1-minute load average was %.2f before anything started: other processes "
                     "were using the cores, so the times are noisier and graspd's parallel (rayon) numbers "
                     "pessimistic" % before)
        if m.get("steps"):
            L.append("- steps (wall time; CPU cores used by the step and, on average, by other processes "
                     "during it, from /proc/stat):")
            L += ["    - %s" % s for s in m["steps"]]
        if m.get("commands"):
            L += ["- commands (in this order, one after the other):", ""]
            L += ["      " + c for c in m["commands"]]
        L.append("")
    if a.graspd and a.score:
        d = Data(json.load(open(a.graspd)), json.load(open(a.score)),
                 json.load(open(a.timings)) if a.timings else None)
        L += ["### Targets", ""] + targets_section(d) + [""]
        L += ["### Same grasps, same run: the baseline's `score` (mean seconds per grasp over the %d reference "
              "grasps)" % len(d.g["grasps"]), ""]
        L += score_section(d) + [""]
        if d.t:
            L += ["### The baseline's `time%s` medians next to graspd's" % (" --quick" if d.t.get("quick") else ""),
                  ""]
            L += time_section(d, json.load(open(a.plan)) if a.plan else None) + [""]
        L += ["### Values (same inputs; the Monte Carlo metrics use different random streams)", ""]
        L += values_section(d) + [""]
    if a.plan:
        gp = json.load(open(a.plan))

        def objfiles(pairs):
            out = {}
            for v in pairs or []:
                obj, _, f = v.partition("=")
                if f and os.path.isfile(f):
                    out[obj] = json.load(open(f))
            return out

        timings = json.load(open(a.timings)) if a.timings else None
        L += ["### Planner", ""]
        L += planner_section(gp, objfiles(a.baseline_plan), objfiles(a.baseline_rescore), timings)
        L += ["### Samplers (1000 candidates wanted, Sawyer opening 0.03-0.075 m, mu 0.5, seed 0, 200 draws per "
              "candidate allowed)", ""]
        L += samplers_section(gp) + [""]
    if a.criterion:
        L += ["### Criterion medians (`cargo bench -p graspd-core --features bench --bench metrics`)", ""]
        L += criterion_section(a.criterion, a.since) + [""]
    print("\n".join(L))


if __name__ == "__main__":
    main()
