use super::kernels::*;
use super::shifts::matmul;
use super::*;
use crate::rng::Rng;

fn gaussian(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = Rng::stream(seed, crate::rng::streams::RESERVOIR);
    (0..n * n).map(|_| rng.normal()).collect()
}

fn relative_gap(n: usize, seed: u64) -> f64 {
    let w = gaussian(n, seed);
    let dense = spectral_radius_dense(&w, n);
    let arnoldi = arnoldi_dominant(&w, n).expect("Arnoldi converges on a Gaussian matrix");
    (arnoldi - dense).abs() / dense
}

#[test]
fn arnoldi_matches_the_dense_schur_result_on_reservoir_draws() {
    // The reservoir's own draws (W before scaling) at several sizes and seeds.
    for (n, seed) in [(160, 1), (200, 2), (300, 3), (400, 1), (600, 1), (600, 2)] {
        let gap = relative_gap(n, seed);
        assert!(gap < 1e-12, "n = {n}, seed {seed}: Arnoldi vs dense relative gap {gap:e}");
    }
}

/// The scheme above 1,000 units, on smaller draws (the same code at any
/// size): it finds the spectral radius of W rounded to `f32`, and that is
/// within a few 1e-9 of W's own.
#[test]
fn the_f32_scheme_finds_the_radius_of_w_rounded_to_f32() {
    for (n, seed) in [(200, 2), (400, 1), (600, 3)] {
        let w = gaussian(n, seed);
        let w32 = rounded_to_f32(&w);
        let fast = arnoldi_with(&w32, n, F32_SCHEME).expect("Arnoldi converges on a Gaussian matrix");
        let of_rounded = spectral_radius_dense(&rounded_widened(&w), n);
        let of_w = spectral_radius_dense(&w, n);
        let gap = (fast - of_rounded).abs() / of_rounded;
        assert!(gap < 1e-10, "n = {n}, seed {seed}: against the rounded W's dense result, gap {gap:e}");
        let gap = (fast - of_w).abs() / of_w;
        assert!(gap < 2e-8, "n = {n}, seed {seed}: against W's own dense result, gap {gap:e}");
    }
}

/// Above 1,000 units `spectral_radius` takes the `f32` scheme, on two cores
/// where there are two: the same bits as the one-core run of that scheme,
/// within 1e-8 of the `f64` scheme's radius of W itself.
#[test]
fn above_a_thousand_units_the_radius_is_that_of_w_rounded_to_f32() {
    let n = F32_ABOVE + 1;
    let w = gaussian(n, 1);
    let w32 = rounded_to_f32(&w);
    let rho = spectral_radius(&w, n);
    let one_core = arnoldi(n, &|x, y| rows(&w32, x, y), F32_SCHEME).expect("converges");
    assert_eq!(rho.to_bits(), one_core.to_bits(), "two cores against one");
    let of_w = arnoldi_with(&w, n, F64_SCHEME).expect("converges");
    let gap = (rho - of_w).abs() / of_w;
    assert!(gap < 1e-8, "against W's own radius: gap {gap:e}");
    assert!(gap > 0.0, "the rounded W is another matrix");
}

#[test]
fn arnoldi_finds_a_dominant_real_eigenvalue_and_a_dominant_pair() {
    let n = 200;
    // Diagonal-plus-small: eigenvalues near 1..n/100 with a known top one.
    let mut w = gaussian(n, 7);
    w.iter_mut().for_each(|x| *x *= 1e-3);
    w[0] += 5.0; // a real eigenvalue near 5 dominates
    let dense = spectral_radius_dense(&w, n);
    let fast = spectral_radius(&w, n);
    assert!((fast - dense).abs() < 1e-12 * dense, "real: {fast} vs {dense}");
    // A rotation block [[0, -3], [3, 0]] dominates: eigenvalues ±3i.
    let mut w = gaussian(n, 8);
    w.iter_mut().for_each(|x| *x *= 1e-3);
    w[1] -= 3.0;
    w[n] += 3.0;
    let dense = spectral_radius_dense(&w, n);
    let fast = spectral_radius(&w, n);
    assert!((fast - dense).abs() < 1e-12 * dense, "pair: {fast} vs {dense}");
    assert!((dense - 3.0).abs() < 0.01);
}

#[test]
fn small_matrices_use_the_dense_result() {
    assert_eq!(spectral_radius(&[0.0, -2.0, 2.0, 0.0], 2), spectral_radius_dense(&[0.0, -2.0, 2.0, 0.0], 2));
    let w = gaussian(100, 1);
    assert_eq!(spectral_radius(&w, 100), spectral_radius_dense(&w, 100));
}

