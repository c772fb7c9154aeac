//! What A2C's and PPO's configs share: the shared knobs and their ranges, the [`Settings`] the
//! core reads, the study's shared `paper` settings, and `config!`, which declares either config
//! with the shared fields written once.

use serde::Serialize;

use super::nets::{Activation, NetConfig, Norm};
use crate::knobs::{check_knobs, Knob};
use crate::nn::Init;

/// What every config declared by `config!` gives the core: its shared settings, and its whole
/// validation.
pub trait SharedSettings {
    fn settings(&self) -> Settings;
    fn validate(&self) -> Result<(), String>;
}

/// What raising γ does, for every algorithm's table.
pub const GAMMA_RAISE: &str =
    "rewards further ahead count for more (a horizon of about 1/(1 − γ) steps): longer, noisier returns to learn from";

/// The numeric knobs A2C and PPO share, and their ranges (each algorithm adds its own).
pub const KNOBS: &[Knob] = &[
    Knob::real("gamma", 0.0, 1.0, false, true, "discount γ").raise(GAMMA_RAISE),
    Knob::real("lambda", 0.0, 1.0, true, true, "GAE λ: how far advantages look ahead (0: one-step TD, 1: Monte Carlo)")
        .raise("the advantages add up more of the rewards that really came and lean less on the critic: less bias while V(s) is poor, more variance from the rewards' noise"),
    Knob::real("actor_lr", 0.0, 1.0, false, true, "actor (policy) learning rate")
        .raise("bigger policy steps per update: faster learning, until updates overshoot and returns collapse or the run diverges"),
    Knob::real("critic_lr", 0.0, 1.0, false, true, "critic (value) learning rate")
        .raise("V(s) follows the returns faster, and chases their noise sooner"),
    Knob::real("ent_coef", 0.0, 1.0, true, true, "entropy bonus coefficient")
        .raise("a wider, more exploring policy that settles later"),
    Knob::real("critic_l2", 0.0, 1.0, true, true, "L2 penalty on the critic's parameters"),
    Knob::real("max_grad_norm", 0.0, 1e6, false, true, "actor gradient-norm clip"),
    Knob::real("critic_max_grad_norm", 0.0, 1e6, false, true, "critic gradient-norm clip (none: no clip)").optional(),
    Knob::real("obs_clip", 0.0, 1e6, false, true, "observation clip after normalisation"),
    Knob::real("init_log_std", -5.0, 2.0, true, true, "initial log-std of the policy"),
    Knob::real("min_log_std", -5.0, 2.0, true, true, "floor on the policy's log-std after each step (none: no floor)")
        .optional()
        .raise("the policy stays wider: it keeps exploring and its gait stays one that noise does not knock over, at the cost of a less precise one"),
    Knob::real("hip_limit_penalty", 0.0, 10.0, true, true, "subtracted from the learner's reward for each hip at one of its limits after a step (none: no penalty; the reported returns are the env's)")
        .optional()
        .raise("gaits that rest a hip on its stop are learnt less often: such gaits seldom carry over to Box2D, whose limits give (docs/PHYSICS.md, Gaits that lean on a limit)"),
    Knob::real("knee_limit_penalty", 0.0, 10.0, true, true, "subtracted from the learner's reward for each knee at one of its limits after a step (none: no penalty; the reported returns are the env's)")
        .optional()
        .raise("gaits that fold or lock a knee against its stop are learnt less often; the knees then fold less, and such gaits carry over to Box2D no more often (docs/PHYSICS.md, Knees that fold)"),
    Knob::real("speed_cap", 0.0, 100.0, true, true, "hull speed (m/s) above which the learner forfeits the shaping's reward for going faster (none: no cap; the reported returns are the env's)")
        .optional()
        .raise("faster gaits keep more of their reward; at 5 m/s (a walk that finishes in about 840 steps) the gaits learnt were slower but carried over to Box2D no more often (docs/solve/README.md, A cap on the hull's speed)"),
    Knob::real("obs_noise", 0.0, 10.0, true, true, "std of a normal draw added to each entry of the observation the learner acts on and learns from in training, after normalisation (none: no noise; evaluations never see it)")
        .optional()
        .raise("the policy learns to act on states a little off the true one, as our port's are off Box2D's (docs/solve/README.md, Noise on the learner's observations)"),
    Knob::int("num_envs", 1.0, 64.0, "environments stepped in lock-step"),
    Knob::int("rollout_steps", 1.0, 100_000.0, "steps per env per rollout (whole episodes: the minimum total)"),
    Knob::int("total_steps", 1.0, 1e12, "planned run length in env steps (for learning-rate annealing)"),
];

