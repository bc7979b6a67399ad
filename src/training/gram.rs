//! The lower triangle of BᵀB for a block of reservoir states, in a fixed
//! order: entry (i, j) is summed over the block's rows first to last in
//! `f32` (multiply, then add: never fused), then added to the `f64`
//! accumulation. Every kernel below (AVX-512, AVX2, wasm simd128,
//! portable) vectorises across j only, so each entry's own sum is the same
//! sequence of roundings on all of them: a model trained in the browser has
//! the bits of one trained by `recna train` (a BLAS would fuse the
//! multiply-add on one machine and not on another, and block the sum by its
//! own cache sizes).
//!
//! The block is packed by panels of [`PANEL`] columns (row after row, zero
//! beyond the last column), so that every kernel reads both factors of a
//! tile contiguously: as the rows arrive ([`PackedBlock`], what training
//! uses), or, in the tests, from a row-major block.

/// Columns of a panel: 16 lanes, one AVX-512 register, two AVX2, four
/// simd128.
const PANEL: usize = 16;

/// Panels packed beyond the last one (zeros), so that a tile of two
/// panels may start at the last.
const SPARE_PANELS: usize = 1;

/// Packs `rows` rows of `block` (row-major, `n1` columns) by panels; panel
/// p's row r starts at `(p * rows + r) * PANEL` (the tests' way in).
#[cfg(test)]
fn pack(block: &[f32], rows: usize, n1: usize, packed: &mut Vec<f32>) {
    let panels = n1.div_ceil(PANEL) + SPARE_PANELS;
    packed.clear();
    packed.resize(panels * rows * PANEL, 0.0);
    for (r, row) in block.chunks_exact(n1).take(rows).enumerate() {
        for (p, chunk) in row.chunks(PANEL).enumerate() {
            let at = (p * rows + r) * PANEL;
            packed[at..at + chunk.len()].copy_from_slice(chunk);
        }
    }
}

/// Up to `capacity` rows of M (`n1` columns: a state and its 1), packed by
/// panels as they arrive: panel p's row r starts at `(p * capacity + r) *
/// PANEL`. Training fills one and adds its Gram matrix every `capacity`
/// rows, with no row-major copy (which, beside W and the packed one,
/// would not leave W's share in a core's 2 MiB L2 at 600 units).
#[derive(Clone)]
pub(super) struct PackedBlock {
    data: Vec<f32>,
    n1: usize,
    capacity: usize,
    rows: usize,
}

impl PackedBlock {
    /// An empty block (zeros: lanes past column n1 - 1, and the spare
    /// panel, are never written, so they stay zero).
    pub(super) fn new(n1: usize, capacity: usize) -> PackedBlock {
        assert!(n1 > 0 && capacity > 0);
        let panels = n1.div_ceil(PANEL) + SPARE_PANELS;
        PackedBlock { data: vec![0.0; panels * capacity * PANEL], n1, capacity, rows: 0 }
    }

    /// Rows held.
    pub(super) fn rows(&self) -> usize {
        self.rows
    }

    /// Appends the row `x` followed by `last` (n1 values in all).
    pub(super) fn push(&mut self, x: &[f32], last: f32) {
        assert!(x.len() + 1 == self.n1 && self.rows < self.capacity);
        let r = self.rows;
        for (p, chunk) in x.chunks(PANEL).enumerate() {
            let at = (p * self.capacity + r) * PANEL;
            self.data[at..at + chunk.len()].copy_from_slice(chunk);
        }
        let j = self.n1 - 1;
        self.data[((j / PANEL) * self.capacity + r) * PANEL + j % PANEL] = last;
        self.rows += 1;
    }

    /// Adds the lower triangle of the held rows' BᵀB to `gram` (`n1` ×
    /// `n1`, row-major), with [`add_lower_gram`]'s bits, and empties the
    /// block.
    pub(super) fn add_lower_gram_and_clear(&mut self, gram: &mut [f64]) {
        add_packed(&self.data, self.rows, self.capacity, self.n1, gram);
        self.rows = 0;
    }
}

