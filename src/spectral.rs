//! The spectral radius of a dense square matrix: the implicitly restarted
//! Arnoldi method (Sorensen 1992, the algorithm of ARPACK's `dnaupd`) for the
//! eigenvalue of largest modulus, with a dense real Schur decomposition as
//! the reference and the fallback.
//!
//! A reservoir's W is a dense N(0, 1) draw, whose eigenvalues fill a disc
//! (the circular law): the outermost ones are close in modulus, so a power
//! iteration would crawl. Arnoldi's Krylov space finds the edge of the
//! spectrum well; the restarts keep its basis small (m = 60 or 80 vectors)
//! by filtering out the Ritz values of smaller modulus as exact shifts. The
//! answer is accepted only when the Ritz pair's true residual, computed with
//! W as the products read it, is below a tolerance times |λ|. When the Ritz
//! estimate has converged and W refuses the pair, the restarts have drifted
//! (see [`arnoldi`]), and the factorisation starts afresh from the Ritz
//! vector (at most three times; of reservoir seeds 1-30, seven needed one at
//! 2,000 units with [`F64_SCHEME`]; of seeds 1-100 at 1,000 units, two: 44
//! and 81). Otherwise (no convergence within the restart budget) the dense
//! Schur decomposition decides. The cost is a few hundred products W v,
//! O(n²) each, against the O(n³) of a full Schur decomposition: at 2,000
//! units about 30 times fewer flops.
//!
//! Two schemes ([`Scheme`]). Up to 1,000 units, where every committed
//! reservoir is: W's own `f64` entries, 60 vectors, 16 Ritz values kept,
//! explicit shifts and a residual of 1e-13 ([`F64_SCHEME`]). Above: W rounded
//! to `f32`, 80 vectors, 24 kept, implicit shifts and 1e-11 ([`F32_SCHEME`]).
//! The products are bound by reading W (32 MB as `f64` at 2,000 units), and
//! the rounded W is half the bytes; implicit shifts make the larger basis,
//! which needs fewer products, cheap. Both widen every entry to `f64` and sum
//! in `f64`.
//!
//! Everything is deterministic (a fixed start vector, fixed loop orders), so
//! the same matrix gives the same bits on every run and platform.

use nalgebra::{Complex, DMatrix, DVector};

mod kernels;
mod shifts;
mod two_cores;

use kernels::{dot, rows, Entry};

/// Below this size the dense Schur decomposition is as fast and exact.
const DENSE_BELOW: usize = 160;
/// Restart budget before falling back to the dense decomposition.
const MAX_RESTARTS: usize = 300;
/// Fresh factorisations (from the Ritz vector) allowed when a converged
/// Ritz estimate fails the check against W as the products read it; each
/// takes one restart of the `MAX_RESTARTS` budget.
const MAX_FRESH_STARTS: usize = 3;
/// Above this size the products read W rounded to `f32` (see
/// [`F32_SCHEME`]).
const F32_ABOVE: usize = 1000;

/// The Krylov basis, what a restart keeps and how, and when the answer is
/// accepted.
#[derive(Clone, Copy, Debug)]
struct Scheme {
    /// Krylov basis size, m.
    basis: usize,
    /// Ritz values kept at a restart (the other m − kept are the shifts).
    kept: usize,
    /// How the shifts are applied.
    shifts: Shifts,
    /// Accepted relative residual of the dominant Ritz pair.
    tolerance: f64,
}

/// How a restart applies its shifts (see [`shifts`]).
#[derive(Clone, Copy, Debug)]
enum Shifts {
    /// Explicit QR steps, O(m³) a shift.
    Explicit,
    /// Implicit (bulge-chasing) QR steps, O(m²) a shift.
    Implicit,
}

/// Up to [`F32_ABOVE`] units: W's own `f64` entries. Every committed
/// reservoir is in this range, and its bits are pinned (the tests).
const F64_SCHEME: Scheme = Scheme { basis: 60, kept: 16, shifts: Shifts::Explicit, tolerance: 1e-13 };

/// Above [`F32_ABOVE`] units: the spectral radius of W rounded to `f32`, the
/// precision the reservoir runs at, which halves the bytes each product
/// reads. Against W's own (over reservoir seeds 1-30 at 2,000 units) it
/// differs by up to 4.9e-9, relative, about what rounding the scaled W to
/// `f32` for the run does anyway (`recna bench` prints that W's radius), so a
/// residual of 1e-11 is close enough. Implicit shifts make a restart's dense
/// work O(m²) a shift, so a larger basis pays: 80 vectors, 24 kept (chosen
/// on those seeds: 658 products on average and 866 at most, against 895 and
/// 2,191 with [`F64_SCHEME`]'s settings on the rounded W; the speed log has
/// the sweep).
const F32_SCHEME: Scheme = Scheme { basis: 80, kept: 24, shifts: Shifts::Implicit, tolerance: 1e-11 };
/// From this size the products run on two cores (where there are two).
const TWO_CORES_FROM: usize = 1000;

