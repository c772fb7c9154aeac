//! `Trainer`: one training run, driven a slice at a time from a web worker.

use js_sys::{Float64Array, Uint32Array, Uint8Array};
use wasm_bindgen::prelude::*;

use super::{env_config, js_err, parse_json, seed};
use crate::algo::checkpoint::Checkpoint;
use crate::algo::policy_file::PolicyFile;
use crate::algo::{Algo, AlgoConfig, Preset, TrainReport, Trainer};
use crate::env::EnvConfig;

/// A training run: `new Trainer(algo, preset, overridesJson, hardcore, seed)`, then
/// `train(envSteps)` a slice at a time. After each slice the finished episodes are read as typed
/// arrays (`episodeReturns()`, …) or CSV rows, and finished iterations as a small JSON array.
#[wasm_bindgen(js_name = Trainer)]
pub struct JsTrainer {
    inner: Trainer,
    /// Written into exported policy files; a checkpoint that does not say is `None`.
    preset: Option<Preset>,
    env: EnvConfig,
    seed: u64,
    last: TrainReport,
    /// The driver's part of the checkpoint this run was resumed from (`checkpointRun`).
    resumed_run: Option<serde_json::Value>,
    /// The helpers `shareEnvs` shared the envs with (their link ids), for `evaluate`.
    helpers: Vec<usize>,
}

#[wasm_bindgen(js_class = Trainer)]
impl JsTrainer {
    /// `algo`: "q-learning" | "a2c" | "ppo"; `preset`: "paper" | "tuned"; `overrides`: a JSON
    /// object of config fields (may be empty). Throws with the offending field's name.
    #[wasm_bindgen(constructor)]
    pub fn new(
        algo: &str,
        preset: &str,
        overrides: &str,
        hardcore: bool,
        seed_value: f64,
    ) -> Result<JsTrainer, JsError> {
        super::kernels::install();
        let (algo, preset) = (Algo::parse(algo).map_err(js_err)?, Preset::parse(preset).map_err(js_err)?);
        let config = AlgoConfig::from_preset(algo, preset, &parse_json(overrides, "config")?).map_err(js_err)?;
        let env = env_config(hardcore);
        let seed = seed(seed_value)?;
        let mut inner = Trainer::new(&config, &env, seed).map_err(js_err)?;
        inner.set_clock(Box::new(|| js_sys::Date::now() / 1000.0));
        Ok(JsTrainer {
            inner,
            preset: Some(preset),
            env,
            seed,
            last: TrainReport::default(),
            resumed_run: None,
            helpers: vec![],
        })
    }

    /// The run a checkpoint file holds (written by `checkpoint()` or by the CLI's `wl train`),
    /// ready to go on exactly as if it had never stopped. Throws saying why a truncated,
    /// corrupt, foreign or inconsistent file is refused.
    #[wasm_bindgen(js_name = fromCheckpoint)]
    pub fn from_checkpoint(text: &str) -> Result<JsTrainer, JsError> {
        super::kernels::install();
        let c = Checkpoint::from_json(text).map_err(js_err)?;
        let mut inner = Trainer::from_checkpoint(&c).map_err(js_err)?;
        inner.set_clock(Box::new(|| js_sys::Date::now() / 1000.0));
        // The preset, where the driver kept it: the page's `preset`, the CLI's `options.preset`.
        let preset = c.run.as_ref().and_then(|r| {
            let name = r.get("preset").or_else(|| r.get("options")?.get("preset"))?;
            Preset::parse(name.as_str()?).ok()
        });
        Ok(JsTrainer {
            inner,
            preset,
            env: c.env,
            seed: c.seed,
            last: TrainReport::default(),
            resumed_run: c.run,
            helpers: vec![],
        })
    }