/// The tiles of the lower triangle, as (first row i0, first panel q0):
/// `MR` rows of G at a time (`MR` divides [`PANEL`], so a tile's row
/// factors lie in one panel), `NQ` panels of columns at a time, up to the
/// panel holding the diagonal.
fn tiles<const MR: usize, const NQ: usize>(n1: usize) -> impl Iterator<Item = (usize, usize)> {
    const { assert!(PANEL.is_multiple_of(MR) && NQ <= SPARE_PANELS + 1) };
    (0..n1).step_by(MR).flat_map(move |i0| {
        let last_panel = (i0 + MR - 1).min(n1 - 1) / PANEL;
        (0..=last_panel).step_by(NQ).map(move |q0| (i0, q0))
    })
}

/// Where a tile's factors start in the packed block (`len` floats, shaped
/// `shape`): its `MR` row factors (lanes `i0 % PANEL..` of panel `i0 / PANEL`)
/// and its `NQ` column panels (`q0..q0 + NQ`). Asserts that every read of the
/// tile lies inside the block: row r < rows of the row panel at lanes
/// i0 % PANEL + m < PANEL (`MR` divides `PANEL`), and of panels up to
/// n1.div_ceil(PANEL) (the spare panel), which the kernels' loads rely on.
#[inline(always)]
fn tile_starts<const MR: usize, const NQ: usize>(
    i0: usize,
    q0: usize,
    shape: Packed,
    len: usize,
) -> (usize, [usize; NQ]) {
    let Packed { rows, panel_rows, .. } = shape;
    let a_at = (i0 / PANEL) * panel_rows * PANEL + i0 % PANEL;
    let b_at: [usize; NQ] = std::array::from_fn(|k| (q0 + k) * panel_rows * PANEL);
    assert!(rows <= panel_rows);
    assert!(a_at + (rows - 1) * PANEL + MR <= len);
    assert!(b_at[NQ - 1] + rows * PANEL <= len);
    (a_at, b_at)
}

/// The shape of a packed block: `rows` rows held, panels `panel_rows` rows
/// apart, `n1` columns.
#[derive(Clone, Copy)]
struct Packed {
    rows: usize,
    panel_rows: usize,
    n1: usize,
}

/// A tile's sums, `MR` rows of G by `NQ` panels of columns, added to `gram`
/// where the entry lies on or below the diagonal (so inside the matrix).
#[inline(always)]
fn store<const MR: usize, const NQ: usize>(
    sums: &[[[f32; PANEL]; NQ]; MR],
    i0: usize,
    q0: usize,
    n1: usize,
    gram: &mut [f64],
) {
    for (m, row) in sums.iter().enumerate() {
        let i = i0 + m;
        if i >= n1 {
            break;
        }
        let g = &mut gram[i * n1..i * n1 + i + 1];
        for (dq, lanes) in row.iter().enumerate() {
            let j0 = (q0 + dq) * PANEL;
            for (gj, &s) in g.iter_mut().skip(j0).zip(lanes) {
                *gj += f64::from(s);
            }
        }
    }
}

/// Adds the lower triangle of BᵀB to `gram` (`n1` × `n1`, row-major), B
/// being `rows` rows of `block` (row-major, `n1` columns), on the widest SIMD
/// the CPU has (every kernel the same bits). `packed` is scratch space.
#[cfg(test)]
fn add_lower_gram(block: &[f32], rows: usize, n1: usize, gram: &mut [f64], packed: &mut Vec<f32>) {
    assert!(block.len() >= rows * n1 && gram.len() == n1 * n1);
    if rows == 0 || n1 == 0 {
        return;
    }
    pack(block, rows, n1, packed);
    add_packed(packed, rows, rows, n1, gram);
}

/// Adds the lower triangle of BᵀB to `gram`, B being the first `rows` rows
/// of a block packed with panels `panel_rows` rows apart, on the widest SIMD
/// the CPU has (every kernel the same bits).
fn add_packed(packed: &[f32], rows: usize, panel_rows: usize, n1: usize, gram: &mut [f64]) {
    assert!(gram.len() == n1 * n1);
    if rows == 0 || n1 == 0 {
        return;
    }
    let shape = Packed { rows, panel_rows, n1 };
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU supports AVX-512F, checked just above.
            return unsafe { gram_avx512(packed, shape, gram) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked just above.
            return unsafe { gram_avx2(packed, shape, gram) };
        }
    }
    #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
    return gram_simd128(packed, shape, gram);
    #[allow(unreachable_code)]
    gram_portable(packed, shape, gram);
}

