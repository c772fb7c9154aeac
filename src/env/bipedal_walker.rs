//! BipedalWalker-v3, faithful to Gymnasium, on rapier2d.
//!
//! # Action space
//! `[f32; 4]`: hip −1, knee −1, hip +1, knee +1, nominally in [−1, 1]. Each is a torque command
//! with a speed cap: the sign picks the motor's target speed (±4 rad/s hips, ±6 rad/s knees)
//! and `min(|a|, 1)` scales the torque cap of 80 N·m. As in Gymnasium, finite out-of-range
//! values are not rejected: their torque saturates at 80 N·m and their sign still applies (the
//! torque cost uses the clipped magnitude too). A NaN or ±inf component is refused with
//! [`EnvError::NonFiniteAction`] before anything changes, so the episode can go on.
//!
//! # Observation space
//! `[f32; 24]`: hull angle (accumulated, never wrapped), 0.04·hull angular velocity,
//! 0.12·vx and 0.08·vy of the hull's centre of mass; per leg: hip angle (relative to the ±0.05
//! reference angle), hip speed/4, knee angle + 1, knee speed/6, shin ground contact (0 or 1);
//! then 10 lidar fractions in [0, 1] (1 = no hit within 5.33 m).
//!
//! # Rewards
//! `130/30 · Δx` of the hull origin minus `5 · Δ|hull angle|` (the shaping difference), minus
//! `0.028 · Σ min(|a_j|, 1)` for torque. A fall gives exactly −100, *replacing* that step's
//! reward. Reaching the finish (x > 88.67 m) is worth about 364 points of shaping in all.
//!
//! # Episode end
//! `terminated` when the hull touches the ground (latched until reset), the hull origin goes
//! behind x = 0, or it passes the finish line. `truncated` when the time limit is reached
//! (1600 steps normal, 2000 hardcore), which is not a failure: value bootstraps should use it.
//!
//! # Start of an episode
//! Gymnasium builds an inconsistent pose and lets Box2D resolve it in a hidden step inside
//! `reset` and the agent's first step. We start the robot directly in the state Box2D reaches
//! after that first step (spec §5.2; the fixtures' trace at t = 1), consistent with the joints,
//! plus the hull's random push. So our step k corresponds to Gymnasium's step k + 1; the time
//! limit still counts agent steps.

use std::fmt;

use super::contact_flags::ContactFlag;
use super::lidar::{LidarScene, LIDAR_RAYS};
use super::physics::{BodyPose, PhysicsSettings, RobotState, WalkerWorld, FPS, MOTORS_TORQUE, SPEED_HIP, SPEED_KNEE};
use super::randomization::{HullKicks, Perturbation};
use super::rng::Draws;
use super::terrain::{Terrain, SCALE, TERRAIN_GRASS, TERRAIN_LENGTH, TERRAIN_STARTPAD, TERRAIN_STEP};
use crate::random::Rng;
use serde::{Deserialize, Serialize};

/// Observation values: hull angle and velocities, per-leg joints and contact, 10 lidar rays.
pub const OBS_DIM: usize = 24;
pub type Observation = [f32; OBS_DIM];
/// Action values: hip and knee torque of each leg.
pub const ACT_DIM: usize = 4;
pub type Action = [f32; ACT_DIM];
/// The return at which BipedalWalker-v3 counts as solved (Gymnasium registers the env with
/// `reward_threshold=300`); the rule built on it is `algo::solved`.
pub const REWARD_THRESHOLD: f64 = 300.0;
/// Reward lost per N·m of motor torque used, per step (Gymnasium's `0.00035 * MOTORS_TORQUE`).
pub const TORQUE_COST: f64 = 0.00035;
/// The hull's initial x-force is drawn from U(−INITIAL_RANDOM, INITIAL_RANDOM) newtons.
pub const INITIAL_RANDOM: f64 = 5.0;
pub const VIEWPORT_W: f64 = 600.0;
pub const VIEWPORT_H: f64 = 400.0;
pub const INIT_X: f64 = TERRAIN_STEP * TERRAIN_STARTPAD as f64 / 2.0;
/// Hull x beyond which the episode ends in success.
pub const FINISH_X: f64 = (TERRAIN_LENGTH as f64 - TERRAIN_GRASS as f64) * TERRAIN_STEP;
/// Farther than any part of the walker moves in one 20 ms step (1 m is 50 m/s; it walks at
/// about 1–2 m/s and falls at a few).
const MAX_STEP_ADVANCE: f64 = 1.0;
/// Slack on the hull's x at the start (`INIT_X`; its push moves it by millimetres before the
/// first step).
const START_SLACK: f64 = 0.5;
/// More than any episode can return. The return is the shaping's gain (`130/30 · x − 5 · |hull
/// angle|`, the angle term never above 0) less the torque costs (never below 0), a fall's −100
/// replacing a step's reward only after the hull stood before the finish. So it is at most
/// `130/30 ·` (the finish, plus one step past it, less the start) plus `5 ·` the start's
/// |angle| (upright: below π/2). About 378: walking gaits score 300–330. Evaluations stop once
/// even this on every episode left could not reach a solving mean (`algo::solved`).
pub const MAX_RETURN: f64 =
    progress_shaping(FINISH_X + MAX_STEP_ADVANCE - (INIT_X - START_SLACK)) + 5.0 * std::f64::consts::FRAC_PI_2;
