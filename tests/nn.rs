#![cfg(not(target_arch = "wasm32"))]
#![allow(clippy::needless_range_loop)] // finite differences probe index by index
//! The MLP against independent oracles: central finite differences for every layer's
//! gradients, closed forms for the Gaussian's log-prob and entropy, hand-computed Adam steps.

use walker_lab::nn::adam::{add_l2, clip_grad_norm, clip_grad_norm_sequential, l2_penalty};
use walker_lab::nn::gaussian::{entropy, log_prob, log_prob_grad, HALF_LN_2PI};
use walker_lab::nn::init::orthogonal;
use walker_lab::random::Rng;

use walker_lab::nn::mlp::CHUNK_ROWS;
use walker_lab::nn::{init_mlp, Adam, GaussianPolicy, Init, LayerSpec, Mlp};

include!("common/gemm_oracle.rs");

#[test]
fn the_matrix_kernel_sums_like_a_naive_loop_bit_for_bit() {
    check_gemm_against_naive_loop();
}

#[test]
fn the_weight_transpose_moves_every_element_to_its_place() {
    check_transpose_against_definition();
}

fn random_vec(rng: &mut Rng, n: usize, scale: f32) -> Vec<f32> {
    (0..n).map(|_| scale * (rng.normal() as f32)).collect()
}

/// L = Σ c ⊙ f(x): its gradient with respect to the output is c.
fn loss(net: &mut Mlp, x: &[f32], batch: usize, c: &[f32]) -> f64 {
    net.forward(x, batch).iter().zip(c).map(|(&y, &c)| y as f64 * c as f64).sum()
}

/// Compares backward's parameter and input gradients with central differences of `loss`.
/// Batch-norm in training mode keeps updating its running statistics during the probes, which
/// does not affect the training-mode output, so the probes stay valid.
fn check_gradients(mut net: Mlp, batch: usize, seed: u64) {
    let mut rng = Rng::new(seed);
    let x = random_vec(&mut rng, batch * net.inputs(), 1.0);
    let c = random_vec(&mut rng, batch * net.outputs(), 1.0);
    net.zero_grad();
    net.forward(&x, batch);
    let dx = net.backward(&c).to_vec();
    let grads = net.grads.clone();
    let eps = 1e-2f32;
    let close = |analytic: f32, numeric: f64, what: &str| {
        let tol = 2e-3 + 2e-2 * numeric.abs();
        assert!((analytic as f64 - numeric).abs() <= tol, "{what}: backward {analytic}, finite difference {numeric}");
    };
    for k in 0..net.params.len() {
        let orig = net.params[k];
        net.params[k] = orig + eps;
        let up = loss(&mut net, &x, batch, &c);
        net.params[k] = orig - eps;
        let down = loss(&mut net, &x, batch, &c);
        net.params[k] = orig;
        close(grads[k], (up - down) / (2.0 * eps as f64), &format!("param {k}"));
    }
    let mut xp = x.clone();
    for k in 0..x.len() {
        xp[k] = x[k] + eps;
        let up = loss(&mut net, &xp, batch, &c);
        xp[k] = x[k] - eps;
        let down = loss(&mut net, &xp, batch, &c);
        xp[k] = x[k];
        close(dx[k], (up - down) / (2.0 * eps as f64), &format!("input {k}"));
    }
}

fn net(inputs: usize, layers: Vec<LayerSpec>, seed: u64) -> Mlp {
    let mut net = Mlp::new(inputs, layers).unwrap();
    init_mlp(&mut net, Init::TorchDefault, 1.0, &mut Rng::new(seed));
    // Non-trivial affine / batch-norm parameters so that γ and β gradients are tested.
    let mut rng = Rng::new(seed + 100);
    for l in 0..net.layers().len() {
        if let LayerSpec::Affine { .. } | LayerSpec::BatchNorm { .. } = net.layers()[l] {
            let range = net.layer_params(l);
            for p in &mut net.params[range] {
                *p += 0.3 * (rng.normal() as f32);
            }
        }
    }
    net
}