/// The portable kernel: the tiles' sums lane by lane (what targets without
/// a kernel of their own run).
fn gram_portable(packed: &[f32], shape: Packed, gram: &mut [f64]) {
    gram_portable_tiles::<4>(packed, shape, gram)
}

/// [`gram_portable`] in tiles of `MR` rows of G (the tests also run the
/// tilings of the wasm kernel, 2 rows, and of AVX-512, 8, here).
fn gram_portable_tiles<const MR: usize>(packed: &[f32], shape: Packed, gram: &mut [f64]) {
    let Packed { rows, n1, .. } = shape;
    for (i0, q0) in tiles::<MR, 1>(n1) {
        let mut acc = [[[0.0f32; PANEL]; 1]; MR];
        let (a_at, [b_at]) = tile_starts::<MR, 1>(i0, q0, shape, packed.len());
        let (a_src, b_src) = (&packed[a_at..], &packed[b_at..]);
        for r in 0..rows {
            let a = &a_src[r * PANEL..][..MR];
            let b = &b_src[r * PANEL..][..PANEL];
            for (acc_m, &a_m) in acc.iter_mut().zip(a) {
                for (s, &b_c) in acc_m[0].iter_mut().zip(b) {
                    *s += a_m * b_c;
                }
            }
        }
        store(&acc, i0, q0, n1, gram);
    }
}

/// Rows of G an AVX-512 tile holds, by two panels: 16 accumulators of the
/// 32 registers.
#[cfg(target_arch = "x86_64")]
const AVX512_ROWS: usize = 8;

/// The AVX-512 kernel: one register a panel.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn gram_avx512(packed: &[f32], shape: Packed, gram: &mut [f64]) {
    use std::arch::x86_64::*;
    let Packed { rows, n1, .. } = shape;
    const MR: usize = AVX512_ROWS;
    const NQ: usize = 2;
    for (i0, q0) in tiles::<MR, NQ>(n1) {
        let (a_at, b_at) = tile_starts::<MR, NQ>(i0, q0, shape, packed.len());
        let mut acc = [[_mm512_setzero_ps(); NQ]; MR];
        let p = packed.as_ptr();
        for r in 0..rows {
            // SAFETY: in bounds, asserted by `tile_starts`; unaligned loads.
            // Raw reads, no slice: a bounds check's exit inside this loop
            // made LLVM store all 16 accumulators to the stack every row.
            let b = b_at.map(|at| unsafe { _mm512_loadu_ps(p.add(at + r * PANEL)) });
            for (m, acc_m) in acc.iter_mut().enumerate() {
                let a_m = _mm512_set1_ps(unsafe { *p.add(a_at + r * PANEL + m) });
                for (s, b_q) in acc_m.iter_mut().zip(b) {
                    *s = _mm512_add_ps(*s, _mm512_mul_ps(a_m, b_q));
                }
            }
        }
        let mut sums = [[[0.0f32; PANEL]; NQ]; MR];
        for (s, a) in sums.iter_mut().flatten().zip(acc.iter().flatten()) {
            // SAFETY: `s` holds 16 floats.
            unsafe { _mm512_storeu_ps(s.as_mut_ptr(), *a) };
        }
        store(&sums, i0, q0, n1, gram);
    }
}

