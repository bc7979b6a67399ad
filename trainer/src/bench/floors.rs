//! What bounds training's time: the bytes of W it reads, at the rate this
//! machine streams a buffer of W's size with its widest loads (a floor: no
//! kernel reads W faster), and the arithmetic of its paired state updates,
//! at the rate the library's kernel runs on rows of W that stay in L1 (an
//! estimate, not a strict floor: see [`arithmetic`]).

use super::report::cache_bytes;
use super::{thousands, timed, Report};
use anyhow::Result;
use recna::reservoir::{Reservoir, ReservoirParams, N_INPUTS};

/// W's bytes read, half on each core, as often as a training or a
/// generation reads them.
pub(super) fn memory(table: &mut Report, reps: usize, quick: bool) {
    // (id, what, bytes of W, the reads timed, the jobs: (their reads, what they are)).
    type Case = (&'static str, &'static str, usize, usize, &'static [(usize, &'static str)]);
    let cases: &[Case] = &[
        (
            "memory-w-600",
            "f32 W of 600 units",
            600 * 608 * 4,
            22_500,
            &[(22_500, "training at 600 units (22,500 paired steps)")],
        ),
        (
            "memory-w-2000",
            "f32 W of 2,000 units",
            2000 * 2000 * 4,
            1_125,
            &[
                (22_500, "training at 2,000 units (22,500 paired steps)"),
                // Above 1,000 units the spectral radius's products read W
                // rounded to f32 (669 products on average at 2,000 units over
                // reservoir seeds 1-60).
                (670, "generation at 2,000 units (about 670 products)"),
            ],
        ),
    ];
    for &(id, what, bytes, reads, jobs) in if quick { &cases[..1] } else { cases } {
        // W's rows start on cache lines (64-byte aligned): so does the
        // buffer, so that no 64-byte load spans two lines.
        let buffer: Vec<u32> = (0..bytes / 4 + 16).map(|i| i as u32).collect();
        let start = buffer.as_ptr().align_offset(64).min(16);
        let words = &buffer[start..start + bytes / 4];
        let (a, b) = words.split_at(words.len() / 2);
        let (t, _) = timed(reps, || {
            std::thread::scope(|s| {
                let other = s.spawn(|| read_times(b, reads));
                read_times(a, reads) ^ other.join().expect("no panic")
            })
        });
        let best = t.best();
        let rate = (bytes * reads) as f64 / best;
        let floors: Vec<String> = jobs
            .iter()
            .map(|&(job_reads, job)| format!("{job} reads it for at least {:.3} s", (bytes * job_reads) as f64 / rate))
            .collect();
        let what = format!(
            "memory: read the {what} ({:.1} MB, half on each core) {} times, {}",
            bytes as f64 / 1e6,
            thousands(reads),
            read_width()
        );
        table.push(id, &what, t, None, format!("{:.0} GB/s: {}", rate / 1e9, floors.join("; ")));
    }
}

/// The paired state update (W x for two states, then the input term, bias
/// and tanh) of the first 16 units of the 600-unit reservoir, whose 38.9 KB
/// of W stay in L1, as often on each core as training at 600 units updates
/// its 300 units there: the same multiplies, adds and tanh, with W's loads
/// as cheap as they get (where L1d holds 48 KiB, as on the AVX-512 VM; a
/// 32 KiB L1d holds half of it, and the rest comes from L2). Not a strict
/// floor: 16 units a call spend more around the kernel than training's 300
/// do (in one quick run with 8 units a call, 0.368 s against 0.150-0.182 s
/// with 16), and training's steps each wait for the other core's half.
pub(super) fn arithmetic(table: &mut Report, reps: usize) -> Result<()> {
    const UNITS: usize = 600;
    const ROWS: usize = 16;
    const STEPS: usize = 22_500;
    let reservoir = Reservoir::generate(ReservoirParams::recna(UNITS, 1))?;
    let calls = STEPS * (UNITS / 2) / ROWS;
    let mut x = reservoir.zero_state();
    let stride = x.len();
    for (j, v) in x.iter_mut().take(UNITS).enumerate() {
        *v = ((j % 13) as f32 - 6.0) / 8.0;
    }
    let run = || {
        let r = &reservoir;
        let (x0, x1) = (&x[..], &x[..]);
        let u = [0.0f32; N_INPUTS];
        let (mut o0, mut o1, mut scratch) = ([0.0f32; ROWS], [0.0f32; ROWS], [0.0f32; 2 * ROWS]);
        let mut sum = 0.0f32;
        for _ in 0..calls {
            let x = std::hint::black_box([x0, x1]);
            r.update_rows_pair([r, r], x, [&u, &u], 0..ROWS, [&mut o0, &mut o1], &mut scratch);
            sum += o0[0] + o1[ROWS - 1];
        }
        sum
    };
    let (t, _) = timed(reps, || {
        std::thread::scope(|s| {
            let other = s.spawn(run);
            run() + other.join().expect("no panic")
        })
    });
    let best = t.best();
    // Multiply-adds a second on each core (two states, `stride` columns).
    let rate = (calls * ROWS * stride * 2) as f64 / best;
    let l1d_bytes = cache_bytes(1);
    let l1d = l1d_bytes.map(|b| format!("; L1d {} KiB a core", b >> 10)).unwrap_or_default();
    // The rows and the two states (where /sys does not say, taken to fit).
    let fits = l1d_bytes.is_none_or(|b| b as usize >= (ROWS + 2) * stride * 4);
    let from = if fits { "from L1" } else { "from L1 and L2 (the rows and states exceed this L1d)" };
    let what = format!(
        "arithmetic: the paired update of {ROWS} units (their {:.1} KB of W{l1d}) {} times on each core, as many units as training at 600 units updates",
        (ROWS * stride * 4) as f64 / 1e3,
        thousands(calls)
    );
    table.push(
        "arithmetic-pair-600",
        &what,
        t,
        None,
        format!(
            "{:.1} G multiply-adds a second a core (multiply, then add): with W's loads {from}, training at 600 units' paired updates would take about {best:.3} s (MᵀM and the steps' waits not counted)",
            rate / 1e9
        ),
    );
    Ok(())
}

