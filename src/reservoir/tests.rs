use super::matvec::*;
use super::*;
use crate::rng::Rng;

#[test]
fn spectral_radius_after_scaling_is_the_target() {
    for (n, seed) in [(50, 1), (100, 2), (200, 3)] {
        let r = Reservoir::generate(ReservoirParams::paper(n, seed)).unwrap();
        let w: Vec<f64> = r.w_rows().concat().iter().map(|&v| f64::from(v)).collect();
        let rho = spectral_radius(&w, n);
        assert!((rho - 0.9).abs() < 1e-6, "n={n}: rho={rho}");
    }
}

#[test]
fn spectral_radius_of_known_matrices() {
    // Rotation by 90 degrees scaled by 2: eigenvalues +-2i.
    assert!((spectral_radius(&[0.0, -2.0, 2.0, 0.0], 2) - 2.0).abs() < 1e-12);
    // Upper triangular: eigenvalues on the diagonal.
    let m = [0.5, 3.0, 1.0, 0.0, -1.5, 2.0, 0.0, 0.0, 0.25];
    assert!((spectral_radius(&m, 3) - 1.5).abs() < 1e-12);
}

#[test]
fn input_weights_follow_the_ternary_distribution() {
    let r = Reservoir::generate(ReservoirParams::paper(400, 5)).unwrap();
    let all: Vec<f32> = r.w_in_rows().concat().into_iter().chain(r.bias().iter().copied()).collect();
    let n = all.len() as f64;
    let neg = all.iter().filter(|&&v| v == -0.2).count() as f64 / n;
    let pos = all.iter().filter(|&&v| v == 0.2).count() as f64 / n;
    let zero = all.iter().filter(|&&v| v == 0.0).count() as f64 / n;
    assert_eq!(neg + pos + zero, 1.0, "only -0.2, 0 and 0.2 occur");
    assert!((neg - 0.1).abs() < 0.01 && (pos - 0.1).abs() < 0.01, "neg {neg} pos {pos}");
}

#[test]
fn behavior_column_has_its_own_scale_and_density() {
    let p = ReservoirParams { behavior_scale: 1.0, behavior_density: 1.0, ..ReservoirParams::paper(300, 9) };
    let r = Reservoir::generate(p).unwrap();
    let col: Vec<f32> = r.w_in_rows().iter().map(|row| row[BEHAVIOR_INPUT]).collect();
    assert!(col.iter().all(|&v| v == 1.0 || v == -1.0));
    let pos = col.iter().filter(|&&v| v > 0.0).count();
    assert!((120..180).contains(&pos), "{pos} positive of 300");
}

#[test]
fn same_seed_same_bits_and_stored_scale_rebuilds() {
    let p = ReservoirParams::recna(120, 42);
    let a = Reservoir::generate(p).unwrap();
    let b = Reservoir::generate(p).unwrap();
    assert_eq!(a.checksum(), b.checksum());
    let c = Reservoir::with_scale(p, a.scale_factor).unwrap();
    assert_eq!(a.checksum(), c.checksum());
    let d = Reservoir::generate(ReservoirParams { seed: 43, ..p }).unwrap();
    assert_ne!(a.checksum(), d.checksum());
}

#[test]
fn state_update_is_deterministic_and_matches_a_scalar_reference() {
    let r = Reservoir::generate(ReservoirParams::recna(37, 3)).unwrap();
    let mut x = r.zero_state();
    let mut scratch = Vec::new();
    let mut reference = vec![0.0f64; 37];
    let w = r.w_rows();
    let w_in = r.w_in_rows();
    for t in 0..50 {
        let mut u = [0.0f32; N_INPUTS];
        for (k, v) in u.iter_mut().enumerate() {
            *v = ((t * 7 + k * 3) % 11) as f32 / 10.0;
        }
        r.update(&mut x, &u, &mut scratch);
        let next: Vec<f64> = (0..37)
            .map(|i| {
                let s: f64 = (0..37).map(|j| f64::from(w[i][j]) * reference[j]).sum::<f64>()
                    + (0..N_INPUTS).map(|k| f64::from(w_in[i][k]) * f64::from(u[k])).sum::<f64>()
                    + f64::from(r.bias()[i]);
                libm::tanh(s)
            })
            .collect();
        reference = next;
        for i in 0..37 {
            assert!((f64::from(x[i]) - reference[i]).abs() < 1e-5, "t={t} i={i}");
        }
    }
    assert!(x[37..].iter().all(|&v| v == 0.0), "padding stays zero");
}