/// 3 → 6 with the study's affine "batch norm", tanh, → 2, tanh.
fn affine_layers() -> Vec<LayerSpec> {
    vec![
        LayerSpec::Linear { inputs: 3, outputs: 6 },
        LayerSpec::Affine { features: 6 },
        LayerSpec::Tanh,
        LayerSpec::Linear { inputs: 6, outputs: 2 },
        LayerSpec::Tanh,
    ]
}

/// 3 → 4 with a real batch norm, tanh, → 2.
fn batch_norm_layers() -> Vec<LayerSpec> {
    vec![
        LayerSpec::Linear { inputs: 3, outputs: 4 },
        LayerSpec::BatchNorm { features: 4, momentum: 0.1, eps: 1e-5 },
        LayerSpec::Tanh,
        LayerSpec::Linear { inputs: 4, outputs: 2 },
    ]
}

#[test]
fn linear_and_tanh_gradients_match_finite_differences() {
    let layers =
        vec![LayerSpec::Linear { inputs: 5, outputs: 7 }, LayerSpec::Tanh, LayerSpec::Linear { inputs: 7, outputs: 3 }];
    check_gradients(net(5, layers, 1), 4, 11);
}

#[test]
fn relu_gradients_match_finite_differences() {
    // A probe of ±eps that crosses ReLU's kink breaks the finite difference, so take the first
    // seed whose pre-activations all lie farther than 2·eps from 0 (asserted, not assumed).
    let layers =
        vec![LayerSpec::Linear { inputs: 4, outputs: 6 }, LayerSpec::Relu, LayerSpec::Linear { inputs: 6, outputs: 2 }];
    let batch = 3;
    let seed = (0..100)
        .find(|&seed| {
            let n = net(4, layers.clone(), seed);
            let mut first = Mlp::new(4, vec![layers[0].clone()]).unwrap();
            first.params.copy_from_slice(&n.params[n.layer_params(0)]);
            let x = random_vec(&mut Rng::new(seed + 1000), batch * 4, 1.0);
            first.forward(&x, batch).iter().all(|v| v.abs() > 0.05)
        })
        .expect("some seed keeps clear of the kink");
    check_gradients(net(4, layers, seed), batch, seed + 1000);
}

#[test]
fn the_studys_affine_batch_norm_gradients_match_finite_differences() {
    check_gradients(net(3, affine_layers(), 3), 5, 13);
}

#[test]
fn batch_norm_gradients_match_finite_differences_in_training_and_eval_mode() {
    let train = net(3, batch_norm_layers(), 4);
    check_gradients(train, 6, 14);
    let mut eval = net(3, batch_norm_layers(), 4);
    eval.training = false;
    // Non-trivial running statistics.
    let at = eval.buffers.len() / 2;
    eval.buffers[..at].copy_from_slice(&[0.3, -0.2, 0.1, 0.5]);
    eval.buffers[at..].copy_from_slice(&[0.5, 2.0, 1.5, 0.8]);
    check_gradients(eval, 6, 15);
}

#[test]
fn gradients_over_several_chunks_match_finite_differences() {
    // Two full chunks of CHUNK_ROWS and a short one; a training batch norm keeps one pass.
    let batch = 2 * CHUNK_ROWS + 6;
    let layers =
        vec![LayerSpec::Linear { inputs: 5, outputs: 7 }, LayerSpec::Tanh, LayerSpec::Linear { inputs: 7, outputs: 3 }];
    check_gradients(net(5, layers, 21), batch, 31);
    check_gradients(net(3, affine_layers(), 22), batch, 32);
    check_gradients(net(3, batch_norm_layers(), 23), batch, 33);
}

