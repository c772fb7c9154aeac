//! Domain randomisation: the ranges of factors on the nominal physics (ground friction, motor
//! torque cap, body densities), on the legs' geometry, and the solvers (substeps × PGS
//! iterations), grounds and joint-limit slop that `PhysicsSettings::randomize` gives, and one
//! episode's draw of them, which `physics.rs` applies when it builds the world.

use serde::{Deserialize, Serialize};

use super::physics::PHYSICS_KNOBS;
use crate::knobs::{check_knobs, Knob};
use crate::random::{splitmix64, Rng};

/// Ranges of the factors [`Randomization::draw`] applies to the nominal physics, per episode.
/// A range left out is [1, 1] (nominal).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Randomization {
    /// The ground's friction (the contact friction is the geometric mean with a body's).
    #[serde(default = "nominal")]
    pub friction: [f32; 2],
    /// The motors' torque cap (`MOTORS_TORQUE`); the reward's torque cost stays nominal.
    #[serde(default = "nominal")]
    pub torque: [f32; 2],
    /// Every body's density, so its mass and inertia.
    #[serde(default = "nominal")]
    pub density: [f32; 2],
    /// The thighs' and shins' length (the hull is raised so the feet start at the same height).
    /// Left out of the JSON while nominal, so configs written before it read the same.
    #[serde(default = "nominal", skip_serializing_if = "is_nominal")]
    pub leg_length: [f32; 2],
    /// The thighs' and shins' width (left out of the JSON while nominal).
    #[serde(default = "nominal", skip_serializing_if = "is_nominal")]
    pub leg_width: [f32; 2],
    /// Solvers to train across, [substeps, PGS iterations] each: every episode steps with one
    /// of them, drawn uniformly (empty: the settings' own). Box2D solves one coarse step, rapier
    /// converges best with substeps; a gait that walks under both is less tied to either.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub solvers: Vec<[usize; 2]>,
    /// Grounds to train across, [natural frequency (Hz), damping ratio] each
    /// (`PhysicsSettings::contact_hz`, `contact_damping`): every episode's ground contacts take
    /// one of them, drawn uniformly (empty: the settings' own). A softer ground than rapier's
    /// tracks which gaits fall in Box2D more closely (`docs/PHYSICS.md`, *Transfer*). Left out of
    /// the JSON while empty.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub grounds: Vec<[f32; 2]>,
    /// A range of extra room beyond every joint limit, in radians (`PhysicsSettings::limit_slop`):
    /// every episode's joints take one value, uniform in it (none: the settings' own). Box2D
    /// lets a joint held against its limit rest anywhere up to its angular slop past it, and
    /// where depends on how fast it got there (it decides a limit's state once per step); a
    /// gait trained across the range cannot lean on one exact stop (`docs/PHYSICS.md`, *Gaits
    /// that lean on a limit*). Left out of the JSON while none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limit_slop: Option<[f32; 2]>,
    /// Random kicks to the hull, [m/s, rad/s]: before every step the hull's velocity changes by
    /// a normal draw of this standard deviation along each axis, and its angular velocity by one
    /// of the second (none: no kicks). Our port and Box2D differ by about 0.07–0.2 m/s and
    /// 0.4 rad/s in the hull's velocities after one step from the same state (`docs/PHYSICS.md`,
    /// *The one-step replay*); a gait that recovers from kicks of that size does not need our
    /// port's exact step. The draws come from a stream of their own, so the terrain and the
    /// other factors are those of the same seed without them. Left out of the JSON while none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hull_kick: Option<[f32; 2]>,
}

impl Randomization {
    /// Training across two solvers, rapier's converged 4 × 12 (the default) and a Box2D-like
    /// single coarse step of 32 PGS iterations, with nominal friction, torque and masses: the
    /// setting under which tuned PPO's gait carried over to Gymnasium's Box2D env in the
    /// transfer screen (`docs/PHYSICS.md`, *Transfer*).
    pub fn across_solvers() -> Self {
        Self { solvers: vec![[4, 12], [1, 32]], ..Self::NOMINAL }
    }

