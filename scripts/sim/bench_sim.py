#!/usr/bin/env python3
"""The work of scripts/bench-sim (run by it, in the simulator's virtualenv): grasp metrics and
plans of graspd against the MuJoCo simulator of ../shared/sim. See `scripts/bench-sim --help`.

Per mesh: a seeded random grasp set (grasp_gen.py), labelled by the simulator (cached), scored
by `graspd score` (one run per distinct set of extra flags), ROC AUC of every metric against
the simulated success (roc.py), then `graspd plan --top K` per ranking metric, simulated
(cached per plan). Writes one JSON report and prints the Markdown tables on stdout.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import hashlib
import json
import math
import os
import platform
import re
import shlex
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import grasp_gen  # noqa: E402
import roc  # noqa: E402

GRASPD_GRIPPER = "franka-hand"   # graspd's preset ...
SIM_GRIPPER = "franka"           # ... and the simulator's: 0-0.08 m, the same boxes, 70 N
GRIP_FORCE = 70.0                # N, the Franka hand's continuous force (both sides)


@dataclass
class MetricSpec:
    """A column: a `graspd score` metric, its sign (+1: higher predicts success), the extra
    flags of its `score`/`plan` run, and its worst value (given to grasps score cannot resolve)."""
    label: str
    metric: str
    sign: float = 1.0
    flags: list = field(default_factory=list)
    worst: float = -math.inf


# Every metric of `graspd score` today. A name not listed here is passed to graspd as is
# (higher is better; "-name" for lower is better; "name:flag=value:..." adds `--flag value`).
KNOWN = {
    "force_closure": MetricSpec("force_closure", "force_closure", worst=0.0),
    "gravity_resistance": MetricSpec("gravity_resistance", "gravity_resistance", sign=-1.0),
    "ferrari_canny": MetricSpec("ferrari_canny", "ferrari_canny", worst=0.0),
    "ferrari_canny_exact": MetricSpec("ferrari_canny_exact", "ferrari_canny_exact", worst=0.0),
    "robust_force_closure": MetricSpec("robust_force_closure", "robust_force_closure",
                                       flags=["--rfc-mode", "contacts"], worst=0.0),
    "robust_force_closure_pose": MetricSpec("robust_force_closure_pose", "robust_force_closure",
                                            flags=["--rfc-mode", "pose"], worst=0.0),
}


def parse_spec(s: str) -> MetricSpec:
    """A metric column from its name (see KNOWN for the forms)."""
    s = s.strip()
    if s in KNOWN:
        return dataclasses.replace(KNOWN[s], flags=list(KNOWN[s].flags))
    label, sign = s, 1.0
    if s.startswith("-"):
        sign, s = -1.0, s[1:]
    name, *opts = s.split(":")
    if not re.fullmatch(r"[a-z0-9_]+", name):
        raise SystemExit(f"bench-sim: bad metric {label!r}: expected a snake_case name")
    flags = []
    for o in opts:
        k, eq, v = o.partition("=")
        flags += [f"--{k}"] + ([v] if eq else [])
    return MetricSpec(label, name, sign, flags)


def sha256_file(path: str) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def sha256_json(obj) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True).encode()).hexdigest()


def log(msg: str):
    print(f"bench-sim: {msg}", file=sys.stderr, flush=True)


class Runner:
    """Runs commands, records each distinct command line (paths relative to the repository)."""

    def __init__(self, root: str):
        self.root = root
        self.commands: list[str] = []
        self.tmp: str | None = None     # shown as $TMP

    def show(self, cmd) -> str:
        def rel(a):
            a = str(a)
            if self.tmp and a.startswith(self.tmp + os.sep):
                return "$TMP" + a[len(self.tmp):]
            if os.path.isabs(a) and a.startswith(self.root + os.sep):
                return os.path.relpath(a, self.root)
            return a
        return " ".join(shlex.quote(rel(a)) for a in cmd)

    def run(self, cmd, check=True, record=True, **kw) -> subprocess.CompletedProcess:
        line = self.show(cmd)
        if record and line not in self.commands:
            self.commands.append(line)
        p = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, **kw)
        if check and p.returncode != 0:
            raise SystemExit(f"bench-sim: command failed (exit {p.returncode}): {line}\n{p.stderr.strip()}")
        return p


def as_value(v):
    """A metric's JSON value as a float: bools 0/1, "inf" strings, {"p": ...} objects."""
    if v is None:
        return None
    if isinstance(v, bool):
        return 1.0 if v else 0.0
    if isinstance(v, (int, float)):
        return float(v)
    if isinstance(v, str):
        return float(v)             # "inf", "-inf", "nan"
    if isinstance(v, dict):
        for k in ("p", "value"):
            if k in v:
                return as_value(v[k])
    raise ValueError(f"cannot read a metric value from {v!r}")