#[test]
fn a_nilpotent_matrix_falls_back_to_the_dense_result() {
    // A shift matrix: the Krylov space is invariant after n steps of
    // nothing, the spectral radius is 0; Arnoldi must not invent one.
    let n = 200;
    let mut w = vec![0.0; n * n];
    for i in 1..n {
        w[i * n + i - 1] = 1.0;
    }
    let rho = spectral_radius(&w, n);
    assert!(rho < 1e-6, "nilpotent: {rho}");
}

/// The fallback finds the radius of W as Arnoldi read it: above 1,000
/// units that of W rounded to `f32` (0.1 I: 0.1 rounded, not 0.1), up to
/// 1,000 that of W itself.
#[test]
fn the_dense_fallback_reads_w_as_arnoldi_does() {
    for (n, want) in [(1000, 0.1), (1001, f64::from(0.1f32))] {
        let mut w = vec![0.0; n * n];
        for i in 0..n {
            w[i * n + i] = 0.1;
        }
        assert_eq!(dense_as_read(&w, n), want, "n = {n}");
    }
}

/// 1,000 units, where the products run on two cores (2,000 units, whose
/// dense reference takes a minute, is checked by `recna bench`).
#[test]
fn arnoldi_matches_dense_at_a_thousand_units() {
    let gap = relative_gap(1000, 1);
    assert!(gap < 1e-12, "n = 1000: gap {gap:e}");
}

/// The first reservoir seed at 1,000 units whose restarts drift (44): its
/// Ritz estimate converges while W itself refuses the Ritz pair (a true
/// residual of 1e-4 to 1e-11, restart after restart), so without a fresh
/// start from the Ritz vector Arnoldi spent its 300 restarts (13,518
/// products, 6 s) and returned None. Seeds 1-43 at 1,000 units need no
/// fresh start. (Its bits are pinned below.)
#[test]
fn arnoldi_starts_afresh_when_w_refuses_a_converged_ritz_pair() {
    let gap = relative_gap(1000, 44);
    assert!(gap < 1e-12, "n = 1000, seed 44: gap {gap:e}");
}

#[test]
fn every_matvec_kernel_sums_each_row_as_dot_does() {
    // Row counts with and without a partial block of 4, lengths with and
    // without a tail past the 8 lanes; every square size through the
    // two-core helper too; W itself and W rounded to f32.
    for (m, n) in [(1, 1), (3, 7), (4, 8), (9, 13), (160, 163), (1001, 1001)] {
        let w: Vec<f64> = gaussian(m.max(n), 7)[..m * n].to_vec();
        let x: Vec<f64> = gaussian(n, 8)[..n].to_vec();
        let w32 = rounded_to_f32(&w);
        // The f32 entries widen exactly: their sums are those of the
        // rounded W in f64.
        let want32: Vec<u64> = rounded_widened(&w).chunks_exact(n).map(|row| dot(row, &x).to_bits()).collect();
        let got32: Vec<u64> = w32.chunks_exact(n).map(|row| dot(row, &x).to_bits()).collect();
        assert_eq!(got32, want32, "dot of f32 entries, {m} x {n}");
        check_kernels(&w, &x, m, n);
        check_kernels(&w32, &x, m, n);
    }
}

/// Every kernel of `T` against [`dot`], bit for bit.
fn check_kernels<T: Entry>(w: &[T], x: &[f64], m: usize, n: usize) {
    let kind = std::any::type_name::<T>();
    let want: Vec<u64> = w.chunks_exact(n).map(|row| dot(row, x).to_bits()).collect();
    let mut y = vec![0.0; m];
    rows_portable(w, x, &mut y);
    assert_eq!(y.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), want, "{kind} portable, {m} x {n}");
    rows(w, x, &mut y);
    assert_eq!(y.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), want, "{kind} widest SIMD, {m} x {n}");
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2.
        unsafe { rows_avx2(w, x, &mut y) };
        assert_eq!(y.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), want, "{kind} AVX2, {m} x {n}");
    }
    if m == n {
        // Twice with one helper: the second product reuses its buffers.
        two_cores::with_two_cores(w, n, |product| {
            for round in 0..2 {
                y.fill(0.0);
                product(x, &mut y);
                let got: Vec<u64> = y.iter().map(|v| v.to_bits()).collect();
                assert_eq!(got, want, "{kind} two cores, {n}, product {round}");
            }
        });
    }
}