/// Largest |eigenvalue| of a square row-major matrix, from its real Schur
/// form (O(n³); the reference).
pub fn spectral_radius_dense(w: &[f64], n: usize) -> f64 {
    let m = DMatrix::from_row_slice(n, n, w);
    let schur = nalgebra::linalg::Schur::new(m);
    schur.complex_eigenvalues().iter().map(|&z| modulus(z)).fold(0.0, f64::max)
}

/// Largest |eigenvalue| of a square row-major matrix `w` (n × n): implicitly
/// restarted Arnoldi from n = 160 up, the dense Schur form below 160 or when
/// Arnoldi does not converge. Above 1,000 units both find that of `w`
/// rounded to `f32`, within a few 1e-9 of `w`'s own (`F32_SCHEME`'s doc).
pub fn spectral_radius(w: &[f64], n: usize) -> f64 {
    assert_eq!(w.len(), n * n, "spectral_radius: w must be n × n");
    if n < DENSE_BELOW {
        return spectral_radius_dense(w, n);
    }
    match arnoldi_dominant(w, n) {
        Some(rho) => rho,
        None => dense_as_read(w, n),
    }
}

/// The dense spectral radius of W as Arnoldi's products read it: above
/// [`F32_ABOVE`] units, `w` rounded to `f32`.
fn dense_as_read(w: &[f64], n: usize) -> f64 {
    if n > F32_ABOVE {
        spectral_radius_dense(&rounded_widened(w), n)
    } else {
        spectral_radius_dense(w, n)
    }
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// The Arnoldi factorisation W V_j = V_j H_j + f e_jᵀ, grown column by
/// column; `v` holds the basis vectors (each of length n).
struct Factorisation<'a> {
    /// y = W x.
    product: &'a dyn Fn(&[f64], &mut [f64]),
    n: usize,
    v: Vec<Vec<f64>>,
    /// H, m × m (upper Hessenberg; m is the scheme's basis).
    h: DMatrix<f64>,
    /// The residual f (orthogonal to every column of V).
    f: Vec<f64>,
}

impl<'a> Factorisation<'a> {
    /// The empty factorisation of W (its `product`) from the direction of
    /// `start`, for a basis of `m` vectors.
    fn start(product: &'a dyn Fn(&[f64], &mut [f64]), mut start: Vec<f64>, m: usize) -> Self {
        let n = start.len();
        let s = norm(&start);
        start.iter_mut().for_each(|x| *x /= s);
        Factorisation { product, n, v: vec![start], h: DMatrix::zeros(m, m), f: vec![0.0; n] }
    }

    /// Extends the factorisation from `from` to m columns: classical
    /// Gram-Schmidt with one reorthogonalisation (DGKS). Returns false on an
    /// exact invariant subspace with no usable next vector (left to the
    /// dense fallback).
    fn extend(&mut self, from: usize) -> bool {
        let n = self.n;
        let mut wv = vec![0.0; n];
        for j in from..self.h.ncols() {
            let beta = norm(&self.f);
            if j > 0 {
                if !(beta > 0.0 && beta.is_finite()) {
                    return false;
                }
                self.h[(j, j - 1)] = beta;
                let next: Vec<f64> = self.f.iter().map(|x| x / beta).collect();
                if self.v.len() > j {
                    self.v[j] = next;
                } else {
                    self.v.push(next);
                }
            }
            (self.product)(&self.v[j], &mut wv);
            self.f.copy_from_slice(&wv);
            for pass in 0..2 {
                for i in 0..=j {
                    let c = dot(&self.v[i], &self.f);
                    for (fk, vk) in self.f.iter_mut().zip(&self.v[i]) {
                        *fk -= c * vk;
                    }
                    if pass == 0 {
                        self.h[(i, j)] = c;
                    } else {
                        self.h[(i, j)] += c;
                    }
                }
            }
        }
        true
    }
}

