//! A restart's shifts: the unwanted Ritz values applied to the small
//! Hessenberg matrix H as exact shifts, each a QR step H ← Qᵀ H Q, single for
//! a real shift and double for a conjugate pair, with Q accumulated.
//!
//! Two ways, one for each [`super::Scheme`]:
//! - [`explicit`] (up to 1,000 units, kept for its bits): forms the shifted
//!   matrix (H − μ)(H − μ̄), factors it by QR and multiplies out Qᵀ H Q:
//!   O(m³) a shift. Its products leave entries below H's subdiagonal that the
//!   exact arithmetic would not (up to 8e-11 ‖H‖_F seen at 2,000 units), and
//!   it sets them to zero.
//! - [`implicit`] (above 1,000 units): Francis's bulge chase (Golub and Van
//!   Loan, *Matrix Computations*, 4th ed., § 7.5: algorithm 7.5.1 for a pair,
//!   its single-shift analogue with reflectors of two entries for a real
//!   shift): the same step by the implicit Q theorem, with 3 × 3 (or 2 × 2)
//!   reflectors that chase a bulge down H and leave it Hessenberg after each
//!   step, O(m²) a shift. With 80 basis vectors and 56 shifts a restart this
//!   is what makes a larger basis cheap.
//!
//! Both use only correctly rounded operations in a fixed order, so the same
//! bits on every target.

use super::modulus;
use nalgebra::{Complex, DMatrix};

/// One shift of a restart.
#[derive(Clone, Copy, Debug)]
enum Shift {
    Real(f64),
    /// μ and its conjugate, applied together (a real double step).
    Pair(Complex<f64>),
}

/// The shifts in order, conjugate pairs (adjacent, equal to 1e-12) joined.
fn sequence(shifts: &[Complex<f64>]) -> Vec<Shift> {
    let mut out = Vec::with_capacity(shifts.len());
    let mut i = 0;
    while i < shifts.len() {
        let mu = shifts[i];
        if i + 1 < shifts.len() && conjugates(mu, shifts[i + 1]) {
            out.push(Shift::Pair(mu));
            i += 2;
        } else {
            out.push(Shift::Real(mu.re));
            i += 1;
        }
    }
    out
}

/// Whether `b` is `a`'s conjugate (to 1e-12, relative), `a` not real: the
/// pairs that a restart keeps together and that a double step applies.
pub(super) fn conjugates(a: Complex<f64>, b: Complex<f64>) -> bool {
    a.im != 0.0 && modulus(b.conj() - a) <= 1e-12 * modulus(a).max(1.0)
}

/// A B of small dense matrices, each entry summed over k in order (nalgebra's
/// product calls a BLAS kernel that fuses multiply-adds where the CPU has
/// them, and so differs between targets).
///
/// Column by column (nalgebra stores columns): c_j += a_k b_kj for k in
/// order, so each entry still sums its k terms first to last from 0.
pub(super) fn matmul(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    assert_eq!(a.ncols(), b.nrows());
    let (m, n) = (a.nrows(), b.ncols());
    let mut c = DMatrix::<f64>::zeros(m, n);
    for j in 0..n {
        let cj = &mut c.as_mut_slice()[j * m..(j + 1) * m];
        for k in 0..a.ncols() {
            let bkj = b[(k, j)];
            // The Hessenberg factors are half zeros. Skipping an exact zero
            // term gives the same bits: c starts at +0 and never becomes -0
            // (x - x rounds to +0), so adding ±0 changes nothing (finite
            // inputs; a NaN or infinity in `a` would be lost, and the
            // Arnoldi answer is checked against W by its products).
            if bkj == 0.0 {
                continue;
            }
            for (ci, &aik) in cj.iter_mut().zip(&a.as_slice()[k * m..(k + 1) * m]) {
                *ci += aik * bkj;
            }
        }
    }
    c
}

/// Applies `shifts` to the Hessenberg matrix `h` by explicit QR steps,
/// returning Qᵀ H Q and the accumulated Q.
pub(super) fn explicit(mut h: DMatrix<f64>, shifts: &[Complex<f64>]) -> (DMatrix<f64>, DMatrix<f64>) {
    let m = h.nrows();
    let mut q_acc = DMatrix::<f64>::identity(m, m);
    for shift in sequence(shifts) {
        let shifted = match shift {
            Shift::Pair(mu) => {
                // (H − μ)(H − μ̄) = H² − 2 Re μ H + |μ|² I, real.
                let mut m2 = matmul(&h, &h) - &h * (2.0 * mu.re);
                for d in 0..m {
                    m2[(d, d)] += mu.norm_sqr();
                }
                m2
            }
            Shift::Real(mu) => {
                let mut m1 = h.clone();
                for d in 0..m {
                    m1[(d, d)] -= mu;
                }
                m1
            }
        };
        let q = shifted.qr().q();
        h = matmul(&matmul(&q.transpose(), &h), &q);
        // Restore the Hessenberg shape the exact arithmetic would give.
        for c in 0..m {
            for r in (c + 2)..m {
                h[(r, c)] = 0.0;
            }
        }
        q_acc = matmul(&q_acc, &q);
    }
    (h, q_acc)
}

