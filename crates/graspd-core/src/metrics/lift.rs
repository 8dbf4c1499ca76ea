//! Lift probability: the probability that a parallel-jaw grasp picks the object up, under the
//! gripper's pose noise. Dimensionless, in [0, 1]; higher is better.
//!
//! Each sample perturbs the tip pose in its own frame (translation `N(0, σ²)` per axis,
//! rotation `exp(ω^)` with `ω ~ N(0, σ_r²)` per axis, as robust force closure's pose mode) and
//! succeeds when, at the perturbed pose:
//!
//! 1. the open gripper (fingers at the grasp's opening, palm) is free of the mesh and the
//!    support plane, but for grazes within the pads' compliance ([`crate::grasp::PATCH_TOLERANCE`]);
//! 2. both pads close on the object ([`close_pads`](crate::grasp::close_pads)): each finger
//!    sweeps to its first touch; the squeeze settles it ([`close_and_settle`]) stably, and
//!    without throwing it: no touched feature leaves its pad with the jaws then closing
//!    freely by more than [`LiftParams::THROW_TRAVEL`] (one pad pushing the object with the
//!    whole grip force and nothing opposite);
//! 3. the pads **hold** it ([`hold`]): squeezed with the gripper's grip force, the pad contacts
//!    resist gravity and each disturbance of the shake set within friction.
//!
//! # The hold model (two squeezing pads)
//! The pads squeeze with the grip force `F` (N per pad, the gripper's `max_grip_force`) along
//! the line between the contacts, which must lie in both friction cones (the two-contact line
//! test, Nguyen 1988, on the pads' contacts). That squeeze, at angle `θ_i` to contact `i`'s
//! normal, gives a normal force `N_i = F cos θ_i` and uses `F sin θ_i` of the friction
//! `μ N_i`, leaving a tangential capacity `T_i = μ N_i - F sin θ_i`. A disturbance `(f, τ)`
//! acting at the centre of mass is moved to the grasp centre `o` (the contacts' midpoint):
//! `τ_o = τ + (c - o) × f`. The pads share it: the force across the contact line `u`
//! equally; the torque about axes across `u` first by the patches' pressure moments (up to
//! `N_i e_i / 2` per pad for a patch `e_i` long across that axis), the rest by opposite
//! tangential forces over the contacts' distance `d`; the force along `u` by the coupled
//! fingers (a parallel gripper's jaws move together), up to the grip force. Each pad then
//! holds when its tangential load `|t_i| <= T_i`.
//!
//! The torque about the closing axis is not a limit: where it exceeds the pads' torsional
//! friction the object turns about the axis between the two coaxial pads, which keep
//! squeezing it, until it hangs where the torque is within that friction (a pivoting grasp:
//! the object is lifted, turned in the hand). The sliding it takes to get there is not
//! charged against the tangential capacity. This is where the hold model departs from a
//! limit surface of force and torsion taken as a failure criterion (Goyal, Ruina &
//! Papadopoulos 1991): a torsional slip does not drop the object. In the MuJoCo simulator of
//! the benchmarks, a 0.25 kg bottle held off its centre of mass pivots and stays held
//! (BENCHMARKS.md, "Lift probability against simulation").
//!
//! # The disturbance set
//! Gravity `m g` along the gravity direction, alone and plus each of: `±a` along each axis of
//! the gripper (linear acceleration of the hand while lifting and moving, default 1 g), and
//! `±α` about each axis of the gripper through the grasp centre (angular acceleration,
//! default 20 rad/s², the fastest joint acceleration of a Franka arm), whose load on the
//! object is `m α × (c - o)` and `I_c α`. Masses in kg, lengths in m, forces in N.

use super::montecarlo::{chunk_rng, run_chunks_until, NEVER};
use super::stats::wilson95;
use crate::grasp::{close_and_settle, PadClosure};
use crate::gripper::{CollisionChecker, Gripper};
use crate::mesh::Mesh;
use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::Rng;
use rand_distr::StandardNormal;
use serde::Serialize;
use std::cell::Cell;
use std::sync::atomic::AtomicBool;