#[test]
fn a_chunked_pass_is_its_chunks_passes_with_their_gradients_added_in_order() {
    // The oracle: each chunk's rows through a network of their own in one pass (at most
    // CHUNK_ROWS rows, so not chunked), its gradients summed from zero, the sums added in chunk
    // order. Outputs and input gradients must be those rows' bits, parameter gradients the sums'.
    let layers = vec![
        LayerSpec::Linear { inputs: 24, outputs: 64 },
        LayerSpec::Tanh,
        LayerSpec::Linear { inputs: 64, outputs: 64 },
        LayerSpec::Tanh,
        LayerSpec::Linear { inputs: 64, outputs: 4 },
    ];
    let base = net(24, layers, 7);
    let mut rng = Rng::new(8);
    for batch in [CHUNK_ROWS + 1, 4 * CHUNK_ROWS, 5 * CHUNK_ROWS - 3] {
        let x = random_vec(&mut rng, batch * 24, 1.0);
        let dy = random_vec(&mut rng, batch * 4, 1.0);
        let mut whole = base.clone();
        whole.grads.fill(0.5); // backward adds into what is there
        let y = whole.forward(&x, batch).to_vec();
        let dx = whole.backward(&dy).to_vec();
        let (mut y_oracle, mut dx_oracle, mut g_oracle) = (Vec::new(), Vec::new(), vec![0.5f32; base.params.len()]);
        for rows in (0..batch).step_by(CHUNK_ROWS).map(|r| r..batch.min(r + CHUNK_ROWS)) {
            let mut part = base.clone();
            part.zero_grad();
            y_oracle.extend_from_slice(part.forward(&x[rows.start * 24..rows.end * 24], rows.len()));
            dx_oracle.extend_from_slice(part.backward(&dy[rows.start * 4..rows.end * 4]));
            for (g, &p) in g_oracle.iter_mut().zip(&part.grads) {
                *g += p;
            }
        }
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&y), bits(&y_oracle), "outputs, batch {batch}");
        assert_eq!(bits(&dx), bits(&dx_oracle), "input gradients, batch {batch}");
        assert_eq!(bits(&whole.grads), bits(&g_oracle), "parameter gradients, batch {batch}");
        // And the chunks change the gradient's summation order, not its value.
        let mut one_sum = base.clone();
        one_sum.grads.fill(0.5);
        for rows in (0..batch).map(|r| r..r + 1) {
            one_sum.forward(&x[rows.start * 24..rows.end * 24], 1);
            one_sum.backward(&dy[rows.start * 4..rows.end * 4]);
        }
        for (k, (&a, &b)) in whole.grads.iter().zip(&one_sum.grads).enumerate() {
            assert!((a - b).abs() <= 1e-4 * (1.0 + b.abs()), "param {k}: chunked {a}, row by row {b}");
        }
    }
}

#[test]
fn the_studys_affine_batch_norm_is_gamma_x_over_sqrt_one_plus_eps_plus_beta() {
    let mut n = Mlp::new(2, vec![LayerSpec::Affine { features: 2 }]).unwrap();
    n.params.copy_from_slice(&[2.0, -1.0, 0.5, 0.25]);
    let y = n.forward(&[1.0, 3.0], 1).to_vec();
    let s = 1.0 / (1.0f32 + 1e-5).sqrt();
    assert_eq!(y, vec![2.0 * (1.0 * s) + 0.5, -(3.0 * s) + 0.25]);
}

#[test]
fn batch_norm_updates_running_statistics_like_pytorch() {
    // Batch [1, 3] on one feature: mean 2, unbiased variance 2. With momentum 0.5 from (0, 1):
    // running mean 1, running variance 1.5; the output is (x − 2)/√(1 + 1e-5) (biased variance 1).
    let mut n = Mlp::new(1, vec![LayerSpec::BatchNorm { features: 1, momentum: 0.5, eps: 1e-5 }]).unwrap();
    let y = n.forward(&[1.0, 3.0], 2).to_vec();
    assert_eq!(n.buffers, vec![1.0, 1.5]);
    let s = 1.0 / (1.0f32 + 1e-5).sqrt();
    assert_eq!(y, vec![-s, s]);
}

