//! The reservoir's matrix-vector products, W x for one state or for two
//! or four at once, in a fixed layout of 16 lanes: each row's products are
//! summed lane by lane over 16-float chunks (multiply, then add: never
//! fused) and the lanes reduced pairwise in a fixed order. The AVX-512,
//! AVX2, wasm simd128 and portable kernels follow that layout exactly, so
//! every one gives the same bits.

use super::LANES;

/// `out[i] = sum_j w[i, j] x[j]` over padded rows, in 16 fixed lanes.
#[inline(always)]
pub(super) fn matvec_lanes(w: &[f32], stride: usize, n: usize, x: &[f32], out: &mut [f32]) {
    let x = &x[..stride];
    for (i, o) in out.iter_mut().enumerate().take(n) {
        let row = &w[i * stride..(i + 1) * stride];
        let mut acc = [0.0f32; LANES];
        for (rc, xc) in row.chunks_exact(LANES).zip(x.chunks_exact(LANES)) {
            let rc: &[f32; LANES] = rc.try_into().expect("exact chunk");
            let xc: &[f32; LANES] = xc.try_into().expect("exact chunk");
            acc = lanes_mul_add(acc, rc, xc);
        }
        *o = reduce_lanes(&acc);
    }
}

/// acc + a * b lane by lane (two roundings, never fused).
#[inline(always)]
fn lanes_mul_add(acc: [f32; LANES], a: &[f32; LANES], b: &[f32; LANES]) -> [f32; LANES] {
    let mut p = [0.0f32; LANES];
    for k in 0..LANES {
        p[k] = acc[k] + a[k] * b[k];
    }
    p
}

/// Pairwise sum of the 16 lanes in a fixed order.
#[inline(always)]
fn reduce_lanes(acc: &[f32; LANES]) -> f32 {
    let mut a8 = [0.0f32; 8];
    for k in 0..8 {
        a8[k] = acc[k] + acc[k + 8];
    }
    let a4 = [a8[0] + a8[4], a8[1] + a8[5], a8[2] + a8[6], a8[3] + a8[7]];
    (a4[0] + a4[2]) + (a4[1] + a4[3])
}

/// The row loop of the blocked kernels: checks that `w` holds `n` rows of
/// `stride` floats and each state and output its length, then `rows(i)`
/// sums rows `i..i + R` for each of the `S` states, `row(i)` row `i` alone
/// (the last `n mod R` rows), only ever for rows below `n`; the sums go to
/// `out`. Inlined into each kernel, so that the closures compile with the
/// kernel's SIMD.
#[cfg(any(target_arch = "x86_64", all(target_arch = "wasm32", target_feature = "simd128")))]
#[inline(always)]
fn store_row_blocks<const R: usize, const S: usize>(
    (w, stride, n): (&[f32], usize, usize),
    x: &[&[f32]; S],
    out: &mut [&mut [f32]; S],
    mut rows: impl FnMut(usize) -> [[f32; S]; R],
    mut row: impl FnMut(usize) -> [f32; S],
) {
    assert!(w.len() >= n * stride && stride.is_multiple_of(LANES));
    assert!(x.iter().all(|x| x.len() >= stride) && out.iter().all(|o| o.len() >= n));
    let mut i = 0;
    while i + R <= n {
        for (r, sums) in rows(i).iter().enumerate() {
            for (o, &v) in out.iter_mut().zip(sums) {
                o[i + r] = v;
            }
        }
        i += R;
    }
    for i in i..n {
        for (o, &v) in out.iter_mut().zip(&row(i)) {
            o[i] = v;
        }
    }
}

/// Rows the AVX-512 kernels process together, so that their independent
/// accumulator chains overlap in the pipeline (a row's own sum order is
/// unchanged): 4 for one state (bound by streaming W), 8 for a pair (16
/// accumulators of the 32 registers; measured best of 2, 4, 8 and 12).
#[cfg(target_arch = "x86_64")]
const SINGLE_ROWS: usize = 4;
#[cfg(target_arch = "x86_64")]
const PAIR_ROWS: usize = 8;