/// An m × m upper Hessenberg matrix with Gaussian entries.
fn hessenberg(m: usize, seed: u64) -> DMatrix<f64> {
    let g = gaussian(m, seed);
    DMatrix::from_fn(m, m, |r, c| if r > c + 1 { 0.0 } else { g[r * m + c] })
}

/// The largest |entry| of a − b.
fn max_gap(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).iter().fold(0.0, |g: f64, x| g.max(x.abs()))
}

/// Implicit shifts as a restart applies them: H's own eigenvalues of
/// smaller modulus (real ones and conjugate pairs) on an 80 × 80 H. The
/// result is Qᵀ H Q for an orthogonal Q, exactly Hessenberg, and its leading
/// block keeps the dominant eigenvalue.
#[test]
fn implicit_shifts_are_qr_steps_that_keep_h_hessenberg() {
    let m = 80;
    let h = hessenberg(m, 5);
    let mut ev: Vec<Complex<f64>> =
        nalgebra::linalg::Schur::new(h.clone()).complex_eigenvalues().iter().copied().collect();
    ev.sort_by(|&a, &b| modulus(b).total_cmp(&modulus(a)).then(b.re.total_cmp(&a.re)).then(b.im.total_cmp(&a.im)));
    // Keep 24 (or 25, not to split a pair), as `arnoldi` does.
    let kept = if ev[23].im != 0.0 && (ev[24].conj() - ev[23]).norm() < 1e-12 { 25 } else { 24 };
    assert!(ev[kept..].iter().any(|z| z.im != 0.0) && ev[kept..].iter().any(|z| z.im == 0.0), "real and pair shifts");
    let (hp, q) = shifts::implicit(h.clone(), &ev[kept..]);
    let scale = h.iter().fold(0.0, |g: f64, x| g.max(x.abs()));
    let identity = DMatrix::<f64>::identity(m, m);
    assert!(max_gap(&matmul(&q.transpose(), &q), &identity) < 1e-13, "Q is orthogonal");
    let similar = matmul(&matmul(&q.transpose(), &h), &q);
    let gap = max_gap(&similar, &hp);
    assert!(gap < 1e-12 * scale, "H+ = Qᵀ H Q: gap {gap:e}");
    for c in 0..m {
        for r in c + 2..m {
            assert_eq!(hp[(r, c)], 0.0, "H+ is Hessenberg: ({r}, {c})");
        }
    }
    // The dominant eigenvalue survives in the leading block, which the
    // restart keeps. (Not all the kept ones: with 56 exact shifts the steps
    // are forward unstable and H+[kept, kept − 1] does not vanish, in either
    // way; the dominant one comes out to 1.3e-9 here, and the explicit
    // steps' to 1.3e-7.)
    let block = hp.view((0, 0), (kept, kept)).into_owned();
    let dominant = nalgebra::linalg::Schur::new(block)
        .complex_eigenvalues()
        .iter()
        .copied()
        .fold(Complex::new(0.0, 0.0), |b, z| if modulus(z) > modulus(b) { z } else { b });
    let gap = (dominant - ev[0]).norm() / modulus(ev[0]);
    assert!(gap < 1e-8, "the dominant eigenvalue {} came out as {dominant}: gap {gap:e}", ev[0]);
}

/// A few shifts: Q's first column is p(H) e₁ normalised, up to sign, with
/// p(z) = Π (z − μ) (the defining property of a shifted QR sweep, by which
/// the implicit steps equal the explicit ones).
#[test]
fn implicit_shifts_start_q_at_the_shift_polynomial_applied_to_e1() {
    // m = 3 and 4 reach the edges of the chase's ranges (the last 3 × 3
    // reflector is the first).
    for m in [3, 4, 12] {
        let h = hessenberg(m, 9);
        let shifts = [
            Complex::new(0.5, 1.5),
            Complex::new(0.5, -1.5),
            Complex::new(-1.0, 0.0),
            Complex::new(2.0, 0.0),
            Complex::new(-0.3, 0.7),
            Complex::new(-0.3, -0.7),
        ];
        let (_, q) = shifts::implicit(h.clone(), &shifts);
        // p(H) e₁, one factor at a time: (H − μ) for a real shift, H² − 2 Re μ H + |μ|² for a pair.
        let mut p = DVector::<f64>::zeros(m);
        p[0] = 1.0;
        for mu in [shifts[0], shifts[2], shifts[3], shifts[4]] {
            let hp = &h * &p;
            p = if mu.im != 0.0 { &h * &hp - hp * (2.0 * mu.re) + &p * mu.norm_sqr() } else { hp - &p * mu.re };
        }
        p /= p.norm();
        let sign = if q[(0, 0)] * p[0] < 0.0 { -1.0 } else { 1.0 };
        let gap = (0..m).map(|r| (q[(r, 0)] * sign - p[r]).abs()).fold(0.0, f64::max);
        assert!(gap < 1e-12, "m = {m}: first column of Q against p(H) e1: gap {gap:e}");
    }
}