#[test]
fn acting_in_eval_mode_uses_and_keeps_the_running_statistics() {
    // What the training loops act with: the batch is one observation per env, so batch norm
    // must not normalise by it, nor fold it into the running statistics.
    let mut n = Mlp::new(1, vec![LayerSpec::BatchNorm { features: 1, momentum: 0.5, eps: 1e-5 }]).unwrap();
    n.buffers.copy_from_slice(&[1.0, 4.0]);
    let y = n.forward_eval(&[1.0, 3.0], 2).to_vec();
    assert_eq!(n.buffers, vec![1.0, 4.0], "running statistics untouched");
    assert_eq!(y, n.infer(&[1.0, 3.0], 2), "the same as inference");
    assert!(n.training, "training mode restored");
    let s = 1.0 / (4.0f32 + 1e-5).sqrt();
    assert_eq!(y, vec![0.0, 2.0 * s]);
}

#[test]
fn gaussian_log_prob_and_entropy_match_closed_forms() {
    let mean = [0.3f32, -0.7, 0.0, 1.2];
    let log_std = [-1.0f32, -0.5, 0.0, 0.4];
    let action = [0.1f32, -0.2, 0.9, 1.0];
    // log of the product of univariate normal densities, in f64.
    let want: f64 = (0..4)
        .map(|j| {
            let s = (log_std[j] as f64).exp();
            let z = (action[j] as f64 - mean[j] as f64) / s;
            (-(0.5 * z * z)).exp() / (s * (2.0 * std::f64::consts::PI).sqrt())
        })
        .map(f64::ln)
        .sum();
    assert!((log_prob(&mean, &log_std, &action) as f64 - want).abs() < 1e-5);
    // Differential entropy of N(μ, Σ): ½ ln((2πe)^k det Σ).
    let det: f64 = log_std.iter().map(|&l| (2.0 * l as f64).exp()).product();
    let want_h = 0.5 * ((2.0 * std::f64::consts::PI * std::f64::consts::E).powi(4) * det).ln();
    assert!((entropy(&log_std) as f64 - want_h).abs() < 1e-5);
    assert!((HALF_LN_2PI as f64 - 0.5 * (2.0 * std::f64::consts::PI).ln()).abs() < 1e-7);
}

#[test]
fn gaussian_log_prob_gradient_matches_finite_differences() {
    let mean = [0.3f32, -0.7, 0.0];
    let log_std = [-1.0f32, -0.5, 0.2];
    let action = [0.1f32, -0.2, 0.9];
    let (mut dm, mut dl) = ([0.0f32; 3], [0.0f32; 3]);
    log_prob_grad(&mean, &log_std, &action, 1.0, &mut dm, &mut dl);
    let eps = 1e-3;
    for j in 0..3 {
        let (mut up, mut down) = (mean, mean);
        up[j] += eps;
        down[j] -= eps;
        let fd = (log_prob(&up, &log_std, &action) - log_prob(&down, &log_std, &action)) / (2.0 * eps);
        assert!((fd - dm[j]).abs() < 1e-2 * (1.0 + fd.abs()), "mean {j}: {} vs {fd}", dm[j]);
        let (mut up, mut down) = (log_std, log_std);
        up[j] += eps;
        down[j] -= eps;
        let fd = (log_prob(&mean, &up, &action) - log_prob(&mean, &down, &action)) / (2.0 * eps);
        assert!((fd - dl[j]).abs() < 1e-2 * (1.0 + fd.abs()), "log_std {j}: {} vs {fd}", dl[j]);
    }
}

#[test]
fn gaussian_samples_have_the_policys_mean_and_std() {
    let p = GaussianPolicy::new(1, vec![LayerSpec::Linear { inputs: 1, outputs: 2 }], -1.0).unwrap();
    let mut rng = Rng::new(3);
    let n = 100_000;
    let mut out = [0.0f32; 2];
    let (mut s, mut s2) = (0.0f64, 0.0f64);
    for _ in 0..n {
        p.sample(&[0.5, 0.5], &mut rng, &mut out);
        s += out[0] as f64;
        s2 += (out[0] as f64 - 0.5).powi(2);
    }
    let (mean, std) = (s / n as f64, (s2 / n as f64).sqrt());
    assert!((mean - 0.5).abs() < 0.005 && (std - (-1.0f64).exp()).abs() < 0.005, "mean {mean}, std {std}");
}