/// [`reduce_lanes`] of lanes 0-7 in `lo` and 8-15 in `hi`, in registers: the
/// same additions in the same order.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn reduce_halves(lo: std::arch::x86_64::__m256, hi: std::arch::x86_64::__m256) -> f32 {
    use std::arch::x86_64::*;
    let a8 = _mm256_add_ps(lo, hi);
    let a4 = _mm_add_ps(_mm256_castps256_ps128(a8), _mm256_extractf128_ps(a8, 1));
    // [a4[0] + a4[2], a4[1] + a4[3], ..], then the sum of those two.
    let a2 = _mm_add_ps(a4, _mm_movehl_ps(a4, a4));
    _mm_cvtss_f32(_mm_add_ss(a2, _mm_shuffle_ps(a2, a2, 1)))
}

/// [`reduce_lanes`] of a 16-lane register.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn reduce_zmm(v: std::arch::x86_64::__m512) -> f32 {
    use std::arch::x86_64::*;
    let lo = _mm512_castps512_ps256(v);
    let hi = _mm256_castpd_ps(_mm512_extractf64x4_pd(_mm512_castps_pd(v), 1));
    reduce_halves(lo, hi)
}

/// `R` rows (from row `i`) of [`matvec_avx512`], with the row count a
/// constant so that the accumulators stay in registers.
///
/// SAFETY: AVX-512F must be present; rows i..i + R of `w` (`stride` apart,
/// a multiple of 16) and `stride` floats of `x` must be readable.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn rows_avx512<const R: usize>(w: *const f32, stride: usize, x: *const f32) -> [f32; R] {
    use std::arch::x86_64::*;
    // SAFETY: as the caller promises.
    unsafe {
        let mut acc = [_mm512_setzero_ps(); R];
        for c in (0..stride).step_by(LANES) {
            let v = _mm512_loadu_ps(x.add(c));
            for (r, a) in acc.iter_mut().enumerate() {
                *a = _mm512_add_ps(*a, _mm512_mul_ps(_mm512_loadu_ps(w.add(r * stride + c)), v));
            }
        }
        std::array::from_fn(|r| reduce_zmm(acc[r]))
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn matvec_avx512(w: &[f32], stride: usize, n: usize, x: &[f32], out: &mut [f32]) {
    assert!(w.len() >= n * stride && x.len() >= stride && out.len() >= n && stride.is_multiple_of(LANES));
    let mut i = 0;
    while i < n {
        // SAFETY: AVX-512F is enabled for this function, and rows i.. of
        // `w` and the state are inside the slices (asserted above).
        unsafe {
            let wi = w.as_ptr().add(i * stride);
            if n - i >= SINGLE_ROWS {
                out[i..i + SINGLE_ROWS].copy_from_slice(&rows_avx512::<SINGLE_ROWS>(wi, stride, x.as_ptr()));
                i += SINGLE_ROWS;
            } else {
                out[i] = rows_avx512::<1>(wi, stride, x.as_ptr())[0];
                i += 1;
            }
        }
    }
}

/// The matrix-vector product in AVX2: one whole row at a time (2 or 4 rows,
/// or half rows, were no faster on a Zen 3 core; in a closed loop, 2 rows
/// were slower).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub(super) fn matvec_avx2(w: &[f32], stride: usize, n: usize, x: &[f32], out: &mut [f32]) {
    matvec_states_avx2::<1, 1, 2>(w, stride, n, [x], [out]);
}