/// The settings A2C and PPO share: the core reads them, and each config holds them beside its
/// own (`config!` below writes the configs' shared fields once).
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    pub gamma: f32,
    pub lambda: f32,
    pub actor_lr: f32,
    pub critic_lr: f32,
    pub anneal_lr: bool,
    pub total_steps: u64,
    pub num_envs: usize,
    pub rollout_steps: usize,
    pub whole_episodes: bool,
    pub ent_coef: f32,
    pub critic_l2: f32,
    pub max_grad_norm: f32,
    pub critic_max_grad_norm: Option<f32>,
    pub normalize_obs: bool,
    pub obs_clip: f32,
    pub normalize_reward: bool,
    pub bootstrap_truncation: bool,
    pub init_log_std: f32,
    pub min_log_std: Option<f32>,
    pub hip_limit_penalty: Option<f32>,
    pub knee_limit_penalty: Option<f32>,
    pub speed_cap: Option<f32>,
    pub obs_noise: Option<f32>,
    pub tanh_mean: bool,
    pub actor: NetConfig,
    pub critic: NetConfig,
}

/// Declares an actor-critic algorithm's config: the shared fields, documented here once, with the
/// algorithm's own fields (and the struct `$own` holding just those) in three places between
/// them. The places keep each config's fields, and so its JSON, in their historical order, which
/// the policy files and the golden checksums depend on.
macro_rules! config {
    (
        $(#[$meta:meta])*
        pub struct $name:ident, own $own:ident, knobs $knobs:path {
            after whole_episodes { $($(#[$am:meta])* $a:ident: $at:ty,)* }
            after critic_max_grad_norm { $($(#[$bm:meta])* $b:ident: $bt:ty,)* }
            after bootstrap_truncation { $($(#[$cm:meta])* $c:ident: $ct:ty,)* }
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
        #[serde(default, deny_unknown_fields)]
        pub struct $name {
            /// Discount γ.
            pub gamma: f32,
            /// GAE λ.
            pub lambda: f32,
            /// Actor learning rate.
            pub actor_lr: f32,
            /// Critic learning rate.
            pub critic_lr: f32,
            /// Anneal both learning rates linearly to 0 over `total_steps`.
            pub anneal_lr: bool,
            /// The run's planned length in env steps (for annealing).
            pub total_steps: u64,
            /// Environments stepped in lock-step.
            pub num_envs: usize,
            /// Steps per env per rollout; with `whole_episodes`, the minimum total.
            pub rollout_steps: usize,
            /// Collect whole episodes until at least `rollout_steps` steps (the study's way; one env).
            pub whole_episodes: bool,
            $($(#[$am])* pub $a: $at,)*
            /// Entropy bonus coefficient.
            pub ent_coef: f32,
            /// L2 penalty coefficient on all critic parameters (the study's `l2_reg`).
            pub critic_l2: f32,
            /// Actor gradient-norm clip.
            pub max_grad_norm: f32,
            /// Critic gradient-norm clip; `None` (the study) does not clip.
            pub critic_max_grad_norm: Option<f32>,
            $($(#[$bm])* pub $b: $bt,)*
            /// Normalise observations by running statistics, clipped to ±`obs_clip`.
            pub normalize_obs: bool,
            /// Observation clip.
            pub obs_clip: f32,
            /// Scale rewards by the running std of the discounted return, clipped to ±10.
            pub normalize_reward: bool,
            /// A time-limit truncation bootstraps from V(s_T) (false: treated as a fall, the study's way).
            pub bootstrap_truncation: bool,
            $($(#[$cm])* pub $c: $ct,)*
            /// Initial log-std of the Gaussian policy.
            pub init_log_std: f32,
            /// Floor on the log-std, applied after each actor step; `None` (the study) has none.
            /// Absent from the JSON when `None`, so older configs and their checksums read the same.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub min_log_std: Option<f32>,
            /// Subtracted from the learner's reward for each hip at one of its limits after a step
            /// (`env::episodes::hips_at_limit`); the episodes' returns stay the env's. `None` has
            /// none and is absent from the JSON, as `min_log_std`.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub hip_limit_penalty: Option<f32>,
            /// The same for each knee at one of its limits (`env::episodes::knees_at_limit`).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub knee_limit_penalty: Option<f32>,
            /// The hull speed (m/s) above which the learner's reward loses what the shaping paid
            /// for the excess (`env::episodes::over_speed_reward`); none and absent as above.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub speed_cap: Option<f32>,
            /// The std of a normal draw added to each entry of the (normalised) observation the
            /// learner acts on and learns from in training; evaluations see none. None and absent
            /// as above.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub obs_noise: Option<f32>,
            /// tanh on the actor's mean (the study's A2C does this; its PPO does not).
            pub tanh_mean: bool,
            pub actor: $crate::algo::nets::NetConfig,
            pub critic: $crate::algo::nets::NetConfig,
        }

        /// The algorithm's own settings, beside the shared [`Settings`](crate::algo::actor_critic::Settings).
        pub struct $own {
            $($(#[$am])* pub $a: $at,)*
            $($(#[$bm])* pub $b: $bt,)*
            $($(#[$cm])* pub $c: $ct,)*
        }

        impl Default for $name {
            fn default() -> Self {
                Self::tuned()
            }
        }

        impl $name {
            /// The config made of the shared settings and the algorithm's own.
            pub fn from_parts(s: $crate::algo::actor_critic::Settings, own: $own) -> Self {
                Self {
                    gamma: s.gamma,
                    lambda: s.lambda,
                    actor_lr: s.actor_lr,
                    critic_lr: s.critic_lr,
                    anneal_lr: s.anneal_lr,
                    total_steps: s.total_steps,
                    num_envs: s.num_envs,
                    rollout_steps: s.rollout_steps,
                    whole_episodes: s.whole_episodes,
                    ent_coef: s.ent_coef,
                    critic_l2: s.critic_l2,
                    max_grad_norm: s.max_grad_norm,
                    critic_max_grad_norm: s.critic_max_grad_norm,
                    normalize_obs: s.normalize_obs,
                    obs_clip: s.obs_clip,
                    normalize_reward: s.normalize_reward,
                    bootstrap_truncation: s.bootstrap_truncation,
                    init_log_std: s.init_log_std,
                    min_log_std: s.min_log_std,
                    hip_limit_penalty: s.hip_limit_penalty,
                    knee_limit_penalty: s.knee_limit_penalty,
                    speed_cap: s.speed_cap,
                    obs_noise: s.obs_noise,
                    tanh_mean: s.tanh_mean,
                    actor: s.actor,
                    critic: s.critic,
                    $($a: own.$a,)*
                    $($b: own.$b,)*
                    $($c: own.$c,)*
                }
            }

            /// Checks every knob (the shared ones and the algorithm's `$knobs`), the rules
            /// between them, and the algorithm's own rules (its `check_rules`).
            pub fn validate(&self) -> Result<(), String> {
                self.settings().validate(self)?;
                $crate::knobs::check_knobs("", $knobs, self)?;
                self.check_rules()
            }

            /// The shared settings.
            pub fn settings(&self) -> $crate::algo::actor_critic::Settings {
                $crate::algo::actor_critic::Settings {
                    gamma: self.gamma,
                    lambda: self.lambda,
                    actor_lr: self.actor_lr,
                    critic_lr: self.critic_lr,
                    anneal_lr: self.anneal_lr,
                    total_steps: self.total_steps,
                    num_envs: self.num_envs,
                    rollout_steps: self.rollout_steps,
                    whole_episodes: self.whole_episodes,
                    ent_coef: self.ent_coef,
                    critic_l2: self.critic_l2,
                    max_grad_norm: self.max_grad_norm,
                    critic_max_grad_norm: self.critic_max_grad_norm,
                    normalize_obs: self.normalize_obs,
                    obs_clip: self.obs_clip,
                    normalize_reward: self.normalize_reward,
                    bootstrap_truncation: self.bootstrap_truncation,
                    init_log_std: self.init_log_std,
                    min_log_std: self.min_log_std,
                    hip_limit_penalty: self.hip_limit_penalty,
                    knee_limit_penalty: self.knee_limit_penalty,
                    speed_cap: self.speed_cap,
                    obs_noise: self.obs_noise,
                    tanh_mean: self.tanh_mean,
                    actor: self.actor.clone(),
                    critic: self.critic.clone(),
                }
            }
        }

        impl $crate::algo::actor_critic::SharedSettings for $name {
            fn settings(&self) -> $crate::algo::actor_critic::Settings {
                $name::settings(self)
            }

            fn validate(&self) -> Result<(), String> {
                $name::validate(self)
            }
        }
    };
}
pub(crate) use config;

impl Settings {
    /// The study's settings for both A2C and PPO (seed notes §3–4), truncation bootstrapped:
    /// Adam 4e-4 actor, 8e-4 critic; L2 1e-3 on the critic; the actor's gradient norm clipped to
    /// 40; whole episodes until ≥ 2048 steps; observations normalised, clipped to ±5; log-std −1;
    /// the same network shape for the actor and the critic; no entropy bonus.
    pub fn paper(net: NetConfig, tanh_mean: bool) -> Self {
        Self {
            gamma: 0.99,
            lambda: 0.99,
            actor_lr: 4e-4,
            critic_lr: 8e-4,
            anneal_lr: false,
            total_steps: 3_000_000,
            num_envs: 1,
            rollout_steps: 2048,
            whole_episodes: true,
            ent_coef: 0.0,
            critic_l2: 1e-3,
            max_grad_norm: 40.0,
            critic_max_grad_norm: None,
            normalize_obs: true,
            obs_clip: 5.0,
            normalize_reward: false,
            bootstrap_truncation: true,
            init_log_std: -1.0,
            min_log_std: None,
            hip_limit_penalty: None,
            knee_limit_penalty: None,
            speed_cap: None,
            obs_noise: None,
            tanh_mean,
            actor: net.clone(),
            critic: net,
        }
    }

    /// What both `tuned` presets share, after RL Zoo's recipe for this env: γ 0.99; one learning
    /// rate for the actor and the critic, annealed to 0 over 5M env steps; 16 envs; observations
    /// normalised (clipped to ±10) and rewards scaled; gradient norms clipped to 0.5 for both
    /// networks; log-std −1; no entropy bonus, L2, floor or noise; `width`-`width` tanh
    /// networks, orthogonally initialised, with the actor's head scaled by 0.01. And ours: the
    /// learner pays 0.05 a step for each hip at one of its limits (`hip_limit_penalty`), which
    /// keeps the gaits off the stops that Box2D's limits do not have, so that they carry over to
    /// Gymnasium's env (`docs/solve/README.md`, *A cost on a hip at its limit*, and for PPO *PPO
    /// with 64-64 networks*). Each preset sets λ, the rate and the rollout length, and adds what
    /// is its own.
    pub fn tuned(width: usize, lambda: f32, lr: f32, rollout_steps: usize) -> Self {
        let net = |head_gain| NetConfig {
            hidden: vec![width, width],
            activation: Activation::Tanh,
            norm: Norm::None,
            init: Init::Orthogonal,
            head_gain,
        };
        Self {
            gamma: 0.99,
            lambda,
            actor_lr: lr,
            critic_lr: lr,
            anneal_lr: true,
            total_steps: 5_000_000,
            num_envs: 16,
            rollout_steps,
            whole_episodes: false,
            ent_coef: 0.0,
            critic_l2: 0.0,
            max_grad_norm: 0.5,
            critic_max_grad_norm: Some(0.5),
            normalize_obs: true,
            obs_clip: 10.0,
            normalize_reward: true,
            bootstrap_truncation: true,
            init_log_std: -1.0,
            min_log_std: None,
            hip_limit_penalty: Some(0.05),
            knee_limit_penalty: None,
            speed_cap: None,
            obs_noise: None,
            tanh_mean: false,
            actor: net(0.01),
            critic: net(1.0),
        }
    }

    /// Checks the shared knobs of `config` (serialised: the names are the fields') and the rules
    /// between them.
    pub fn validate(&self, config: &impl Serialize) -> Result<(), String> {
        check_knobs("", KNOBS, config)?;
        if self.whole_episodes && self.num_envs != 1 {
            return Err("whole_episodes collects from one env: set num_envs to 1".into());
        }
        if let Some(floor) = self.min_log_std.filter(|f| *f > self.init_log_std) {
            return Err(format!(
                "min_log_std ({floor}) is above init_log_std ({}): the policy would start below its floor",
                self.init_log_std
            ));
        }
        self.actor.validate("actor")?;
        self.critic.validate("critic")
    }
}
