//! The products W v of the spectral radius's Arnoldi method: each row's dot
//! product with v in eight `f64` lanes (multiply, then add, never fused),
//! the lanes reduced in one fixed order, so every kernel (AVX-512, AVX2,
//! portable; four rows at a time where it pays) gives [`dot`]'s bits. W's
//! entries are `f64` or `f32` ([`Entry`]), each widened to `f64` as it is
//! read.

/// An entry type of the W that the products read: `f64` (W itself) or `f32`
/// (W rounded, above [`super::F32_ABOVE`] units). Each entry is widened to `f64`
/// exactly as it is read, so the products' arithmetic is `f64` in both.
pub(super) trait Entry: Copy + Into<f64> + Send + Sync {
    /// Four entries from `p`, widened to `f64`.
    ///
    /// # Safety
    /// The CPU has AVX2, and `p` points at four readable entries.
    #[cfg(target_arch = "x86_64")]
    unsafe fn load4(p: *const Self) -> std::arch::x86_64::__m256d;

    /// Eight entries from `p`, widened to `f64`.
    ///
    /// # Safety
    /// The CPU has AVX-512F, and `p` points at eight readable entries.
    #[cfg(target_arch = "x86_64")]
    unsafe fn load8(p: *const Self) -> std::arch::x86_64::__m512d;
}

#[cfg(target_arch = "x86_64")]
impl Entry for f64 {
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn load4(p: *const f64) -> std::arch::x86_64::__m256d {
        // SAFETY: four readable f64 at p (the caller's contract).
        unsafe { std::arch::x86_64::_mm256_loadu_pd(p) }
    }

    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn load8(p: *const f64) -> std::arch::x86_64::__m512d {
        // SAFETY: eight readable f64 at p (the caller's contract).
        unsafe { std::arch::x86_64::_mm512_loadu_pd(p) }
    }
}

#[cfg(target_arch = "x86_64")]
impl Entry for f32 {
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn load4(p: *const f32) -> std::arch::x86_64::__m256d {
        use std::arch::x86_64::*;
        // SAFETY: four readable f32 at p (the caller's contract); the
        // widening to f64 is exact.
        unsafe { _mm256_cvtps_pd(_mm_loadu_ps(p)) }
    }

    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn load8(p: *const f32) -> std::arch::x86_64::__m512d {
        use std::arch::x86_64::*;
        // SAFETY: eight readable f32 at p (the caller's contract); the
        // widening to f64 is exact.
        unsafe { _mm512_cvtps_pd(_mm256_loadu_ps(p)) }
    }
}

#[cfg(not(target_arch = "x86_64"))]
impl Entry for f64 {}

#[cfg(not(target_arch = "x86_64"))]
impl Entry for f32 {}

/// Dot products of the rows of `w` with `x`, compiled for the widest SIMD
/// the CPU has (the lane layout, and so the bits, are the same in each:
/// [`dot`]'s).
pub(super) fn rows<T: Entry>(w: &[T], x: &[f64], y: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has AVX-512F.
            return unsafe { rows_avx512(w, x, y) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2.
            return unsafe { rows_avx2(w, x, y) };
        }
    }
    rows_portable(w, x, y)
}

/// Rows the x86 kernels sum together: independent add chains that overlap
/// in the pipeline (one chain alone is bound by the add's latency); each
/// row's lanes and sum order are [`dot`]'s.
#[cfg(target_arch = "x86_64")]
const BLOCK_ROWS: usize = 4;