/// `R` rows (from row `i`) of [`matvec_pair_avx512`], with the row count a
/// constant so that the accumulators stay in registers.
///
/// SAFETY: AVX-512F must be present; rows i..i + R of `w` (`stride` apart,
/// a multiple of 16) and `stride` floats of `x0`, `x1` must be readable.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn pair_rows_avx512<const R: usize>(
    w: *const f32,
    stride: usize,
    x0: *const f32,
    x1: *const f32,
) -> [[f32; 2]; R] {
    use std::arch::x86_64::*;
    // SAFETY: as the caller promises.
    unsafe {
        let mut acc0 = [_mm512_setzero_ps(); R];
        let mut acc1 = [_mm512_setzero_ps(); R];
        for c in (0..stride).step_by(LANES) {
            let v0 = _mm512_loadu_ps(x0.add(c));
            let v1 = _mm512_loadu_ps(x1.add(c));
            for r in 0..R {
                let m = _mm512_loadu_ps(w.add(r * stride + c));
                acc0[r] = _mm512_add_ps(acc0[r], _mm512_mul_ps(m, v0));
                acc1[r] = _mm512_add_ps(acc1[r], _mm512_mul_ps(m, v1));
            }
        }
        std::array::from_fn(|r| [reduce_zmm(acc0[r]), reduce_zmm(acc1[r])])
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn matvec_pair_avx512(w: &[f32], stride: usize, n: usize, x: [&[f32]; 2], out: [&mut [f32]; 2]) {
    let [x0, x1] = x;
    let [out0, out1] = out;
    assert!(w.len() >= n * stride && stride.is_multiple_of(LANES));
    assert!(x0.len() >= stride && x1.len() >= stride && out0.len() >= n && out1.len() >= n);
    let (x0p, x1p) = (x0.as_ptr(), x1.as_ptr());
    let mut i = 0;
    while i < n {
        // SAFETY: AVX-512F is enabled for this function, and rows i.. of
        // `w` and the two states are inside the slices (asserted above).
        let (rows, sums) = unsafe {
            let wi = w.as_ptr().add(i * stride);
            if n - i >= PAIR_ROWS {
                (PAIR_ROWS, pair_rows_avx512::<PAIR_ROWS>(wi, stride, x0p, x1p))
            } else {
                let one = pair_rows_avx512::<1>(wi, stride, x0p, x1p);
                (1, [one[0]; PAIR_ROWS])
            }
        };
        for (r, [s0, s1]) in sums.iter().take(rows).enumerate() {
            out0[i + r] = *s0;
            out1[i + r] = *s1;
        }
        i += rows;
    }
}

/// Two matrix-vector products in AVX2 sharing each load of W: one whole
/// row at a time (more rows, or half rows, were no faster on a Zen 3 core).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub(super) fn matvec_pair_avx2(w: &[f32], stride: usize, n: usize, x: [&[f32]; 2], out: [&mut [f32]; 2]) {
    matvec_states_avx2::<1, 2, 2>(w, stride, n, x, out);
}

/// `R` rows (from `w`) times `S` states of the AVX2 kernels, over the 8-lane
/// halves `h0 .. h0 + HN` of every 16-float chunk: each lane's sum over the
/// chunks in order, as in every kernel. Splitting a row's 16 lanes over
/// passes changes no sum (a lane's products never meet another lane's
/// before the reduction), and lets one load of x serve `R` rows and one load
/// of W `S` states within AVX2's 16 registers.
///
/// # Safety
///
/// AVX2 must be present; rows `0..R` of `w` (`stride` floats apart) and every
/// state in `x` hold `stride` floats, `stride` a multiple of 16, and
/// `h0 + HN <= 2`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn halves_avx2<const R: usize, const S: usize, const HN: usize>(
    w: *const f32,
    stride: usize,
    x: [*const f32; S],
    h0: usize,
) -> [[[std::arch::x86_64::__m256; HN]; S]; R] {
    use std::arch::x86_64::*;
    let mut acc = [[[_mm256_setzero_ps(); HN]; S]; R];
    let mut xv = [[_mm256_setzero_ps(); HN]; S];
    let mut c = 0;
    while c < stride {
        let at = c + 8 * h0;
        // SAFETY (all loads): `at + 8 HN <= c + 16 <= stride`, inside every
        // row and state (the caller's contract).
        for (xv_s, xs) in xv.iter_mut().zip(&x) {
            for (k, v) in xv_s.iter_mut().enumerate() {
                *v = unsafe { _mm256_loadu_ps(xs.add(at + 8 * k)) };
            }
        }
        // In the second of two half passes, W's lines are in L1 already:
        // fetch the next R rows' line at this column meanwhile, so that
        // their first pass does not wait on L3 (a prefetch changes no
        // value, and never faults, past W's end too). On a Zen 3 core (W
        // from L3, 600 units, four states) about 12 % off a state update;
        // in whole-row passes, where the loads already bound the loop, a
        // prefetch made them slower.
        if HN == 1 && h0 == 1 {
            for r in 0..R {
                // `wrapping_add`: the last block's next rows lie past W's
                // end, where `add` would be undefined.
                let next = w.wrapping_add((R + r) * stride + c).cast::<i8>();
                // A safe call in this AVX2 function (it implies SSE): a
                // prefetch reads nothing the program sees and never faults.
                _mm_prefetch::<_MM_HINT_T0>(next);
            }
        }
        for (r, acc_r) in acc.iter_mut().enumerate() {
            for k in 0..HN {
                let m = unsafe { _mm256_loadu_ps(w.add(r * stride + at + 8 * k)) };
                for (a, xs) in acc_r.iter_mut().zip(&xv) {
                    a[k] = _mm256_add_ps(a[k], _mm256_mul_ps(m, xs[k]));
                }
            }
        }
        c += LANES;
    }
    acc
}