/// Parameters of [`lift_probability`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiftParams {
    /// Number of perturbed samples.
    pub samples: usize,
    /// Translation noise of the pose, standard deviation per axis (m).
    pub sigma: f64,
    /// Rotation noise of the pose, standard deviation per axis (rad).
    pub rotation_sigma: f64,
    /// Friction coefficient between pads and object.
    pub mu: f64,
    /// Grip force of each pad (N).
    pub grip_force: f64,
    /// Object mass (kg).
    pub mass: f64,
    /// Gravitational acceleration (m/s²).
    pub g: f64,
    /// Unit gravity direction (object frame).
    pub gravity_direction: Vector3<f64>,
    /// Centre of mass (m, object frame).
    pub center_of_mass: Point3<f64>,
    /// Inertia about the centre of mass (kg·m², object frame).
    pub inertia: Matrix3<f64>,
    /// Linear acceleration of the shake set along each gripper axis (m/s²).
    pub shake_acceleration: f64,
    /// Angular acceleration of the shake set about each gripper axis (rad/s²).
    pub shake_angular_acceleration: f64,
    /// Soft contact radius of a pad (m): the radius over which an elastomer pad pressed on a
    /// point spreads its pressure. A contact holds only with that disc on the pad (its
    /// distance to the pad's border at least this).
    pub soft_radius: f64,
    /// RNG seed.
    pub seed: u64,
}

impl LiftParams {
    /// Default pose noise: 3 mm per axis and 0.03 rad (1.7°) per axis, a calibrated arm with
    /// a depth camera.
    pub const SIGMA: f64 = 0.003;
    /// See [`LiftParams::SIGMA`].
    pub const ROTATION_SIGMA: f64 = 0.03;
    /// Default linear shake: 1 g.
    pub const SHAKE_ACCELERATION: f64 = 9.81;
    /// Default angular shake: 20 rad/s².
    pub const SHAKE_ANGULAR_ACCELERATION: f64 = 20.0;
    /// Default soft contact radius of a pad: 2 mm.
    pub const SOFT_RADIUS: f64 = 0.002;
    /// Default sample count.
    pub const SAMPLES: usize = 64;
    /// The largest free travel of the jaws while the squeeze settles the object (m, 2 mm):
    /// beyond it, the object is thrown, not caught. When a touched feature leaves its pad over
    /// the border as the object turns or slides, with nothing else of the object within the
    /// pads' compliance behind it ([`Settled::free_travel`]), the other pad pushes the object
    /// with the whole grip force `F` and nothing opposite until the jaws meet it again: it
    /// gains up to `F δ` of kinetic energy over the free travel `δ` (0.14 J at 70 N and 2 mm,
    /// 3.4 m/s for a 24 g pawn) and leaves the hand. Shorter jumps are taken up by the
    /// elastomer pads, which deform by about their soft contact radius
    /// ([`LiftParams::SOFT_RADIUS`], the same 2 mm) under the grip force. The value is that
    /// radius, the same for every object and gripper (BENCHMARKS.md gives the AUCs at 1 and
    /// 3 mm too).
    ///
    /// [`Settled::free_travel`]: crate::grasp::Settled::free_travel
    pub const THROW_TRAVEL: f64 = 0.002;
}

/// Why a sample failed (counts over the samples).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct LiftFailures {
    /// The open gripper collided with the mesh or the support plane.
    pub collision: usize,
    /// A pad closed on nothing, or started in the object.
    pub missed: usize,
    /// The squeeze line left a friction cone (the object would slip out).
    pub slip: usize,
    /// A disturbance of the shake set (or gravity) exceeded the pads' friction.
    pub load: usize,
    /// While the squeeze settled the object, a touched point left its pad and the jaws closed
    /// freely by more than [`LiftParams::THROW_TRAVEL`]: the object is thrown.
    pub thrown: usize,
}

/// Result of [`lift_probability`].
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct LiftProbability {
    /// Estimated probability that the grasp lifts the object.
    pub p: f64,
    /// 95 % Wilson score interval of `p`.
    pub ci95: [f64; 2],
    /// Samples that lifted.
    pub successes: usize,
    /// Samples drawn.
    pub samples: usize,
    /// Why the others failed.
    pub failures: LiftFailures,
}

/// The outcome of the hold check of one pad closure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Hold {
    /// The pads hold under every disturbance; the largest friction use over the pads and the
    /// disturbances, in [0, 1]: a pad's tangential load over its capacity, squared, or the
    /// load along the closing axis over the jaws' grip force.
    Holds(f64),
    /// The squeeze line leaves a friction cone.
    Slips,
    /// A disturbance exceeds the pads' friction (its use, > 1).
    Overloaded(f64),
}