def write_json(path: str, obj, indent=None):
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w") as f:
        json.dump(obj, f, indent=indent)
    os.replace(tmp, path)


class Bench:
    def __init__(self, a):
        self.a = a
        self.root = a.root
        self.r = Runner(a.root)
        self.graspd = a.graspd
        self.sim_run = os.path.join(a.sim, "run")
        self.sim_sha = sha256_file(os.path.join(a.sim, "simgrasp.py"))
        self.gen_sha = sha256_file(os.path.join(HERE, "grasp_gen.py"))
        from importlib.metadata import version
        self.sim_versions = {k: version(k) for k in ("mujoco", "coacd", "trimesh")}
        self.metrics = [parse_spec(s) for s in a.metrics.split(",") if s.strip()]
        self.rankings = [parse_spec(s) for s in a.rankings.split(",") if s.strip()] if a.rankings else []
        labels = [m.label for m in self.metrics]
        if len(set(labels)) != len(labels):
            raise SystemExit(f"bench-sim: a metric is listed twice in {a.metrics}")
        os.makedirs(os.path.join(a.cache, "labels"), exist_ok=True)
        os.makedirs(os.path.join(a.cache, "plans"), exist_ok=True)
        self.sim_cpu_s = 0.0
        self.sim_wall_s = 0.0

    # -- the simulator -------------------------------------------------------------------
    def simulate(self, mesh: str, mass: float, grasps_path: str, out_path: str):
        """Labels the grasps of `grasps_path` with the simulator into `out_path`."""
        a = self.a
        tmp = f"{out_path}.tmp{os.getpid()}.json"
        cmd = [self.sim_run, "--mesh", mesh, "--units", a.units, "--mass", repr(mass),
               "--mu", repr(a.mu), "--gripper", SIM_GRIPPER, "--grip-force", repr(GRIP_FORCE),
               "--plan", grasps_path, "--out", tmp]
        t0 = time.time()
        p = self.r.run(cmd, record=False)
        self.r.commands.append(self.r.show(cmd[:-1] + [out_path]))
        self.sim_wall_s += time.time() - t0
        with open(tmp) as f:
            out = json.load(f)
        if abs(out["mass"] - mass) > 1e-12 * max(1.0, mass):
            raise SystemExit(f"bench-sim: the simulator used mass {out['mass']} kg, not {mass}")
        self.sim_cpu_s += sum(r.get("cpu_s", 0.0) for r in out["results"])
        os.replace(tmp, out_path)
        log(f"  simulator: {p.stdout.strip()}")
        return out

    # -- graspd score --------------------------------------------------------------------
    def score_flags(self, mass: float):
        # The simulated object floats in free space (no table): no support plane for the
        # collision report and lift probability.
        return ["--gripper", GRASPD_GRIPPER, "--mass", repr(mass), "--mu", repr(self.a.mu),
                "--grip-force-limit", repr(GRIP_FORCE), "--units", self.a.units,
                "--support-plane", "none"]

    def resolvable(self, mesh: str, grasps: list, mass: float, tmp: str):
        """Indices of the grasps `graspd score` resolves (both pads close on the surface),
        and the error of each one it does not: score reports every grasp's result or error
        (exit code 2 when any failed), so one cheap run (force_closure only) tells them apart."""
        path = os.path.join(tmp, "resolve.json")
        write_json(path, {"grasps": grasps})
        cmd = [self.graspd, "score", "--mesh", mesh, "--grasps", path,
               "--metrics", "force_closure", "--json"] + self.score_flags(mass)
        p = self.r.run(cmd, check=False, record=False)
        try:
            res = json.loads(p.stdout)["results"]
        except (ValueError, KeyError):
            raise SystemExit(f"bench-sim: graspd score failed (exit {p.returncode}): {p.stderr.strip()}")
        keep, unresolved = [], {}
        for r in res:
            if "error" in r:
                unresolved[r["index"]] = r["error"]["message"]
            else:
                keep.append(r["index"])
        return sorted(keep), unresolved

    def score(self, mesh: str, grasps: list, keep: list, mass: float, tmp: str):
        """{label: [value or None per grasp]} (sign applied; None = unresolved) and the
        score results of the first run (for the collision check), by original index.

        Every grasp of the set goes into one file, the unresolved ones too (`score` reports
        their errors and goes on, exit code 2): `score` seeds grasp i's Monte Carlo with
        seed + i, so each grasp keeps its seed whichever others resolve, and a change to
        graspd that resolves more grasps does not re-seed the rest."""
        path = os.path.join(tmp, "score.json")
        write_json(path, {"grasps": grasps})
        groups: dict[tuple, list[MetricSpec]] = {}
        for m in self.metrics:
            groups.setdefault(tuple(m.flags), []).append(m)
        values = {m.label: [None] * len(grasps) for m in self.metrics}
        first = {}
        wanted = set(keep)
        for flags, specs in groups.items():
            names = sorted({m.metric for m in specs})
            cmd = [self.graspd, "score", "--mesh", mesh, "--grasps", path, "--metrics",
                   ",".join(names)] + self.score_flags(mass) + list(flags) + ["--json"]
            p = self.r.run(cmd, check=False)
            if p.returncode not in (0, 2):
                raise SystemExit(f"bench-sim: graspd score failed (exit {p.returncode}): {p.stderr.strip()}")
            res = json.loads(p.stdout)["results"]
            if len(res) != len(grasps):
                raise SystemExit(f"bench-sim: graspd score returned {len(res)} results for {len(grasps)} grasps")
            for r in res:
                i = r["index"]
                if "error" in r:
                    if i in wanted:
                        raise SystemExit(f"bench-sim: graspd score could not score grasp {i} with "
                                         f"{','.join(names)}: {r['error']['message']}")
                    continue
                if i not in wanted:
                    continue
                first.setdefault(i, r)
                for m in specs:
                    v = as_value(r.get(m.metric))
                    if v is None:
                        raise SystemExit(f"bench-sim: graspd score gave no {m.metric} for grasp {i}")
                    values[m.label][i] = m.sign * v
        return values, first

    # -- one object ----------------------------------------------------------------------
    def mass_of(self, mesh_path: str):
        """The simulator's default mass, and graspd's volume as a cross-check."""
        mesh = grasp_gen.load_mesh(mesh_path, self.a.units)
        mass, source = grasp_gen.simulator_mass(mesh)
        p = self.r.run([self.graspd, "mesh-info", mesh_path, "--units", self.a.units, "--json"])
        info = json.loads(p.stdout)
        vol_graspd = as_value(info.get("volume"))
        vol_trimesh = float(mesh.volume)
        if mesh.is_watertight and vol_graspd is not None and \
                abs(vol_graspd - vol_trimesh) > 1e-3 * abs(vol_trimesh):
            log(f"  warning: graspd's volume {vol_graspd:.6g} m^3 differs from trimesh's {vol_trimesh:.6g}")
        return mesh, mass, source, vol_trimesh, vol_graspd

    def labels(self, mesh_path: str, stem: str, mesh_sha: str, mesh, mass: float):
        """The grasp set and its simulator labels, from the cache when the key matches."""
        a = self.a
        key = {"mesh_sha256": mesh_sha, "units": a.units, "grasps": a.grasps, "seed": a.seed,
               "generator_sha256": self.gen_sha, "generator": dataclasses.asdict(grasp_gen.GenParams()),
               "simulator_sha256": self.sim_sha, "simulator_packages": self.sim_versions,
               "mass": mass, "mu": a.mu, "gripper": SIM_GRIPPER, "grip_force": GRIP_FORCE}
        d = os.path.join(a.cache, "labels", f"{stem}-{sha256_json(key)[:16]}")
        gpath, spath = os.path.join(d, "grasps.json"), os.path.join(d, "sim.json")
        if os.path.exists(spath) and os.path.exists(gpath):
            with open(gpath) as f:
                gset = json.load(f)
            with open(spath) as f:
                sim = json.load(f)
            if len(sim["results"]) == len(gset["grasps"]) == a.grasps:
                log(f"  labels from the cache: {os.path.relpath(d, self.root)}")
                return gset, sim, d, True
        os.makedirs(d, exist_ok=True)
        write_json(os.path.join(d, "key.json"), key, indent=1)
        grasps, pairs, draws = grasp_gen.generate(mesh, a.grasps, a.seed)
        gset = {"grasps": grasps, "pairs": pairs,
                "generator": {"params": key["generator"], "seed": a.seed, "surface_draws": draws,
                              "source_sha256": self.gen_sha}}
        write_json(gpath, gset)
        log(f"  {len(grasps)} grasps ({draws} surface draws); simulating "
            f"(~0.25 s of CPU each, plus the convex decomposition on a mesh's first run)")
        sim = self.simulate(mesh_path, mass, gpath, spath)
        return gset, sim, d, False

    def plans(self, mesh_path: str, stem: str, mesh_sha: str, mass: float, tmp: str):
        out = {}
        a = self.a
        for rk in self.rankings:
            cmd = [self.graspd, "plan", "--mesh", mesh_path, "--gripper", GRASPD_GRIPPER,
                   "--mass", repr(mass), "--mu", repr(a.mu), "--grip-force-limit", repr(GRIP_FORCE),
                   "--units", a.units, "--top", str(a.top), "--metric", rk.metric] + rk.flags + ["--json"]
            p = self.r.run(cmd)
            plan = json.loads(p.stdout)
            grasps = [{"tip_pose": g["tip_pose"], "opening": g["opening"]} for g in plan["grasps"]]
            entry = {"returned": len(grasps), "reason": plan.get("reason"),
                     "grasps": [{"rank": g["rank"], "score": as_value(g["score"]),
                                 "contact_distance": g["contact_distance"], "opening": g["opening"],
                                 "clearance_margin": g["clearance_margin"]} for g in plan["grasps"]]}
            if grasps:
                key = {"mesh_sha256": mesh_sha, "units": a.units, "simulator_sha256": self.sim_sha,
                       "simulator_packages": self.sim_versions, "mass": mass, "mu": a.mu, "gripper": SIM_GRIPPER, "grip_force": GRIP_FORCE,
                       "grasps": grasps}
                spath = os.path.join(a.cache, "plans", f"{stem}-{sha256_json(key)[:16]}.json")
                cached = os.path.exists(spath)
                if cached:
                    with open(spath) as f:
                        sim = json.load(f)
                else:
                    gpath = os.path.join(tmp, f"plan-{rk.label}.json")
                    write_json(gpath, {"grasps": grasps})
                    log(f"  simulating the top {len(grasps)} of the plan ranked by {rk.label}")
                    sim = self.simulate(mesh_path, mass, gpath, spath)
                for g, s in zip(entry["grasps"], sim["results"]):
                    g["success"], g["reason"] = bool(s["success"]), s["reason"]
                entry["held"] = sum(g["success"] for g in entry["grasps"])
                entry["sim_cached"] = cached
            else:
                entry["held"] = 0
            out[rk.label] = entry
            log(f"  plan ranked by {rk.label}: {entry['held']}/{entry['returned']} held"
                + (f" (reason: {entry['reason']})" if entry["reason"] else ""))
        return out

    def object(self, mesh_path: str):
        a = self.a
        name = os.path.basename(mesh_path)
        stem = re.sub(r"[^A-Za-z0-9._-]", "_", name)
        log(f"{name}:")
        mesh_sha = sha256_file(mesh_path)
        mesh, mass, mass_source, vol_t, vol_g = self.mass_of(mesh_path)
        log(f"  mass {mass:.6g} kg ({mass_source})")
        gset, sim, cache_dir, cached = self.labels(mesh_path, stem, mesh_sha, mesh, mass)
        grasps = gset["grasps"]
        success = [bool(r["success"]) for r in sim["results"]]
        reasons = [r["reason"] for r in sim["results"]]
        free = [r["reason"] != "collision_at_start" for r in sim["results"]]
        with tempfile.TemporaryDirectory(prefix="bench-sim.") as tmp:
            self.r.tmp = tmp
            keep, unresolved = self.resolvable(mesh_path, grasps, mass, tmp)
            values, first = self.score(mesh_path, grasps, keep, mass, tmp)
            plans = self.plans(mesh_path, stem, mesh_sha, mass, tmp) if self.rankings else {}
        filled = {}
        for m in self.metrics:
            filled[m.label] = [m.worst if v is None else (m.worst if math.isnan(v) else v)
                               for v in values[m.label]]
        idx_free = [i for i in range(len(grasps)) if free[i]]
        auc_free = {m.label: roc.auc([filled[m.label][i] for i in idx_free],
                                     [success[i] for i in idx_free]) for m in self.metrics}
        auc_all = {m.label: roc.auc(filled[m.label], success) for m in self.metrics}
        # graspd's collision check of the tip pose (approach path and support plane included)
        # against the simulator's start test (the open hand only, no floor)
        agree = {"graspd_and_sim": 0, "graspd_only": 0, "sim_only": 0, "neither": 0,
                 "unresolved": len(unresolved)}
        for i, r in first.items():
            g = bool(r.get("collision", {}).get("collides")) if r.get("collision") else False
            s = not free[i]
            agree[{(True, True): "graspd_and_sim", (True, False): "graspd_only",
                   (False, True): "sim_only", (False, False): "neither"}[(g, s)]] += 1
        count = {}
        for x in reasons:
            count[x] = count.get(x, 0) + 1
        unres_kinds = {}
        for msg in unresolved.values():
            k = re.sub(r"[0-9.]+", "#", msg)
            unres_kinds[k] = unres_kinds.get(k, 0) + 1
        obj = {
            "mesh": os.path.relpath(os.path.abspath(mesh_path), self.root)
            if os.path.abspath(mesh_path).startswith(self.root + os.sep) else mesh_path,
            "name": name, "mesh_sha256": mesh_sha, "units": a.units,
            "mass_kg": mass, "mass_source": mass_source,
            "volume_m3_trimesh": vol_t, "volume_m3_graspd": vol_g,
            "convex_pieces": sim.get("convex_pieces"),
            "label_cache": os.path.relpath(cache_dir, self.root), "labels_from_cache": cached,
            "grasps": len(grasps), "surface_draws": gset["generator"].get("surface_draws"),
            "free_at_start": len(idx_free),
            "successes_free": sum(success[i] for i in idx_free),
            "successes_all": sum(success),
            "sim_reasons": dict(sorted(count.items())),
            "sim_cpu_s": round(sum(r.get("cpu_s", 0.0) for r in sim["results"]), 2),
            "unresolved_by_score": len(unresolved), "unresolved_messages": unres_kinds,
            "unresolved_sim_success": sum(success[i] for i in unresolved),
            "collision_graspd_vs_sim": agree,
            "auc_free": auc_free, "auc_all": auc_all,
            "plans": plans,
            "per_grasp": [{"index": i, "success": success[i], "reason": reasons[i],
                           "resolved": i not in unresolved,
                           "values": {m.label: values[m.label][i] for m in self.metrics}}
                          for i in range(len(grasps))],
        }
        log(f"  {len(idx_free)} of {len(grasps)} free at the start, {obj['successes_free']} held; "
            f"{len(unresolved)} unresolved by graspd score; AUC (free): "
            + ", ".join(f"{k} {fmt_auc(v)}" for k, v in auc_free.items()))
        return obj, filled, success, free


