//! What training reports: one record per finished episode and one per iteration, with
//! CleanRL's metric names (`episodic_return`, `policy_loss`, `value_loss`, `entropy`,
//! `approx_kl`, `clipfrac`, `explained_variance`, `sps`).

use serde::{Deserialize, Serialize};

/// One finished training episode (stochastic policy, exploration on).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    /// 0-based index over the whole run.
    pub episode: u64,
    /// Env steps taken by the run when this episode ended.
    pub global_step: u64,
    /// The iteration this episode was collected in (0-based).
    pub iteration: u64,
    pub episodic_return: f64,
    pub episodic_length: u32,
    /// Ended by a fall or leaving the map (not by the time limit).
    pub terminated: bool,
}

impl EpisodeRecord {
    /// The columns of an episodes CSV (`wl train`'s `episodes.csv`, the page's download).
    pub const CSV_HEADER: &'static str = "episode,global_step,iteration,episodic_return,episodic_length,terminated";

    /// This episode as a CSV row of [`EpisodeRecord::CSV_HEADER`]'s columns (no newline).
    pub fn csv_row(&self) -> String {
        format!(
            "{},{},{},{},{},{}",
            self.episode, self.global_step, self.iteration, self.episodic_return, self.episodic_length, self.terminated
        )
    }
}

/// One iteration: a rollout and the update that followed (for Q-learning, one episode).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct IterationMetrics {
    /// 0-based.
    pub iteration: u64,
    /// Env steps taken by the run at the end of this iteration.
    pub global_step: u64,
    /// Episodes that ended during this iteration, and their returns (the study plots the max).
    pub episodes: u32,
    pub episodic_return_mean: Option<f64>,
    pub episodic_return_max: Option<f64>,
    pub episodic_length_mean: Option<f64>,
    pub policy_loss: Option<f64>,
    pub value_loss: Option<f64>,
    pub entropy: Option<f64>,
    pub approx_kl: Option<f64>,
    pub clipfrac: Option<f64>,
    pub explained_variance: Option<f64>,
    pub learning_rate: f64,
    /// Q-learning: exploration rate and states in the table.
    pub epsilon: Option<f64>,
    pub states: Option<u64>,
    /// Env steps per second of this iteration (collection + update), by the run's clock.
    pub sps: f64,
    /// Seconds since the run started, by the run's clock (0 without one).
    pub wall_time: f64,
    /// Where this iteration's time went, by the run's clock.
    pub timings: Timings,
}

/// Seconds spent per phase (all 0 without a clock).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Timings {
    /// Stepping the environments (physics, lidar, reward) and storing the transitions.
    pub env: f64,
    /// Choosing actions: the policy's forward pass and sampling (Q-learning: table lookups).
    pub policy: f64,
    /// Learning: GAE and the gradient steps (Q-learning: the table update).
    pub update: f64,
}

impl std::ops::AddAssign for Timings {
    fn add_assign(&mut self, o: Self) {
        self.env += o.env;
        self.policy += o.policy;
        self.update += o.update;
    }
}

/// What one call of `train(env_steps)` produced.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TrainReport {
    pub episodes: Vec<EpisodeRecord>,
    pub iterations: Vec<IterationMetrics>,
    /// Env steps taken in this call (a slice can overshoot its budget by less than one step of
    /// every env).
    pub env_steps: u64,
}

impl TrainReport {
    pub fn append(&mut self, other: TrainReport) {
        self.episodes.extend(other.episodes);
        self.iterations.extend(other.iterations);
        self.env_steps += other.env_steps;
    }
}

/// Summary statistics over a finished iteration's episode records.
pub fn episode_stats(records: &[EpisodeRecord]) -> (Option<f64>, Option<f64>, Option<f64>) {
    if records.is_empty() {
        return (None, None, None);
    }
    let n = records.len() as f64;
    let mean = records.iter().map(|r| r.episodic_return).sum::<f64>() / n;
    let max = records.iter().map(|r| r.episodic_return).fold(f64::NEG_INFINITY, f64::max);
    let len = records.iter().map(|r| r.episodic_length as f64).sum::<f64>() / n;
    (Some(mean), Some(max), Some(len))
}

/// A wall clock in seconds, supplied by the edge (`Instant` natively, `performance.now()` in
/// the browser): the core never reads the time itself, and timing never changes a result.
pub type Clock = Box<dyn Fn() -> f64 + Send>;

/// A run's time keeping: its clock, when it and the current iteration started, and where the
/// current iteration's time went. Without a clock every reading is 0.
pub struct RunClock {
    clock: Clock,
    started_at: f64,
    /// (time, env steps) when the current iteration started.
    iteration_started: (f64, u64),
    /// Where this iteration's time went so far.
    pub timings: Timings,
}

impl Default for RunClock {
    fn default() -> Self {
        Self { clock: Box::new(|| 0.0), started_at: 0.0, iteration_started: (0.0, 0), timings: Timings::default() }
    }
}

impl RunClock {
    /// Starts timing with `clock`, the run being at `global_step`.
    pub fn set(&mut self, clock: Clock, global_step: u64) {
        self.started_at = clock();
        self.iteration_started = (self.started_at, global_step);
        self.clock = clock;
    }

    pub fn now(&self) -> f64 {
        (self.clock)()
    }

    /// Ends the current iteration at time `now` and `global_step`: fills in the metrics'
    /// `sps`, `wall_time` and `timings`, and starts the next iteration.
    pub fn end_iteration(&mut self, now: f64, global_step: u64, m: &mut IterationMetrics) {
        let (t0, s0) = self.iteration_started;
        m.sps = if now > t0 { (global_step - s0) as f64 / (now - t0) } else { 0.0 };
        m.wall_time = now - self.started_at;
        m.timings = std::mem::take(&mut self.timings);
        self.iteration_started = (now, global_step);
    }
}