    /// Every range [1, 1] and no solver list: draws [`Perturbation::NOMINAL`].
    pub const NOMINAL: Self = Self {
        friction: [1.0, 1.0],
        torque: [1.0, 1.0],
        density: [1.0, 1.0],
        leg_length: [1.0, 1.0],
        leg_width: [1.0, 1.0],
        solvers: Vec::new(),
        grounds: Vec::new(),
        limit_slop: None,
        hull_kick: None,
    };
}

fn nominal() -> [f32; 2] {
    [1.0, 1.0]
}

fn is_nominal(range: &[f32; 2]) -> bool {
    *range == nominal()
}

/// The kicks' two standard deviations (m/s, rad/s): up to several times the one-step
/// differences between the engines, and no more than a walker survives.
pub const HULL_KICK_KNOB: Knob =
    Knob::real("hull_kick", 0.0, 1.0, true, true, "standard deviations of the hull's kicks per step, [m/s, rad/s]")
        .list(2, 2);

/// Each range's ends are factors within 0.5–2 (a list knob of two values, low then high).
pub const RANDOMIZATION_KNOBS: &[Knob] = &[
    Knob::real("friction", 0.5, 2.0, true, true, "factor range on the ground's friction").list(2, 2),
    Knob::real("torque", 0.5, 2.0, true, true, "factor range on the motors' torque cap").list(2, 2),
    Knob::real("density", 0.5, 2.0, true, true, "factor range on every body's density").list(2, 2),
    Knob::real("leg_length", 0.5, 2.0, true, true, "factor range on the legs' length").list(2, 2),
    Knob::real("leg_width", 0.5, 2.0, true, true, "factor range on the legs' width").list(2, 2),
];

impl Randomization {
    pub fn validate(&self) -> Result<(), String> {
        // Every range, the ones left out of the JSON while nominal included.
        let ranges = serde_json::json!({
            "friction": self.friction, "torque": self.torque, "density": self.density,
            "leg_length": self.leg_length, "leg_width": self.leg_width,
        });
        check_knobs("physics.randomize", RANDOMIZATION_KNOBS, &ranges)?;
        // The same ranges as the settings' own solver fields.
        let solver_knobs: Vec<Knob> =
            PHYSICS_KNOBS.iter().filter(|k| matches!(k.name, "substeps" | "pgs_iterations")).copied().collect();
        for (i, &[substeps, pgs_iterations]) in self.solvers.iter().enumerate() {
            let solver = serde_json::json!({ "substeps": substeps, "pgs_iterations": pgs_iterations });
            check_knobs(&format!("physics.randomize.solvers[{i}]"), &solver_knobs, &solver)?;
        }
        // Optional as settings, required in a ground (so a NaN, which serialises as null, is refused).
        let ground_knobs: Vec<Knob> = PHYSICS_KNOBS
            .iter()
            .filter(|k| matches!(k.name, "contact_hz" | "contact_damping"))
            .map(|k| Knob { optional: false, ..*k })
            .collect();
        for (i, &[hz, damping]) in self.grounds.iter().enumerate() {
            let ground = serde_json::json!({ "contact_hz": hz, "contact_damping": damping });
            check_knobs(&format!("physics.randomize.grounds[{i}]"), &ground_knobs, &ground)?;
        }
        // The same range as the settings' own slop, for both ends.
        if let Some(range) = self.limit_slop {
            let slop: Vec<Knob> =
                PHYSICS_KNOBS.iter().filter(|k| k.name == "limit_slop").map(|k| k.list(2, 2)).collect();
            check_knobs("physics.randomize", &slop, &serde_json::json!({ "limit_slop": range }))?;
        }
        if let Some(kick) = self.hull_kick {
            check_knobs("physics.randomize", &[HULL_KICK_KNOB], &serde_json::json!({ "hull_kick": kick }))?;
        }
        let slop = self.limit_slop.map(|r| ("limit_slop", r));
        for (name, [lo, hi]) in [
            ("friction", self.friction),
            ("torque", self.torque),
            ("density", self.density),
            ("leg_length", self.leg_length),
            ("leg_width", self.leg_width),
        ]
        .into_iter()
        .chain(slop)
        {
            if lo > hi {
                return Err(format!("physics.randomize.{name}: the range's low end {lo} is above its high end {hi}"));
            }
        }
        Ok(())
    }