/// The dominant eigenvalue's modulus by implicitly restarted Arnoldi, or
/// None when it does not converge within the budget. From
/// [`TWO_CORES_FROM`] units on two cores (not on wasm, which has no threads
/// here): each product's rows are split between the calling thread and a
/// helper (each row's sum is the same either way, so the bits do not depend
/// on the split).
fn arnoldi_dominant(w: &[f64], n: usize) -> Option<f64> {
    assert_eq!(w.len(), n * n, "arnoldi_dominant: w must be n × n");
    if n > F32_ABOVE {
        arnoldi_with(&rounded_to_f32(w), n, F32_SCHEME)
    } else {
        arnoldi_with(w, n, F64_SCHEME)
    }
}

/// W rounded to `f32`, as the products above [`F32_ABOVE`] units read it.
fn rounded_to_f32(w: &[f64]) -> Vec<f32> {
    w.iter().map(|&v| v as f32).collect()
}

/// `w` rounded to `f32` and widened back (exactly): the matrix the products
/// above [`F32_ABOVE`] units read, as `f64`.
fn rounded_widened(w: &[f64]) -> Vec<f64> {
    rounded_to_f32(w).into_iter().map(f64::from).collect()
}

/// [`arnoldi`] on the products of `w` (on two cores from
/// [`TWO_CORES_FROM`] units, where there are two).
fn arnoldi_with<T: Entry>(w: &[T], n: usize, scheme: Scheme) -> Option<f64> {
    if n >= TWO_CORES_FROM && crate::two_threads::two_cores_available() {
        two_cores::with_two_cores(w, n, |product| arnoldi(n, product, scheme))
    } else {
        arnoldi(n, &|x, y| rows(w, x, y), scheme)
    }
}

/// [`arnoldi_dominant`] with W given by its `product` y = W x.
///
/// When the Ritz estimate has converged and W refuses the Ritz pair, the
/// restarts have drifted (the comment at the check says how), and the
/// factorisation starts afresh from the Ritz vector.
fn arnoldi(n: usize, product: &dyn Fn(&[f64], &mut [f64]), scheme: Scheme) -> Option<f64> {
    // A fixed, dense start vector (no zero entries, no structure).
    let start: Vec<f64> = (0..n).map(|i| 1.0 + 0.5 * libm::sin(1.0 + i as f64 * 0.618_033_988_749_895)).collect();
    let m = scheme.basis;
    let mut fac = Factorisation::start(product, start, m);
    let mut from = 0;
    let mut fresh_starts = 0;
    for _ in 0..MAX_RESTARTS {
        if !fac.extend(from) {
            return None;
        }
        let beta = norm(&fac.f);
        let hm = fac.h.clone();
        let mut ritz: Vec<Complex<f64>> =
            nalgebra::linalg::Schur::new(hm.clone()).complex_eigenvalues().iter().copied().collect();
        // Largest modulus first; ties broken by the real, then imaginary part.
        ritz.sort_by(|&a, &b| {
            modulus(b).total_cmp(&modulus(a)).then(b.re.total_cmp(&a.re)).then(b.im.total_cmp(&a.im))
        });
        let top = ritz[0];
        let y = eigenvector(&hm, top)?;
        // Ritz estimate: |β| |e_mᵀ y| with ‖y‖ = 1.
        let estimate = beta * modulus(y[m - 1]);
        if estimate <= scheme.tolerance * modulus(top) {
            let (xr, xi) = ritz_vector(&fac, &y);
            if true_residual_ok(&fac, &xr, &xi, top, scheme.tolerance) {
                return Some(modulus(top));
            }
            // The estimate trusts W V = V H + f eᵀ, and W itself says that
            // relation has drifted. With explicit shifts (up to 1,000 units)
            // a restart's QR steps (on (H − μ)(H − μ̄) for a pair) leave
            // entries below H's subdiagonal that are not rounding noise (up
            // to 8e-11 ‖H‖_F seen at 2,000 units), and dropping them puts an
            // error into the kept columns that every later restart carries
            // (with implicit shifts no draw of seeds 1-60 at 2,000 units has
            // come here; the path stays for any that would). Restarting with
            // shifts again would go on from the same error (300 restarts,
            // then the dense fallback); a fresh factorisation from the Ritz
            // vector (either real part of a pair's: both lie in its
            // invariant subspace) has no error and starts near the answer.
            if fresh_starts == MAX_FRESH_STARTS {
                return None;
            }
            fresh_starts += 1;
            fac = Factorisation::start(product, if norm(&xi) > norm(&xr) { xi } else { xr }, m);
            from = 0;
            continue;
        }
        // Keep the `scheme.kept` largest Ritz values; a conjugate pair is not
        // split.
        let mut kept = scheme.kept;
        if shifts::conjugates(ritz[kept - 1], ritz[kept]) {
            kept += 1;
        }
        let (h_new, q) = match scheme.shifts {
            Shifts::Explicit => shifts::explicit(hm, &ritz[kept..]),
            Shifts::Implicit => shifts::implicit(hm, &ritz[kept..]),
        };
        // V_k ← V_m Q[:, :k]; f ← v_{k+1} h+_{k+1,k} + f q_{m,k}.
        let mut v_new = vec![vec![0.0; n]; kept + 1];
        for (c, vc) in v_new.iter_mut().enumerate() {
            for (r, vr) in fac.v.iter().enumerate().take(m) {
                let qrc = q[(r, c)];
                for (a, b) in vc.iter_mut().zip(vr) {
                    *a += qrc * b;
                }
            }
        }
        let sub = h_new[(kept, kept - 1)];
        let tail = q[(m - 1, kept - 1)];
        let next = v_new.pop().expect("kept + 1 vectors");
        for (fk, nk) in fac.f.iter_mut().zip(&next) {
            *fk = nk * sub + *fk * tail;
        }
        fac.v.truncate(kept);
        for (dst, src) in fac.v.iter_mut().zip(v_new) {
            *dst = src;
        }
        fac.h.fill(0.0);
        for c in 0..kept {
            for r in 0..=(c + 1).min(kept - 1) {
                fac.h[(r, c)] = h_new[(r, c)];
            }
        }
        from = kept;
    }
    None
}