/// Whether the pads of `closure` hold the object under gravity and the shake set (see the
/// module docs).
pub fn hold(closure: &PadClosure, p: &LiftParams) -> Hold {
    let [c0, c1] = closure.contacts();
    let line = c1.point - c0.point;
    let d = line.norm();
    if !(d.is_finite() && d > 0.0) {
        return Hold::Slips;
    }
    let u = line / d;
    let cos_half = p.mu.atan().cos();
    // Each pad must press with its face, its soft contact disc on the pad.
    let on_pads = closure
        .pads
        .iter()
        .zip(closure.margins())
        .all(|(pad, m)| pad.patch.face_on && m >= p.soft_radius);
    if !on_pads || !closure.squeeze_holds(cos_half) {
        return Hold::Slips;
    }
    // The squeeze pushes contact 0 along +u and contact 1 along -u, at these angles to the
    // inward normals.
    let cos0 = u.dot(&-c0.normal);
    let cos1 = (-u).dot(&-c1.normal);
    let rot = closure.pose.rotation;
    let (ex, ey, ez) = (rot * Vector3::x(), rot * Vector3::y(), rot * Vector3::z());
    // The tangential force each pad can still take (N).
    let caps = [cos0, cos1].map(|cos| {
        let normal = p.grip_force * cos;
        let sin = (1.0 - cos * cos).max(0.0).sqrt();
        (p.mu * normal - p.grip_force * sin).max(0.0)
    });
    // How far the centres of pressure can move apart across the closing axis (tip-frame x and
    // z): pad 0 anywhere in its region, pad 1 anywhere in its own.
    let (a, b) = (closure.pads[0].patch.region, closure.pads[1].patch.region);
    let dx = (a[0] - b[1], a[1] - b[0]);
    let dz = (a[2] - b[3], a[3] - b[2]);
    let o = Point3::from((c0.point.coords + c1.point.coords) / 2.0);
    let lever = p.center_of_mass - o;
    let weight = p.gravity_direction * (p.mass * p.g);
    let f_grip = p.grip_force;
    let mut worst: f64 = 0.0;
    let mut check = |f: Vector3<f64>, tau_c: Vector3<f64>| {
        // The load on the object, force and torque about o; the pads supply the opposite.
        let tau = tau_c + lever.cross(&f);
        let (f_x, f_y, f_z) = (f.dot(&ex), f.dot(&ey), f.dot(&ez));
        let (t_x, t_z) = (tau.dot(&ex), tau.dot(&ez));
        // Coupled jaws take the force along the closing axis up to the grip force.
        let mut usage = f_y.abs() / (2.0 * f_grip);
        // Torque across the axis: the squeeze forces ±F ŷ at centres of pressure Δ = cp0 - cp1
        // apart make F (-Δz, 0, Δx); as much as the regions allow, the rest by friction.
        let shift_z = (t_x / f_grip).clamp(dz.0.min(0.0), dz.1.max(0.0));
        let shift_x = (-t_z / f_grip).clamp(dx.0.min(0.0), dx.1.max(0.0));
        let rest_x = t_x - f_grip * shift_z;
        let rest_z = t_z + f_grip * shift_x;
        // Opposite tangential forces at the contacts, d apart, make the rest: a torque about
        // x needs ±z forces rest_x / d, one about z needs ∓x forces rest_z / d.
        let couple = Vector3::new(rest_z, 0.0, -rest_x) / d;
        // The torque about the closing axis, t_y, is not among them: beyond the pads'
        // torsional friction it turns the object about the axis, which the coaxial pads
        // allow without letting go, until it hangs where the torque is within that friction.
        for (i, &cap) in caps.iter().enumerate() {
            let sign = if i == 0 { -1.0 } else { 1.0 };
            let t = Vector3::new(-f_x / 2.0, 0.0, -f_z / 2.0) + couple * sign;
            let load = t.norm();
            let ft = if cap > 0.0 {
                load / cap
            } else if load > 0.0 {
                f64::INFINITY
            } else {
                0.0
            };
            usage = usage.max(ft * ft);
        }
        worst = worst.max(usage);
    };
    // Gravity alone, then plus each shake.
    check(weight, Vector3::zeros());
    for axis in [ex, ey, ez] {
        for s in [1.0, -1.0] {
            let a = axis * (s * p.shake_acceleration);
            // The hand accelerates by a: the object's inertial load is -m a.
            check(weight - a * p.mass, Vector3::zeros());
            let alpha = axis * (s * p.shake_angular_acceleration);
            // Rotation about the grasp centre: the centre of mass accelerates by α × (c - o)
            // and the body needs I α about it; the load is the reverse.
            let acc = alpha.cross(&lever);
            check(weight - acc * p.mass, -(p.inertia * alpha));
        }
    }
    if worst <= 1.0 {
        Hold::Holds(worst)
    } else {
        Hold::Overloaded(worst)
    }
}