pub const TIME_LIMIT_NORMAL: u32 = 1600;
pub const TIME_LIMIT_HARDCORE: u32 = 2000;
pub const FALL_REWARD: f64 = -100.0;

/// Box2D's state after Gymnasium's reset step and first zero-action step, before the push:
/// the mean of the two fixtures' traces at t = 1 (spec §5.2). Hull origin height from ray 0.
pub const SPAWN: RobotState = RobotState {
    hull: BodyPose { x: 4.6481, y: 5.7325, angle: -0.00523 },
    hull_linvel: [-0.0305, -0.0154],
    hull_angvel: 0.0,
    joint_angles: [0.4355, -0.88509, 0.33826, -0.88354],
    joint_speeds: [0.2579, -0.4928, 0.2775, -0.5324],
};

/// Environment configuration.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EnvConfig {
    /// Hardcore terrain: stumps, stairs and pits.
    pub hardcore: bool,
    /// Time limit in agent steps; `None` means Gymnasium's: 1600 normal, 2000 hardcore.
    pub max_episode_steps: Option<u32>,
    /// How the physics is stepped (see `docs/PHYSICS.md`).
    pub physics: PhysicsSettings,
}

impl EnvConfig {
    pub fn hardcore() -> Self {
        Self { hardcore: true, ..Self::default() }
    }

    /// The env a policy trained here is evaluated on: this one without domain randomisation,
    /// which is a training device, not the env a score is claimed for.
    pub fn nominal(&self) -> Self {
        let mut c = self.clone();
        c.physics.randomize = None;
        c
    }

    pub fn time_limit(&self) -> u32 {
        self.max_episode_steps.unwrap_or(if self.hardcore { TIME_LIMIT_HARDCORE } else { TIME_LIMIT_NORMAL })
    }

    pub fn validate(&self) -> Result<(), String> {
        if self.max_episode_steps == Some(0) {
            return Err("max_episode_steps must be at least 1".into());
        }
        self.physics.validate()
    }
}

/// The result of one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    pub obs: Observation,
    pub reward: f64,
    pub terminated: bool,
    pub truncated: bool,
}

/// Why a step was refused.
#[derive(Clone, Debug, PartialEq)]
pub enum EnvError {
    /// An action component was NaN or infinite; nothing was changed.
    NonFiniteAction { index: usize, value: f32 },
}

/// What the observation's entry 2 is per m/s of the hull's forward speed (Gymnasium's scaling).
pub const OBS_SPEED_X: f32 = 0.3 * (VIEWPORT_W / SCALE) as f32 / FPS;

/// The hull's forward speed (m/s) an observation shows: its entry 2 read back (to within an
/// f32 rounding or two: the entry is computed left to right, `0.3 · v · 20 / 50`).
pub fn hull_speed(obs: &Observation) -> f32 {
    obs[2] / OBS_SPEED_X
}

/// The shaping's forward term for `x` metres: Gymnasium's `130 · x / SCALE`, in that order.
pub const fn progress_shaping(x: f64) -> f64 {
    130.0 * x / SCALE
}

/// The shaping reward one step earns for moving forward at `speed` m/s for its 1/FPS s: the
/// `130/30 · Δx` of the shaping.
pub fn progress_reward(speed: f32) -> f64 {
    progress_shaping(speed as f64) / FPS as f64
}