def fmt_auc(r, se=True):
    if r is None or r["auc"] is None:
        return "—"
    s = f"{r['auc']:.2f}"
    if se and r.get("se") is not None:
        s += f" ± {r['se']:.2f}"
    return s


def markdown(report) -> str:
    labels = [m["label"] for m in report["settings"]["metrics"]]
    L = []
    s = report["settings"]
    L.append(f"Run: {report['date_utc']} – {report['finished_utc']}, {report['machine']}; "
             f"{report['versions']['graspd']} (commit {report['versions']['git']}); simulator "
             f"`simgrasp.py` sha256 {report['versions']['simulator_sha256'][:12]}, MuJoCo "
             f"{report['versions'].get('mujoco', '?')}, CoACD {report['versions'].get('coacd', '?')}.")
    L.append("")
    L.append(f"Command: `{report['command']}` ({s['grasps']} grasps per object, seed {s['seed']}, "
             f"µ {s['mu']}, graspd `{GRASPD_GRIPPER}` / simulator `{SIM_GRIPPER}`, {GRIP_FORCE:g} N, "
             f"gravity -z). Simulator CPU for the grasp sets {report['labels_cpu_s']:.0f} s "
             f"(the sum of its per-grasp times); this run {report['wall_s']:.0f} s wall, of which "
             f"{report['sim_wall_s']:.0f} s in the simulator (labels not in the cache, and plans).")
    L.append("")
    L.append("ROC AUC of each metric against the simulated success (± DeLong standard error), on the "
             "grasps whose open hand does not collide at the start (n free); grasps `graspd score` "
             "cannot resolve count as the metric's worst value:")
    L.append("")
    hdr = ["object", "mass (g)", "n", "free", "held", "unresolved"] + labels
    L.append("| " + " | ".join(hdr) + " |")
    L.append("|" + "---|" * len(hdr))
    rows = report["objects"] + [report["pooled"]]
    for o in rows:
        mass = f"{1e3 * o['mass_kg']:.1f}" if "mass_kg" in o else ""
        name = o["name"] if o is not report["pooled"] else "**all (pooled)**"
        L.append("| " + " | ".join([name, mass, str(o["grasps"]), str(o["free_at_start"]),
                                    str(o["successes_free"]), str(o["unresolved_by_score"])]
                                   + [fmt_auc(o["auc_free"][k]) for k in labels]) + " |")
    L.append("")
    L.append("The same over all grasps (a colliding start counts as a failure):")
    L.append("")
    hdr = ["object", "n", "held"] + labels
    L.append("| " + " | ".join(hdr) + " |")
    L.append("|" + "---|" * len(hdr))
    for o in rows:
        name = o["name"] if o is not report["pooled"] else "**all (pooled)**"
        L.append("| " + " | ".join([name, str(o["grasps"]), str(o["successes_all"])]
                                   + [fmt_auc(o["auc_all"][k], se=False) for k in labels]) + " |")
    ranks = [r["label"] for r in s["rankings"]]
    if ranks:
        L.append("")
        L.append(f"Planned grasps that hold in simulation (`graspd plan --top {s['top']}`, "
                 "held / returned, by ranking metric):")
        L.append("")
        hdr = ["object"] + ranks
        L.append("| " + " | ".join(hdr) + " |")
        L.append("|" + "---|" * len(hdr))
        tot = {r: [0, 0] for r in ranks}
        for o in report["objects"]:
            cells = []
            for r in ranks:
                p = o["plans"][r]
                tot[r][0] += p["held"]
                tot[r][1] += p["returned"]
                c = f"{p['held']}/{p['returned']}"
                fails = [g["reason"] for g in p["grasps"] if not g.get("success")]
                if fails:
                    c += " (" + ", ".join(sorted(set(fails))) + ")"
                if p["reason"]:
                    c += f" ({p['reason']})"
                cells.append(c)
            L.append("| " + " | ".join([o["name"]] + cells) + " |")
        L.append("| **all** | " + " | ".join(f"{h}/{n}" for h, n in tot.values()) + " |")
    return "\n".join(L) + "\n"