/// Any range of units, whatever its length and start (blocks of 64 and 16
/// units, an overlapping last block, single units), gets the bits of the
/// update written unit by unit: W x in the 16 lanes, the input term summed
/// over the inputs in order, `pre + (term + bias)`, tanh and the leak.
#[test]
fn update_rows_of_any_range_give_the_bits_of_the_unit_by_unit_update() {
    for (n, leak) in [(203, 1.0), (45, 0.7), (9, 0.5)] {
        let r = Reservoir::generate(ReservoirParams { leak_rate: leak, ..ReservoirParams::recna(n, 5) }).unwrap();
        let mut rng = Rng::seed_from_u64(6);
        let mut x = r.zero_state();
        for v in x.iter_mut().take(n) {
            *v = (rng.uniform() * 2.0 - 1.0) as f32;
        }
        let u: [f32; N_INPUTS] = std::array::from_fn(|_| (rng.uniform() * 2.0 - 1.0) as f32);
        let mut pre = vec![0.0f32; n];
        matvec_lanes(&r.w, r.stride, n, &x, &mut pre);
        let w_in = r.w_in_rows();
        let a = leak as f32;
        let want: Vec<f32> = (0..n)
            .map(|i| {
                let term = (0..N_INPUTS).fold(0.0f32, |s, k| s + w_in[i][k] * u[k]);
                let y = tanh_f32(pre[i] + (term + r.bias()[i]));
                if a == 1.0 {
                    y
                } else {
                    (1.0 - a) * x[i] + a * y
                }
            })
            .collect();
        let ranges = [0..n, 0..1, 1..n, 3..n.min(20), n / 2..n, n.saturating_sub(17)..n, 0..n.min(80), 2..n.min(85)];
        for rows in ranges {
            let mut out = vec![f32::NAN; rows.len()];
            let mut scratch = vec![0.0f32; rows.len()];
            r.update_rows(&x, &u, rows.clone(), &mut out, &mut scratch);
            let same = out.iter().zip(&want[rows.clone()]).all(|(a, b)| a.to_bits() == b.to_bits());
            assert!(same, "n = {n}, units {rows:?}");
        }
    }
}

#[test]
fn bad_parameters_are_named() {
    let e = ReservoirParams { spectral_radius: f64::NAN, ..ReservoirParams::paper(10, 1) }.validate().unwrap_err();
    assert_eq!(e.field, "spectral_radius");
    let e = ReservoirParams { leak_rate: 0.0, ..ReservoirParams::paper(10, 1) }.validate().unwrap_err();
    assert_eq!(e.field, "leak_rate");
    let e = ReservoirParams { size: 0, ..ReservoirParams::paper(10, 1) }.validate().unwrap_err();
    assert_eq!(e.field, "size");
    let e = ReservoirParams { input_probability: 0.7, ..ReservoirParams::paper(10, 1) }.validate().unwrap_err();
    assert_eq!(e.field, "input_probability");
    for bad in [f64::NAN, -0.0, 1.5] {
        let e = ReservoirParams { proximity: bad, ..ReservoirParams::paper(10, 1) }.validate().unwrap_err();
        assert_eq!(e.field, "proximity", "{bad}");
    }
    let e = ReservoirParams { proximity: 0.05, distance_cap: 0.35, ..ReservoirParams::paper(10, 1) }.validate();
    assert_eq!(e.unwrap_err().field, "distance_cap", "a proximity coding reads no cap");
}