/// The standard normal distribution function, `Φ(x) = (1 + erf(x / √2)) / 2`.
fn standard_normal_cdf(x: f64) -> f64 {
    0.5 * (1.0 + libm::erf(x / std::f64::consts::SQRT_2))
}

/// A first-order estimate of [`lift_probability`] from the unperturbed grasp alone
/// (dimensionless, in [0, 1]; deterministic): 0 unless the open gripper at `pose` is free, both
/// pads close, the squeeze settles the object stably (clear of the palm) and the pads [`hold`]
/// it, as in each sample of the Monte Carlo, and then the product of
///
/// - per pad, `Φ(m_i / σ)`: the chance that a translation error of the pose along one axis
///   (standard deviation `σ = p.sigma`) leaves the contact on the pad, `m_i` its distance to
///   the pad's border ([`PadClosure::margins`]);
/// - `Φ((atan μ − θ) / σ_r)`: the chance that a rotation error (`σ_r = p.rotation_sigma`) keeps
///   the squeeze inside the friction cones, `θ` the largest angle between the squeeze (the
///   line between the contacts, and each pad's push) and a contact's inward normal;
/// - `1 − u`, with `u` the hold's friction use under gravity and the shake set.
///
/// It treats the errors as independent and each failure as one-sided, so it is a ranking,
/// not a probability to report: the planner uses it to choose which candidates get the Monte
/// Carlo of [`lift_probability`] (one closing per candidate instead of [`LiftParams::SAMPLES`]).
pub fn nominal_lift(
    mesh: &Mesh,
    checker: &CollisionChecker,
    gripper: &Gripper,
    pose: &Isometry3<f64>,
    opening: f64,
    p: &LiftParams,
) -> f64 {
    let Ok(closure) = settle_at(mesh, checker, gripper, pose, opening, p, &Cell::new(0)) else {
        return 0.0;
    };
    let Hold::Holds(usage) = hold(&closure, p) else {
        return 0.0;
    };
    let [a, b] = closure.contacts();
    let y = closure.pose.rotation * Vector3::y();
    let Some(u) = (b.point - a.point).try_normalize(0.0) else {
        return 0.0;
    };
    let angle = |d: Vector3<f64>, n: Vector3<f64>| d.dot(&-n).clamp(-1.0, 1.0).acos();
    let theta = [
        angle(u, a.normal),
        angle(-u, b.normal),
        angle(y, a.normal),
        angle(-y, b.normal),
    ]
    .into_iter()
    .fold(0.0, f64::max);
    let cover: f64 = closure
        .margins()
        .iter()
        .map(|m| standard_normal_cdf(m / p.sigma.max(1e-12)))
        .product();
    let cone = standard_normal_cdf((p.mu.atan() - theta) / p.rotation_sigma.max(1e-12));
    cover * cone * (1.0 - usage).max(0.0)
}

const SALT: u64 = 0x1F7;

/// Largest turn of the object while the squeeze settles it (rad, about 35°).
pub const MAX_TURN: f64 = 0.6;

fn normal3(rng: &mut impl Rng, s: f64) -> Vector3<f64> {
    Vector3::new(
        rng.sample::<f64, _>(StandardNormal),
        rng.sample::<f64, _>(StandardNormal),
        rng.sample::<f64, _>(StandardNormal),
    ) * s
}

/// What one sample gives.
enum Outcome {
    Lifts,
    Collision,
    Missed,
    Slip,
    Load,
    Thrown,
}