    /// The run's whole state as a checkpoint file (the CLI's format: `wl train --resume` and
    /// `fromCheckpoint` both take it). `run` is the page's own record to keep inside it — any
    /// JSON (its curve, its row), or empty for none. Throws if `run` is not JSON.
    pub fn checkpoint(&self, run: &str) -> Result<String, JsError> {
        let c = self.inner.checkpoint(&self.env, self.seed).map_err(js_err)?;
        let c = if run.trim().is_empty() { c } else { c.with_run(parse_json(run, "checkpoint run")?) };
        Ok(c.to_json())
    }

    /// The driver's record inside the checkpoint this run was resumed from, as JSON (none for a
    /// new run, or a checkpoint without one).
    #[wasm_bindgen(getter, js_name = checkpointRun)]
    pub fn checkpoint_run(&self) -> Option<String> {
        self.resumed_run.as_ref().map(|r| r.to_string())
    }

    /// Trains for at least `env_steps` more env steps; returns how many episodes ended.
    pub fn train(&mut self, env_steps: u32) -> Result<u32, JsError> {
        self.last = self.inner.train(env_steps as u64).map_err(js_err)?;
        Ok(self.last.episodes.len() as u32)
    }

    /// Trains until the current iteration (rollout and update) is complete; returns how many
    /// episodes ended. For benchmarks that must count only steps already learned from.
    #[wasm_bindgen(js_name = trainIteration)]
    pub fn train_iteration(&mut self) -> Result<u32, JsError> {
        let next = self.inner.iteration() + 1;
        self.last = self.inner.train_until(u64::MAX / 2, next).map_err(js_err)?;
        Ok(self.last.episodes.len() as u32)
    }

    /// Returns of the episodes that ended in the last slice.
    #[wasm_bindgen(js_name = episodeReturns)]
    pub fn episode_returns(&self) -> Float64Array {
        let v: Vec<f64> = self.last.episodes.iter().map(|e| e.episodic_return).collect();
        Float64Array::from(&v[..])
    }

    #[wasm_bindgen(js_name = episodeLengths)]
    pub fn episode_lengths(&self) -> Uint32Array {
        let v: Vec<u32> = self.last.episodes.iter().map(|e| e.episodic_length).collect();
        Uint32Array::from(&v[..])
    }

    /// The run's env step count when each episode ended.
    #[wasm_bindgen(js_name = episodeSteps)]
    pub fn episode_steps(&self) -> Float64Array {
        let v: Vec<f64> = self.last.episodes.iter().map(|e| e.global_step as f64).collect();
        Float64Array::from(&v[..])
    }

    /// The iteration each episode was collected in.
    #[wasm_bindgen(js_name = episodeIterations)]
    pub fn episode_iterations(&self) -> Float64Array {
        let v: Vec<f64> = self.last.episodes.iter().map(|e| e.iteration as f64).collect();
        Float64Array::from(&v[..])
    }

    /// 1 where the episode ended in a fall (not the time limit).
    #[wasm_bindgen(js_name = episodeFell)]
    pub fn episode_fell(&self) -> Uint8Array {
        let v: Vec<u8> = self.last.episodes.iter().map(|e| e.terminated as u8).collect();
        Uint8Array::from(&v[..])
    }

    /// The episodes that ended in the last slice as CSV rows (each ending in a newline), in the
    /// columns of `episodesCsvHeader()`: the CLI's `episodes.csv` schema.
    #[wasm_bindgen(js_name = episodesCsv)]
    pub fn episodes_csv(&self) -> String {
        self.last.episodes.iter().map(|e| e.csv_row() + "\n").collect()
    }

    /// Iterations finished in the last slice (CleanRL's metric names), as a JSON array.
    #[wasm_bindgen(js_name = iterationsJson)]
    pub fn iterations_json(&self) -> String {
        serde_json::to_string(&self.last.iterations).expect("metrics serialise")
    }

    /// The first iteration whose best training episode reached 300 (the study's rule), if any.
    #[wasm_bindgen(getter, js_name = firstMax300)]
    pub fn first_max_300(&self) -> Option<f64> {
        self.inner.milestones().first_iteration_max_300.map(|i| i as f64)
    }