/// A reflector for entries too small below x₀ for v₀ (their squares at the
/// edge of the subnormals) is the identity, not NaN; an ordinary one maps x
/// to (‖x‖, 0, 0).
#[test]
fn reflectors_map_x_to_its_norm_and_never_make_nan() {
    let mut a = DMatrix::from_column_slice(3, 1, &[3.0, 4.0, 12.0]);
    shifts::Reflector::new(&[3.0, 4.0, 12.0]).rows(&mut a, 0, 0);
    assert!((a[0] - 13.0).abs() < 1e-14 && a[1].abs() < 1e-14 && a[2].abs() < 1e-14, "{a}");
    for x in [[1.0, 2.3e-162, 0.0], [40.0, 1e-161, 1e-170]] {
        let mut a = DMatrix::from_column_slice(3, 1, &x);
        shifts::Reflector::new(&x).rows(&mut a, 0, 0);
        assert!(a.iter().all(|e| e.is_finite()), "{x:?} gave {a}");
        assert_eq!(a[0], x[0]);
    }
}

#[test]
fn matmul_skipping_zero_terms_sums_as_the_full_product_does() {
    // A Hessenberg factor (zeros below the subdiagonal) against a dense one,
    // against the triple loop with every term.
    // Sizes with whole and part tiles, and the Arnoldi basis's 60; a
    // column of zeros.
    for m in [1, 3, 12, 60, 61] {
        let g = gaussian(m, 3);
        let a = DMatrix::from_fn(m, m, |r, c| g[r * m + c]);
        let h = DMatrix::from_fn(m, m, |r, c| if r > c + 1 { 0.0 } else { g[c * m + r] - 0.5 });
        let mut z = h.clone();
        z.column_mut(m / 2).fill(0.0);
        for (x, y) in [(&a, &h), (&h, &a), (&h, &h), (&a, &z)] {
            let got = matmul(x, y);
            for i in 0..m {
                for j in 0..m {
                    let mut s = 0.0;
                    for k in 0..m {
                        s += x[(i, k)] * y[(k, j)];
                    }
                    assert_eq!(got[(i, j)].to_bits(), s.to_bits(), "m = {m}, ({i}, {j})");
                }
            }
        }
    }
}

/// The spectral radius's bits on reservoir draws, pinned: the scale factor,
/// and so W's `f32` bits and every committed result, follow from them, so a
/// faster Arnoldi or matmul must keep every operation's order (values of
/// 2026-12-23; a tiled `matmul` kept them, and was no faster).
#[test]
fn spectral_radius_bits_are_pinned() {
    for (n, seed, bits) in [
        (160, 1, 0x402b_134d_4d0b_ce28u64),
        (200, 2, 0x402d_2ba6_c354_23a9),
        (400, 3, 0x4034_a688_f474_d368),
        (600, 1, 0x4039_1036_4b5a_414c),
        (1000, 4, 0x403f_e4d2_f2d3_ac90),
        // A draw that starts afresh once (values of 2026-12-24).
        (1000, 44, 0x403f_c637_e2b9_9d7e),
        // The f32 scheme (values of 2026-12-24, with implicit shifts and 80
        // vectors).
        (1001, 1, 0x4040_7655_26e3_eb89),
        (1200, 2, 0x4041_bc99_7065_3c87),
    ] {
        let rho = spectral_radius(&gaussian(n, seed), n);
        assert_eq!(rho.to_bits(), bits, "n = {n}, seed {seed}: {rho}");
    }
}

#[test]
fn a_panic_in_a_two_core_run_reaches_the_caller_instead_of_hanging() {
    // The helper spins between products; the calling thread's panic must
    // stop it, or the scope would wait for it for ever.
    let n = 8;
    let w = gaussian(n, 1);
    let message = crate::two_threads::tests::panic_within_20_s(move || {
        two_cores::with_two_cores(&w, n, |product| {
            let mut y = vec![0.0; n];
            product(&vec![1.0; n], &mut y);
            panic!("on purpose, after a product");
        });
    });
    assert!(message.is_some_and(|m| m.contains("on purpose")), "the body's panic is the one raised");
}