/// The gripper at `pose` with `opening` closed on the object and settled: its pads' touch,
/// or why there is none: the open gripper collides, a pad closes on nothing or starts inside
/// (missed), the squeeze does not settle the object stably (slip), settling it let the jaws
/// close freely by more than [`LiftParams::THROW_TRAVEL`] (thrown), or turning or sliding it
/// brought it against the palm (collision). The open gripper may graze the surface by up to
/// [`PATCH_TOLERANCE`] (its boxes shrunk by that much), the pads' compliance, as a pad within
/// it of the surface touches from the start ([`close_pads`](crate::grasp::close_pads)).
/// `hit` names the open gripper's box that collided last (checked first; updated when one
/// collides): the answer is the same whichever it names.
///
/// [`PATCH_TOLERANCE`]: crate::grasp::PATCH_TOLERANCE
fn settle_at(
    mesh: &Mesh,
    checker: &CollisionChecker,
    gripper: &Gripper,
    pose: &Isometry3<f64>,
    opening: f64,
    p: &LiftParams,
    hit: &Cell<usize>,
) -> Result<PadClosure, Outcome> {
    let mut open = gripper.boxes(opening, 0.0);
    for b in &mut open {
        b.half_extents -= Vector3::repeat(crate::grasp::PATCH_TOLERANCE);
    }
    // The box that collided in the last sample is checked first.
    if let Some(k) = checker.colliding_box(&open, pose, hit.get()) {
        hit.set(k);
        return Err(Outcome::Collision);
    }
    let settled = close_and_settle(
        mesh,
        gripper,
        pose,
        opening,
        p.mu,
        crate::grasp::PATCH_TOLERANCE,
        MAX_TURN,
        LiftParams::THROW_TRAVEL,
    )
    .map_err(|_| Outcome::Missed)?;
    if settled.free_travel > 0.0 {
        return Err(Outcome::Thrown);
    }
    if !settled.stable {
        return Err(Outcome::Slip);
    }
    let closure = settled.closure;
    // Turning or sliding the object toward the palm may have brought the two together.
    if settled.turned > 0.0 || settled.slid > 0.0 {
        let palm = gripper.boxes(closure.closed_opening, 0.0)[2];
        if checker.box_collides(&palm, &closure.pose).is_some() {
            return Err(Outcome::Collision);
        }
    }
    Ok(closure)
}

/// One perturbed sample of the grasp at `pose` with `opening`.
#[allow(clippy::too_many_arguments)]
fn sample(
    mesh: &Mesh,
    checker: &CollisionChecker,
    gripper: &Gripper,
    pose: &Isometry3<f64>,
    opening: f64,
    p: &LiftParams,
    rng: &mut impl Rng,
    hit: &Cell<usize>,
) -> Outcome {
    let t = normal3(rng, p.sigma);
    let w = normal3(rng, p.rotation_sigma);
    let q =
        pose * Isometry3::from_parts(Translation3::from(t), UnitQuaternion::from_scaled_axis(w));
    let closure = match settle_at(mesh, checker, gripper, &q, opening, p, hit) {
        Ok(c) => c,
        Err(o) => return o,
    };
    match hold(&closure, p) {
        Hold::Holds(_) => Outcome::Lifts,
        Hold::Slips => Outcome::Slip,
        Hold::Overloaded(_) => Outcome::Load,
    }
}

fn tally(outcomes: impl Iterator<Item = Outcome>) -> (usize, LiftFailures) {
    let mut ok = 0;
    let mut f = LiftFailures::default();
    for o in outcomes {
        match o {
            Outcome::Lifts => ok += 1,
            Outcome::Collision => f.collision += 1,
            Outcome::Missed => f.missed += 1,
            Outcome::Slip => f.slip += 1,
            Outcome::Load => f.load += 1,
            Outcome::Thrown => f.thrown += 1,
        }
    }
    (ok, f)
}

fn add(a: LiftFailures, b: LiftFailures) -> LiftFailures {
    LiftFailures {
        collision: a.collision + b.collision,
        missed: a.missed + b.missed,
        slip: a.slip + b.slip,
        load: a.load + b.load,
        thrown: a.thrown + b.thrown,
    }
}

/// Lift probability of the grasp at `pose` (tip frame to object frame) with `opening` (m)
/// by `gripper` on `mesh` (collisions by `checker`, which carries the support plane):
/// bit-identical for a seed on any number of threads.
pub fn lift_probability(
    mesh: &Mesh,
    checker: &CollisionChecker,
    gripper: &Gripper,
    pose: &Isometry3<f64>,
    opening: f64,
    p: &LiftParams,
) -> LiftProbability {
    lift_probability_until(mesh, checker, gripper, pose, opening, p, &NEVER)
}

/// [`lift_probability`] that stops drawing samples once `stop` is raised (its result is then
/// to be discarded; see [`run_chunks_until`]).
pub fn lift_probability_until(
    mesh: &Mesh,
    checker: &CollisionChecker,
    gripper: &Gripper,
    pose: &Isometry3<f64>,
    opening: f64,
    p: &LiftParams,
    stop: &AtomicBool,
) -> LiftProbability {
    let chunks = run_chunks_until(
        LIFT_CHUNK,
        p.samples,
        p.seed,
        SALT,
        stop,
        |rng, _, count| {
            let hit = Cell::new(0);
            tally((0..count).map(|_| sample(mesh, checker, gripper, pose, opening, p, rng, &hit)))
        },
    );
    let (successes, failures) = chunks
        .into_iter()
        .fold((0, LiftFailures::default()), |(k, f), (k2, f2)| {
            (k + k2, add(f, f2))
        });
    finish(successes, failures, p.samples)
}