    /// The first iteration at which the mean of the last 100 training episodes reached 300.
    #[wasm_bindgen(getter, js_name = firstMean300)]
    pub fn first_mean_300(&self) -> Option<f64> {
        self.inner.milestones().first_iteration_mean100_300.map(|i| i as f64)
    }

    /// Changes knobs mid-run (a JSON object merged into the current config), keeping the
    /// weights. Throws, changing nothing, if a value is invalid or would change the networks.
    #[wasm_bindgen(js_name = setConfig)]
    pub fn set_config(&mut self, overrides: &str) -> Result<(), JsError> {
        let next = self.inner.config().with_overrides(&parse_json(overrides, "config")?).map_err(js_err)?;
        self.inner.set_config(&next).map_err(js_err)
    }

    /// The full current config as JSON.
    #[wasm_bindgen(js_name = configJson)]
    pub fn config_json(&self) -> String {
        self.inner.config().to_json().to_string()
    }

    /// The current policy as a policy file (the CLI's format), for the viewer or a download.
    #[wasm_bindgen(js_name = exportPolicy)]
    pub fn export_policy(&self) -> Result<String, JsError> {
        Ok(PolicyFile::from_trainer(&self.inner, self.preset, &self.env, self.seed).map_err(js_err)?.to_json())
    }

    #[wasm_bindgen(getter, js_name = globalStep)]
    pub fn global_step(&self) -> f64 {
        self.inner.global_step() as f64
    }

    #[wasm_bindgen(getter)]
    pub fn iteration(&self) -> f64 {
        self.inner.iteration() as f64
    }

    /// Keeps (or stops keeping) what GAE reads of each rollout, for `lensBatch` (the page turns
    /// it on for the selected run only). Changes nothing about training.
    #[wasm_bindgen(js_name = keepLens)]
    pub fn keep_lens(&mut self, on: bool) {
        self.inner.keep_gae_batch(on);
    }

    /// What GAE read of the last rollout learned from, as JSON for `new Lens(json)`: rewards,
    /// values, ends and bootstrap values, with the run's γ, λ and iteration. None until
    /// `keepLens(true)` and an iteration after it, and always for Q-learning.
    #[wasm_bindgen(js_name = lensBatch)]
    pub fn lens_batch(&self) -> Option<String> {
        self.inner.gae_batch().map(|b| serde_json::to_string(b).expect("a batch serialises"))
    }

    /// How this run's envs would be shared by `workers` workers (this one first): the counts, as
    /// `shareEnvs` takes them. One worker for Q-learning's single env.
    #[wasm_bindgen(js_name = envShares)]
    pub fn env_shares(&mut self, workers: u32) -> Result<Vec<u32>, JsError> {
        let shares = super::shards::shares(self.inner.env_pool().len(), workers as usize).map_err(js_err)?;
        Ok(shares.into_iter().map(|n| n as u32).collect())
    }

    /// The run's env pool as it stands (JSON), for helper workers' `new EnvShard(...)`.
    #[wasm_bindgen(js_name = envPoolJson)]
    pub fn env_pool_json(&mut self) -> String {
        serde_json::to_string(&self.inner.env_pool().snapshot()).expect("a pool serialises")
    }

    /// The run's env config (JSON), for helper workers' `new EnvShard(...)`.
    #[wasm_bindgen(js_name = envConfigJson)]
    pub fn env_config_json(&self) -> String {
        serde_json::to_string(&self.env).expect("an env config serialises")
    }

