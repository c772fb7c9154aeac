//! The flags several commands share: the environment (`EnvArgs`), a seed or `random`
//! (`SeedArg`) and an algorithm's preset with its overrides (`RunArgs`).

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
        let physics = match &self.physics {
            Some(text) => parse_physics(text)?,
            None => PhysicsSettings::default(),
        };
        let config = EnvConfig { hardcore: self.hardcore, physics, ..EnvConfig::default() };
        config.validate()?;
        Ok(config)
    }
}

/// `--physics JSON`: the fields given override the defaults (checked with the env's config).
pub fn parse_physics(text: &str) -> Result<PhysicsSettings, String> {
    serde_json::from_str(text).map_err(|e| format!("--physics {text}: {e}"))
}

/// `--stop-margin`: points in [0, 50].
pub fn stop_margin(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(m) if (0.0..=50.0).contains(&m) => Ok(m),
        _ => Err(format!("a margin in points, from 0 to 50, got {text}")),
    }
}

/// `--stop-streak`: evaluations in a row, from 1 to 20.
pub fn stop_streak(text: &str) -> Result<u64, String> {
    match text.parse::<u64>() {
        Ok(n) if (1..=20).contains(&n) => Ok(n),
        _ => Err(format!("a number of evaluations in a row, from 1 to 20, got {text}")),
    }
}

/// `--threads`: a whole number of at least 1 (clap names the value refused).
pub fn at_least_one(text: &str) -> Result<usize, String> {
    match text.parse::<usize>() {
        Ok(n) if n >= 1 => Ok(n),
        _ => Err(format!("must be a whole number of threads, at least 1 (got {text:?})")),
    }
}

/// `--seed`: a whole number, or `random` for one drawn from the OS (`walker_lab::seed`) when the
/// command starts, after every flag has been checked.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SeedArg {
    Given(u64),
    Random,
}

impl SeedArg {
    /// clap's parser: `random` or a whole number in [0, 2⁶⁴ − 1] (clap names the value refused).
    pub fn parse(text: &str) -> Result<Self, String> {
        if text == "random" {
            return Ok(Self::Random);
        }
        text.parse()
            .map(Self::Given)
            .map_err(|_| format!("a seed is a whole number from 0 to {} or `random`", u64::MAX))
    }

    /// The seed. A drawn one is printed to stderr with the flag that repeats the run; the run's
    /// files record the number.
    pub fn resolve(self) -> Result<u64, String> {
        match self {
            Self::Given(seed) => Ok(seed),
            Self::Random => {
                let seed = walker_lab::seed::draw()?;
                eprintln!("seed: {seed} (drawn from the OS; --seed {seed} repeats this run)");
                Ok(seed)
            }
        }
    }
}

/// The knobs shared by `train`, `sweep` and `config`: algorithm, preset and overrides.
#[derive(Args, Clone)]
pub struct RunArgs {
    /// q-learning, a2c or ppo (required; each command's `algorithm` group says so, since
    /// `train --resume` reads it from the checkpoint instead).
    #[arg(long, value_parser = ["q-learning", "a2c", "ppo"])]
    pub algo: Option<String>,
    /// paper (the study's settings, bugs fixed) or tuned (ours).
    #[arg(long, default_value = "tuned", value_parser = ["paper", "tuned"])]
    pub preset: String,
    // The knob flags' help names the knob each sets and its range, from the knob tables.
    #[arg(long, allow_negative_numbers = true, help = knob_help("GAE λ", Algo::lambda_knob))]
    pub lambda: Option<f64>,
    #[arg(long, allow_negative_numbers = true, help = knob_help("Learning rate", |a| Some(a.learning_rate_knob())))]
    pub lr: Option<f64>,
    #[arg(long, allow_negative_numbers = true, help = knob_help("Critic learning rate", |a| actor_critic(a, "critic_lr")))]
    pub critic_lr: Option<f64>,
    #[arg(long, allow_negative_numbers = true, help = knob_help("Discount γ", |_| Some("gamma")))]
    pub gamma: Option<f64>,
    #[arg(long, help = knob_help("Parallel environments", |a| actor_critic(a, "num_envs")))]
    pub envs: Option<u64>,
    /// Any other config fields as a JSON object, e.g. '{"epochs":10,"actor":{"hidden":[128,128]}}'
    /// (`walker-lab config --algo ppo --preset tuned` prints them all).
    #[arg(long, value_name = "JSON")]
    pub set: Option<String>,
    #[command(flatten)]
    pub env: EnvArgs,
}

