//! The one-step replay against Box2D: our port is put in each state Box2D's walker passed
//! through, takes the same action for one step, and where our five bodies end is compared with
//! where Box2D's did.
//!
//! The open-loop replay (`episodes::replay_fixture`) drifts from Box2D within a second, because
//! a walker amplifies any difference; after that it compares two different walks. Started again
//! from Box2D's own state at every step, the error does not accumulate: each step's difference is
//! our physics' error on that state alone, on the states a gait actually visits (its falls
//! included). `scripts/gymnasium_states.py` records them in Gymnasium's env; `wl replay --states`
//! replays them. The teleport keeps our solver's warm-start impulses from the step before, which
//! started from Box2D's previous state, as Box2D's own warm start does.

use serde::Deserialize;

use super::bipedal_walker::SPAWN;
use super::physics::{BodyState, PhysicsSettings, WalkerWorld, KNEE_LIMITS};
use super::randomization::Perturbation;
use super::terrain::Terrain;

/// The recording's `format` field and the version this reads.
pub const FORMAT: &str = "walker-lab-box2d-states";
pub const VERSION: u32 = 1;

/// Episodes recorded in Gymnasium's env by `scripts/gymnasium_states.py`.
#[derive(Clone, Debug, Deserialize)]
pub struct Recording {
    pub format: String,
    pub version: u32,
    pub hardcore: bool,
    pub episodes: Vec<RecordedEpisode>,
}

#[derive(Clone, Debug, Deserialize)]
pub struct RecordedEpisode {
    pub seed: u64,
    pub terrain: RecordedTerrain,
    pub steps: Vec<RecordedStep>,
    /// The bodies after the last step.
    #[serde(rename = "final")]
    pub last: [BodyState; 5],
    /// Whether the episode ended in a fall in Box2D.
    pub fell: bool,
}

/// The ground polyline's vertices and the obstacle quads, in metres.
#[derive(Clone, Debug, Deserialize)]
pub struct RecordedTerrain {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub obstacles: Vec<[[f64; 2]; 4]>,
}

/// Box2D's state before a step, the action taken, and Box2D's shin contact flags after it.
#[derive(Clone, Debug, Deserialize)]
pub struct RecordedStep {
    pub bodies: [BodyState; 5],
    pub action: [f32; 4],
    pub contacts: [bool; 2],
}

impl Recording {
    /// Reads a recording, refusing another format or version, an empty episode, a terrain whose
    /// x and y differ in length, and non-finite numbers, each by name.
    pub fn parse(text: &str) -> Result<Self, String> {
        let r: Recording = serde_json::from_str(text).map_err(|e| format!("not a Box2D state recording: {e}"))?;
        if r.format != FORMAT {
            return Err(format!("format {:?} is not {FORMAT:?}", r.format));
        }
        if r.version != VERSION {
            return Err(format!("version {} is not supported (this reads version {VERSION})", r.version));
        }
        if r.episodes.is_empty() {
            return Err("the recording has no episodes".into());
        }
        for (i, e) in r.episodes.iter().enumerate() {
            let at = format!("episode {i} (seed {})", e.seed);
            if e.steps.is_empty() {
                return Err(format!("{at}: no steps"));
            }
            let t = &e.terrain;
            if t.x.len() != t.y.len() || t.x.len() < 2 {
                return Err(format!("{at}: terrain x has {} vertices and y {}", t.x.len(), t.y.len()));
            }
            let finite = |v: &[f32]| v.iter().all(|x| x.is_finite());
            for (k, s) in e.steps.iter().enumerate() {
                if !s.bodies.iter().all(|b| finite(b)) || !finite(&s.action) {
                    return Err(format!("{at}, step {k}: a body state or the action is not finite"));
                }
            }
            if !e.last.iter().all(|b| finite(b)) {
                return Err(format!("{at}: the final state is not finite"));
            }
        }
        Ok(r)
    }
}

impl RecordedEpisode {
    /// Knee-steps (two per step) on which Box2D's knee stands more than `margin` past its
    /// upper limit: the sign of a foot strike Box2D resolved in a time-of-impact sub-step,
    /// which solves the contact without the joints.
    pub fn knees_past_limit(&self, margin: f32) -> usize {
        let upper = KNEE_LIMITS[1] + margin;
        self.steps
            .iter()
            .flat_map(|s| [(1, 2), (3, 4)].map(|(thigh, shin)| s.bodies[shin][2] - s.bodies[thigh][2]))
            .filter(|&a| a > upper)
            .count()
    }
}