#[test]
fn adam_takes_the_hand_computed_steps() {
    // Reference: PyTorch's Adam update written out by hand (lr 0.1, β 0.9/0.999, ε 1e-8):
    // step 1 moves each parameter by lr·sign(g); step 2 with g = (0.2, 0.3) gives
    // m̂ = (0.342105, 0.110526), √v̂ = (0.380719, 0.223652), so p = (0.8101425, −1.9494190).
    let mut p = vec![1.0f32, -2.0];
    let mut adam = Adam::new(2, 0.1);
    adam.step(&mut p, &[0.5, -0.1]);
    assert!((p[0] - 0.9).abs() < 1e-6 && (p[1] + 1.9).abs() < 1e-6, "{p:?}");
    adam.step(&mut p, &[0.2, 0.3]);
    assert!((p[0] - 0.810_142_5).abs() < 2e-6 && (p[1] + 1.949_419).abs() < 2e-6, "{p:?}");
    assert_eq!(adam.steps(), 2);
}

#[test]
fn l2_penalty_gradient_is_twice_coef_theta() {
    let params = [1.0f32, -2.0, 0.5];
    let mut g = [0.0f32; 3];
    add_l2(&mut g, &params, 1e-3);
    assert_eq!(g, [2e-3, -4e-3, 1e-3]);
    assert!((l2_penalty(&params, 1e-3) - 5.25e-3).abs() < 1e-9);
}

#[test]
fn clip_grad_norm_scales_to_the_limit_and_only_above_it() {
    let (mut a, mut b) = (vec![3.0f32], vec![4.0f32]);
    let norm = clip_grad_norm(&mut [&mut a, &mut b], 1.0);
    assert_eq!(norm, Some(5.0));
    let after = (a[0] * a[0] + b[0] * b[0]).sqrt();
    assert!((after - 1.0).abs() < 1e-5, "{after}");
    let (mut a, mut b) = (vec![0.3f32], vec![0.4f32]);
    assert_eq!(clip_grad_norm(&mut [&mut a, &mut b], 1.0), None);
    assert_eq!((a[0], b[0]), (0.3, 0.4));
}

/// The lane-summed shortcut must give the sequential sum's bits in every case, above all for
/// norms within rounding of the limit, where only the sequential sum can decide.
#[test]
fn clip_grad_norm_gives_the_sequential_sums_bits_at_and_around_the_limit() {
    let mut rng = Rng::new(11);
    let mut near = 0;
    for trial in 0..400 {
        let len = [1, 7, 16, 33, 20_228][trial % 5];
        let g: Vec<f32> = random_vec(&mut rng, len, 1.0);
        let tail: Vec<f32> = random_vec(&mut rng, 4, 1.0);
        let sq: f64 = g.iter().chain(&tail).map(|&v| (v as f64) * (v as f64)).sum();
        let norm = sq.sqrt() as f32;
        // Limits far below, far above, and within a few ulps of the norm (either side), and
        // within 1e-6 of it, where the additive 1e-6 of PyTorch's coefficient decides.
        let ulps = (trial % 9) as i32 - 4;
        let max_norm = match trial % 4 {
            0 => norm * 0.5,
            1 => norm * 2.0,
            2 => f32::from_bits((norm.to_bits() as i32 + ulps) as u32),
            _ => norm + 1e-6 + ulps as f32 * 1e-7,
        };
        let (mut a1, mut b1) = (g.clone(), tail.clone());
        let (mut a2, mut b2) = (g.clone(), tail.clone());
        let fast = clip_grad_norm(&mut [&mut a1, &mut b1], max_norm);
        let exact = clip_grad_norm_sequential(&mut [&mut a2, &mut b2], max_norm);
        assert_eq!(fast.map(f32::to_bits), exact.map(f32::to_bits), "trial {trial}");
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!((bits(&a1), bits(&b1)), (bits(&a2), bits(&b2)), "trial {trial}");
        near += usize::from(trial % 4 >= 2 && exact.is_some());
    }
    assert!(near > 50, "the near-limit cases must include clipped ones ({near})");
    let mut nan = vec![1.0f32, f32::NAN];
    assert!(clip_grad_norm(&mut [&mut nan], 1.0).is_none(), "a NaN norm does not clip, as before");
}