    /// One episode's factors, each uniform in its range, then its solver, then the geometry,
    /// then the ground, then the limits' slop (each drawn after the ones before it existed, and
    /// the slop only when it is given, so the draws of configs written before it are unchanged).
    pub fn draw(&self, rng: &mut Rng) -> Perturbation {
        let u = |rng: &mut Rng, [lo, hi]: [f32; 2]| lo + (hi - lo) * rng.uniform01() as f32;
        let (friction, torque, density) = (u(rng, self.friction), u(rng, self.torque), u(rng, self.density));
        let solver = pick(rng, &self.solvers);
        let (leg_length, leg_width) = (u(rng, self.leg_length), u(rng, self.leg_width));
        let ground = pick(rng, &self.grounds);
        let limit_slop = self.limit_slop.map(|range| u(rng, range));
        Perturbation { friction, torque, density, solver, leg_length, leg_width, ground, limit_slop }
    }
}

/// Mixed into an episode's seed for its domain-randomisation draws, so they never share the
/// terrain's stream.
const RANDOMIZATION_STREAM: u64 = 0xd0_a1b2_4e5a_7d01;
/// Mixed into an episode's seed for its kicks to the hull ([`Randomization::hull_kick`]), a
/// stream apart from the other draws so that adding kicks changes nothing else.
const KICK_STREAM: u64 = 0x6b1c_4e7f_29d3_85a7;

impl Randomization {
    /// The episode of `seed`'s factors ([`Randomization::draw`]) and kicks, each drawn from a
    /// stream of that seed of its own, apart from the terrain's.
    pub fn for_episode(&self, seed: u64) -> (Perturbation, Option<HullKicks>) {
        let p = self.draw(&mut Rng::new(splitmix64(seed) ^ RANDOMIZATION_STREAM));
        let kicks = self.hull_kick.map(|sd| HullKicks::new(sd, Rng::new(splitmix64(seed) ^ KICK_STREAM)));
        (p, kicks)
    }
}

/// An episode's kicks to the hull ([`Randomization::hull_kick`]): their standard deviations and
/// the stream they are drawn from.
#[derive(Clone, Debug)]
pub struct HullKicks {
    sd: [f32; 2],
    rng: Rng,
}

impl HullKicks {
    pub fn new(sd: [f32; 2], rng: Rng) -> Self {
        Self { sd, rng }
    }

    /// The next step's change to the hull's [vx, vy, ω]: three normal draws, scaled.
    pub fn draw(&mut self) -> [f32; 3] {
        let [v, w] = self.sd;
        [v, v, w].map(|sd| sd * self.rng.normal() as f32)
    }
}

/// One of `list`, drawn uniformly (one draw), or none, without a draw, from an empty list.
fn pick<T: Copy>(rng: &mut Rng, list: &[T]) -> Option<T> {
    (!list.is_empty()).then(|| list[((rng.uniform01() * list.len() as f64) as usize).min(list.len() - 1)])
}

/// One episode's factors on the nominal physics ([`Perturbation::NOMINAL`]: Gymnasium's).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Perturbation {
    pub friction: f32,
    pub torque: f32,
    pub density: f32,
    /// [substeps, PGS iterations] in place of the settings' own.
    pub solver: Option<[usize; 2]>,
    /// Factors on the legs' length and width.
    pub leg_length: f32,
    pub leg_width: f32,
    /// The ground contacts' [natural frequency (Hz), damping ratio] in place of the settings' own.
    pub ground: Option<[f32; 2]>,
    /// Extra room beyond every joint limit (rad) in place of the settings' own.
    pub limit_slop: Option<f32>,
}

impl Perturbation {
    pub const NOMINAL: Self = Self {
        friction: 1.0,
        torque: 1.0,
        density: 1.0,
        solver: None,
        leg_length: 1.0,
        leg_width: 1.0,
        ground: None,
        limit_slop: None,
    };
}