impl RecordedTerrain {
    pub fn to_terrain(&self) -> Terrain {
        Terrain { x: self.x.clone(), y: self.y.clone(), obstacles: self.obstacles.clone(), clouds: vec![] }
    }
}

/// Our error after one step from Box2D's state, against Box2D's state after that step.
#[derive(Clone, Debug, PartialEq)]
pub struct StepError {
    pub t: usize,
    /// |Δ| of the hull's centre-of-mass velocity x, y (m/s) and angular velocity (rad/s).
    pub hull_velocity: [f32; 3],
    /// |Δ| of the joints' speeds (rad/s): hip −1, knee −1, hip +1, knee +1.
    pub joint_speed: [f32; 4],
    /// |Δ| of the joints' angles (rad), same order.
    pub joint_angle: [f32; 4],
    /// Box2D's shin contact flags after the step, and whether ours touch the ground.
    pub box2d_contacts: [bool; 2],
    pub our_contacts: [bool; 2],
}

impl StepError {
    fn between(t: usize, ours: &[BodyState; 5], box2d: &[BodyState; 5], contacts: [[bool; 2]; 2]) -> Self {
        let d = |a: f32, b: f32| (a - b).abs();
        // Joint j: parent body, child body (hips hang from the hull, knees from the thighs).
        let pair = |j: usize| if j % 2 == 0 { (0, j + 1) } else { (j, j + 1) };
        let rel = |s: &[BodyState; 5], j: usize, k: usize| {
            let (p, c) = pair(j);
            s[c][k] - s[p][k]
        };
        let wrap = |a: f32| {
            let tau = std::f32::consts::TAU;
            a - tau * (a / tau).round()
        };
        StepError {
            t,
            hull_velocity: [d(ours[0][3], box2d[0][3]), d(ours[0][4], box2d[0][4]), d(ours[0][5], box2d[0][5])],
            joint_speed: std::array::from_fn(|j| d(rel(ours, j, 5), rel(box2d, j, 5))),
            joint_angle: std::array::from_fn(|j| wrap(rel(ours, j, 2) - rel(box2d, j, 2)).abs()),
            box2d_contacts: contacts[0],
            our_contacts: contacts[1],
        }
    }

    /// The largest joint-speed error.
    pub fn max_joint_speed(&self) -> f32 {
        self.joint_speed.iter().fold(0.0, |m, &x| m.max(x))
    }
}

/// Replays one recorded episode step by step from Box2D's states (see the module docs).
pub fn replay_episode(settings: &PhysicsSettings, ep: &RecordedEpisode) -> Vec<StepError> {
    let mut world = WalkerWorld::new(settings, &ep.terrain.to_terrain(), &SPAWN, Perturbation::NOMINAL);
    let shins = world.robot.shins();
    (0..ep.steps.len())
        .map(|t| {
            let step = &ep.steps[t];
            let next = ep.steps.get(t + 1).map_or(&ep.last, |s| &s.bodies);
            world.set_body_states(&step.bodies);
            world.set_motors(&step.action);
            world.step();
            StepError::between(t, &world.body_states(), next, [step.contacts, shins.map(|c| world.touching(c))])
        })
        .collect()
}

/// Our port's own episode under the recorded actions, open-loop from Box2D's first state,
/// recorded as `scripts/gymnasium_states.py` records Box2D's (our shin contacts as the flags).
/// Replaying it with [`replay_episode`] measures what the teleport itself costs: the error a
/// perfect copy of our own physics would show (`wl replay --states FILE --floor`).
pub fn own_episode(settings: &PhysicsSettings, ep: &RecordedEpisode) -> RecordedEpisode {
    let mut world = WalkerWorld::new(settings, &ep.terrain.to_terrain(), &SPAWN, Perturbation::NOMINAL);
    let shins = world.robot.shins();
    world.set_body_states(&ep.steps[0].bodies);
    let steps = ep
        .steps
        .iter()
        .map(|s| {
            let bodies = world.body_states();
            world.set_motors(&s.action);
            world.step();
            RecordedStep { bodies, action: s.action, contacts: shins.map(|c| world.touching(c)) }
        })
        .collect();
    RecordedEpisode { seed: ep.seed, terrain: ep.terrain.clone(), steps, last: world.body_states(), fell: false }
}