/// Past t ≈ 16,600 Adam skips a division by the bias correction, which is then exactly 1:
/// the steps must stay PyTorch's formula, bit for bit, on both sides of that point.
#[test]
fn adam_matches_its_formula_bit_for_bit_over_twenty_thousand_steps() {
    let mut rng = Rng::new(3);
    let n = 9;
    let mut adam = Adam::new(n, 1e-3);
    let mut params = random_vec(&mut rng, n, 1.0);
    let mut reference = params.clone();
    let (mut m, mut v) = (vec![0.0f32; n], vec![0.0f32; n]);
    let (mut b1t, mut b2t) = (1.0f64, 1.0f64);
    for t in 1..=20_000 {
        let mut grads = random_vec(&mut rng, n, 0.1);
        grads[0] = 0.0; // a parameter whose gradient is always zero: v decays towards 0
        adam.step(&mut params, &grads);
        b1t *= 0.9f32 as f64;
        b2t *= 0.999f32 as f64;
        let step_size = (1e-3f32 as f64 / (1.0 - b1t)) as f32;
        let bias2_sqrt = (1.0 - b2t).sqrt() as f32;
        for i in 0..n {
            m[i] = 0.9 * m[i] + (1.0 - 0.9) * grads[i];
            v[i] = 0.999 * v[i] + (1.0 - 0.999) * grads[i] * grads[i];
            reference[i] -= step_size * (m[i] / (v[i].sqrt() / bias2_sqrt + 1e-8));
        }
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&params), bits(&reference), "step {t}");
    }
    assert_eq!(((1.0 - b2t).sqrt() as f32), 1.0, "the test must reach the shortcut");
}

#[test]
fn orthogonal_init_gives_orthonormal_rows_or_columns() {
    for (inputs, outputs) in [(24, 8), (8, 24), (16, 16)] {
        let mut w = vec![0.0f32; inputs * outputs];
        orthogonal(&mut w, inputs, outputs, 1.0, &mut Rng::new(5));
        // W is outputs × inputs with W[o][i] = w[i·outputs + o]; the smaller side is orthonormal.
        let (n, m) = (outputs.min(inputs), outputs.max(inputs));
        for a in 0..n {
            for b in 0..n {
                let d: f32 = (0..m)
                    .map(|k| {
                        let (ra, rb) = if outputs <= inputs { ((k, a), (k, b)) } else { ((a, k), (b, k)) };
                        w[ra.0 * outputs + ra.1] * w[rb.0 * outputs + rb.1]
                    })
                    .sum();
                let want = if a == b { 1.0 } else { 0.0 };
                assert!((d - want).abs() < 1e-5, "{inputs}×{outputs}: <{a},{b}> = {d}");
            }
        }
    }
}

#[test]
fn the_same_seed_gives_the_same_weights_and_gradients() {
    let build = || {
        let mut n = Mlp::new(
            24,
            vec![
                LayerSpec::Linear { inputs: 24, outputs: 64 },
                LayerSpec::Tanh,
                LayerSpec::Linear { inputs: 64, outputs: 4 },
            ],
        )
        .unwrap();
        init_mlp(&mut n, Init::Orthogonal, 0.01, &mut Rng::new(9));
        let x = random_vec(&mut Rng::new(10), 8 * 24, 1.0);
        n.forward(&x, 8);
        n.backward_params(&[1.0; 32]);
        n
    };
    let (a, b) = (build(), build());
    assert_eq!(a.params, b.params);
    assert_eq!(a.grads, b.grads);
}

#[test]
fn a_layer_list_that_does_not_fit_is_refused() {
    let e = Mlp::new(3, vec![LayerSpec::Linear { inputs: 4, outputs: 2 }]).unwrap_err();
    assert!(e.contains("expects 4 inputs but receives 3"), "{e}");
    let e = Mlp::new(2, vec![LayerSpec::BatchNorm { features: 2, momentum: 2.0, eps: 1e-5 }]).unwrap_err();
    assert!(e.contains("momentum"), "{e}");
}