impl RunArgs {
    pub fn algo(&self) -> Algo {
        Algo::parse(self.algo.as_deref().expect("clap requires --algo")).expect("clap checked")
    }

    pub fn preset(&self) -> Preset {
        Preset::parse(&self.preset).expect("clap checked")
    }

    /// The preset with the flags and `--set` on top, validated.
    pub fn config(&self, total_steps: Option<u64>) -> Result<AlgoConfig, String> {
        let algo = self.algo();
        let mut o = serde_json::Map::new();
        let gaussian = algo != Algo::QLearning;
        // JSON has no NaN or infinity: name the flag, its value and the knob it sets before
        // they become null.
        for (flag, knob, v) in [
            ("--lambda", algo.lambda_knob().unwrap_or("lambda"), self.lambda),
            ("--lr", algo.learning_rate_knob(), self.lr),
            ("--critic-lr", "critic_lr", self.critic_lr),
            ("--gamma", "gamma", self.gamma),
        ] {
            if let Some(v) = v.filter(|v| !v.is_finite()) {
                return Err(format!("{flag} {v}: not a finite number (it sets {knob})"));
            }
        }
        if let Some(l) = self.lambda {
            let Some(knob) = algo.lambda_knob() else {
                return Err("--lambda is GAE's λ (A2C, PPO); Q-learning's learning rate is --lr (α)".into());
            };
            o.insert(knob.into(), json!(l));
        }
        if let Some(lr) = self.lr {
            o.insert(algo.learning_rate_knob().into(), json!(lr));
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

/// A2C's and PPO's knob `name`; none for Q-learning.
fn actor_critic(algo: Algo, name: &'static str) -> Option<&'static str> {
    (algo != Algo::QLearning).then_some(name)
}

/// `what`, then the knob that `knob_of` says the flag sets for each algorithm, with its range
/// from that algorithm's knob table: "GAE λ: lambda in [0, 1] (a2c, ppo)".
fn knob_help(what: &str, knob_of: fn(Algo) -> Option<&'static str>) -> String {
    let mut parts: Vec<(String, Vec<&str>)> = Vec::new();
    // What raising it does, in the knob table's words (the page's help says the same).
    let mut raises: Vec<(&str, &str)> = Vec::new();
    for algo in Algo::ALL {
        let Some(name) = knob_of(algo) else { continue };
        let Some(k) = AlgoConfig::knobs(algo).into_iter().find(|k| k.name == name) else { continue };
        if !k.raise.is_empty() && !raises.contains(&(name, k.raise)) {
            raises.push((name, k.raise));
        }
        let text = format!("{name}{}{}", if k.integer { ", " } else { " in " }, k.range_text());
        match parts.iter_mut().find(|(t, _)| *t == text) {
            Some((_, algos)) => algos.push(algo.name()),
            None => parts.push((text, vec![algo.name()])),
        }
    }
    let parts: Vec<String> = parts.into_iter().map(|(t, algos)| format!("{t} ({})", algos.join(", "))).collect();
    let raise = match &raises[..] {
        [] => String::new(),
        [(_, r)] => format!(". Raise it: {r}"),
        _ => raises.iter().map(|(name, r)| format!(". Raise {name}: {r}")).collect(),
    };
    format!("{what}: {}{raise}", parts.join("; "))
}

fn merge_into(base: &mut Value, patch: Value) {
    if let (Value::Object(b), Value::Object(p)) = (base, patch) {
        for (k, v) in p {
            b.insert(k, v);
        }
    }
}