/// The x86 SIMD kernels and the portable one give the same bits (the wasm
/// kernels are checked in node: `tests/browser/wasm-kernels.test.mjs`).
#[test]
fn simd_and_portable_matvec_agree_bit_for_bit() {
    let r = Reservoir::generate(ReservoirParams::recna(203, 8)).unwrap();
    let mut rng = Rng::seed_from_u64(2);
    let mut x = r.zero_state();
    for v in x.iter_mut().take(203) {
        *v = (rng.uniform() * 2.0 - 1.0) as f32;
    }
    let mut fast = vec![0.0f32; 203];
    let mut portable = vec![0.0f32; 203];
    matvec(&r.w, r.stride, 203, &x, &mut fast);
    matvec_lanes(&r.w, r.stride, 203, &x, &mut portable);
    for i in 0..203 {
        assert_eq!(fast[i].to_bits(), portable[i].to_bits(), "unit {i}");
    }
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        let mut avx2 = vec![0.0f32; 203];
        // SAFETY: AVX2 is present, checked just above.
        unsafe { matvec_avx2(&r.w, r.stride, 203, &x, &mut avx2) };
        assert!(avx2.iter().zip(&portable).all(|(a, b)| a.to_bits() == b.to_bits()));
    }
}

/// The paired kernels give each state exactly the single product's bits, on
/// every SIMD width, and a paired update the bits of two single updates.
#[test]
fn paired_update_gives_the_bits_of_two_single_updates() {
    for (n, leak) in [(203, 1.0), (45, 0.7)] {
        let r = Reservoir::generate(ReservoirParams { leak_rate: leak, ..ReservoirParams::recna(n, 8) }).unwrap();
        let mut rng = Rng::seed_from_u64(3);
        let mut draw = || {
            let mut x = r.zero_state();
            for v in x.iter_mut().take(n) {
                *v = (rng.uniform() * 2.0 - 1.0) as f32;
            }
            x
        };
        let (x0, x1) = (draw(), draw());
        let mut want = [vec![0.0f32; n], vec![0.0f32; n]];
        matvec_lanes(&r.w, r.stride, n, &x0, &mut want[0]);
        matvec_lanes(&r.w, r.stride, n, &x1, &mut want[1]);
        let (mut p0, mut p1) = (vec![0.0f32; n], vec![0.0f32; n]);
        matvec_pair(&r.w, r.stride, n, [&x0, &x1], [&mut p0, &mut p1]);
        assert!(p0.iter().zip(&want[0]).all(|(a, b)| a.to_bits() == b.to_bits()), "n = {n}, first");
        assert!(p1.iter().zip(&want[1]).all(|(a, b)| a.to_bits() == b.to_bits()), "n = {n}, second");
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            let (mut q0, mut q1) = (vec![0.0f32; n], vec![0.0f32; n]);
            // SAFETY: AVX2 is present, checked just above.
            unsafe { matvec_pair_avx2(&r.w, r.stride, n, [&x0, &x1], [&mut q0, &mut q1]) };
            assert!(q0.iter().zip(&want[0]).all(|(a, b)| a.to_bits() == b.to_bits()));
            assert!(q1.iter().zip(&want[1]).all(|(a, b)| a.to_bits() == b.to_bits()));
        }
        let u0: [f32; N_INPUTS] = std::array::from_fn(|k| (k % 5) as f32 / 4.0);
        let u1: [f32; N_INPUTS] = std::array::from_fn(|k| (k % 3) as f32 / 2.0 - 0.5);
        let mut scratch = vec![0.0f32; 2 * n];
        let (mut y0, mut y1) = (vec![0.0f32; n], vec![0.0f32; n]);
        r.update_rows_pair([&r, &r], [&x0, &x1], [&u0, &u1], 0..n, [&mut y0, &mut y1], &mut scratch);
        let (mut s0, mut s1) = (x0.clone(), x1.clone());
        let mut scratch = Vec::new();
        r.update(&mut s0, &u0, &mut scratch);
        r.update(&mut s1, &u1, &mut scratch);
        assert!(y0.iter().zip(&s0).all(|(a, b)| a.to_bits() == b.to_bits()), "n = {n}, update 0");
        assert!(y1.iter().zip(&s1).all(|(a, b)| a.to_bits() == b.to_bits()), "n = {n}, update 1");
    }
}