/// The error [`BipedalWalker::step`] refuses `action` with, if any: its first non-finite component.
pub fn check_action(action: &Action) -> Result<(), EnvError> {
    match action.iter().enumerate().find(|(_, a)| !a.is_finite()) {
        Some((index, &value)) => Err(EnvError::NonFiniteAction { index, value }),
        None => Ok(()),
    }
}

impl fmt::Display for EnvError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EnvError::NonFiniteAction { index, value } => {
                write!(f, "action[{index}] is {value}: every action component must be a finite number")
            }
        }
    }
}

impl std::error::Error for EnvError {}

/// BipedalWalker-v3 (or its hardcore variant).
pub struct BipedalWalker {
    config: EnvConfig,
    terrain: Terrain,
    lidar_scene: LidarScene,
    world: WalkerWorld,
    lidar: [f32; LIDAR_RAYS],
    /// Accumulated hull angle (Box2D never wraps it) and the last wrapped reading.
    hull_angle: f32,
    last_wrapped_angle: f32,
    prev_shaping: f64,
    game_over: bool,
    leg_contact: [bool; 2],
    /// Gymnasium's contact flags, replayed (with `PhysicsSettings::box2d_contact_flags`).
    contact_flags: [ContactFlag; 2],
    steps: u32,
    /// This episode's kicks to the hull, if the physics randomises them.
    kicks: Option<HullKicks>,
}

impl BipedalWalker {
    /// Creates the environment, reset with seed 0. Panics on an invalid config; use
    /// [`BipedalWalker::try_new`] for input from users.
    pub fn new(config: EnvConfig) -> Self {
        Self::try_new(config).expect("valid env config")
    }

    pub fn try_new(config: EnvConfig) -> Result<Self, String> {
        config.validate()?;
        let mut rng = Rng::new(0);
        let terrain = Terrain::generate(config.hardcore, &mut rng);
        let push = rng.uniform(-INITIAL_RANDOM, INITIAL_RANDOM);
        let world = WalkerWorld::new(&config.physics, &terrain, &SPAWN, Perturbation::NOMINAL);
        let lidar_scene = LidarScene::new(&terrain);
        let mut env = Self {
            config,
            terrain,
            lidar_scene,
            world,
            lidar: [1.0; LIDAR_RAYS],
            hull_angle: 0.0,
            last_wrapped_angle: 0.0,
            prev_shaping: 0.0,
            game_over: false,
            leg_contact: [false; 2],
            contact_flags: Default::default(),
            steps: 0,
            kicks: None,
        };
        env.start(push);
        Ok(env)
    }

    pub fn config(&self) -> &EnvConfig {
        &self.config
    }

    /// This episode's factors on the nominal physics (all 1 without domain randomisation).
    pub fn perturbation(&self) -> Perturbation {
        self.world.perturbation()
    }

    /// Starts a new episode; the same seed gives the same terrain, push, physics (with
    /// `PhysicsSettings::randomize`, drawn from a stream of its own), kicks (another stream) and
    /// trajectory.
    pub fn reset(&mut self, seed: u64) -> Observation {
        let (p, kicks) = match &self.config.physics.randomize {
            Some(r) => r.for_episode(seed),
            None => (Perturbation::NOMINAL, None),
        };
        let obs = self.reset_perturbed(&mut Rng::new(seed), p);
        self.kicks = kicks;
        obs
    }

    /// Starts a new episode from any source of draws (e.g. Gymnasium's recorded ones), with
    /// the nominal physics and no kicks.
    pub fn reset_with(&mut self, draws: &mut impl Draws) -> Observation {
        let obs = self.reset_perturbed(draws, Perturbation::NOMINAL);
        self.kicks = None;
        obs
    }

    fn reset_perturbed(&mut self, draws: &mut impl Draws, p: Perturbation) -> Observation {
        self.terrain = Terrain::generate(self.config.hardcore, draws);
        let push = draws.uniform(-INITIAL_RANDOM, INITIAL_RANDOM);
        self.lidar_scene = LidarScene::new(&self.terrain);
        self.world = WalkerWorld::new(&self.config.physics, &self.terrain, &SPAWN, p);
        self.start(push)
    }