/// Lanes 0-3 in `lo`, 4-7 in `hi` reduced as [`dot`] does, then the tail.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn reduce_lanes<T: Entry>(
    lo: std::arch::x86_64::__m256d,
    hi: std::arch::x86_64::__m256d,
    row_tail: &[T],
    x_tail: &[f64],
) -> f64 {
    use std::arch::x86_64::*;
    // [a0 + a4, a1 + a5, a2 + a6, a3 + a7]
    // SAFETY: a __m256d is four f64 lanes, lane 0 first.
    let t: [f64; 4] = unsafe { std::mem::transmute(_mm256_add_pd(lo, hi)) };
    let mut s = (t[0] + t[1]) + (t[2] + t[3]);
    for (&p, q) in row_tail.iter().zip(x_tail) {
        s += p.into() * q;
    }
    s
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
pub(super) fn rows_avx512<T: Entry>(w: &[T], x: &[f64], y: &mut [f64]) {
    use std::arch::x86_64::*;
    let n = x.len();
    let body = n / 8 * 8;
    assert_eq!(w.len(), n * y.len());
    let blocks = y.len() / BLOCK_ROWS * BLOCK_ROWS;
    for i in (0..blocks).step_by(BLOCK_ROWS) {
        // SAFETY: AVX-512F is enabled for this function; rows i..i + 4 of
        // `w` are inside it (asserted above) and every load reads 8 values
        // at c + 8 <= body <= n of a row or of `x`.
        let acc = unsafe {
            let mut acc = [_mm512_setzero_pd(); BLOCK_ROWS];
            for c in (0..body).step_by(8) {
                let v = _mm512_loadu_pd(x.as_ptr().add(c));
                for (r, a) in acc.iter_mut().enumerate() {
                    *a = _mm512_add_pd(*a, _mm512_mul_pd(T::load8(w.as_ptr().add((i + r) * n + c)), v));
                }
            }
            acc
        };
        for (r, a) in acc.iter().enumerate() {
            let row = &w[(i + r) * n..(i + r + 1) * n];
            y[i + r] =
                reduce_lanes(_mm512_castpd512_pd256(*a), _mm512_extractf64x4_pd(*a, 1), &row[body..], &x[body..]);
        }
    }
    for (row, yi) in w[blocks * n..].chunks_exact(n).zip(y[blocks..].iter_mut()) {
        *yi = dot(row, x);
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub(super) fn rows_avx2<T: Entry>(w: &[T], x: &[f64], y: &mut [f64]) {
    use std::arch::x86_64::*;
    let n = x.len();
    let body = n / 8 * 8;
    assert_eq!(w.len(), n * y.len());
    let blocks = y.len() / BLOCK_ROWS * BLOCK_ROWS;
    for i in (0..blocks).step_by(BLOCK_ROWS) {
        // SAFETY: AVX2 is enabled for this function; rows i..i + 4 of `w`
        // are inside it (asserted above) and every load reads 4 values at
        // c + 8 <= body <= n of a row or of `x`.
        let acc = unsafe {
            let mut acc = [[_mm256_setzero_pd(); 2]; BLOCK_ROWS];
            for c in (0..body).step_by(8) {
                let (v0, v1) = (_mm256_loadu_pd(x.as_ptr().add(c)), _mm256_loadu_pd(x.as_ptr().add(c + 4)));
                for (r, [lo, hi]) in acc.iter_mut().enumerate() {
                    let p = w.as_ptr().add((i + r) * n + c);
                    *lo = _mm256_add_pd(*lo, _mm256_mul_pd(T::load4(p), v0));
                    *hi = _mm256_add_pd(*hi, _mm256_mul_pd(T::load4(p.add(4)), v1));
                }
            }
            acc
        };
        for (r, [lo, hi]) in acc.iter().enumerate() {
            let row = &w[(i + r) * n..(i + r + 1) * n];
            y[i + r] = reduce_lanes(*lo, *hi, &row[body..], &x[body..]);
        }
    }
    for (row, yi) in w[blocks * n..].chunks_exact(n).zip(y[blocks..].iter_mut()) {
        *yi = dot(row, x);
    }
}

/// Four rows at a time: four independent sums (one add chain each would be
/// bound by the add's latency), each row's lanes and order as [`dot`]'s, so
/// the bits are the same as one row at a time.
#[inline(always)]
pub(super) fn rows_portable<T: Entry>(w: &[T], x: &[f64], y: &mut [f64]) {
    let n = x.len();
    let mut blocks = w.chunks_exact(4 * n).zip(y.chunks_exact_mut(4));
    for (block, y4) in &mut blocks {
        let (r0, rest) = block.split_at(n);
        let (r1, rest) = rest.split_at(n);
        let (r2, r3) = rest.split_at(n);
        let mut acc = [[0.0f64; 8]; 4];
        let chunks = n / 8 * 8;
        for c in (0..chunks).step_by(8) {
            let xc = &x[c..c + 8];
            for (a, row) in acc.iter_mut().zip([r0, r1, r2, r3]) {
                let rc = &row[c..c + 8];
                for l in 0..8 {
                    a[l] += rc[l].into() * xc[l];
                }
            }
        }
        for ((yi, a), row) in y4.iter_mut().zip(&acc).zip([r0, r1, r2, r3]) {
            let mut s = ((a[0] + a[4]) + (a[1] + a[5])) + ((a[2] + a[6]) + (a[3] + a[7]));
            for (&p, q) in row[chunks..].iter().zip(&x[chunks..]) {
                s += p.into() * q;
            }
            *yi = s;
        }
    }
    let done = y.len() / 4 * 4;
    for (row, yi) in w[done * n..].chunks_exact(n).zip(y[done..].iter_mut()) {
        *yi = dot(row, x);
    }
}

/// A dot product summed in 8 lanes (multiply, then add), the lanes reduced
/// in a fixed order, then the tail.
#[inline(always)]
pub(super) fn dot<T: Entry>(a: &[T], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for l in 0..8 {
            acc[l] += x[l].into() * y[l];
        }
    }
    let mut s = ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7]));
    for (&x, y) in ra.iter().zip(rb) {
        s += x.into() * y;
    }
    s
}