/// `R` rows from row `i` times `S` states of W x in AVX2, their two 8-lane
/// halves in passes of `HN` ([`halves_avx2`]), reduced as [`reduce_lanes`].
///
/// # Safety
///
/// As [`halves_avx2`], for rows `i..i + R` (`HN` is 1 or 2, checked when
/// compiled).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn rows_avx2<const R: usize, const S: usize, const HN: usize>(
    w: &[f32],
    stride: usize,
    i: usize,
    x: [*const f32; S],
) -> [[f32; S]; R] {
    use std::arch::x86_64::*;
    const { assert!(HN == 1 || HN == 2) };
    let mut full = [[[_mm256_setzero_ps(); 2]; S]; R];
    let mut h0 = 0;
    while h0 < 2 {
        // SAFETY: the caller's contract; h0 + HN <= 2.
        let part = unsafe { halves_avx2::<R, S, HN>(w.as_ptr().add(i * stride), stride, x, h0) };
        for r in 0..R {
            for s in 0..S {
                full[r][s][h0..h0 + HN].copy_from_slice(&part[r][s]);
            }
        }
        h0 += HN;
    }
    full.map(|r| r.map(|[lo, hi]| reduce_halves(lo, hi)))
}

/// W x for `S` states in AVX2: `R` rows at a time in passes of `HN` halves,
/// the last rows one at a time; each product sums and reduces as every
/// other kernel does, so the bits are theirs.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn matvec_states_avx2<const R: usize, const S: usize, const HN: usize>(
    w: &[f32],
    stride: usize,
    n: usize,
    x: [&[f32]; S],
    mut out: [&mut [f32]; S],
) {
    let xp = x.map(|x| x.as_ptr());
    // SAFETY (both): AVX2 is enabled for this function; the rows are below
    // n, so inside `w`, and every state holds `stride` floats (both checked
    // by `store_row_blocks`).
    store_row_blocks(
        (w, stride, n),
        &x,
        &mut out,
        |i| unsafe { rows_avx2::<R, S, HN>(w, stride, i, xp) },
        |i| unsafe { rows_avx2::<1, S, 2>(w, stride, i, xp)[0] },
    );
}