/// A unit eigenvector of the small matrix `h` for its eigenvalue `lambda`,
/// by two steps of inverse iteration with a slightly perturbed shift.
fn eigenvector(h: &DMatrix<f64>, lambda: Complex<f64>) -> Option<DVector<Complex<f64>>> {
    let m = h.nrows();
    let shift = lambda * Complex::new(1.0 + 1e-10, 1e-10);
    let a = DMatrix::from_fn(m, m, |r, c| {
        Complex::new(h[(r, c)], 0.0) - if r == c { shift } else { Complex::new(0.0, 0.0) }
    });
    let lu = a.lu();
    let mut y = DVector::from_element(m, Complex::new(1.0, 0.0));
    for _ in 0..3 {
        y = lu.solve(&y)?;
        let s = y.norm();
        if !(s.is_finite() && s > 0.0) {
            return None;
        }
        y /= Complex::new(s, 0.0);
    }
    Some(y)
}

/// The Ritz vector V y, as its real and imaginary parts.
fn ritz_vector(fac: &Factorisation, y: &DVector<Complex<f64>>) -> (Vec<f64>, Vec<f64>) {
    let n = fac.n;
    let (mut xr, mut xi) = (vec![0.0; n], vec![0.0; n]);
    for (j, vj) in fac.v.iter().enumerate() {
        for ((a, b), v) in xr.iter_mut().zip(xi.iter_mut()).zip(vj) {
            *a += y[j].re * v;
            *b += y[j].im * v;
        }
    }
    (xr, xi)
}

/// Checks the Ritz pair (λ, x = xr + i xi) against W as the products read it:
/// ‖W x − λ x‖ ≤ 2 tolerance |λ| ‖x‖.
fn true_residual_ok(fac: &Factorisation, xr: &[f64], xi: &[f64], lambda: Complex<f64>, tolerance: f64) -> bool {
    let n = fac.n;
    let (mut wr, mut wi) = (vec![0.0; n], vec![0.0; n]);
    (fac.product)(xr, &mut wr);
    (fac.product)(xi, &mut wi);
    let mut r2 = 0.0;
    let mut x2 = 0.0;
    for k in 0..n {
        let rr = wr[k] - (lambda.re * xr[k] - lambda.im * xi[k]);
        let ri = wi[k] - (lambda.re * xi[k] + lambda.im * xr[k]);
        r2 += rr * rr + ri * ri;
        x2 += xr[k] * xr[k] + xi[k] * xi[k];
    }
    r2.sqrt() <= 2.0 * tolerance * modulus(lambda) * x2.sqrt()
}

/// |z| as √(re² + im²): correctly rounded operations only, so the same bits
/// on every target (`Complex::norm` calls the platform's `hypot`, which
/// glibc and wasm's libm round differently). The moduli here are O(1).
fn modulus(z: Complex<f64>) -> f64 {
    (z.re * z.re + z.im * z.im).sqrt()
}

#[cfg(test)]
mod tests;