/// The AVX2 kernel: two registers a panel, 4 rows of G (8 accumulators of
/// the 16 registers).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn gram_avx2(packed: &[f32], shape: Packed, gram: &mut [f64]) {
    use std::arch::x86_64::*;
    let Packed { rows, n1, .. } = shape;
    const MR: usize = 4;
    for (i0, q0) in tiles::<MR, 1>(n1) {
        let (a_at, [b_at]) = tile_starts::<MR, 1>(i0, q0, shape, packed.len());
        let mut acc = [[_mm256_setzero_ps(); 2]; MR];
        let p = packed.as_ptr();
        for r in 0..rows {
            // SAFETY: in bounds, asserted by `tile_starts`; unaligned loads
            // (raw reads, as in `gram_avx512`).
            let b = [0, 8].map(|h| unsafe { _mm256_loadu_ps(p.add(b_at + r * PANEL + h)) });
            for (m, acc_m) in acc.iter_mut().enumerate() {
                let a_m = _mm256_set1_ps(unsafe { *p.add(a_at + r * PANEL + m) });
                for (s, b_h) in acc_m.iter_mut().zip(b) {
                    *s = _mm256_add_ps(*s, _mm256_mul_ps(a_m, b_h));
                }
            }
        }
        let mut sums = [[[0.0f32; PANEL]; 1]; MR];
        for (s, a) in sums.iter_mut().zip(&acc) {
            for (h, half) in a.iter().enumerate() {
                // SAFETY: lanes 8h..8h + 8 of a 16-float array.
                unsafe { _mm256_storeu_ps(s[0].as_mut_ptr().add(8 * h), *half) };
            }
        }
        store(&sums, i0, q0, n1, gram);
    }
}

/// Rows of G a wasm tile holds: 2 rows × 4 `f32x4` = 8 accumulators, which
/// with the panel's 4 vectors and the broadcast fit the 16 SIMD registers a
/// browser's x86-64 code generator has (4 rows needed 21, and spilled).
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
const SIMD128_ROWS: usize = 2;