/// Means and 95th percentiles of a set of steps' errors.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ErrorSummary {
    pub steps: usize,
    /// Hull vx, vy, ω: mean |Δ|, then the 95th percentile.
    pub hull_velocity_mean: [f32; 3],
    pub hull_velocity_p95: [f32; 3],
    /// Over all four joints.
    pub joint_speed_mean: f32,
    pub joint_speed_p95: f32,
    pub joint_angle_mean: f32,
    /// Share of the shin flags (two per step) on which our contact and Box2D's differ.
    pub contacts_disagree: f32,
}

impl ErrorSummary {
    pub fn of<'a>(errors: impl IntoIterator<Item = &'a StepError>) -> Option<Self> {
        let errors: Vec<&StepError> = errors.into_iter().collect();
        if errors.is_empty() {
            return None;
        }
        let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
        let p95 = |v: &mut Vec<f32>| {
            v.sort_by(f32::total_cmp);
            v[((v.len() - 1) as f32 * 0.95).round() as usize]
        };
        let hull: [Vec<f32>; 3] = std::array::from_fn(|k| errors.iter().map(|e| e.hull_velocity[k]).collect());
        let mut speeds: Vec<f32> = errors.iter().flat_map(|e| e.joint_speed).collect();
        let angles: Vec<f32> = errors.iter().flat_map(|e| e.joint_angle).collect();
        let disagree =
            errors.iter().flat_map(|e| (0..2).map(|i| e.box2d_contacts[i] != e.our_contacts[i])).filter(|&d| d).count();
        Some(ErrorSummary {
            steps: errors.len(),
            hull_velocity_mean: std::array::from_fn(|k| mean(&hull[k])),
            hull_velocity_p95: std::array::from_fn(|k| p95(&mut hull[k].clone())),
            joint_speed_mean: mean(&speeds),
            joint_speed_p95: p95(&mut speeds),
            joint_angle_mean: mean(&angles),
            contacts_disagree: disagree as f32 / (2 * errors.len()) as f32,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::physics::PhysicsSettings;
    use crate::env::rng::Draws;
    use crate::random::Rng;

    /// An episode of our own port under random actions from the spawn, recorded as the Python
    /// script records Box2D's.
    fn own_recording(settings: &PhysicsSettings, steps: usize) -> RecordedEpisode {
        let mut rng = Rng::new(7);
        let terrain = Terrain::generate(false, &mut rng);
        let spawn = WalkerWorld::new(settings, &terrain, &SPAWN, Perturbation::NOMINAL).body_states();
        let actions = (0..steps)
            .map(|_| RecordedStep {
                bodies: spawn,
                action: std::array::from_fn(|_| rng.uniform(-1.0, 1.0) as f32),
                contacts: [false; 2],
            })
            .collect();
        let t = RecordedTerrain { x: terrain.x.clone(), y: terrain.y.clone(), obstacles: terrain.obstacles.clone() };
        own_episode(settings, &RecordedEpisode { seed: 7, terrain: t, steps: actions, last: spawn, fell: false })
    }

    #[test]
    fn our_own_states_replay_to_the_teleport_floor() {
        // The oracle is the port itself: teleported to the state it recorded, each step must
        // reproduce the recorded next state. Over the first steps (standing, then the first
        // swings) it does, to rounding (within 0.01; a rotation stored as (cos, sin) goes through its
        // angle): this pins the body order, the velocity convention and the joint pairs. Later,
        // a teleport (which marks the bodies as moved) can send a contact or joint-limit event
        // on a state that sits on its threshold the other way: that is the floor, small against
        // Box2D's errors (docs/PHYSICS.md, *The one-step replay*).
        let settings = PhysicsSettings::default();
        let ep = own_recording(&settings, 300);
        let errors = replay_episode(&settings, &ep);
        assert_eq!(errors.len(), 300);
        assert!(errors[..30].iter().any(|e| e.our_contacts.contains(&true)), "no contact: a weak test");
        for e in &errors[..30] {
            let worst =
                e.hull_velocity.iter().chain(&e.joint_speed).chain(&e.joint_angle).fold(0.0f32, |m, &x| m.max(x));
            assert!(worst < 1e-2, "step {}: {e:?}", e.t);
        }
        let s = ErrorSummary::of(&errors).unwrap();
        assert!(s.hull_velocity_mean.iter().all(|&v| v < 0.05) && s.joint_speed_mean < 0.5, "{s:?}");
        assert!(s.contacts_disagree < 0.02, "{s:?}");
    }

    #[test]
    fn another_physics_shows_in_the_errors() {
        // Recorded with one coarse solver step, replayed with the default: the errors are not
        // zero, and they are measured from each recorded state (they do not grow along the
        // episode as an open-loop replay's do).
        let coarse = PhysicsSettings { substeps: 1, pgs_iterations: 4, ..PhysicsSettings::default() };
        let ep = own_recording(&coarse, 200);
        let errors = replay_episode(&PhysicsSettings::default(), &ep);
        let s = ErrorSummary::of(&errors).expect("steps");
        assert!(s.joint_speed_mean > 1e-3, "{s:?}");
        let early = ErrorSummary::of(&errors[..100]).unwrap().joint_speed_mean;
        let late = ErrorSummary::of(&errors[100..]).unwrap().joint_speed_mean;
        assert!(late < 10.0 * early, "errors accumulate: {early} then {late}");
    }

    #[test]
    fn bad_recordings_are_refused_by_name() {
        let ok = |eps: &str| format!(r#"{{"format":"{FORMAT}","version":1,"hardcore":false,"episodes":{eps}}}"#);
        let step = r#"{"bodies":[[0,0,0,0,0,0],[0,0,0,0,0,0],[0,0,0,0,0,0],[0,0,0,0,0,0],[0,0,0,0,0,0]],"action":[0,0,0,0],"contacts":[false,false]}"#;
        let last = r#"[[0,0,0,0,0,0],[0,0,0,0,0,0],[0,0,0,0,0,0],[0,0,0,0,0,0],[0,0,0,0,0,0]]"#;
        let ep = |x: &str, steps: &str| {
            format!(
                r#"[{{"seed":3,"terrain":{{"x":{x},"y":[1,1],"obstacles":[]}},"steps":{steps},"final":{last},"fell":false}}]"#
            )
        };
        assert!(Recording::parse(&ok(&ep("[0,1]", &format!("[{step}]")))).is_ok());
        let err = |text: String| Recording::parse(&text).unwrap_err();
        assert!(err(ok("[]")).contains("no episodes"));
        assert!(err(ok(&ep("[0,1]", "[]"))).contains("seed 3): no steps"));
        assert!(err(ok(&ep("[0,1,2]", &format!("[{step}]")))).contains("terrain x has 3 vertices and y 2"));
        assert!(
            err(ok(&ep("[0,1]", &format!("[{step}]"))).replace("\"version\":1", "\"version\":2")).contains("version 2")
        );
        assert!(err("{}".into()).contains("not a Box2D state recording"));
        assert!(err(ok("[]").replace(FORMAT, "walker-lab-policy")).contains("\"walker-lab-policy\""));
    }

    #[test]
    fn knees_past_their_limit_are_counted() {
        let mut ep = own_recording(&PhysicsSettings::default(), 3);
        assert_eq!(ep.knees_past_limit(0.0), 0, "the spawn's knees are bent");
        // Shin +1 turned 0.2 rad past the thigh's angle beyond the knee's upper limit (−0.1).
        ep.steps[1].bodies[4][2] = ep.steps[1].bodies[3][2] - 0.1 + 0.2;
        assert_eq!(ep.knees_past_limit(0.0698), 1);
        assert_eq!(ep.knees_past_limit(0.25), 0);
    }

    #[test]
    fn summary_percentile_and_disagreement() {
        let e = |t: usize, v: f32, ours: bool| StepError {
            t,
            hull_velocity: [v; 3],
            joint_speed: [v; 4],
            joint_angle: [0.0; 4],
            box2d_contacts: [true, false],
            our_contacts: [ours, false],
        };
        let errors: Vec<StepError> = (0..20).map(|t| e(t, t as f32, t < 10)).collect();
        let s = ErrorSummary::of(&errors).unwrap();
        assert_eq!(s.steps, 20);
        assert_eq!(s.joint_speed_mean, 9.5);
        assert_eq!(s.hull_velocity_p95, [18.0; 3]);
        assert_eq!(s.contacts_disagree, 10.0 / 40.0);
        assert!(ErrorSummary::of(&[]).is_none());
    }
}
