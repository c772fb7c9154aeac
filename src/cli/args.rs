//! The flags several commands share: the environment (`EnvArgs`) and an algorithm's preset with
//! its overrides (`RunArgs`).

use clap::Args;
use serde_json::{json, Value};
use walker_lab::algo::{Algo, AlgoConfig, Preset};
use walker_lab::env::{EnvConfig, PhysicsSettings};

#[derive(Args, Clone)]
pub struct EnvArgs {
    /// Hardcore terrain (stumps, stairs, pits; 2000-step limit).
    #[arg(long)]
    pub hardcore: bool,
    /// Physics settings as JSON, overriding the defaults, e.g. '{"substeps":8}'.
    #[arg(long, value_name = "JSON")]
    pub physics: Option<String>,
}

impl EnvArgs {
    pub fn config(&self) -> Result<EnvConfig, String> {
        let physics: PhysicsSettings = match &self.physics {
            Some(text) => serde_json::from_str(text).map_err(|e| format!("--physics: {e}"))?,
            None => PhysicsSettings::default(),
        };
        let config = EnvConfig { hardcore: self.hardcore, physics, ..EnvConfig::default() };
        config.validate()?;
        Ok(config)
    }
}

/// The knobs shared by `train`, `sweep` and `config`: algorithm, preset and overrides.
#[derive(Args, Clone)]
pub struct RunArgs {
    /// q-learning, a2c or ppo.
    #[arg(long, value_parser = ["q-learning", "a2c", "ppo"])]
    pub algo: String,
    /// paper (the study's settings, bugs fixed) or tuned (ours).
    #[arg(long, default_value = "tuned", value_parser = ["paper", "tuned"])]
    pub preset: String,
    /// GAE λ in [0, 1] (A2C, PPO).
    #[arg(long, allow_negative_numbers = true)]
    pub lambda: Option<f64>,
    /// Learning rate: the actor's for A2C/PPO, α for Q-learning; in (0, 1].
    #[arg(long, allow_negative_numbers = true)]
    pub lr: Option<f64>,
    /// Critic learning rate (A2C, PPO), in (0, 1].
    #[arg(long, allow_negative_numbers = true)]
    pub critic_lr: Option<f64>,
    /// Discount γ in (0, 1].
    #[arg(long, allow_negative_numbers = true)]
    pub gamma: Option<f64>,
    /// Parallel environments (A2C, PPO), 1 to 64.
    #[arg(long)]
    pub envs: Option<u64>,
    /// Any other config fields as a JSON object, e.g. '{"epochs":4,"actor":{"hidden":[64,64]}}'
    /// (`walker-lab config --algo ppo --preset tuned` prints them all).
    #[arg(long, value_name = "JSON")]
    pub set: Option<String>,
    #[command(flatten)]
    pub env: EnvArgs,
}

impl RunArgs {
    pub fn algo(&self) -> Algo {
        Algo::parse(&self.algo).expect("clap checked")
    }

    pub fn preset(&self) -> Preset {
        Preset::parse(&self.preset).expect("clap checked")
    }

    /// The preset with the flags and `--set` on top, validated.
    pub fn config(&self, total_steps: Option<u64>) -> Result<AlgoConfig, String> {
        let algo = self.algo();
        let mut o = serde_json::Map::new();
        let gaussian = algo != Algo::QLearning;
        if let Some(l) = self.lambda {
            if !gaussian {
                return Err("--lambda is GAE's λ (A2C, PPO); Q-learning's learning rate is --lr (α)".into());
            }
            o.insert("lambda".into(), json!(l));
        }
        if let Some(lr) = self.lr {
            o.insert(if gaussian { "actor_lr" } else { "alpha" }.into(), json!(lr));
        }
        if let Some(lr) = self.critic_lr {
            if !gaussian {
                return Err("--critic-lr applies to A2C and PPO".into());
            }
            o.insert("critic_lr".into(), json!(lr));
        }
        if let Some(g) = self.gamma {
            o.insert("gamma".into(), json!(g));
        }
        if let Some(n) = self.envs {
            if !gaussian {
                return Err("--envs applies to A2C and PPO (Q-learning runs one env)".into());
            }
            o.insert("num_envs".into(), json!(n));
        }
        if let (Some(steps), true) = (total_steps, gaussian) {
            o.insert("total_steps".into(), json!(steps));
        }
        let mut overrides = Value::Object(o);
        if let Some(text) = &self.set {
            let set: Value = serde_json::from_str(text).map_err(|e| format!("--set: not JSON: {e}"))?;
            if !set.is_object() {
                return Err("--set must be a JSON object".into());
            }
            merge_into(&mut overrides, set);
        }
        AlgoConfig::from_preset(algo, self.preset(), &overrides)
    }
}

fn merge_into(base: &mut Value, patch: Value) {
    if let (Value::Object(b), Value::Object(p)) = (base, patch) {
        for (k, v) in p {
            b.insert(k, v);
        }
    }
}
