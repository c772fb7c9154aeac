//! The environment: BipedalWalker-v3 on rapier2d (see [`bipedal_walker`] for its spaces,
//! rewards and termination), its terrain generator, lidar, the scripted heuristic controller.

pub mod bipedal_walker;
pub mod contact_flags;
pub mod episodes;
pub mod heuristic;
pub mod lidar;
pub mod physics;
mod physics_settings;
pub mod randomization;
pub mod rng;
pub mod state_replay;
pub mod terrain;

pub use bipedal_walker::{check_action, Action, BipedalWalker, EnvConfig, EnvError, Observation, Step};
pub use heuristic::{Heuristic, HeuristicParams};
pub use physics::PhysicsSettings;
pub use randomization::{HullKicks, Perturbation, Randomization};
pub use rng::{Draws, RecordedDraws};
pub use terrain::Terrain;
