//! The physics settings: how rapier is stepped and how Box2D's contact rules are imitated, as
//! one serialisable struct with its knob table. The world that uses them is `physics.rs`.

use rapier2d::prelude::{CoefficientCombineRule, IntegrationParameters, SpringCoefficients};
use serde::{Deserialize, Serialize};

use super::physics::FPS;
use super::randomization::Randomization;
use crate::knobs::{check_knobs, Knob};

/// The numeric physics settings and their ranges (checked by `validate`).
pub const PHYSICS_KNOBS: &[Knob] = &[
    Knob::int("substeps", 1.0, 64.0, "rapier substeps per env step"),
    Knob::int("pgs_iterations", 1.0, 256.0, "PGS iterations per substep (Box2D: 180 in one step)"),
    Knob::real("motor_factor", 0.0, f64::MAX, false, true, "velocity motor damping factor"),
    Knob::real("contact_skin", 0.0, 0.05, true, true, "contact skin on every collider (m)"),
    Knob::real("touch_distance", 0.0, 0.1, true, true, "distance that counts as touching (m)"),
    Knob::real("limit_slop", 0.0, 0.1, true, true, "extra room beyond each joint limit (rad)"),
    Knob::real("contact_hz", 0.0, 10_000.0, false, true, "ground contact stiffness: natural frequency (Hz)").optional(),
    Knob::real("contact_damping", 0.0, 1_000.0, false, true, "ground contact stiffness: damping ratio").optional(),
    Knob::int("stabilization_iterations", 0.0, 64.0, "rapier's unbiased (relax) iterations per substep").optional(),
];

/// How the physics is stepped and how Box2D's contact rules are imitated.
///
/// Defaults are the settings chosen in `docs/PHYSICS.md`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PhysicsSettings {
    /// rapier substeps per 20 ms env step (`num_solver_iterations`).
    pub substeps: usize,
    /// PGS iterations per substep (`num_internal_pgs_iterations`).
    pub pgs_iterations: usize,
    /// Warm-start joint impulses across steps (Box2D does; rapier's default is off).
    pub warmstart_joints: bool,
    /// Damping factor of the velocity motor; large makes it a rigid speed servo like Box2D's.
    pub motor_factor: f32,
    /// Contact skin on every collider, metres (Box2D's polygon radius is 0.01).
    pub contact_skin: f32,
    /// A manifold point closer than this (geometric distance, metres) counts as touching.
    pub touch_distance: f32,
    /// Extra room beyond each joint limit, radians (Box2D's angular slop is
    /// `physics::BOX2D_ANGULAR_SLOP`, 0.0349).
    pub limit_slop: f32,
    /// Ground as one polyline (true) or 199 separate segments (false; ghost collisions).
    pub terrain_polyline: bool,
    /// Mix friction as Box2D does, sqrt(f1·f2) (true), or with rapier's default average (false).
    pub geometric_mean_friction: bool,
    /// The shins' contact flags as Gymnasium's Box2D callbacks leave them (per terrain segment,
    /// the last Begin/End event wins: `contact_flags.rs`) instead of whether the shin touches the
    /// ground. Left out of the JSON while off, so files written before it read the same.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub box2d_contact_flags: bool,
    /// Domain randomisation: every `reset(seed)` draws the episode's friction, motor strength
    /// and body densities from these ranges (`None`: Gymnasium's values). Left out of the JSON
    /// while off.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub randomize: Option<Randomization>,
    /// Softness of the contacts with the ground (a fixed body): the natural frequency (Hz) of
    /// rapier's spring-like position correction. `None`: rapier's 60 Hz. Box2D corrects
    /// penetration by position projection, which is stiffer. Left out of the JSON while `None`,
    /// as are the two below.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contact_hz: Option<f32>,
    /// The damping ratio of that correction. `None`: rapier's 10.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contact_damping: Option<f32>,
    /// rapier's unbiased (relax) iterations after each substep's biased solve. `None`: rapier's 1.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stabilization_iterations: Option<usize>,
    /// Keep a contact pair's points while it moves less than 5 cm (rapier's contact recycling,
    /// the default, `None`) or compute them afresh every step (`Some(false)`), as Box2D does.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contact_recycling: Option<bool>,
}

impl Default for PhysicsSettings {
    fn default() -> Self {
        Self {
            substeps: 4,
            pgs_iterations: 12,
            warmstart_joints: true,
            motor_factor: 1.0e5,
            contact_skin: 0.01,
            touch_distance: 0.021,
            limit_slop: 0.0,
            terrain_polyline: true,
            geometric_mean_friction: true,
            box2d_contact_flags: false,
            randomize: None,
            contact_hz: None,
            contact_damping: None,
            stabilization_iterations: None,
            contact_recycling: None,
        }
    }
}

impl PhysicsSettings {
    /// Checks every field against [`PHYSICS_KNOBS`].
    pub fn validate(&self) -> Result<(), String> {
        check_knobs("physics", PHYSICS_KNOBS, self)?;
        // A NaN serialises as `null`, which the table reads as absent for optional knobs.
        for (name, v) in [("contact_hz", self.contact_hz), ("contact_damping", self.contact_damping)] {
            if let Some(v) = v.filter(|v| !v.is_finite()) {
                return Err(format!("physics.{name} must be a finite number, got {v}"));
            }
        }
        self.randomize.as_ref().map_or(Ok(()), Randomization::validate)
    }

    pub(super) fn integration_parameters(&self) -> IntegrationParameters {
        let defaults = IntegrationParameters::default();
        let ground = defaults.static_contact_softness;
        IntegrationParameters {
            dt: 1.0 / FPS,
            num_solver_iterations: self.substeps,
            num_internal_pgs_iterations: self.pgs_iterations,
            warmstart_joints: self.warmstart_joints,
            static_contact_softness: SpringCoefficients {
                natural_frequency: self.contact_hz.unwrap_or(ground.natural_frequency),
                damping_ratio: self.contact_damping.unwrap_or(ground.damping_ratio),
            },
            num_internal_stabilization_iterations: self
                .stabilization_iterations
                .unwrap_or(defaults.num_internal_stabilization_iterations),
            contact_recycling: self.contact_recycling.unwrap_or(defaults.contact_recycling),
            ..defaults
        }
    }

    pub(super) fn friction_rule(&self) -> CoefficientCombineRule {
        if self.geometric_mean_friction {
            CoefficientCombineRule::GeometricMean
        } else {
            CoefficientCombineRule::Average
        }
    }
}