    /// Hands the physics of this run's envs after the first `shares[0]` to helper workers, helper
    /// `h` taking the next `shares[h + 1]` over `buffers[h]` (each serving an `EnvShard` built
    /// from `envPoolJson()` for its envs). Training gives the same bits as on one worker; a
    /// helper that stops answering fails the next slice, naming it. Throws, changing nothing, if
    /// the shares do not add up or a buffer is not an env shard's.
    #[wasm_bindgen(js_name = shareEnvs)]
    pub fn share_envs(&mut self, buffers: js_sys::Array, shares: Vec<u32>) -> Result<(), JsError> {
        let buffers: Vec<js_sys::SharedArrayBuffer> = buffers
            .iter()
            .map(|b| b.dyn_into().map_err(|_| JsError::new("shareEnvs: every buffer must be a SharedArrayBuffer")))
            .collect::<Result<_, _>>()?;
        if shares.len() != buffers.len() + 1 {
            return Err(JsError::new(&format!(
                "shareEnvs: {} shares for this worker and {} helpers",
                shares.len(),
                buffers.len()
            )));
        }
        let counts: Vec<usize> = shares[1..].iter().map(|&n| n as usize).collect();
        let remote = super::shards::SharedEnvs::new(&buffers, counts).map_err(js_err)?;
        let links = remote.links.clone();
        self.inner.env_pool().hand_over(shares[0] as usize, Box::new(remote)).map_err(js_err)?;
        self.helpers = links;
        Ok(())
    }

    /// Scores the current policy as the CLI's periodic evaluations do: one deterministic episode
    /// per seed of `episodes` seeds from `firstSeed` (`selectionSeeds()` for the CLI's), in the
    /// run's env without domain randomisation, the episodes shared with the helpers of
    /// `shareEnvs`. With `stopRule` (`"bound"` or `"likely"`, as `wl train --until-solved
    /// --eval-stop`), it gives up after the first block of episodes after which that rule says
    /// so (`algo::evaluate_in_blocks`); without, it plays them all. Returns `{ returns:
    /// Float64Array (the episodes played, in seed order), mean, solved, stoppedEarly, stoppedBy
    /// (the rule that stopped it, or null), reason (why, or null) }`, `solved` by the core's
    /// rule (a mean ≥ 300 over ≥ 100 episodes). The same numbers on any number of workers.
    /// Throws on a rule it does not know, naming it, and on a policy that acts with a
    /// non-finite action.
    pub fn evaluate(
        &self,
        first_seed: f64,
        episodes: u32,
        stop_rule: Option<String>,
    ) -> Result<js_sys::Object, JsError> {
        let first = seed(first_seed)?;
        let rule = stop_rule.as_deref().map(crate::algo::EvalStop::parse).transpose().map_err(js_err)?;
        let seeds = first..first + episodes as u64;
        let policy = self.inner.policy();
        let (returns, stopped) = crate::algo::evaluate_in_blocks(
            seeds,
            rule,
            |r| *r,
            |block| super::shards::evaluate_shared(&policy, &self.env, block, &self.helpers),
        )
        .map_err(js_err)?;
        let mean = returns.iter().sum::<f64>() / returns.len().max(1) as f64;
        let out = js_sys::Object::new();
        super::set(&out, "returns", Float64Array::from(&returns[..]).into());
        super::set(&out, "mean", mean.into());
        super::set(&out, "solved", crate::algo::solved(returns.len(), mean).into());
        super::set(&out, "stoppedEarly", stopped.is_some().into());
        let (by, reason) = match stopped {
            Some(r) => (JsValue::from_str(r.name()), JsValue::from_str(r.reason())),
            None => (JsValue::NULL, JsValue::NULL),
        };
        super::set(&out, "stoppedBy", by);
        super::set(&out, "reason", reason);
        Ok(out)
    }

    /// How many of the run's envs this worker steps itself (all, unless `shareEnvs` shared them).
    #[wasm_bindgen(getter, js_name = localEnvs)]
    pub fn local_envs(&mut self) -> u32 {
        self.inner.env_pool().local_envs() as u32
    }

    /// Why training stopped, if the run diverged ("diverged at iteration N: … is not finite");
    /// `train` then refuses with the same message.
    #[wasm_bindgen(getter)]
    pub fn diverged(&self) -> Option<String> {
        self.inner.diverged().map(str::to_string)
    }
}