/// Spectral radius 0 is the memoryless comparison (W = 0): the state is
/// tanh(W_in u + b) of the current input alone, whatever came before; a
/// stored scale of 0 is accepted only with it.
#[test]
fn spectral_radius_zero_has_no_memory() {
    let p = ReservoirParams { spectral_radius: 0.0, ..ReservoirParams::recna(50, 5) };
    let r = Reservoir::generate(p).unwrap();
    assert_eq!(r.scale_factor, 0.0);
    assert!(r.w_rows().iter().flatten().all(|&v| v == 0.0));
    let mut scratch = Vec::new();
    let u = [0.3f32; N_INPUTS];
    let (mut a, mut b) = (r.zero_state(), r.zero_state());
    r.update(&mut a, &u, &mut scratch);
    let other = [0.9f32; N_INPUTS];
    for _ in 0..5 {
        r.update(&mut b, &other, &mut scratch);
    }
    r.update(&mut b, &u, &mut scratch);
    assert_eq!(a, b, "the state forgets everything but the last input");
    assert!(a[..50].iter().any(|&v| v != 0.0));
    assert_eq!(Reservoir::with_scale(p, 0.0).unwrap().checksum(), r.checksum());
    let e = Reservoir::with_scale(ReservoirParams::recna(50, 5), 0.0).unwrap_err();
    assert_eq!(e.field, "scale_factor");
}

/// Four states updated in one pass over W are the bits of four single
/// updates (n = 203 leaves a partial block of rows; 45 a short reservoir),
/// also where two of them are finished by a reservoir with the same W and
/// other input weights (the paper's behaviour column, another leak).
#[test]
fn four_state_update_gives_the_bits_of_four_single_updates() {
    for (n, leak) in [(203, 1.0), (45, 0.7)] {
        let r = Reservoir::generate(ReservoirParams { leak_rate: leak, ..ReservoirParams::recna(n, 9) }).unwrap();
        let paper = Reservoir::generate(ReservoirParams { leak_rate: 0.5, ..ReservoirParams::paper(n, 9) }).unwrap();
        assert!(r.shares_w(&paper) && paper.shares_w(&r), "the behaviour column does not move W");
        assert_ne!(r.w_in_rows(), paper.w_in_rows());
        let fin = [&r, &paper, &r, &paper];
        let mut rng = Rng::seed_from_u64(4);
        let xs: Vec<Vec<f32>> = (0..4)
            .map(|_| {
                let mut x = r.zero_state();
                for v in x.iter_mut().take(n) {
                    *v = (rng.uniform() * 2.0 - 1.0) as f32;
                }
                x
            })
            .collect();
        let us: Vec<[f32; N_INPUTS]> =
            (0..4).map(|s| std::array::from_fn(|k| ((k + 3 * s) % 7) as f32 / 3.0 - 1.0)).collect();
        let mut ys = vec![vec![0.0f32; n]; 4];
        let mut scratch = vec![0.0f32; 4 * n];
        {
            let [y0, y1, y2, y3] = &mut ys[..] else { unreachable!() };
            let x: [&[f32]; 4] = std::array::from_fn(|s| xs[s].as_slice());
            let u: [&[f32; N_INPUTS]; 4] = std::array::from_fn(|s| &us[s]);
            r.update_rows_quad(fin, x, u, 0..n, [y0, y1, y2, y3], &mut scratch);
        }
        let mut one = Vec::new();
        for s in 0..4 {
            let mut want = xs[s].clone();
            fin[s].update(&mut want, &us[s], &mut one);
            assert!(ys[s].iter().zip(&want).all(|(a, b)| a.to_bits() == b.to_bits()), "n = {n}, state {s}");
        }
    }
}