/// Samples per Monte Carlo chunk of lift probability (16: each sample closes and settles the
/// pads, so a call spreads over the cores and adaptive sampling drops hopeless candidates
/// after 16 samples rather than 64).
pub const LIFT_CHUNK: usize = 16;

/// Successes among the samples of chunks `chunks` (of [`LIFT_CHUNK`] samples each, the same
/// streams as [`lift_probability`]), computed sequentially: the building block of adaptive
/// sampling.
pub fn lift_successes(
    mesh: &Mesh,
    checker: &CollisionChecker,
    gripper: &Gripper,
    pose: &Isometry3<f64>,
    opening: f64,
    p: &LiftParams,
    chunks: std::ops::Range<usize>,
) -> usize {
    chunks
        .map(|c| {
            let start = c * LIFT_CHUNK;
            let count = LIFT_CHUNK.min(p.samples.saturating_sub(start));
            let mut rng = chunk_rng(p.seed, SALT, c);
            let hit = Cell::new(0);
            tally(
                (0..count)
                    .map(|_| sample(mesh, checker, gripper, pose, opening, p, &mut rng, &hit)),
            )
            .0
        })
        .sum()
}

fn finish(successes: usize, failures: LiftFailures, n: usize) -> LiftProbability {
    LiftProbability {
        p: if n == 0 {
            0.0
        } else {
            successes as f64 / n as f64
        },
        ci95: wilson95(successes, n),
        successes,
        samples: n,
        failures,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grasp::{close_pads, tip_pose_from_contacts};
    use crate::mesh::{Mesh, RepairOptions};
    use crate::shapes::box_mesh_subdivided;

    /// The 5 x 4 x 6 cm box on z = 0, and a pose closing across x at its centre, from above.
    fn box_and_pose() -> (Mesh, Isometry3<f64>) {
        let m = Mesh::from_raw(
            box_mesh_subdivided(Vector3::new(0.05, 0.04, 0.06), 4),
            &RepairOptions::default(),
        )
        .unwrap();
        let pose = tip_pose_from_contacts(
            &Point3::new(-0.025, 0.0, 0.03),
            &Point3::new(0.025, 0.0, 0.03),
        );
        (m, pose)
    }

    fn params(m: &Mesh, mass: f64) -> LiftParams {
        let mp = m.mass_properties();
        LiftParams {
            samples: 64,
            sigma: LiftParams::SIGMA,
            rotation_sigma: LiftParams::ROTATION_SIGMA,
            mu: 0.5,
            grip_force: 70.0,
            mass,
            g: 9.81,
            gravity_direction: -Vector3::z(),
            center_of_mass: mp.center_of_mass,
            inertia: mp.inertia_per_kg * mass,
            shake_acceleration: LiftParams::SHAKE_ACCELERATION,
            shake_angular_acceleration: LiftParams::SHAKE_ANGULAR_ACCELERATION,
            soft_radius: LiftParams::SOFT_RADIUS,
            seed: 3,
        }
    }

    fn franka() -> Gripper {
        Gripper::preset("franka-hand").unwrap()
    }

    #[test]
    fn a_centred_face_grasp_holds_until_the_load_exceeds_friction() {
        let (m, pose) = box_and_pose();
        let c = close_pads(&m, &franka(), &pose, 0.07).unwrap();
        let Hold::Holds(u) = hold(&c, &params(&m, 0.25)) else {
            panic!("a 0.25 kg box squeezed face-on with 70 N must hold");
        };
        assert!(u < 0.1, "{u}");
        // Closed form: with the load along the pads, friction 2 μ F = 70 N carries
        // m (g + a) at most, so 70 / (2 × 9.81) ≈ 3.6 kg with the 1 g shake; the
        // torques across the closing axis only lower it.
        assert!(matches!(hold(&c, &params(&m, 4.0)), Hold::Overloaded(_)));
        let Hold::Holds(u1) = hold(&c, &params(&m, 1.0)) else {
            panic!("1 kg holds");
        };
        let Hold::Holds(u2) = hold(&c, &params(&m, 2.0)) else {
            panic!("2 kg holds");
        };
        assert!(u2 > u1, "use grows with the load: {u1} {u2}");
    }

    #[test]
    fn a_torque_about_the_closing_axis_beyond_torsional_friction_pivots_the_object() {
        // A 30 x 4 x 4 cm bar of 0.5 kg held 13 cm from its centre of mass, closing across y
        // from above: gravity's torque about the closing axis, m g 0.13 = 0.64 N·m, is three
        // times what the pads' torsional friction can take (μ F r ≈ 0.5 × 70 N × 4 mm per
        // pad), so the bar turns between the pads until it hangs; each pad's tangential load,
        // m (g + a) / 2 ≈ 4.9 N with the 1 g shake, is far within μ F = 35 N: it lifts.
        let m = Mesh::from_raw(
            box_mesh_subdivided(Vector3::new(0.3, 0.04, 0.04), 4),
            &RepairOptions::default(),
        )
        .unwrap();
        let x = -0.13;
        let pose =
            tip_pose_from_contacts(&Point3::new(x, -0.02, 0.02), &Point3::new(x, 0.02, 0.02));
        let c = close_pads(&m, &franka(), &pose, 0.06).unwrap();
        let p = params(&m, 0.5);
        assert!((p.center_of_mass.x).abs() < 1e-9);
        let Hold::Holds(u) = hold(&c, &p) else {
            panic!("a torsional slip pivots the bar, it does not drop it");
        };
        // Far within friction: the largest use is the jaws' share of the 1 g shake along the
        // closing axis, m a / (2 F) = 4.9 / 140 = 0.035 (the pads' tangential loads, at most
        // ~6.5 N of 35 N with the angular shake, use (6.5 / 35)² ≈ 0.034).
        assert!((u - 0.035).abs() < 1e-3, "{u}");
        // Heavy enough that the pads cannot carry its weight and shake, it drops.
        assert!(matches!(hold(&c, &params(&m, 4.0)), Hold::Overloaded(_)));
    }

    #[test]
    fn slippery_pads_on_a_tilted_face_slip() {
        // Pads closing across a tilted wedge face slip when friction is below its tilt.
        let (m, pose) = box_and_pose();
        let tilt = nalgebra::UnitQuaternion::from_scaled_axis(Vector3::y() * 0.3);
        let turned = Isometry3::rotation_wrt_point(tilt, Point3::new(0.0, 0.0, 0.03)) * pose;
        let c = close_pads(&m, &franka(), &turned, 0.08).unwrap();
        let mut p = params(&m, 0.25);
        p.mu = 0.1;
        assert_eq!(hold(&c, &p), Hold::Slips);
    }

    #[test]
    fn without_noise_the_probability_is_the_nominal_outcome() {
        let (m, pose) = box_and_pose();
        let checker = CollisionChecker::new(&m, None);
        let mut p = params(&m, 0.25);
        p.sigma = 0.0;
        p.rotation_sigma = 0.0;
        let r = lift_probability(&m, &checker, &franka(), &pose, 0.07, &p);
        assert_eq!((r.successes, r.samples, r.p), (64, 64, 1.0));
        // Beside the box the pads close on nothing.
        let away = Isometry3::translation(0.0, 0.0, 0.2) * pose;
        let r = lift_probability(&m, &checker, &franka(), &away, 0.07, &p);
        assert_eq!(r.p, 0.0);
        assert_eq!(r.failures.missed, 64);
        // Narrower than the box: the open gripper collides.
        let r = lift_probability(&m, &checker, &franka(), &pose, 0.04, &p);
        assert_eq!(r.failures.collision, 64);
    }

    #[test]
    fn pads_that_slip_off_a_shoulder_throw_the_object() {
        // A 20 mm radius body with a 1 mm 45° bevel at its top edge and a 10 mm neck above
        // (the settling test of grasp/pads.rs): the pads' lower rims on the bevel slide off
        // it and the jaws close freely by 18 mm onto the neck.
        let profile = [
            (0.0, 0.0),
            (0.02, 0.0),
            (0.02, 0.03),
            (0.019, 0.031),
            (0.01, 0.031),
            (0.01, 0.06),
            (0.0, 0.06),
        ];
        let m = Mesh::from_raw(
            crate::shapes::solid_of_revolution(&profile, 96).unwrap(),
            &RepairOptions::default(),
        )
        .unwrap();
        // Closing along x, approaching along y: the pads' width upright.
        let rot = Matrix3::from_columns(&[Vector3::z(), Vector3::x(), Vector3::y()]);
        let pose = Isometry3::from_parts(
            Translation3::new(0.0, 0.0, 0.0405),
            UnitQuaternion::from_matrix(&rot),
        );
        let checker = CollisionChecker::new(&m, None);
        let mut p = params(&m, 0.05);
        p.sigma = 0.0;
        p.rotation_sigma = 0.0;
        let r = lift_probability(&m, &checker, &franka(), &pose, 0.06, &p);
        assert_eq!((r.successes, r.failures.thrown), (0, 64), "{r:?}");
        assert_eq!(nominal_lift(&m, &checker, &franka(), &pose, 0.06, &p), 0.0);
        // Higher, the pads close on the neck alone and hold it.
        let up = Isometry3::translation(0.0, 0.0, 0.01) * pose;
        let r = lift_probability(&m, &checker, &franka(), &up, 0.06, &p);
        assert_eq!((r.successes, r.failures.thrown), (64, 0), "{r:?}");
    }

    #[test]
    fn the_nominal_estimate_follows_the_margins_and_the_outcome() {
        let (m, pose) = box_and_pose();
        let checker = CollisionChecker::new(&m, None);
        let p = params(&m, 0.25);
        let g = franka();
        let centred = nominal_lift(&m, &checker, &g, &pose, 0.07, &p);
        // Centred on a 4 x 6 cm face: both contacts are further than 3 σ (9 mm) from the pad
        // border and the squeeze runs along the normals, so the estimate is the friction
        // margin 1 - u alone.
        let c = close_pads(&m, &g, &pose, 0.07).unwrap();
        let Hold::Holds(u) = hold(&c, &p) else {
            panic!("holds");
        };
        assert!(
            c.margins().iter().all(|&x| x > 3.0 * p.sigma),
            "{:?}",
            c.margins()
        );
        assert!(
            (centred - (1.0 - u)).abs() < 0.01,
            "{centred} vs {}",
            1.0 - u
        );
        // Raising the gripper until its pads overhang the box's top edge (z = 6 cm) moves the
        // contacts toward the pads' border: the estimate falls, and the Monte Carlo agrees.
        let raised = |dz: f64| Isometry3::translation(0.0, 0.0, dz) * pose;
        let values: Vec<f64> = (0..=20)
            .map(|k| nominal_lift(&m, &checker, &g, &raised(0.02 + 0.001 * k as f64), 0.07, &p))
            .collect();
        assert!(
            values.windows(2).all(|w| w[1] <= w[0] + 1e-12),
            "{values:?}"
        );
        let low = values.iter().rposition(|&v| v > 0.0).unwrap();
        assert!(values[low] < 0.7 * centred, "{values:?}");
        let mc = |q: &Isometry3<f64>| lift_probability(&m, &checker, &g, q, 0.07, &p).p;
        let (lo, hi) = (mc(&raised(0.02 + 0.001 * low as f64)), mc(&pose));
        assert!(lo < hi, "{lo} {hi}");
        // What the nominal grasp does not survive is 0: pads on nothing, a colliding
        // gripper, a load beyond friction.
        let away = Isometry3::translation(0.0, 0.0, 0.2) * pose;
        assert_eq!(nominal_lift(&m, &checker, &g, &away, 0.07, &p), 0.0);
        assert_eq!(nominal_lift(&m, &checker, &g, &pose, 0.04, &p), 0.0);
        assert_eq!(
            nominal_lift(&m, &checker, &g, &pose, 0.07, &params(&m, 4.0)),
            0.0
        );
    }

    #[test]
    fn seeded_identical_on_any_thread_count_and_rigid_motion_invariant() {
        // The pawn's head: a sphere of radius 16.25 mm about z = 61.75 mm.
        let m = Mesh::from_raw(crate::shapes::pawn(), &RepairOptions::default()).unwrap();
        let (r, z) = (0.01625, 0.06175);
        let pose = tip_pose_from_contacts(&Point3::new(-r, 0.0, z), &Point3::new(r, 0.0, z));
        let checker = CollisionChecker::new(&m, None);
        let p = params(&m, 0.1);
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| lift_probability(&m, &checker, &franka(), &pose, 0.045, &p))
        };
        let one = run(1);
        assert_eq!(one, run(3));
        assert!(one.p > 0.5, "a grasp across the head lifts: {one:?}");
        // Moving the object, the pose and gravity together changes nothing.
        let iso = Isometry3::new(Vector3::new(0.3, -0.1, 0.2), Vector3::new(0.4, 0.9, -0.2));
        let m2 = m.transformed(&iso);
        let checker2 = CollisionChecker::new(&m2, None);
        let mut p2 = p;
        p2.gravity_direction = iso.rotation * p.gravity_direction;
        p2.center_of_mass = iso * p.center_of_mass;
        p2.inertia = iso.rotation.to_rotation_matrix().matrix()
            * p.inertia
            * iso.rotation.to_rotation_matrix().matrix().transpose();
        let moved = lift_probability(&m2, &checker2, &franka(), &(iso * pose), 0.045, &p2);
        assert!(
            (moved.p - one.p).abs() <= 2.0 / 64.0,
            "{moved:?} vs {one:?}"
        );
    }
}
