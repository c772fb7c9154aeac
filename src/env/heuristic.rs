//! Gymnasium's scripted walking controller (`BipedalWalkerHeuristics`, spec §14), with its
//! constants as parameters so that they can be re-tuned for this physics.
//!
//! A three-phase state machine per leg pair: lift the moving leg and stand on the other
//! (STAY_ON_ONE_LEG), put the moving leg down (PUT_OTHER_DOWN), push off with the supporting leg
//! (PUSH_OFF), then swap legs. PD terms drive hips and knees to the phase's targets; the hips also
//! level the hull and the knees damp vertical motion. Gymnasium's heuristic works in Box2D because
//! of Box2D's coarse single 20 ms step (see `docs/PHYSICS.md`); [`HeuristicParams::tuned`] is the
//! same controller with constants found by a documented search for this physics.

use std::sync::OnceLock;

use serde::{Deserialize, Serialize};

use super::bipedal_walker::{Action, Observation};

/// The heuristic's constants, named after their role in Gymnasium's source.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeuristicParams {
    /// Target forward speed in observation units (0.12·vx).
    pub speed: f64,
    /// Upper bound of the supporting knee target.
    pub support_knee_angle: f64,
    /// Increment of the supporting knee target per step while standing on one leg.
    pub knee_increment: f64,
    /// Phase 1: moving leg hip and knee targets.
    pub lift_hip: f64,
    pub lift_knee: f64,
    /// Phase 1 → 2 when the supporting hip angle drops below this.
    pub lift_until_hip: f64,
    /// Phase 2: moving leg hip and knee targets.
    pub down_hip: f64,
    pub down_knee: f64,
    /// Phase 3: supporting knee target (push off).
    pub push_knee: f64,
    /// Phase 3 → 1 when the supporting knee exceeds this, or speed exceeds `push_speed_ratio·speed`.
    pub push_until_knee: f64,
    pub push_speed_ratio: f64,
    pub hip_kp: f64,
    pub hip_kd: f64,
    pub knee_kp: f64,
    pub knee_kd: f64,
    /// Hull levelling on the hips: angle and angular-velocity gains.
    pub level_kp: f64,
    pub level_kd: f64,
    /// Vertical damping on the knees.
    pub vertical_kd: f64,
    /// Final scale before clipping to [−1, 1].
    pub out_scale: f64,
}

impl HeuristicParams {
    /// Gymnasium's constants, unmodified.
    pub const PUBLISHED: HeuristicParams = HeuristicParams {
        speed: 0.29,
        support_knee_angle: 0.1,
        knee_increment: 0.03,
        lift_hip: 1.1,
        lift_knee: -0.6,
        lift_until_hip: 0.10,
        down_hip: 0.1,
        down_knee: 0.1,
        push_knee: 1.0,
        push_until_knee: 0.88,
        push_speed_ratio: 1.2,
        hip_kp: 0.9,
        hip_kd: 0.25,
        knee_kp: 4.0,
        knee_kd: 0.25,
        level_kp: 0.9,
        level_kd: 1.5,
        vertical_kd: 15.0,
        out_scale: 0.5,
    };

    pub const COUNT: usize = 19;

    pub fn published() -> Self {
        Self::PUBLISHED
    }

    /// Constants re-tuned for the default physics: `src/env/heuristic_tuned.json`, written by
    /// `walker-lab tune-heuristic --out` (the search and its figures are in `docs/PHYSICS.md`).
    pub fn tuned() -> Self {
        static TUNED: OnceLock<HeuristicParams> = OnceLock::new();
        *TUNED
            .get_or_init(|| serde_json::from_str(include_str!("heuristic_tuned.json")).expect("valid tuned constants"))
    }

    pub fn to_vec(&self) -> Vec<f64> {
        vec![
            self.speed,
            self.support_knee_angle,
            self.knee_increment,
            self.lift_hip,
            self.lift_knee,
            self.lift_until_hip,
            self.down_hip,
            self.down_knee,
            self.push_knee,
            self.push_until_knee,
            self.push_speed_ratio,
            self.hip_kp,
            self.hip_kd,
            self.knee_kp,
            self.knee_kd,
            self.level_kp,
            self.level_kd,
            self.vertical_kd,
            self.out_scale,
        ]
    }

