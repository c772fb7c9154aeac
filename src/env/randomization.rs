//! Domain randomisation: the ranges of factors on the nominal physics (ground friction, motor
//! torque cap, body densities) that `PhysicsSettings::randomize` gives, and one episode's draw
//! of them, which `physics.rs` applies when it builds the world.

use serde::{Deserialize, Serialize};

use crate::knobs::{check_knobs, Knob};
use crate::random::Rng;

/// Ranges of the factors [`Randomization::draw`] applies to the nominal physics, per episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Randomization {
    /// The ground's friction (the contact friction is the geometric mean with a body's).
    pub friction: [f32; 2],
    /// The motors' torque cap (`MOTORS_TORQUE`); the reward's torque cost stays nominal.
    pub torque: [f32; 2],
    /// Every body's density, so its mass and inertia.
    pub density: [f32; 2],
}

/// Each range's ends are factors within 0.5–2 (a list knob of two values, low then high).
pub const RANDOMIZATION_KNOBS: &[Knob] = &[
    Knob::real("friction", 0.5, 2.0, true, true, "factor range on the ground's friction").list(2, 2),
    Knob::real("torque", 0.5, 2.0, true, true, "factor range on the motors' torque cap").list(2, 2),
    Knob::real("density", 0.5, 2.0, true, true, "factor range on every body's density").list(2, 2),
];

impl Randomization {
    pub fn validate(&self) -> Result<(), String> {
        check_knobs("physics.randomize", RANDOMIZATION_KNOBS, self)?;
        for (name, [lo, hi]) in [("friction", self.friction), ("torque", self.torque), ("density", self.density)] {
            if lo > hi {
                return Err(format!("physics.randomize.{name}: the range's low end {lo} is above its high end {hi}"));
            }
        }
        Ok(())
    }

    /// One episode's factors, each uniform in its range.
    pub fn draw(&self, rng: &mut Rng) -> Perturbation {
        let mut u = |[lo, hi]: [f32; 2]| lo + (hi - lo) * rng.uniform01() as f32;
        Perturbation { friction: u(self.friction), torque: u(self.torque), density: u(self.density) }
    }
}

/// One episode's factors on the nominal physics ([`Perturbation::NOMINAL`]: Gymnasium's).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Perturbation {
    pub friction: f32,
    pub torque: f32,
    pub density: f32,
}

impl Perturbation {
    pub const NOMINAL: Self = Self { friction: 1.0, torque: 1.0, density: 1.0 };
}
