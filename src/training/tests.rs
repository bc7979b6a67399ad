use super::*;
use crate::reservoir::ReservoirParams;
use crate::rng::Rng;

/// A small synthetic dataset whose turn is a known function of the inputs.
fn synthetic(n: usize, seed: u64) -> Dataset {
    let mut rng = Rng::seed_from_u64(seed);
    let samples = (0..n)
        .map(|t| {
            let mut distance = [0.0; N_SENSORS];
            let mut colour = [0.0; N_SENSORS];
            for i in 0..N_SENSORS {
                distance[i] = rng.uniform();
                colour[i] = [-1.0, 0.0, 1.0][(rng.next_u64() % 3) as usize];
            }
            let turn = 10.0 * (distance[3] - distance[13]) + 2.0 * colour[8];
            Sample {
                step: t as u64,
                behavior: u8::from(t >= n / 2),
                distance,
                colour,
                turn_deg: turn.clamp(-15.0, 15.0),
                x: 0.0,
                y: 0.0,
                heading_deg: 0.0,
                captured: false,
                collided: false,
            }
        })
        .collect();
    Dataset { samples }
}

/// Least squares by Householder QR on the explicit M, independent of the
/// normal equations.
fn qr_least_squares(reservoir: &Reservoir, data: &Dataset) -> Vec<f64> {
    let n = reservoir.size();
    let rows = data.samples.len();
    let mut m = nalgebra::DMatrix::<f64>::zeros(rows, n + 1);
    let mut y = nalgebra::DVector::<f64>::zeros(rows);
    let mut x = reservoir.zero_state();
    let mut scratch = Vec::new();
    for (t, s) in data.samples.iter().enumerate() {
        reservoir.update(&mut x, &input_of(s), &mut scratch);
        for j in 0..n {
            m[(t, j)] = f64::from(x[j]);
        }
        m[(t, n)] = 1.0;
        y[t] = s.turn_deg / TURN_SCALE_DEG;
    }
    let qr = m.qr();
    let qty = qr.q().transpose() * y;
    let r = qr.r();
    r.solve_upper_triangular(&qty).unwrap().iter().copied().collect()
}

#[test]
fn readout_matches_an_independent_qr_solve() {
    let r = Reservoir::generate(ReservoirParams::recna(40, 11)).unwrap();
    let data = synthetic(3000, 5);
    let (fit, report) = train(&r, &data, &TrainParams { ridge: 0.0, washout: 0, single_thread: false }).unwrap();
    let reference = qr_least_squares(&r, &data);
    let worst = fit.weights.iter().zip(&reference).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    let scale = reference.iter().map(|v| v.abs()).fold(0.0, f64::max);
    assert!(worst < 1e-3 * scale.max(1.0), "worst {worst} scale {scale}");
    assert!(report.nmse > 0.0 && report.nmse < 1.0, "nmse {}", report.nmse);
}

#[test]
fn nmse_from_normal_equations_equals_direct_residuals() {
    let r = Reservoir::generate(ReservoirParams::recna(30, 2)).unwrap();
    let data = synthetic(1000, 6);
    let (fit, report) = train(&r, &data, &TrainParams::default()).unwrap();
    let mut x = r.zero_state();
    let mut scratch = Vec::new();
    let (mut sse, mut ys) = (0.0, Vec::new());
    for s in &data.samples {
        r.update(&mut x, &input_of(s), &mut scratch);
        let pred: f64 = (0..30).map(|j| fit.weights[j] * f64::from(x[j])).sum::<f64>() + fit.weights[30];
        let y = s.turn_deg / TURN_SCALE_DEG;
        sse += (y - pred) * (y - pred);
        ys.push(y);
    }
    let mean = ys.iter().sum::<f64>() / ys.len() as f64;
    let var = ys.iter().map(|y| (y - mean) * (y - mean)).sum::<f64>() / ys.len() as f64;
    let direct = sse / ys.len() as f64 / var;
    assert!((direct - report.nmse).abs() < 1e-6, "direct {direct} vs {}", report.nmse);
}

#[test]
fn fast_fit_agrees_with_the_f64_reference() {
    let r = Reservoir::generate(ReservoirParams::recna(60, 4)).unwrap();
    let data = synthetic(4000, 8);
    let (_, fast) = train(&r, &data, &TrainParams::default()).unwrap();
    let (_, slow) = train_reference_f64(&r, &data, &TrainParams::default()).unwrap();
    assert!((fast.nmse - slow.nmse).abs() < 1e-3, "fast {} slow {}", fast.nmse, slow.nmse);
}

#[test]
fn bad_training_parameters_are_refused() {
    let r = Reservoir::generate(ReservoirParams::recna(10, 1)).unwrap();
    let data = synthetic(50, 1);
    assert!(matches!(
        train(&r, &data, &TrainParams { ridge: -1.0, washout: 0, single_thread: false }),
        Err(TrainError::BadRidge(_))
    ));
    assert!(matches!(
        train(&r, &data, &TrainParams { ridge: 0.0, washout: 50, single_thread: false }),
        Err(TrainError::WashoutTooLong { .. })
    ));
}