/// `R` rows (from `w`) times `S` states of the wasm kernels, over lanes
/// `4 q0 .. 4 (q0 + QN)` only: each lane's sum over the 16-float chunks in
/// order, as in every kernel. Splitting a row's 16 lanes over passes
/// changes no sum (a lane's products never meet another lane's before the
/// reduction) and lets one load of x serve `R` rows, one load of W `S`
/// states, within 8 accumulators (a browser's x86-64 code has 16 SIMD
/// registers). Loads, not arithmetic, bound these kernels. In node 20's V8
/// (600 units), 2 rows of one state in halves and 4 rows of two states in
/// quarters were the fastest shapes, 15 % and 45 % faster than whole rows;
/// in Chromium 156's, where the page runs, whole rows of one state are the
/// fastest (below), and the pair's shape ties with 2 rows in halves and
/// with whole rows.
///
/// # Safety
///
/// Rows `0..R` of `w` (`stride` floats apart) and every state in `x` hold
/// `stride` floats, `stride` a multiple of 16, and `q0 + QN <= 4`.
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
#[inline(always)]
unsafe fn lanes_simd128<const R: usize, const S: usize, const QN: usize>(
    w: *const f32,
    stride: usize,
    x: [*const f32; S],
    q0: usize,
) -> [[[std::arch::wasm32::v128; QN]; S]; R] {
    use std::arch::wasm32::*;
    let mut acc = [[[f32x4_splat(0.0); QN]; S]; R];
    let mut c = 0;
    while c < stride {
        let at = c + 4 * q0;
        // SAFETY (all loads): `at + 4 QN <= c + 16 <= stride`, inside every
        // row and state (the caller's contract); wasm loads need no alignment.
        let xv: [[v128; QN]; S] =
            std::array::from_fn(|s| std::array::from_fn(|k| unsafe { v128_load(x[s].add(at + 4 * k) as *const v128) }));
        for (r, acc_r) in acc.iter_mut().enumerate() {
            let wp = unsafe { w.add(r * stride + at) };
            for k in 0..QN {
                let m = unsafe { v128_load(wp.add(4 * k) as *const v128) };
                for (a, xs) in acc_r.iter_mut().zip(&xv) {
                    a[k] = f32x4_add(a[k], f32x4_mul(m, xs[k]));
                }
            }
        }
        c += LANES;
    }
    acc
}

/// [`reduce_lanes`] of a row's four `f32x4` (lanes k and k + 8, then k and
/// k + 4, then (0 + 2) + (1 + 3)).
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
#[inline(always)]
fn reduce_simd128(a: &[std::arch::wasm32::v128; 4]) -> f32 {
    use std::arch::wasm32::*;
    let a4 = f32x4_add(f32x4_add(a[0], a[2]), f32x4_add(a[1], a[3]));
    (f32x4_extract_lane::<0>(a4) + f32x4_extract_lane::<2>(a4))
        + (f32x4_extract_lane::<1>(a4) + f32x4_extract_lane::<3>(a4))
}

/// `R` rows from row `i` times `S` states of W x in wasm's 128-bit SIMD,
/// their 16 lanes in passes of `QN` quarters ([`lanes_simd128`]), reduced.
///
/// # Safety
///
/// As [`lanes_simd128`], for rows `i..i + R` (`QN` divides 4, checked when
/// compiled).
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
#[inline(always)]
unsafe fn rows_simd128<const R: usize, const S: usize, const QN: usize>(
    w: &[f32],
    stride: usize,
    i: usize,
    x: [&[f32]; S],
) -> [[f32; S]; R] {
    const { assert!(4 % QN == 0) };
    let mut full = [[[std::arch::wasm32::f32x4_splat(0.0); 4]; S]; R];
    for q0 in (0..4).step_by(QN) {
        // SAFETY: the caller's contract; q0 + QN <= 4 as QN divides 4.
        let part = unsafe { lanes_simd128::<R, S, QN>(w.as_ptr().add(i * stride), stride, x.map(|x| x.as_ptr()), q0) };
        for (full_r, part_r) in full.iter_mut().zip(&part) {
            for (f, p) in full_r.iter_mut().zip(part_r) {
                f[q0..q0 + QN].copy_from_slice(p);
            }
        }
    }
    full.map(|r| r.map(|a| reduce_simd128(&a)))
}