/// The wasm kernel: four `f32x4` a panel.
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
fn gram_simd128(packed: &[f32], shape: Packed, gram: &mut [f64]) {
    use std::arch::wasm32::*;
    let Packed { rows, n1, .. } = shape;
    const MR: usize = SIMD128_ROWS;
    for (i0, q0) in tiles::<MR, 1>(n1) {
        let (a_at, [b_at]) = tile_starts::<MR, 1>(i0, q0, shape, packed.len());
        let mut acc = [[f32x4_splat(0.0); 4]; MR];
        let p = packed.as_ptr();
        for r in 0..rows {
            // SAFETY: in bounds, asserted by `tile_starts`; wasm loads need no
            // alignment (raw reads, as in `gram_avx512`).
            let b = [0, 4, 8, 12].map(|q| unsafe { v128_load(p.add(b_at + r * PANEL + q) as *const v128) });
            for (m, acc_m) in acc.iter_mut().enumerate() {
                let a_m = f32x4_splat(unsafe { *p.add(a_at + r * PANEL + m) });
                for (s, b_q) in acc_m.iter_mut().zip(b) {
                    *s = f32x4_add(*s, f32x4_mul(a_m, b_q));
                }
            }
        }
        let mut sums = [[[0.0f32; PANEL]; 1]; MR];
        for (s, a) in sums.iter_mut().zip(&acc) {
            for (q, v) in a.iter().enumerate() {
                // SAFETY: lanes 4q..4q + 4 of a 16-float array.
                unsafe { v128_store(s[0].as_mut_ptr().add(4 * q) as *mut v128, *v) };
            }
        }
        store(&sums, i0, q0, n1, gram);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The definition: entry by entry, rows in order, in `f32`.
    fn reference(block: &[f32], rows: usize, n1: usize) -> Vec<f64> {
        let mut g = vec![0.0; n1 * n1];
        for i in 0..n1 {
            for j in 0..=i {
                let mut s = 0.0f32;
                for r in 0..rows {
                    s += block[r * n1 + i] * block[r * n1 + j];
                }
                g[i * n1 + j] = f64::from(s);
            }
        }
        g
    }

    fn block(rows: usize, n1: usize, seed: u64) -> Vec<f32> {
        let mut rng = crate::rng::Rng::seed_from_u64(seed);
        (0..rows * n1).map(|_| (2.0 * rng.uniform() - 1.0) as f32).collect()
    }

    type Kernel = fn(&[f32], Packed, &mut [f64]);

    /// Every kernel this CPU can run, by name.
    fn kernels() -> Vec<(&'static str, Kernel)> {
        let mut k: Vec<(&'static str, Kernel)> = vec![
            ("portable", gram_portable),
            ("portable, 2-row tiles", gram_portable_tiles::<2>),
            ("portable, 8-row tiles", gram_portable_tiles::<8>),
        ];
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                // SAFETY: the CPU supports AVX-512F, checked just above.
                k.push(("avx512", |p, b, g| unsafe { gram_avx512(p, b, g) }));
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU supports AVX2, checked just above.
                k.push(("avx2", |p, b, g| unsafe { gram_avx2(p, b, g) }));
            }
        }
        k
    }

    #[test]
    fn every_kernel_gives_the_definitions_bits() {
        for (rows, n1) in [(1, 1), (3, 7), (256, 16), (256, 17), (100, 37), (256, 101), (17, 601)] {
            let b = block(rows, n1, (rows * 1000 + n1) as u64);
            let want = reference(&b, rows, n1);
            for (name, kernel) in kernels() {
                let mut packed = Vec::new();
                pack(&b, rows, n1, &mut packed);
                let mut got = vec![0.0; n1 * n1];
                kernel(&packed, Packed { rows, panel_rows: rows, n1 }, &mut got);
                for i in 0..n1 {
                    for j in 0..n1 {
                        let (g, w) = (got[i * n1 + j], want[i * n1 + j]);
                        assert!(
                            g.to_bits() == w.to_bits(),
                            "{name}, {rows} x {n1}: entry ({i}, {j}) is {g}, the definition gives {w}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn the_gram_accumulates_onto_what_is_there() {
        let (rows, n1) = (40, 23);
        let b = block(rows, n1, 5);
        let mut packed = Vec::new();
        let mut g = vec![1.0; n1 * n1];
        add_lower_gram(&b, rows, n1, &mut g, &mut packed);
        let want = reference(&b, rows, n1);
        for i in 0..n1 {
            for j in 0..n1 {
                let expect = if j <= i { 1.0 + want[i * n1 + j] } else { 1.0 };
                assert_eq!(g[i * n1 + j], expect, "entry ({i}, {j})");
            }
        }
    }

    /// Rows packed as they arrive, in blocks of `capacity` (the last one
    /// part full, the block reused after each sum), give the bits of each
    /// block packed from its row-major rows, on every kernel.
    #[test]
    fn a_block_packed_as_rows_arrive_gives_the_packed_copys_bits() {
        for (total, n1, capacity) in [(1, 1, 4), (9, 17, 4), (600, 37, 256), (300, 16, 256), (70, 101, 32)] {
            let m = block(total, n1, (total * 7 + n1) as u64);
            let mut want = vec![0.0; n1 * n1];
            let mut scratch = Vec::new();
            for rows in m.chunks(capacity * n1) {
                add_lower_gram(rows, rows.len() / n1, n1, &mut want, &mut scratch);
            }
            for (name, kernel) in kernels() {
                let mut b = PackedBlock::new(n1, capacity);
                let mut got = vec![0.0; n1 * n1];
                for (r, row) in m.chunks_exact(n1).enumerate() {
                    b.push(&row[..n1 - 1], row[n1 - 1]);
                    if b.rows() == capacity || r + 1 == total {
                        kernel(&b.data, Packed { rows: b.rows, panel_rows: capacity, n1 }, &mut got);
                        b.rows = 0;
                    }
                }
                assert!(
                    got.iter().zip(&want).all(|(g, w)| g.to_bits() == w.to_bits()),
                    "{name}: {total} rows of {n1} in blocks of {capacity}"
                );
            }
            let mut b = PackedBlock::new(n1, capacity);
            let mut got = vec![0.0; n1 * n1];
            for (r, row) in m.chunks_exact(n1).enumerate() {
                b.push(&row[..n1 - 1], row[n1 - 1]);
                if b.rows() == capacity || r + 1 == total {
                    b.add_lower_gram_and_clear(&mut got);
                    assert_eq!(b.rows(), 0);
                }
            }
            assert!(got.iter().zip(&want).all(|(g, w)| g.to_bits() == w.to_bits()), "dispatched: {total} x {n1}");
        }
    }
}
