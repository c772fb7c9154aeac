//! Parameter initialisation: the study's N(0, 0.1), PyTorch's default for `nn.Linear`, and
//! orthogonal (as CleanRL and Stable-Baselines3 initialise PPO).

use serde::{Deserialize, Serialize};

use super::mlp::{LayerSpec, Mlp};
use crate::random::Rng;

/// How the linear layers of a network are initialised. Biases start at 0 unless stated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Init {
    /// Weights ~ N(0, 0.1²) (the study's `set_init`, heads included).
    Normal,
    /// PyTorch's `nn.Linear` default: weights and biases ~ U(−1/√fan_in, 1/√fan_in).
    TorchDefault,
    /// Orthogonal weights with gain √2 for hidden layers (CleanRL's `layer_init`).
    Orthogonal,
}

/// Initialises every linear layer of `net`. The last linear layer (the head) has its weights
/// multiplied by `head_gain` (for `Orthogonal`: its gain replaces √2) and its biases zeroed.
pub fn init_mlp(net: &mut Mlp, init: Init, head_gain: f32, rng: &mut Rng) {
    let linears: Vec<usize> =
        (0..net.layers().len()).filter(|&l| matches!(net.layers()[l], LayerSpec::Linear { .. })).collect();
    let Some(&head) = linears.last() else { return };
    for &l in &linears {
        let LayerSpec::Linear { inputs, outputs } = net.layers()[l] else { unreachable!() };
        let range = net.layer_params(l);
        let (w, b) = net.params[range].split_at_mut(inputs * outputs);
        let is_head = l == head;
        match init {
            Init::Normal => {
                w.iter_mut().for_each(|v| *v = 0.1 * rng.normal() as f32);
                b.fill(0.0);
            }
            Init::TorchDefault => {
                let bound = 1.0 / (inputs as f64).sqrt();
                w.iter_mut().for_each(|v| *v = (bound * (2.0 * rng.uniform01() - 1.0)) as f32);
                b.iter_mut().for_each(|v| *v = (bound * (2.0 * rng.uniform01() - 1.0)) as f32);
            }
            Init::Orthogonal => {
                let gain = if is_head { 1.0 } else { std::f32::consts::SQRT_2 };
                orthogonal(w, inputs, outputs, gain, rng);
                b.fill(0.0);
            }
        }
        if is_head {
            w.iter_mut().for_each(|v| *v *= head_gain);
            b.fill(0.0);
        }
    }
}

/// Fills the input-major weights `w[i · outputs + o] = W[o][i]` with a (semi-)orthogonal matrix
/// times `gain`: orthonormal rows if outputs ≤ inputs, orthonormal columns otherwise, from
/// modified Gram–Schmidt on a Gaussian matrix (the QR that `torch.nn.init.orthogonal_` uses;
/// Gram–Schmidt's R has a positive diagonal, so no sign fix is needed).
pub fn orthogonal(w: &mut [f32], inputs: usize, outputs: usize, gain: f32, rng: &mut Rng) {
    let (rows, cols) = (inputs.max(outputs), inputs.min(outputs));
    // q[c][r]: column c of a rows × cols matrix.
    let mut q: Vec<Vec<f64>> = (0..cols).map(|_| (0..rows).map(|_| rng.normal() as f32 as f64).collect()).collect();
    for c in 0..cols {
        let (done, rest) = q.split_at_mut(c);
        let col = &mut rest[0];
        for prev in done.iter() {
            let d: f64 = col.iter().zip(prev).map(|(a, b)| a * b).sum();
            col.iter_mut().zip(prev).for_each(|(a, b)| *a -= d * b);
        }
        let norm = col.iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-12);
        col.iter_mut().for_each(|v| *v /= norm);
    }
    for i in 0..inputs {
        for o in 0..outputs {
            // outputs ≥ inputs: W (outputs × inputs) = Q, column i; else W = Qᵀ, Q being inputs × outputs.
            let v = if outputs >= inputs { q[i][o] } else { q[o][i] };
            w[i * outputs + o] = gain * v as f32;
        }
    }
}