/// W x for `S` states in wasm's 128-bit SIMD: `R` rows at a time in passes
/// of `QN` lane quarters, the last rows one at a time; each product sums
/// and reduces as every other kernel does, so the bits are theirs.
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
fn matvec_states_simd128<const R: usize, const S: usize, const QN: usize>(
    w: &[f32],
    stride: usize,
    n: usize,
    x: [&[f32]; S],
    mut out: [&mut [f32]; S],
) {
    // SAFETY (both): the rows are below n, so inside `w`, and every state
    // holds `stride` floats (both checked by `store_row_blocks`).
    store_row_blocks(
        (w, stride, n),
        &x,
        &mut out,
        |i| unsafe { rows_simd128::<R, S, QN>(w, stride, i, x) },
        |i| unsafe { rows_simd128::<1, S, 4>(w, stride, i, x)[0] },
    );
}

/// The matrix-vector product in wasm's 128-bit SIMD: one whole row at a
/// time. In headless Chromium 156 (the page's closed loop, 600 units,
/// 2026-12-24, three sittings alternating with 2 rows in two passes of 8
/// lanes, node 20's fastest): a median 2.4-7.3 % more steps a second, and
/// 4 rows in quarters 19 % fewer.
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
fn matvec_simd128(w: &[f32], stride: usize, n: usize, x: &[f32], out: &mut [f32]) {
    matvec_states_simd128::<1, 1, 4>(w, stride, n, [x], [out]);
}

/// Two matrix-vector products in wasm's 128-bit SIMD sharing each load of
/// W (the harvest of two stages side by side): 4 rows at a time, in four
/// passes of 4 lanes.
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
fn matvec_pair_simd128(w: &[f32], stride: usize, n: usize, x: [&[f32]; 2], out: [&mut [f32]; 2]) {
    matvec_states_simd128::<4, 2, 1>(w, stride, n, x, out);
}

/// Rows the four-state AVX-512 kernel processes together: 4 rows x 4
/// states = 16 accumulators.
#[cfg(target_arch = "x86_64")]
const QUAD_ROWS: usize = 4;