    pub fn from_slice(v: &[f64]) -> Self {
        assert_eq!(v.len(), Self::COUNT, "heuristic params need {} values", Self::COUNT);
        HeuristicParams {
            speed: v[0],
            support_knee_angle: v[1],
            knee_increment: v[2],
            lift_hip: v[3],
            lift_knee: v[4],
            lift_until_hip: v[5],
            down_hip: v[6],
            down_knee: v[7],
            push_knee: v[8],
            push_until_knee: v[9],
            push_speed_ratio: v[10],
            hip_kp: v[11],
            hip_kd: v[12],
            knee_kp: v[13],
            knee_kd: v[14],
            level_kp: v[15],
            level_kd: v[16],
            vertical_kd: v[17],
            out_scale: v[18],
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    StayOnOneLeg,
    PutOtherDown,
    PushOff,
}

/// The controller's state for one episode; create a new one (or [`Heuristic::reset`]) per episode.
#[derive(Clone, Debug)]
pub struct Heuristic {
    pub params: HeuristicParams,
    phase: Phase,
    moving_leg: usize,
    supporting_knee_angle: f64,
}

impl Heuristic {
    pub fn new(params: HeuristicParams) -> Self {
        Self { params, phase: Phase::StayOnOneLeg, moving_leg: 0, supporting_knee_angle: params.support_knee_angle }
    }

    pub fn reset(&mut self) {
        *self = Self::new(self.params);
    }

    /// The next action for observation `s`.
    pub fn act(&mut self, s: &Observation) -> Action {
        let p = &self.params;
        let s: [f64; 24] = s.map(|v| v as f64);
        let mut hip_target: [Option<f64>; 2] = [None, None];
        let mut knee_target: [Option<f64>; 2] = [None, None];
        let moving = self.moving_leg;
        let supporting = 1 - moving;
        let (base_m, base_s) = (4 + 5 * moving, 4 + 5 * supporting);

        // The phases fall through, as in the source: several transitions can happen in one call.
        if self.phase == Phase::StayOnOneLeg {
            hip_target[moving] = Some(p.lift_hip);
            knee_target[moving] = Some(p.lift_knee);
            self.supporting_knee_angle += p.knee_increment;
            if s[2] > p.speed {
                self.supporting_knee_angle += p.knee_increment;
            }
            self.supporting_knee_angle = self.supporting_knee_angle.min(p.support_knee_angle);
            knee_target[supporting] = Some(self.supporting_knee_angle);
            if s[base_s] < p.lift_until_hip {
                self.phase = Phase::PutOtherDown;
            }
        }
        if self.phase == Phase::PutOtherDown {
            hip_target[moving] = Some(p.down_hip);
            knee_target[moving] = Some(p.down_knee);
            knee_target[supporting] = Some(self.supporting_knee_angle);
            if s[base_m + 4] != 0.0 {
                self.phase = Phase::PushOff;
                self.supporting_knee_angle = s[base_m + 2].min(p.support_knee_angle);
            }
        }
        if self.phase == Phase::PushOff {
            knee_target[moving] = Some(self.supporting_knee_angle);
            knee_target[supporting] = Some(p.push_knee);
            if s[base_s + 2] > p.push_until_knee || s[2] > p.push_speed_ratio * p.speed {
                self.phase = Phase::StayOnOneLeg;
                self.moving_leg = 1 - self.moving_leg;
            }
        }

        // PD terms only where a target is set; Python treats a target of exactly 0.0 as unset.
        let mut hip_cmd = [0.0f64; 2];
        let mut knee_cmd = [0.0f64; 2];
        for leg in 0..2 {
            let base = 4 + 5 * leg;
            if let Some(t) = hip_target[leg].filter(|&t| t != 0.0) {
                hip_cmd[leg] = p.hip_kp * (t - s[base]) - p.hip_kd * s[base + 1];
            }
            if let Some(t) = knee_target[leg].filter(|&t| t != 0.0) {
                knee_cmd[leg] = p.knee_kp * (t - s[base + 2]) - p.knee_kd * s[base + 3];
            }
            hip_cmd[leg] += p.level_kp * s[0] + p.level_kd * s[1];
            knee_cmd[leg] -= p.vertical_kd * s[3];
        }
        let out = [hip_cmd[0], knee_cmd[0], hip_cmd[1], knee_cmd[1]];
        out.map(|v| (p.out_scale * v).clamp(-1.0, 1.0) as f32)
    }
}
