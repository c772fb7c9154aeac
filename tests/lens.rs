//! The λ lens (`algo::lens`): the batch a trainer keeps is the rollout GAE read, its advantages
//! at any λ match a naive sum of discounted TD errors, the curves over λ behave as the maths
//! says, and keeping the batch changes nothing about training.

use serde_json::json;
use walker_lab::algo::lens::GaeBatch;
use walker_lab::algo::{Algo, AlgoConfig, Preset, Trainer};
use walker_lab::env::EnvConfig;

/// A small PPO run: 4 envs × 32 steps per rollout.
fn small_ppo() -> Trainer {
    let o = json!({ "num_envs": 4, "rollout_steps": 32, "minibatch_size": 32, "epochs": 2 });
    let config = AlgoConfig::from_preset(Algo::Ppo, Preset::Tuned, &o).unwrap();
    Trainer::new(&config, &EnvConfig::default(), 7).unwrap()
}

/// Â_t = Σ_l (γλ)^l δ_{t+l}, summed step by step until the episode or the rollout ends: the
/// definition, written without `compute_gae`'s backward recursion.
fn naive_advantages(b: &GaeBatch, lambda: f32) -> Vec<f32> {
    let (envs, steps) = (b.envs, b.steps());
    let at = |t: usize, e: usize| t * envs + e;
    let delta = |t: usize, e: usize| -> f64 {
        let i = at(t, e);
        let next = if b.terminated[i] {
            0.0
        } else if b.truncated[i] {
            if b.bootstrap_truncation {
                b.truncation_values[i]
            } else {
                0.0
            }
        } else if t + 1 < steps {
            b.values[at(t + 1, e)]
        } else {
            b.last_values[e]
        };
        b.rewards[i] as f64 + b.gamma as f64 * next as f64 - b.values[i] as f64
    };
    let mut out = vec![0.0f32; envs * steps];
    for e in 0..envs {
        for t in 0..steps {
            let (mut sum, mut w) = (0.0f64, 1.0f64);
            for u in t..steps {
                sum += w * delta(u, e);
                let i = at(u, e);
                if b.terminated[i] || b.truncated[i] {
                    break;
                }
                w *= b.gamma as f64 * lambda as f64;
            }
            out[at(t, e)] = sum as f32;
        }
    }
    out
}

#[test]
fn a_kept_batch_is_the_rollout_gae_read_and_its_advantages_match_the_naive_sum() {
    let mut t = small_ppo();
    assert!(t.gae_batch().is_none(), "nothing is kept until asked");
    t.keep_gae_batch(true);
    t.train_until(u64::MAX / 2, 3).unwrap();
    let b = t.gae_batch().expect("a batch after an iteration").clone();
    b.validate().unwrap();
    assert_eq!((b.envs, b.steps(), b.iteration), (4, 32, 2), "the last iteration's rollout");
    assert_eq!(b.lambda, t.config().to_json()["lambda"].as_f64().unwrap() as f32);
    assert!(b.values.iter().all(|v| v.is_finite()), "the critic's values are filled in");
    for lambda in [0.0, 0.5, 0.95, 1.0] {
        let (fast, slow) = (b.advantages(lambda), naive_advantages(&b, lambda));
        for (i, (x, y)) in fast.iter().zip(&slow).enumerate() {
            assert!((x - y).abs() <= 1e-4 * (1.0 + y.abs()), "λ {lambda}, step {i}: {x} vs {y}");
        }
    }
}

#[test]
fn keeping_the_batch_does_not_change_training() {
    let run = |keep: bool| {
        let mut t = small_ppo();
        t.keep_gae_batch(keep);
        t.train_until(u64::MAX / 2, 3).unwrap();
        t.checkpoint(&EnvConfig::default(), 7).unwrap().to_json()
    };
    assert_eq!(run(true), run(false));
}

#[test]
fn q_learning_keeps_no_batch() {
    let config = AlgoConfig::preset(Algo::QLearning, Preset::Paper);
    let mut t = Trainer::new(&config, &EnvConfig::default(), 1).unwrap();
    t.keep_gae_batch(true);
    t.train(200).unwrap();
    assert!(t.gae_batch().is_none());
}

/// A made-up batch: one env, `n` steps of independent rewards ±1, a critic that knows nothing
/// (V = 0), no episode end.
fn ignorant_critic(n: usize) -> GaeBatch {
    let mut rng = walker_lab::random::Rng::new(3);
    let rewards: Vec<f32> = (0..n).map(|_| if rng.uniform01() < 0.5 { 1.0 } else { -1.0 }).collect();
    GaeBatch {
        iteration: 0,
        envs: 1,
        gamma: 0.99,
        lambda: 0.9,
        bootstrap_truncation: true,
        values: vec![0.0; n],
        terminated: vec![false; n],
        truncated: vec![false; n],
        truncation_values: vec![0.0; n],
        last_values: vec![0.0],
        rewards,
    }
}

#[test]
fn the_sweep_shows_variance_growing_with_lambda_and_agreement_with_monte_carlo() {
    let b = ignorant_critic(20_000);
    let lambdas: Vec<f32> = (0..=10).map(|i| i as f32 / 10.0).collect();
    let points = b.sweep(&lambdas);
    // λ = 1 agrees with itself; with V = 0, λ = 0's advantage is the reward alone.
    assert!((points[10].correlation - 1.0).abs() < 1e-9, "{:?}", points[10]);
    assert!((points[0].variance - 1.0).abs() < 0.05, "rewards ±1 have variance ≈ 1: {:?}", points[0]);
    // Summing more discounted rewards of a noisy sequence adds variance.
    for w in points.windows(2) {
        assert!(w[1].variance > w[0].variance, "{:?} then {:?}", w[0], w[1]);
    }
    assert!(points[0].correlation < points[9].correlation, "{:?} vs {:?}", points[0], points[9]);
}

#[test]
fn a_stretch_is_one_envs_series_with_td_errors_at_lambda_zero() {
    let mut t = small_ppo();
    t.keep_gae_batch(true);
    t.train_until(u64::MAX / 2, 1).unwrap();
    let b = t.gae_batch().unwrap();
    let s = b.stretch(2, b.lambda);
    let n = b.steps();
    for series in [&s.rewards, &s.values, &s.td_errors, &s.at_run, &s.at_lambda, &s.monte_carlo] {
        assert_eq!(series.len(), n);
    }
    assert_eq!(s.ended.len(), n);
    assert_eq!(s.at_run, s.at_lambda, "at the run's own λ both are the same");
    let zero = b.advantages(0.0);
    let env2: Vec<f32> = zero.iter().skip(2).step_by(b.envs).copied().collect();
    assert_eq!(s.td_errors, env2);
    assert_ne!(b.stretch(2, 0.0).at_lambda, s.at_run, "another λ gives other advantages");
}

#[test]
fn a_batch_that_does_not_fit_together_is_refused_by_name() {
    let mut b = ignorant_critic(10);
    b.values.pop();
    assert!(b.validate().unwrap_err().contains("values has 9 entries for 10 rewards"));
    let mut b = ignorant_critic(10);
    b.last_values.clear();
    assert!(b.validate().unwrap_err().contains("last_values"));
    let mut b = ignorant_critic(10);
    b.lambda = 1.5;
    assert!(b.validate().unwrap_err().contains("lambda must be in [0, 1], got 1.5"));
    let mut b = ignorant_critic(10);
    b.envs = 3;
    assert!(b.validate().unwrap_err().contains("not a whole number of steps for 3 envs"));
}
