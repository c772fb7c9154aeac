//! The actor and critic networks of A2C and PPO: described by a serde config, and with their
//! optimisers, one gradient step of either.

use serde::{Deserialize, Serialize};

use crate::knobs::{check_knobs, Knob};
use crate::nn::adam::{add_l2, clip_grad_norm, l2_penalty};
use crate::nn::{init_mlp, Adam, GaussianPolicy, Init, LayerSpec, Mlp};
use crate::random::Rng;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Activation {
    Tanh,
    Relu,
}

/// Normalisation after each hidden linear layer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Norm {
    None,
    /// The study's `BatchNorm1d` as it ran (eval mode): a learned per-feature affine map.
    Affine,
    /// A real batch norm (momentum 0.5 as in the study, ε 1e-5).
    BatchNorm,
}

/// A network's numeric knobs and their ranges.
pub const NET_KNOBS: &[Knob] = &[
    Knob::int("hidden", 1.0, 1024.0, "hidden layer widths").list(1, 4),
    Knob::real("head_gain", 0.0, 10.0, false, true, "scale of the head's initial weights"),
];

/// A multi-layer perceptron: linear → [norm] → activation per hidden layer, then a linear head.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NetConfig {
    /// Hidden widths.
    pub hidden: Vec<usize>,
    pub activation: Activation,
    pub norm: Norm,
    pub init: Init,
    /// The head's initial weights are scaled by this.
    pub head_gain: f32,
}

impl Default for NetConfig {
    /// CleanRL's PPO networks: 64-64 tanh, orthogonal (head gain set per network).
    fn default() -> Self {
        Self {
            hidden: vec![64, 64],
            activation: Activation::Tanh,
            norm: Norm::None,
            init: Init::Orthogonal,
            head_gain: 1.0,
        }
    }
}

impl NetConfig {
    /// Checks [`NET_KNOBS`]; `what` names the network in messages.
    pub fn validate(&self, what: &str) -> Result<(), String> {
        check_knobs(what, NET_KNOBS, self)
    }

    /// The layer list for `inputs → outputs`, with a tanh after the head if `tanh_head`.
    pub fn layers(&self, inputs: usize, outputs: usize, tanh_head: bool) -> Vec<LayerSpec> {
        let mut layers = Vec::new();
        let mut width = inputs;
        for &h in &self.hidden {
            layers.push(LayerSpec::Linear { inputs: width, outputs: h });
            match self.norm {
                Norm::None => {}
                Norm::Affine => layers.push(LayerSpec::Affine { features: h }),
                Norm::BatchNorm => layers.push(LayerSpec::BatchNorm { features: h, momentum: 0.5, eps: 1e-5 }),
            }
            layers.push(match self.activation {
                Activation::Tanh => LayerSpec::Tanh,
                Activation::Relu => LayerSpec::Relu,
            });
            width = h;
        }
        layers.push(LayerSpec::Linear { inputs: width, outputs });
        if tanh_head {
            layers.push(LayerSpec::Tanh);
        }
        layers
    }

    pub fn build(&self, inputs: usize, outputs: usize, tanh_head: bool, rng: &mut Rng) -> Result<Mlp, String> {
        let mut net = Mlp::new(inputs, self.layers(inputs, outputs, tanh_head))?;
        init_mlp(&mut net, self.init, self.head_gain, rng);
        Ok(net)
    }

    pub fn build_policy(
        &self,
        inputs: usize,
        outputs: usize,
        tanh_head: bool,
        init_log_std: f32,
        rng: &mut Rng,
    ) -> Result<GaussianPolicy, String> {
        let mut policy = GaussianPolicy::new(inputs, self.layers(inputs, outputs, tanh_head), init_log_std)?;
        init_mlp(&mut policy.net, self.init, self.head_gain, rng);
        Ok(policy)
    }
}

/// The critic's regression loss on a batch: mean (V(s) − R)² + l2 · Σθ² (the study puts the L2
/// penalty in the loss). Adds its gradient into `critic.grads` (zero them first) and returns
/// the mean squared error.
pub fn value_loss(critic: &mut Mlp, obs: &[f32], returns: &[f32], l2: f32) -> f64 {
    let b = returns.len();
    let v = critic.forward(obs, b).to_vec();
    let mut dv = vec![0.0f32; b];
    let mut mse = 0.0f64;
    for k in 0..b {
        let err = v[k] - returns[k];
        mse += (err as f64).powi(2) / b as f64;
        dv[k] = 2.0 * err / b as f32;
    }
    critic.backward_params(&dv);
    if l2 > 0.0 {
        add_l2(&mut critic.grads, &critic.params, l2);
    }
    mse
}

/// As [`value_loss`], returning (mean squared error, mean squared error + L2 penalty). The
/// penalty is a sum over every parameter, so training (which only reports the error) skips it.
pub fn value_loss_parts(critic: &mut Mlp, obs: &[f32], returns: &[f32], l2: f32) -> (f64, f64) {
    let mse = value_loss(critic, obs, returns, l2);
    (mse, mse + l2_penalty(&critic.params, l2) as f64)
}

/// The two networks and their optimisers.
pub struct Networks {
    pub actor: GaussianPolicy,
    pub critic: Mlp,
    pub actor_opt: Adam,
    pub log_std_opt: Adam,
    pub critic_opt: Adam,
    /// The first quantity of a step that was not finite (a loss or a gradient), if any: the
    /// core stops the run at the end of the iteration with it.
    pub nonfinite: Option<&'static str>,
}

fn all_finite(xs: &[f32]) -> bool {
    xs.iter().all(|x| x.is_finite())
}

impl Networks {
    /// One critic step on mean (V − R)² + l2 · Σθ² over `obs` → `returns`, its gradient norm
    /// clipped to `max_grad_norm` if given; returns the mean squared error.
    pub fn critic_step(&mut self, obs: &[f32], returns: &[f32], l2: f32, max_grad_norm: Option<f32>) -> f64 {
        self.critic.zero_grad();
        let mse = value_loss(&mut self.critic, obs, returns, l2);
        if self.nonfinite.is_none() {
            if !mse.is_finite() {
                self.nonfinite = Some("the value loss");
            } else if !all_finite(&self.critic.grads) {
                self.nonfinite = Some("a critic gradient");
            }
        }
        if let Some(max) = max_grad_norm {
            clip_grad_norm(&mut [&mut self.critic.grads], max);
        }
        self.critic_opt.step(&mut self.critic.params, &self.critic.grads);
        mse
    }

    /// One actor step: `loss` adds its gradient into the policy's (zeroed) gradients, whose
    /// norm is clipped to `max_grad_norm` before Adam steps the weights and the log-std, which
    /// then rises to `min_log_std` wherever it fell below.
    pub fn actor_step<T>(
        &mut self,
        max_grad_norm: f32,
        min_log_std: Option<f32>,
        loss: impl FnOnce(&mut GaussianPolicy) -> T,
    ) -> T {
        self.actor.zero_grad();
        let out = loss(&mut self.actor);
        if self.nonfinite.is_none() && !(all_finite(&self.actor.net.grads) && all_finite(&self.actor.log_std_grad)) {
            self.nonfinite = Some("an actor gradient");
        }
        clip_grad_norm(&mut [&mut self.actor.net.grads, &mut self.actor.log_std_grad], max_grad_norm);
        self.actor_opt.step(&mut self.actor.net.params, &self.actor.net.grads);
        self.log_std_opt.step(&mut self.actor.log_std, &self.actor.log_std_grad);
        if let Some(floor) = min_log_std {
            for l in &mut self.actor.log_std {
                *l = l.max(floor);
            }
        }
        out
    }
}
