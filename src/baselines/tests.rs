use super::*;
use crate::dataset::Sample;
use crate::inputs::InputCoding;
use crate::robot::N_SENSORS;

/// Samples with readings drawn from `rng` and the turn given by `f` of them.
fn data(n: usize, seed: u64, f: impl Fn(&[f64; N_SENSORS]) -> f64) -> Dataset {
    let mut rng = Rng::seed_from_u64(seed);
    let samples = (0..n)
        .map(|k| {
            let distance: [f64; N_SENSORS] = std::array::from_fn(|_| rng.uniform());
            Sample::bare(k as u64, (k % 2) as u8, distance, [0.0; N_SENSORS], f(&distance))
        })
        .collect();
    Dataset { samples }
}

fn sample_inputs(s: &Sample) -> [f64; N_INPUTS] {
    input_of(s, InputCoding::PAPER).map(f64::from)
}

#[test]
fn linear_policy_recovers_a_linear_rule() {
    let d = data(2000, 1, |r| 6.0 * r[0] - 3.0 * r[16] + 1.5);
    let p = LinearPolicy::fit(&d, 1e-10).unwrap();
    for s in &d.samples[..50] {
        assert!((p.turn(&sample_inputs(s)) - s.turn_deg).abs() < 1e-6);
    }
    assert!(matches!(LinearPolicy::fit(&data(5, 1, |_| 0.0), 0.0), Err(BaselineError::TooFewSamples(5))));
    assert!(matches!(LinearPolicy::fit(&d, f64::NAN), Err(BaselineError::BadSetting { field: "ridge", .. })));
}

/// The analytic gradient equals central differences of the loss.
#[test]
fn mlp_gradient_matches_finite_differences() {
    let cfg = MlpConfig { hidden: vec![5, 4], ..MlpConfig::new(2, 3) };
    let mut rng = Rng::seed_from_u64(9);
    let mut net = Mlp::new(&cfg, &mut rng);
    for l in &mut net.layers {
        l.b.iter_mut().for_each(|b| *b = 2.0 * rng.uniform() - 1.0);
    }
    let u: Vec<f64> = (0..N_INPUTS).map(|k| (k as f64 * 0.37).sin()).collect();
    let y = 0.3;
    let mut grad = vec![0.0; net.parameters()];
    net.backward(&u, y, &mut grad);
    let loss = |n: &Mlp| 0.5 * (n.forward(&u).last().unwrap()[0] - y).powi(2);
    let mut k = 0;
    for li in 0..net.layers.len() {
        let count = net.layers[li].w.len() + net.layers[li].b.len();
        for p in 0..count {
            let h = 1e-6;
            let mut plus = net.clone();
            let mut minus = net.clone();
            let w = |n: &mut Mlp| -> *mut f64 {
                let l = &mut n.layers[li];
                if p < l.w.len() {
                    &mut l.w[p]
                } else {
                    &mut l.b[p - l.w.len()]
                }
            };
            // SAFETY: each pointer is into its own clone, used at once.
            unsafe {
                *w(&mut plus) += h;
                *w(&mut minus) -= h;
            }
            let numeric = (loss(&plus) - loss(&minus)) / (2.0 * h);
            assert!((numeric - grad[k]).abs() < 1e-7, "parameter {k}: {numeric} vs {}", grad[k]);
            k += 1;
        }
    }
}

/// A nonlinear rule: the MLP fits it far better than the linear policy
/// can, and the same seed gives the same network.
#[test]
fn mlp_learns_a_nonlinear_rule_deterministically() {
    let rule = |r: &[f64; N_SENSORS]| 15.0 * (4.0 * (r[0] - 0.5) * (r[1] - 0.5)).tanh();
    let d = data(3000, 2, rule);
    let cfg = MlpConfig { hidden: vec![16], epochs: 60, learning_rate: 1e-2, ..MlpConfig::new(1, 4) };
    let net = Mlp::fit(&d, &cfg).unwrap();
    let lin = LinearPolicy::fit(&d, 1e-8).unwrap();
    let test = data(500, 3, rule);
    let err = |f: &dyn Fn(&[f64; N_INPUTS]) -> f64| {
        test.samples.iter().map(|s| (f(&sample_inputs(s)) - s.turn_deg).powi(2)).sum::<f64>() / 500.0
    };
    let (mlp_err, lin_err) = (err(&|u| TURN_SCALE_DEG * net.output(u)), err(&|u| lin.turn(u)));
    assert!(mlp_err < 0.2 * lin_err, "MLP {mlp_err} vs linear {lin_err}");
    assert!(net.best_epoch >= 1 && net.held_out_mse.is_finite());
    assert_eq!(Mlp::fit(&d, &cfg).unwrap(), net);
    let other = Mlp::fit(&d, &MlpConfig { seed: 5, ..cfg.clone() }).unwrap();
    assert_ne!(other, net);
    let bad = MlpConfig { hidden: vec![], ..cfg };
    assert!(matches!(Mlp::fit(&d, &bad), Err(BaselineError::BadSetting { field: "hidden", .. })));
}