    fn start(&mut self, push: f64) -> Observation {
        // Box2D's force acts for one 20 ms step; the same momentum as an impulse.
        let hull = self.world.robot.hull;
        let impulse = (push / FPS as f64) as f32;
        self.world.world.bodies[hull].apply_impulse(rapier2d::math::Vector::new(impulse, 0.0), true);
        let pose = self.world.body_pose(hull);
        self.hull_angle = pose.angle;
        self.last_wrapped_angle = pose.angle;
        self.game_over = false;
        self.leg_contact = [false; 2];
        self.contact_flags = Default::default();
        self.steps = 0;
        self.lidar = self.lidar_scene.scan([pose.x, pose.y]);
        self.prev_shaping = self.shaping(pose.x);
        self.observation()
    }

    /// Advances one 20 ms step. Refuses a non-finite action without changing anything.
    pub fn step(&mut self, action: &Action) -> Result<Step, EnvError> {
        check_action(action)?;
        self.world.set_motors(action);
        if let Some(kicks) = &mut self.kicks {
            self.world.kick_hull(kicks.draw());
        }
        self.world.step();
        self.steps += 1;

        let robot = &self.world.robot;
        if self.world.touching(robot.hull_collider) {
            self.game_over = true;
        }
        let shins = robot.shins();
        self.leg_contact = if self.config.physics.box2d_contact_flags {
            let (world, flags, step) = (&self.world, &mut self.contact_flags, self.steps);
            std::array::from_fn(|i| flags[i].update(&world.terrain_contacts(shins[i]), step))
        } else {
            shins.map(|c| self.world.touching(c))
        };
        let pose = self.world.body_pose(robot.hull);
        let mut delta = pose.angle - self.last_wrapped_angle;
        if delta > std::f32::consts::PI {
            delta -= 2.0 * std::f32::consts::PI;
        } else if delta < -std::f32::consts::PI {
            delta += 2.0 * std::f32::consts::PI;
        }
        self.hull_angle += delta;
        self.last_wrapped_angle = pose.angle;
        self.lidar = self.lidar_scene.scan([pose.x, pose.y]);
        let obs = self.observation();

        let shaping = self.shaping(pose.x);
        let mut reward = shaping - self.prev_shaping;
        self.prev_shaping = shaping;
        reward -= action.iter().map(|a| TORQUE_COST * MOTORS_TORQUE as f64 * a.abs().min(1.0) as f64).sum::<f64>();

        let x = pose.x as f64;
        let mut terminated = false;
        if self.game_over || x < 0.0 {
            reward = FALL_REWARD;
            terminated = true;
        }
        if x > FINISH_X {
            terminated = true;
        }
        let truncated = !terminated && self.steps >= self.config.time_limit();
        Ok(Step { obs, reward, terminated, truncated })
    }

    fn shaping(&self, x: f32) -> f64 {
        progress_shaping(x as f64) - 5.0 * (self.hull_angle as f64).abs()
    }

    fn observation(&self) -> Observation {
        let hull = &self.world.world.bodies[self.world.robot.hull];
        let v = hull.linvel();
        let mut obs = [0.0f32; 24];
        obs[0] = self.hull_angle;
        obs[1] = 2.0 * hull.angvel() / FPS;
        obs[2] = 0.3 * v.x * (VIEWPORT_W / SCALE) as f32 / FPS;
        obs[3] = 0.3 * v.y * (VIEWPORT_H / SCALE) as f32 / FPS;
        for side in 0..2 {
            let base = 4 + 5 * side;
            let (hip, hip_speed) = self.world.joint(2 * side);
            let (knee, knee_speed) = self.world.joint(2 * side + 1);
            obs[base] = hip;
            obs[base + 1] = hip_speed / SPEED_HIP;
            obs[base + 2] = knee + 1.0;
            obs[base + 3] = knee_speed / SPEED_KNEE;
            obs[base + 4] = if self.leg_contact[side] { 1.0 } else { 0.0 };
        }
        obs[14..].copy_from_slice(&self.lidar);
        obs
    }

    pub fn terrain(&self) -> &Terrain {
        &self.terrain
    }

    pub fn world(&self) -> &WalkerWorld {
        &self.world
    }

    /// Hull origin (what shaping, lidar and the finish line use).
    pub fn hull_position(&self) -> [f32; 2] {
        let p = self.world.body_pose(self.world.robot.hull);
        [p.x, p.y]
    }

    pub fn lidar(&self) -> &[f32; LIDAR_RAYS] {
        &self.lidar
    }

    pub fn leg_contact(&self) -> [bool; 2] {
        self.leg_contact
    }

    pub fn steps(&self) -> u32 {
        self.steps
    }

    pub fn game_over(&self) -> bool {
        self.game_over
    }
}
