"""Checks of scripts/bench-sim's Python (`scripts/bench-sim --self-test`): the ROC AUC and its
standard error against brute force and against sampling, the grasp generator's geometry on a
box, and the metric specs. Needs only numpy, trimesh and pytest (the simulator's virtualenv);
neither graspd nor the simulator runs here."""

import math
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_sim  # noqa: E402
import grasp_gen  # noqa: E402
import roc  # noqa: E402


def brute_auc(s, y):
    pos = [a for a, b in zip(s, y) if b]
    neg = [a for a, b in zip(s, y) if not b]
    c = sum(1.0 if p > q else 0.5 if p == q else 0.0 for p in pos for q in neg)
    return c / (len(pos) * len(neg))


def test_auc_matches_pair_counting_with_ties_and_infinities():
    rng = np.random.default_rng(3)
    for _ in range(20):
        n = int(rng.integers(5, 60))
        s = rng.integers(0, 5, size=n).astype(float)       # many ties
        s[rng.random(n) < 0.1] = -math.inf                  # the worst value
        y = rng.random(n) < 0.4
        if y.all() or not y.any():
            continue
        assert roc.auc(s, y)["auc"] == pytest.approx(brute_auc(s, y), abs=1e-12)


def test_auc_edge_cases():
    assert roc.auc([1, 2, 3, 4], [0, 0, 1, 1])["auc"] == 1.0
    assert roc.auc([4, 3, 2, 1], [0, 0, 1, 1])["auc"] == 0.0
    assert roc.auc([7, 7, 7, 7], [0, 1, 0, 1])["auc"] == 0.5
    r = roc.auc([1, 2, 3], [1, 1, 1])
    assert r["auc"] is None and r["positives"] == 3
    with pytest.raises(ValueError):
        roc.auc([1, float("nan")], [0, 1])


def test_auc_and_delong_se_against_sampling():
    # Scores N(0,1) for failures and N(d,1) for successes: the true AUC is Phi(d / sqrt 2),
    # and DeLong's standard error should match the spread of the estimates over many draws.
    rng = np.random.default_rng(7)
    d, m, n, reps = 0.8, 60, 90, 400
    truth = 0.5 * (1 + math.erf(d / 2))
    est, se = [], []
    for _ in range(reps):
        s = np.concatenate([rng.normal(d, 1, m), rng.normal(0, 1, n)])
        y = np.concatenate([np.ones(m, bool), np.zeros(n, bool)])
        r = roc.auc(s, y)
        est.append(r["auc"])
        se.append(r["se"])
    assert np.mean(est) == pytest.approx(truth, abs=0.01)
    assert np.mean(se) == pytest.approx(np.std(est), rel=0.15)


@pytest.fixture(scope="module")
def box():
    import trimesh
    return trimesh.creation.box(extents=[0.05, 0.04, 0.06])


def test_generator_geometry_on_a_box(box):
    P = grasp_gen.GenParams()
    grasps, pairs, draws = grasp_gen.generate(box, 300, seed=5)
    assert len(grasps) == len(pairs) == 300 and draws >= 300
    half = np.array([0.025, 0.02, 0.03])
    cos_cone = []
    for g, pr in zip(grasps, pairs):
        T = np.array(g["tip_pose"])
        R = T[:3, :3]
        assert np.allclose(R.T @ R, np.eye(3), atol=1e-12) and np.linalg.det(R) == pytest.approx(1.0)
        assert np.allclose(T[3], [0, 0, 0, 1])
        p, q = np.array(pr["p"]), np.array(pr["q"])
        # both ends on the box's surface (a face: one coordinate at +-half, the rest inside)
        for x in (p, q):
            assert np.all(np.abs(x) <= half + 1e-9)
            assert np.isclose(np.abs(x), half, atol=1e-9).any()
        w = np.linalg.norm(q - p)
        assert w == pytest.approx(pr["width"]) and P.min_width <= w <= P.max_opening - P.width_margin
        assert min(P.max_opening, w + P.open_margin_min) - 1e-12 <= g["opening"] \
            <= min(P.max_opening, w + P.open_margin_max) + 1e-12
        # the ray left p within the cone about the inward normal of p's face
        face = np.isclose(np.abs(p), half, atol=1e-9)
        inward = -np.sign(p) * face
        inward /= np.linalg.norm(inward)
        c = float((q - p) @ inward) / w
        assert c >= math.cos(math.radians(P.cone_deg)) - 1e-9
        cos_cone.append(c)
        # pose noise: a few mm of the midpoint, a few degrees of the pair axis
        assert np.linalg.norm(T[:3, 3] - (p + q) / 2) < 6 * P.pos_sigma
        ang = math.degrees(math.acos(min(1.0, abs(float(R[:, 1] @ (q - p) / w)))))
        assert ang < 6 * P.rot_sigma_deg
        assert abs(pr["ring_angle"]) <= math.radians(P.max_ring_deg) + 1e-12 \
            or abs((q - p)[2] / w) > 1 - 1e-9
    # directions uniform over the cap: cos is uniform on [cos 30, 1]
    lo = math.cos(math.radians(P.cone_deg))
    assert np.mean(cos_cone) == pytest.approx((1 + lo) / 2, abs=0.01)
    # most approaches come from above: the approach axis z points down on average
    zz = np.array([np.array(g["tip_pose"])[2, 2] for g in grasps])
    assert np.mean(zz) < -0.3


def test_generator_is_seeded(box):
    a = grasp_gen.generate(box, 20, seed=1)[0]
    b = grasp_gen.generate(box, 20, seed=1)[0]
    c = grasp_gen.generate(box, 20, seed=2)[0]
    assert a == b and a != c


def test_tip_frame_ring_angle_zero_is_the_most_downward():
    y = np.array([1.0, 0, 0])
    R = grasp_gen.tip_frame(y, 0.0, False)
    assert np.allclose(R[:, 2], [0, 0, -1]) and np.allclose(R[:, 1], y)
    assert np.allclose(np.cross(R[:, 1], R[:, 2]), R[:, 0])
    R = grasp_gen.tip_frame(y, math.pi / 2, False)
    assert abs(R[2, 2]) < 1e-12                 # horizontal approach


def test_simulator_mass_is_density_times_volume(box):
    m, src = grasp_gen.simulator_mass(box)
    assert m == pytest.approx(500 * 0.05 * 0.04 * 0.06) and "density" in src


def test_metric_specs_and_values():
    s = bench_sim.parse_spec("gravity_resistance")
    assert s.sign == -1 and s.metric == "gravity_resistance" and s.worst == -math.inf
    s = bench_sim.parse_spec("robust_force_closure_pose")
    assert s.metric == "robust_force_closure" and s.flags == ["--rfc-mode", "pose"]
    s = bench_sim.parse_spec("-new_metric:samples=200:flag")
    assert (s.label, s.metric, s.sign, s.flags) == ("-new_metric:samples=200:flag", "new_metric", -1,
                                                     ["--samples", "200", "--flag"])
    assert bench_sim.as_value(True) == 1.0 and bench_sim.as_value("inf") == math.inf
    assert bench_sim.as_value({"p": 0.25, "ci95": [0, 1]}) == 0.25
    assert bench_sim.as_value(None) is None