/// `R` rows (from row `i`) of [`matvec_quad_avx512`].
///
/// SAFETY: AVX-512F must be present; rows i..i + R of `w` (`stride` apart,
/// a multiple of 16) and `stride` floats of each state must be readable.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn quad_rows_avx512<const R: usize>(w: *const f32, stride: usize, x: [*const f32; 4]) -> [[f32; 4]; R] {
    use std::arch::x86_64::*;
    // SAFETY: as the caller promises.
    unsafe {
        let mut acc = [[_mm512_setzero_ps(); 4]; R];
        for c in (0..stride).step_by(LANES) {
            let v = x.map(|xs| _mm512_loadu_ps(xs.add(c)));
            for (r, a) in acc.iter_mut().enumerate() {
                let m = _mm512_loadu_ps(w.add(r * stride + c));
                for (a, v) in a.iter_mut().zip(&v) {
                    *a = _mm512_add_ps(*a, _mm512_mul_ps(m, *v));
                }
            }
        }
        std::array::from_fn(|r| acc[r].map(|a| reduce_zmm(a)))
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
pub(super) fn matvec_quad_avx512(w: &[f32], stride: usize, n: usize, x: [&[f32]; 4], out: [&mut [f32]; 4]) {
    assert!(w.len() >= n * stride && stride.is_multiple_of(LANES));
    assert!(x.iter().all(|x| x.len() >= stride) && out.iter().all(|o| o.len() >= n));
    let xp = x.map(|x| x.as_ptr());
    let mut i = 0;
    while i < n {
        // SAFETY: AVX-512F is enabled for this function, and rows i.. of
        // `w` and the four states are inside the slices (asserted above).
        let (rows, sums) = unsafe {
            let wi = w.as_ptr().add(i * stride);
            if n - i >= QUAD_ROWS {
                (QUAD_ROWS, quad_rows_avx512::<QUAD_ROWS>(wi, stride, xp))
            } else {
                (1, [quad_rows_avx512::<1>(wi, stride, xp)[0]; QUAD_ROWS])
            }
        };
        for (r, s) in sums.iter().take(rows).enumerate() {
            for k in 0..4 {
                out[k][i + r] = s[k];
            }
        }
        i += rows;
    }
}

/// Four matrix-vector products in AVX2 sharing each load of W. Measured on
/// a Zen 3 core (2026-12-23, one core, W from L3): 2 rows in two passes of
/// 8 lanes are the fastest shape up to 1,024 units (27.5 against two pair
/// products' 21 G multiply-adds a second at 600), whole rows one at a time
/// up to 1,536; past that the four states' x no longer stay in the 32 KiB
/// L1 beside W's rows, and two pair products are faster.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub(super) fn matvec_quad_avx2(w: &[f32], stride: usize, n: usize, x: [&[f32]; 4], out: [&mut [f32]; 4]) {
    if stride <= 1024 {
        matvec_states_avx2::<2, 4, 1>(w, stride, n, x, out);
    } else if stride <= 1536 {
        matvec_states_avx2::<1, 4, 2>(w, stride, n, x, out);
    } else {
        let [o0, o1, o2, o3] = out;
        matvec_pair_avx2(w, stride, n, [x[0], x[1]], [o0, o1]);
        matvec_pair_avx2(w, stride, n, [x[2], x[3]], [o2, o3]);
    }
}

/// Four matrix-vector products sharing each load of W (four runs of one
/// reservoir in lockstep), on the widest SIMD the CPU has; each product has
/// [`matvec`]'s bits. Without AVX-512 or AVX2, two pair products.
pub(super) fn matvec_quad(w: &[f32], stride: usize, n: usize, x: [&[f32]; 4], out: [&mut [f32]; 4]) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU supports AVX-512F, checked just above.
            return unsafe { matvec_quad_avx512(w, stride, n, x, out) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked just above.
            return unsafe { matvec_quad_avx2(w, stride, n, x, out) };
        }
    }
    let [o0, o1, o2, o3] = out;
    matvec_pair(w, stride, n, [x[0], x[1]], [o0, o1]);
    matvec_pair(w, stride, n, [x[2], x[3]], [o2, o3]);
}

/// Two matrix-vector products sharing each load of W, on the widest SIMD
/// the CPU has; each product has [`matvec`]'s bits.
pub(super) fn matvec_pair(w: &[f32], stride: usize, n: usize, x: [&[f32]; 2], out: [&mut [f32]; 2]) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU supports AVX-512F, checked just above.
            return unsafe { matvec_pair_avx512(w, stride, n, x, out) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked just above.
            return unsafe { matvec_pair_avx2(w, stride, n, x, out) };
        }
    }
    #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
    return matvec_pair_simd128(w, stride, n, x, out);
    #[allow(unreachable_code)]
    {
        let [out0, out1] = out;
        matvec(w, stride, n, x[0], out0);
        matvec(w, stride, n, x[1], out1);
    }
}

/// The matrix-vector product, on the widest SIMD the CPU has; the lane
/// layout, and so every bit of the result, is the same on all of them.
pub(super) fn matvec(w: &[f32], stride: usize, n: usize, x: &[f32], out: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU supports AVX-512F, checked just above.
            return unsafe { matvec_avx512(w, stride, n, x, out) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked just above.
            return unsafe { matvec_avx2(w, stride, n, x, out) };
        }
    }
    #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
    return matvec_simd128(w, stride, n, x, out);
    #[allow(unreachable_code)]
    matvec_lanes(w, stride, n, x, out);
}