/// The loads [`read_times`] uses on this CPU.
fn read_width() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            return "64-byte loads";
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            return "32-byte loads";
        }
    }
    "the compiler's loads"
}

/// Reads every word of `words` `times` times (a wrapping sum), with the
/// widest loads this CPU has, so that the rate is the cache's and not the
/// loop's (a baseline x86-64 build vectorises a plain fold with 16-byte
/// loads: on one AVX-512 core these read an L2-resident buffer at a third
/// of the 64-byte loads' rate, on both cores at about two fifths).
fn read_times(words: &[u32], times: usize) -> u32 {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: AVX-512F is present (checked above).
            return unsafe { read_times_avx512(words, times) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: AVX2 is present (checked above).
            return unsafe { read_times_avx2(words, times) };
        }
    }
    read_times_portable(words, times)
}

/// [`read_times`] as the compiler vectorises it for the build's target.
fn read_times_portable(words: &[u32], times: usize) -> u32 {
    let mut total = 0u32;
    for _ in 0..times {
        let words = std::hint::black_box(words);
        total = words.iter().fold(total, |acc, &w| acc.wrapping_add(w));
    }
    total
}

/// [`read_times`] in 64-byte loads, eight accumulators.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn read_times_avx512(words: &[u32], times: usize) -> u32 {
    use std::arch::x86_64::*;
    let mut acc = [_mm512_setzero_si512(); 8];
    let mut tail = 0u32;
    for _ in 0..times {
        let words = std::hint::black_box(words);
        let chunks = words.chunks_exact(128);
        tail = chunks.remainder().iter().fold(tail, |t, &w| t.wrapping_add(w));
        for chunk in chunks {
            for (k, a) in acc.iter_mut().enumerate() {
                // SAFETY: the 16 words from 16 k lie inside the 128-word chunk.
                let v = unsafe { _mm512_loadu_si512(chunk.as_ptr().add(16 * k).cast()) };
                *a = _mm512_add_epi32(*a, v);
            }
        }
    }
    acc.iter().fold(tail, |t, &a| t.wrapping_add(_mm512_reduce_add_epi32(a) as u32))
}

/// [`read_times`] in 32-byte loads, eight accumulators.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn read_times_avx2(words: &[u32], times: usize) -> u32 {
    use std::arch::x86_64::*;
    let mut acc = [_mm256_setzero_si256(); 8];
    let mut tail = 0u32;
    for _ in 0..times {
        let words = std::hint::black_box(words);
        let chunks = words.chunks_exact(64);
        tail = chunks.remainder().iter().fold(tail, |t, &w| t.wrapping_add(w));
        for chunk in chunks {
            for (k, a) in acc.iter_mut().enumerate() {
                // SAFETY: the 8 words from 8 k lie inside the 64-word chunk.
                let v = unsafe { _mm256_loadu_si256(chunk.as_ptr().add(8 * k).cast()) };
                *a = _mm256_add_epi32(*a, v);
            }
        }
    }
    let mut lanes = [0u32; 8];
    acc.iter().fold(tail, |t, &a| {
        // SAFETY: `lanes` holds 8 words.
        unsafe { _mm256_storeu_si256(lanes.as_mut_ptr().cast(), a) };
        lanes.iter().fold(t, |t, &w| t.wrapping_add(w))
    })
}

#[cfg(test)]
mod tests {
    /// Every path this CPU has sums every word, the tail past the last
    /// whole chunk included, as often as asked.
    #[test]
    fn reads_sum_every_word() {
        for n in [0usize, 1, 63, 64, 127, 128, 129, 1000] {
            let words: Vec<u32> = (0..n as u32).map(|i| i.wrapping_mul(2_654_435_761)).collect();
            let thrice = words.iter().fold(0u32, |t, &w| t.wrapping_add(w)).wrapping_mul(3);
            assert_eq!(super::read_times(&words, 3), thrice, "{n} words");
            assert_eq!(super::read_times_portable(&words, 3), thrice, "{n} words, portable");
            #[cfg(target_arch = "x86_64")]
            {
                if std::arch::is_x86_feature_detected!("avx2") {
                    // SAFETY: AVX2 is present.
                    assert_eq!(unsafe { super::read_times_avx2(&words, 3) }, thrice, "{n} words, AVX2");
                }
                if std::arch::is_x86_feature_detected!("avx512f") {
                    // SAFETY: AVX-512F is present.
                    assert_eq!(unsafe { super::read_times_avx512(&words, 3) }, thrice, "{n} words, AVX-512");
                }
            }
        }
    }
}