/// W is the same bits when only the input weights' settings differ, and
/// another seed, size or spectral radius is another W.
#[test]
fn shares_w_is_w_and_only_w() {
    let r = Reservoir::generate(ReservoirParams::recna(60, 2)).unwrap();
    let inputs =
        ReservoirParams { input_value: 0.5, target_input: 4.0, distance_cap: 0.35, ..ReservoirParams::paper(60, 2) };
    let same = Reservoir::generate(inputs).unwrap();
    assert!(r.shares_w(&same));
    assert_eq!(r.w_rows(), same.w_rows());
    for other in [
        ReservoirParams::recna(60, 3),
        ReservoirParams::recna(61, 2),
        ReservoirParams { spectral_radius: 0.8, ..ReservoirParams::recna(60, 2) },
    ] {
        assert!(!r.shares_w(&Reservoir::generate(other).unwrap()), "{other:?}");
    }
}

#[test]
fn w_rows_start_on_cache_lines_in_every_clone() {
    for n in [1, 17, 600] {
        let r = Reservoir::generate(ReservoirParams::recna(n, 3)).unwrap();
        let c = r.clone();
        for res in [&r, &c] {
            assert_eq!(res.w.as_ptr() as usize % 64, 0, "n = {n}");
            assert_eq!(res.w.len(), n * res.stride);
            assert_eq!(res.stride % LANES, 0);
        }
        // The clone shares the one copy.
        assert_eq!(r.w.as_ptr(), c.w.as_ptr());
        // The padded rows hold W and zeros.
        let rows = r.w_rows();
        for (padded, row) in r.w.chunks_exact(r.stride).zip(&rows) {
            assert_eq!(&padded[..n], &row[..]);
            assert!(padded[n..].iter().all(|&v| v == 0.0));
        }
    }
}

/// Every four-state kernel the CPU has gives each state the bits of the
/// one-state layout, at sizes in each of the AVX2 kernel's shapes (up to
/// 1,024 units, to 1,536, beyond) and with partial row blocks.
#[test]
fn four_state_kernels_give_the_bits_of_the_lane_layout() {
    let mut rng = Rng::seed_from_u64(12);
    for n in [1usize, 5, 16, 45, 203, 1030, 1541] {
        let stride = n.div_ceil(LANES) * LANES;
        let mut random = |len: usize, width: usize| -> Vec<f32> {
            (0..len).map(|k| if k % stride < width { (rng.uniform() * 2.0 - 1.0) as f32 } else { 0.0 }).collect()
        };
        let w = random(n * stride, n);
        let xs: Vec<Vec<f32>> = (0..4).map(|_| random(stride, n)).collect();
        let x: [&[f32]; 4] = std::array::from_fn(|s| xs[s].as_slice());
        let want: Vec<Vec<f32>> = xs
            .iter()
            .map(|x| {
                let mut o = vec![0.0f32; n];
                matvec_lanes(&w, stride, n, x, &mut o);
                o
            })
            .collect();
        type Quad = fn(&[f32], usize, usize, [&[f32]; 4], [&mut [f32]; 4]);
        let mut kernels: Vec<(&str, Quad)> = vec![("dispatch", matvec_quad)];
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: AVX2 is present, checked just above.
                kernels.push(("avx2", |w, s, n, x, o| unsafe { matvec_quad_avx2(w, s, n, x, o) }));
            }
            if std::arch::is_x86_feature_detected!("avx512f") {
                // SAFETY: AVX-512F is present, checked just above.
                kernels.push(("avx512", |w, s, n, x, o| unsafe { matvec_quad_avx512(w, s, n, x, o) }));
            }
        }
        for (name, kernel) in kernels {
            let mut got = vec![vec![0.0f32; n]; 4];
            let [a, b, c, d] = &mut got[..] else { unreachable!() };
            kernel(&w, stride, n, x, [a, b, c, d]);
            for s in 0..4 {
                assert!(
                    got[s].iter().zip(&want[s]).all(|(p, q)| p.to_bits() == q.to_bits()),
                    "{name}, n = {n}, state {s}"
                );
            }
        }
    }
}