def versions(a) -> dict:
    from importlib.metadata import version, PackageNotFoundError
    v = {}
    try:
        v["graspd"] = subprocess.run([a.graspd, "--version"], capture_output=True, text=True).stdout.strip()
    except OSError:
        v["graspd"] = "?"
    g = subprocess.run(["git", "-C", a.root, "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    dirty = subprocess.run(["git", "-C", a.root, "status", "--porcelain", "--untracked-files=no"],
                           capture_output=True, text=True).stdout.strip()
    v["git"] = (g.stdout.strip() or "?") + (" with uncommitted changes" if dirty else "")
    v["rustc"] = a.rustc
    v["python"] = platform.python_version()
    for pkg in ("mujoco", "coacd", "trimesh", "numpy", "scipy"):
        try:
            v[pkg] = version(pkg)
        except PackageNotFoundError:
            v[pkg] = None
    v["simulator_sha256"] = sha256_file(os.path.join(a.sim, "simgrasp.py"))
    v["generator_sha256"] = sha256_file(os.path.join(HERE, "grasp_gen.py"))
    return v


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--root", required=True, help="repository root")
    ap.add_argument("--graspd", required=True, help="the graspd binary")
    ap.add_argument("--sim", required=True, help="the simulator's folder (../shared/sim)")
    ap.add_argument("--cache", required=True)
    ap.add_argument("--out", required=True, help="JSON report")
    ap.add_argument("--grasps", type=int, default=400)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--mu", type=float, default=0.5)
    ap.add_argument("--units", default="m", choices=sorted(grasp_gen.UNITS))
    ap.add_argument("--top", type=int, default=5)
    ap.add_argument("--metrics", required=True)
    ap.add_argument("--rankings", default="")
    ap.add_argument("--command", default="scripts/bench-sim", help="the command line, for the report")
    ap.add_argument("--machine", default=platform.platform())
    ap.add_argument("--rustc", default="")
    ap.add_argument("meshes", nargs="+")
    a = ap.parse_args(argv)
    if a.grasps < 2:
        raise SystemExit("bench-sim: --grasps must be at least 2")
    a.root = os.path.abspath(a.root)
    a.cache = os.path.abspath(a.cache)
    start = datetime.datetime.now(datetime.timezone.utc)
    t0 = time.time()
    b = Bench(a)
    objects, pooled_v, pooled_s, pooled_f = [], {m.label: [] for m in b.metrics}, [], []
    for path in a.meshes:
        obj, filled, success, free = b.object(path)
        objects.append(obj)
        for k in pooled_v:
            pooled_v[k] += filled[k]
        pooled_s += success
        pooled_f += free
    idx = [i for i, f in enumerate(pooled_f) if f]
    pooled = {
        "name": "all", "grasps": len(pooled_s), "free_at_start": len(idx),
        "successes_free": sum(pooled_s[i] for i in idx), "successes_all": sum(pooled_s),
        "unresolved_by_score": sum(o["unresolved_by_score"] for o in objects),
        "auc_free": {k: roc.auc([v[i] for i in idx], [pooled_s[i] for i in idx]) for k, v in pooled_v.items()},
        "auc_all": {k: roc.auc(v, pooled_s) for k, v in pooled_v.items()},
    }
    report = {
        "date_utc": start.strftime("%Y-%m-%d %H:%M UTC"),
        "finished_utc": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "wall_s": round(time.time() - t0, 1), "sim_cpu_s": round(b.sim_cpu_s, 1),
        "labels_cpu_s": round(sum(o["sim_cpu_s"] for o in objects), 1),
        "sim_wall_s": round(b.sim_wall_s, 1),
        "machine": a.machine, "command": a.command, "versions": versions(a),
        "settings": {"grasps": a.grasps, "seed": a.seed, "mu": a.mu, "units": a.units, "top": a.top,
                     "gripper_graspd": GRASPD_GRIPPER, "gripper_sim": SIM_GRIPPER,
                     "grip_force_n": GRIP_FORCE, "gravity": [0, 0, -1],
                     "metrics": [dataclasses.asdict(m) for m in b.metrics],
                     "rankings": [dataclasses.asdict(m) for m in b.rankings],
                     "generator": dataclasses.asdict(grasp_gen.GenParams())},
        "commands": b.r.commands,
        "objects": objects, "pooled": pooled,
    }
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    write_json(a.out, report, indent=1)
    sys.stdout.write(markdown(report))
    log(f"report: {a.out}")


if __name__ == "__main__":
    main()
