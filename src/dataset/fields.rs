//! The CSV's fields as text: parsing a reading, splitting a row at its
//! commas, and writing readings, counts and colour codes exactly as
//! `format!` writes them, without its general machinery (the data's hash is
//! of this text, so every byte is pinned by the tests below).

/// `s.parse::<f64>()`, with a fast path for the plain decimals that `recna
/// collect` writes (`-0.123456`, `-1`): with at most 15 digits, the digits
/// are an exact integer m < 2^53 and the value m / 10^k is one correctly
/// rounded division of two exact doubles, so it is the double nearest the
/// decimal, which `parse` returns too (Clinger's fast path, which `parse`
/// reaches itself only after more general checks). Anything else (an
/// exponent, a sign `+`, more digits, a malformed field) goes to `parse`,
/// with its value or its error.
pub(super) fn parse_f64(s: &str) -> Result<f64, std::num::ParseFloatError> {
    const POW10: [f64; 16] = [1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15];
    let (negative, body) = match s.as_bytes() {
        [b'-', rest @ ..] => (true, rest),
        all => (false, all),
    };
    let (mut m, mut digits, mut point) = (0u64, 0usize, None);
    for &c in body {
        match c {
            b'0'..=b'9' if digits < 15 => {
                m = m * 10 + u64::from(c - b'0');
                digits += 1;
            }
            b'.' if point.is_none() => point = Some(digits),
            _ => return s.parse(),
        }
    }
    if digits == 0 {
        return s.parse();
    }
    let v = m as f64 / POW10[point.map_or(0, |at| digits - at)];
    Ok(if negative { -v } else { v })
}

/// The fields of `line` (`line.split(',')`) into `fields`, emptied first:
/// a byte scan, cheaper than `split`'s search for fields this short, into
/// one buffer for every line.
pub(super) fn split_commas<'a>(line: &'a str, fields: &mut Vec<&'a str>) {
    fields.clear();
    let mut start = 0;
    for (at, &b) in line.as_bytes().iter().enumerate() {
        if b == b',' {
            // A comma is one byte of UTF-8, so both ends are boundaries.
            fields.push(&line[start..at]);
            start = at + 1;
        }
    }
    fields.push(&line[start..]);
}

/// Appends `v` as `format!("{v:.6}")` writes it, the same text (exactly
/// rounded, ties to even, the sign of a negative value kept even when it
/// rounds to zero) without the general formatting machinery: |v| × 10⁶ is
/// rounded in integer arithmetic on v's binary significand (below 9.2 ×
/// 10¹⁸, |v| × 10⁶ × 2 fits in 84 bits). Larger values and non-finite ones
/// go to `format!`.
pub(super) fn push_fixed6(out: &mut Vec<u8>, v: f64) {
    const SCALE: u128 = 1_000_000;
    if !v.is_finite() || v.abs() >= 9.2e18 {
        out.extend_from_slice(format!("{v:.6}").as_bytes());
        return;
    }
    let bits = v.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let fraction = u128::from(bits & ((1 << 52) - 1));
    // |v| = significand × 2^exponent, exactly.
    let (significand, exponent) = if biased == 0 { (fraction, -1074) } else { (fraction | (1 << 52), biased - 1075) };
    let scaled = significand * SCALE;
    let rounded = if exponent >= 0 {
        scaled << exponent
    } else {
        let shift = exponent.unsigned_abs();
        if shift >= 127 {
            // Below 2^53 × 10^6 × 2^-127: far under half a millionth.
            0
        } else {
            let (quotient, rest) = (scaled >> shift, scaled & ((1u128 << shift) - 1));
            let half = 1u128 << (shift - 1);
            quotient + u128::from(rest > half || (rest == half && quotient & 1 == 1))
        }
    };
    if v.is_sign_negative() {
        out.push(b'-');
    }
    // Below 2^64 (|v| < 1.8 × 10¹³: every reading, pose and heading), the
    // digits by u64 arithmetic: u128 division and `Display` took a quarter
    // of `recna train`'s time at 100 units, rendering the data to hash it.
    let Ok(rounded) = u64::try_from(rounded) else {
        out.extend_from_slice(format!("{}.{:06}", rounded / SCALE, rounded % SCALE).as_bytes());
        return;
    };
    push_u64(out, rounded / 1_000_000);
    let mut digits = *b".000000";
    let mut rest = rounded % 1_000_000;
    for d in digits[1..].iter_mut().rev() {
        *d = b'0' + (rest % 10) as u8;
        rest /= 10;
    }
    out.extend_from_slice(&digits);
}

/// Appends `n` in decimal, as `format!("{n}")` writes it.
pub(super) fn push_u64(out: &mut Vec<u8>, mut n: u64) {
    let mut digits = [0u8; 20];
    let mut at = digits.len();
    loop {
        at -= 1;
        digits[at] = b'0' + (n % 10) as u8;
        n /= 10;
        if n == 0 {
            break;
        }
    }
    out.extend_from_slice(&digits[at..]);
}