/// Applies `shifts` to the Hessenberg matrix `h` (at least 3 × 3) by
/// implicit (bulge-chasing) QR steps, returning Qᵀ H Q, Hessenberg, and the
/// accumulated Q.
pub(super) fn implicit(mut h: DMatrix<f64>, shifts: &[Complex<f64>]) -> (DMatrix<f64>, DMatrix<f64>) {
    let m = h.nrows();
    assert!(m >= 3, "implicit shifts need a Hessenberg matrix of 3 × 3 or more");
    let mut q = DMatrix::<f64>::identity(m, m);
    for shift in sequence(shifts) {
        match shift {
            Shift::Pair(mu) => {
                // The first column of (H − μ)(H − μ̄) = H² − s H + t I: three
                // entries, the rest zero.
                let (s, t) = (2.0 * mu.re, mu.norm_sqr());
                let mut x = h[(0, 0)] * h[(0, 0)] + h[(0, 1)] * h[(1, 0)] - s * h[(0, 0)] + t;
                let mut y = h[(1, 0)] * (h[(0, 0)] + h[(1, 1)] - s);
                let mut z = h[(1, 0)] * h[(2, 1)];
                for k in 0..m - 2 {
                    let p = Reflector::new(&[x, y, z]);
                    // Rows k..k + 3 from column k − 1 (the bulge's), then
                    // columns k..k + 3 down to row k + 3.
                    p.rows(&mut h, k, k.saturating_sub(1));
                    p.columns(&mut h, k, (k + 4).min(m));
                    p.columns(&mut q, k, m);
                    if k > 0 {
                        // Annihilated by the reflector (to rounding).
                        h[(k + 1, k - 1)] = 0.0;
                        h[(k + 2, k - 1)] = 0.0;
                    }
                    x = h[(k + 1, k)];
                    y = h[(k + 2, k)];
                    if k + 3 < m {
                        z = h[(k + 3, k)];
                    }
                }
                let p = Reflector::new(&[x, y]);
                p.rows(&mut h, m - 2, m - 3);
                p.columns(&mut h, m - 2, m);
                p.columns(&mut q, m - 2, m);
                h[(m - 1, m - 3)] = 0.0;
            }
            Shift::Real(mu) => {
                let mut x = h[(0, 0)] - mu;
                let mut y = h[(1, 0)];
                for k in 0..m - 1 {
                    let p = Reflector::new(&[x, y]);
                    p.rows(&mut h, k, k.saturating_sub(1));
                    p.columns(&mut h, k, (k + 3).min(m));
                    p.columns(&mut q, k, m);
                    if k > 0 {
                        h[(k + 1, k - 1)] = 0.0;
                    }
                    if k + 2 < m {
                        x = h[(k + 1, k)];
                        y = h[(k + 2, k)];
                    }
                }
            }
        }
    }
    (h, q)
}

/// A Householder reflector P = I − τ v vᵀ (v₀ = 1, two or three entries)
/// with P x = (‖x‖, 0, ...) for the x it was made from (Golub and Van Loan,
/// algorithm 5.1.1, Parlett's choice of v₀), or P = I where there is nothing
/// to annihilate.
pub(super) struct Reflector {
    v: [f64; 3],
    len: usize,
    tau: f64,
}

impl Reflector {
    pub(super) fn new(x: &[f64]) -> Reflector {
        let len = x.len();
        let mut v = [0.0; 3];
        v[0] = 1.0;
        let sigma: f64 = x[1..].iter().map(|e| e * e).sum();
        if sigma == 0.0 {
            // Nothing below x₀ to annihilate: P = I.
            return Reflector { v, len, tau: 0.0 };
        }
        let alpha = x[0];
        let norm = (alpha * alpha + sigma).sqrt();
        // v₀ = α − ‖x‖ without cancellation, so P x = +‖x‖ e₁.
        let v0 = if alpha <= 0.0 { alpha - norm } else { -sigma / (alpha + norm) };
        for (vi, xi) in v[1..len].iter_mut().zip(&x[1..]) {
            *vi = xi / v0;
        }
        if !v.iter().all(|vi| vi.is_finite()) {
            // The entries below x₀ are so small next to it (σ at the edge of
            // the subnormals, as a bulge can get once the chase deflates)
            // that v₀ underflows: P = I leaves them, and the chase zeroes
            // them as annihilated.
            return Reflector { v: [1.0, 0.0, 0.0], len, tau: 0.0 };
        }
        Reflector { v, len, tau: 2.0 * v0 * v0 / (sigma + v0 * v0) }
    }

    /// Rows r0..r0 + len of `a`, columns c0.., ← P rows.
    pub(super) fn rows(&self, a: &mut DMatrix<f64>, r0: usize, c0: usize) {
        let v = &self.v[..self.len];
        for c in c0..a.ncols() {
            let mut s = 0.0;
            for (i, vi) in v.iter().enumerate() {
                s += vi * a[(r0 + i, c)];
            }
            s *= self.tau;
            for (i, vi) in v.iter().enumerate() {
                a[(r0 + i, c)] -= s * vi;
            }
        }
    }

    /// Columns c0..c0 + len of `a`, rows ..r1, ← columns P.
    fn columns(&self, a: &mut DMatrix<f64>, c0: usize, r1: usize) {
        let v = &self.v[..self.len];
        for r in 0..r1 {
            let mut s = 0.0;
            for (i, vi) in v.iter().enumerate() {
                s += a[(r, c0 + i)] * vi;
            }
            s *= self.tau;
            for (i, vi) in v.iter().enumerate() {
                a[(r, c0 + i)] -= s * vi;
            }
        }
    }
}
