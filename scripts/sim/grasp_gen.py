"""Random parallel-jaw grasps on a mesh, the way a grasp-dataset generator draws them.

The distribution follows ACRONYM's (Eppner et al., ICRA 2021): antipodal-ish finger pairs from
surface rays, a random approach about the closing axis, then pose noise, so that the set has
many failures as well as successes. Each grasp:

1. a surface point p, uniform over the area (object frame, metres), with the outward normal n
   of its face;
2. a direction d uniform over the spherical cap of half-angle ``cone_deg`` (30 degrees) about
   the inward normal -n; the ray p + t d is cast into the object and one of its *exit* points
   q is kept (a hit whose face normal points along d): the first one with probability
   ``p_first_exit``, otherwise one drawn uniformly among all of them (a pair that spans more
   than one part of a concave object);
3. the pair is kept if ``min_width <= |q - p| <= max_opening - width_margin``;
4. the tip pose (the frame of graspd's and the simulator's `tip_pose`): origin at the midpoint
   (p + q) / 2, y along q - p (finger 0 on -y, at p), z the approach direction at a ring angle
   theta about y, x = y cross z. theta = 0 is the most downward approach (the direction of -z
   of the object frame projected on the plane normal to y) and theta is uniform in
   [-``max_ring_deg``, +``max_ring_deg``] (100 degrees: mostly from above and from the side,
   a little from below); for a vertical closing axis, where every approach is horizontal,
   theta is uniform over the whole ring;
5. pose noise: the origin moves by a normal offset of ``pos_sigma`` per axis (3 mm), the
   orientation by a rotation vector drawn with ``rot_sigma_deg`` per axis (4 degrees) in the
   object frame, applied about the tip origin;
6. the opening is |q - p| plus a uniform margin in [``open_margin_min``, ``open_margin_max``]
   (10-30 mm), capped at ``max_opening`` (the Franka hand's 0.08 m).

Only `tip_pose` and `opening` are written per grasp (so that graspd resolves the contacts by
closing the fingers, as the simulator does); the pairs that produced them are kept beside them
under "pairs". Deterministic for a given mesh, parameters and seed (numpy's PCG64).
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass

import numpy as np

UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001}


@dataclass(frozen=True)
class GenParams:
    """Parameters of the grasp distribution (metres, degrees)."""
    max_opening: float = 0.08       # gripper's full opening (Franka hand)
    min_width: float = 0.005        # narrowest finger pair kept
    width_margin: float = 0.002     # widest pair kept: max_opening - width_margin
    cone_deg: float = 30.0          # ray cone half-angle about the inward normal
    p_first_exit: float = 0.7       # probability of the ray's first exit point
    max_ring_deg: float = 100.0     # approach ring angle range, 0 = most downward
    pos_sigma: float = 0.003        # pose noise, per axis (m)
    rot_sigma_deg: float = 4.0      # orientation noise, per axis (deg)
    open_margin_min: float = 0.010  # opening margin over the pair distance (m)
    open_margin_max: float = 0.030


def load_mesh(path: str, units: str = "m"):
    """The mesh as the simulator loads it (trimesh, processed, merged vertices, metres)."""
    import trimesh
    mesh = trimesh.load(path, force="mesh", process=True)
    if UNITS[units] != 1.0:
        mesh.apply_scale(UNITS[units])
    mesh.merge_vertices()
    return mesh


def simulator_mass(mesh, density: float = 500.0, default_mass: float = 0.25):
    """The simulator's default mass (kg) and its source: density x volume for a watertight
    mesh, else its fixed default (simgrasp.load_object's rule)."""
    if mesh.is_watertight and mesh.is_volume:
        return density * float(mesh.volume), f"density {density:g} kg/m^3 x volume"
    return default_mass, "simulator default (mesh not watertight)"


def _surface_points(mesh, k: int, rng: np.random.Generator):
    """k points uniform over the surface area, with their face indices."""
    area = np.asarray(mesh.area_faces, float)
    faces = rng.choice(len(area), size=k, p=area / area.sum())
    tri = np.asarray(mesh.triangles)[faces]
    u, v = rng.random(k), rng.random(k)
    flip = u + v > 1.0
    u[flip], v[flip] = 1.0 - u[flip], 1.0 - v[flip]
    pts = tri[:, 0] + u[:, None] * (tri[:, 1] - tri[:, 0]) + v[:, None] * (tri[:, 2] - tri[:, 0])
    return pts, faces


def _cone_directions(axis: np.ndarray, half_angle: float, rng: np.random.Generator):
    """Unit vectors uniform over the spherical cap of `half_angle` (rad) about each unit `axis`."""
    k = len(axis)
    cos_t = 1.0 - rng.random(k) * (1.0 - math.cos(half_angle))
    sin_t = np.sqrt(np.maximum(0.0, 1.0 - cos_t**2))
    phi = rng.random(k) * 2.0 * math.pi
    helper = np.where(np.abs(axis[:, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]])
    e1 = np.cross(axis, helper)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(axis, e1)
    return (cos_t[:, None] * axis + sin_t[:, None]
            * (np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2))


def _rotation(rotvec: np.ndarray) -> np.ndarray:
    """Rotation matrix of a rotation vector (Rodrigues)."""
    a = float(np.linalg.norm(rotvec))
    if a < 1e-15:
        return np.eye(3)
    k = rotvec / a
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(a) * K + (1 - math.cos(a)) * (K @ K)


def tip_frame(y: np.ndarray, theta: float, full_ring: bool) -> np.ndarray:
    """Rotation [x y z] (columns) with closing axis y and approach z at ring angle theta about
    y, theta = 0 the most downward approach (-z of the object frame projected normal to y)."""
    down = np.array([0.0, 0.0, -1.0])
    a = down - (down @ y) * y
    if full_ring or np.linalg.norm(a) < 1e-9:
        a = np.cross(y, [1.0, 0, 0] if abs(y[0]) < 0.9 else [0, 1.0, 0])
    a /= np.linalg.norm(a)
    b = np.cross(y, a)
    z = math.cos(theta) * a + math.sin(theta) * b
    x = np.cross(y, z)
    return np.column_stack([x, y, z])


def generate(mesh, n: int, seed: int, params: GenParams = GenParams(), max_draws: int = 200):
    """`n` grasps ({"tip_pose": 4x4 rows, "opening": m}) and the pairs they came from.

    Raises RuntimeError if fewer than `n` pairs are found in `max_draws * n` surface draws
    (e.g. an object too big for the gripper).
    """
    rng = np.random.default_rng(seed)
    P = params
    grasps, pairs = [], []
    draws = 0
    face_normals = np.asarray(mesh.face_normals, float)
    while len(grasps) < n:
        if draws >= max_draws * n:
            raise RuntimeError(f"only {len(grasps)} of {n} grasps after {draws} surface draws: "
                               f"is the object wider than the {P.max_opening} m opening everywhere?")
        k = max(64, 2 * (n - len(grasps)))
        draws += k
        pts, faces = _surface_points(mesh, k, rng)
        nrm = face_normals[faces]
        dirs = _cone_directions(-nrm, math.radians(P.cone_deg), rng)
        origins = pts + dirs * 1e-6
        locs, ray_idx, tri_idx = mesh.ray.intersects_location(origins, dirs, multiple_hits=True)
        order = np.lexsort((np.einsum("ij,ij->i", locs - origins[ray_idx], dirs[ray_idx]), ray_idx))
        locs, ray_idx, tri_idx = locs[order], ray_idx[order], tri_idx[order]
        # the random choices of every draw are made even when it is rejected (a fixed stream)
        u_first, u_pick = rng.random(k), rng.random(k)
        u_theta, u_open = rng.random(k), rng.random(k)
        noise_p = rng.normal(size=(k, 3)) * P.pos_sigma
        noise_r = rng.normal(size=(k, 3)) * math.radians(P.rot_sigma_deg)
        starts = np.searchsorted(ray_idx, np.arange(k + 1))
        for i in range(k):
            if len(grasps) >= n:
                break
            hits = slice(starts[i], starts[i + 1])
            q_all, t_all = locs[hits], tri_idx[hits]
            d = dirs[i]
            dist = (q_all - pts[i]) @ d
            exits = (face_normals[t_all] @ d > 0) & (dist > 1e-5)
            if not exits.any():
                continue
            q_exit = q_all[exits]
            j = 0 if u_first[i] < P.p_first_exit else min(int(u_pick[i] * len(q_exit)), len(q_exit) - 1)
            q = q_exit[j]
            w = float(np.linalg.norm(q - pts[i]))
            if not (P.min_width <= w <= P.max_opening - P.width_margin):
                continue
            y = (q - pts[i]) / w
            vertical = abs(y[2]) > 1.0 - 1e-9
            if vertical:
                theta = u_theta[i] * 2.0 * math.pi
            else:
                theta = (2.0 * u_theta[i] - 1.0) * math.radians(P.max_ring_deg)
            R = _rotation(noise_r[i]) @ tip_frame(y, theta, vertical)
            T = np.eye(4)
            T[:3, :3] = R
            T[:3, 3] = (pts[i] + q) / 2 + noise_p[i]
            opening = min(P.max_opening,
                          w + P.open_margin_min + u_open[i] * (P.open_margin_max - P.open_margin_min))
            grasps.append({"tip_pose": T.tolist(), "opening": opening})
            pairs.append({"p": pts[i].tolist(), "q": q.tolist(), "width": w,
                          "ring_angle": theta, "exit": j})
    return grasps, pairs, draws


def main(argv=None):
    import argparse
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--mesh", required=True)
    ap.add_argument("--units", choices=sorted(UNITS), default="m")
    ap.add_argument("--grasps", type=int, default=400)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", required=True)
    a = ap.parse_args(argv)
    mesh = load_mesh(a.mesh, a.units)
    grasps, pairs, draws = generate(mesh, a.grasps, a.seed)
    with open(a.out, "w") as f:
        json.dump({"grasps": grasps, "pairs": pairs,
                   "generator": {"params": dataclasses.asdict(GenParams()), "seed": a.seed,
                                 "surface_draws": draws}}, f)
    print(f"{len(grasps)} grasps ({draws} surface draws)")


if __name__ == "__main__":
    main()