/// Writes a colour code as `format!("{c}")` does (`-1`, `0`, `1`; anything
/// else through `format!`).
pub(super) fn push_code(out: &mut Vec<u8>, c: f64) {
    match c {
        1.0 => out.push(b'1'),
        -1.0 => out.extend_from_slice(b"-1"),
        0.0 if c.is_sign_positive() => out.push(b'0'),
        _ => out.extend_from_slice(format!("{c}").as_bytes()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    fn fixed6(v: f64) -> String {
        let mut s = Vec::new();
        push_fixed6(&mut s, v);
        String::from_utf8(s).expect("ASCII")
    }

    /// The fast path of `parse_f64` gives `parse`'s bits, and anything it
    /// does not take goes to `parse`: fixed decimals of every width of the
    /// data's magnitudes and of random doubles, 15 and 16 digits, signed
    /// zeros, and fields that are not plain decimals.
    #[test]
    fn parse_f64_is_parse_bit_for_bit() {
        let mut rng = Rng::seed_from_u64(8);
        let mut fields: Vec<String> = [
            "",
            "-",
            ".",
            "-.",
            "1.",
            ".5",
            "-.5",
            "+1",
            "+0.5",
            "1e5",
            "1.5E-3",
            "inf",
            "-inf",
            "NaN",
            "-0",
            "0",
            "-0.000000",
            "0.000000",
            "1.2.3",
            "1-2",
            " 1",
            "1 ",
            "--1",
            "123456789012345",
            "1234567890123456",
            "0.999999999999999",
            "0.9999999999999999",
            "000000000000001.5",
            "999999999999999.",
            "9007199254740993",
            "0.1",
            "0.2",
            "0.3",
            "2.5",
            "-122.0703125",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        for _ in 0..100_000 {
            let v = (rng.uniform() * 2.0 - 1.0) * [1.0, 100.0, 5000.0, 1e-3][fields.len() % 4];
            let d = fields.len() % 16;
            fields.push(format!("{v:.d$}"));
            fields.push(format!("{v:.6}"));
            fields.push(format!("{}", f64::from_bits(rng.next_u64())));
        }
        for f in &fields {
            match (parse_f64(f), f.parse::<f64>()) {
                (Ok(a), Ok(b)) => assert_eq!(a.to_bits(), b.to_bits(), "`{f}`: {a} against {b}"),
                (Err(a), Err(b)) => assert_eq!(a, b, "`{f}`"),
                (a, b) => panic!("`{f}`: {a:?} against {b:?}"),
            }
        }
    }

    /// The fast formatter writes what `format!("{v:.6}")` writes: for random
    /// bit patterns of every exponent, exact ties (odd multiples of 2^-k
    /// whose 7th decimal is a 5 and nothing after it), the doubles either
    /// side of a tie, signed zeros, subnormals and huge values.
    #[test]
    fn fixed6_is_format_bit_for_bit() {
        let mut rng = Rng::seed_from_u64(6);
        let mut values =
            vec![0.0, -0.0, 1.0, -1.0, 0.5e-6, -0.5e-6, 1e-7, -1e-7, 9.2e18, -9.3e18, 1e300, 5e-324, -5e-324];
        values.extend([0.0078125, 122.0703125, -122.0703125, 0.0234375, 2.5e-6, 3.5e-6, 0.9999995, 999999.9999995]);
        // Either side of 2^64 millionths, where the digits leave u64.
        let edge = u64::MAX as f64 / 1e6;
        for k in -40i64..=40 {
            let v = f64::from_bits(edge.to_bits().wrapping_add_signed(k));
            values.extend([v, -v]);
        }
        for _ in 0..200_000 {
            values.push(f64::from_bits(rng.next_u64()));
            // Readings, poses and headings of the magnitudes recorded.
            values.push((rng.uniform() - 0.5) * [1.0, 30.0, 2000.0, 720.0, 1e-5, 1e9][(rng.next_u64() % 6) as usize]);
        }
        // Exact ties: m × 2^-k with m × 10^6 × 2^-k ending in .5.
        for k in 1..=60 {
            for _ in 0..500 {
                let m = (rng.next_u64() >> 20) | 1;
                let v = m as f64 / 2f64.powi(k);
                values.extend([v, -v, f64::from_bits(v.to_bits() + 1), f64::from_bits(v.to_bits() - 1)]);
            }
            let tie = 15625.0 * ((rng.next_u64() % 1000) as f64 * 2.0 + 1.0) / 128.0;
            values.extend([tie, f64::from_bits(tie.to_bits() + 1), f64::from_bits(tie.to_bits() - 1)]);
        }
        for v in values.into_iter().filter(|v| v.is_finite()) {
            assert_eq!(fixed6(v), format!("{v:.6}"), "{v:e} ({:#x})", v.to_bits());
        }
        for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(fixed6(v), format!("{v:.6}"));
        }
        for n in [0, 1, 9, 10, 99, 100, 999_999, 1_000_000, u64::from(u32::MAX), u64::MAX - 1, u64::MAX] {
            let mut s = b"x".to_vec();
            push_u64(&mut s, n);
            assert_eq!(s, format!("x{n}").into_bytes());
        }
        for c in [-1.0, 0.0, -0.0, 1.0, 0.5] {
            let mut s = Vec::new();
            push_code(&mut s, c);
            assert_eq!(s, format!("{c}").into_bytes());
        }
    }
}
