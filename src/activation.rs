//! A portable, vectorisable `tanh` for `f32`.
//!
//! The reservoir's state update calls tanh 27 million times to harvest 45,000
//! samples of a 600-unit reservoir, so it must be fast, and native and wasm
//! runs must agree to the bit, so it must not come from a platform's C
//! library. This is the rational minimax approximation used by Eigen
//! (`generic_fast_tanh_float`): a degree-13 odd numerator over a degree-6 even
//! denominator on a clamped input, using only IEEE `+ - * /` (no fused
//! multiply-add), so every platform rounds every step the same way. Its
//! largest error against `f64` tanh, measured over [-10, 10] by the test
//! below, is 4.4e-7 (about 7 `f32` ulps at 1, reached where the
//! input is clamped); near 0 the error is far smaller.

// Eigen's constants as published; the compiler rounds each to the nearest f32.
#[allow(clippy::excessive_precision)]
const CLAMP: f32 = 7.905_311;
#[allow(clippy::excessive_precision)]
const A1: f32 = 4.893_524_6e-3;
#[allow(clippy::excessive_precision)]
const A3: f32 = 6.372_619_3e-4;
#[allow(clippy::excessive_precision)]
const A5: f32 = 1.485_722_4e-5;
#[allow(clippy::excessive_precision)]
const A7: f32 = 5.122_297e-8;
#[allow(clippy::excessive_precision)]
const A9: f32 = -8.604_671_5e-11;
#[allow(clippy::excessive_precision)]
const A11: f32 = 2.000_188e-13;
#[allow(clippy::excessive_precision)]
const A13: f32 = -2.760_768_5e-16;
#[allow(clippy::excessive_precision)]
const B0: f32 = 4.893_525_2e-3;
#[allow(clippy::excessive_precision)]
const B2: f32 = 2.268_434_6e-3;
#[allow(clippy::excessive_precision)]
const B4: f32 = 1.185_347e-4;
#[allow(clippy::excessive_precision)]
const B6: f32 = 1.198_258_4e-6;

/// tanh(x) to within 5e-7, identical on every platform.
#[inline(always)]
#[allow(clippy::excessive_precision)]
pub fn tanh_f32(x: f32) -> f32 {
    let x = x.clamp(-CLAMP, CLAMP);
    let x2 = x * x;
    let mut p = A13;
    p = p * x2 + A11;
    p = p * x2 + A9;
    p = p * x2 + A7;
    p = p * x2 + A5;
    p = p * x2 + A3;
    p = p * x2 + A1;
    p *= x;
    let mut q = B6;
    q = q * x2 + B4;
    q = q * x2 + B2;
    q = q * x2 + B0;
    p / q
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tanh_is_accurate_and_odd() {
        let mut worst = 0.0f64;
        let n = 2_000_000;
        for k in 0..=n {
            let x = -10.0 + 20.0 * k as f64 / n as f64;
            let xf = x as f32;
            let got = f64::from(tanh_f32(xf));
            let want = libm::tanh(f64::from(xf));
            worst = worst.max((got - want).abs());
            assert_eq!(tanh_f32(xf).to_bits(), (-tanh_f32(-xf)).to_bits(), "odd at {xf}");
        }
        assert!(worst < 5e-7, "worst error {worst}");
        assert!(tanh_f32(100.0) <= 1.0 && tanh_f32(100.0) > 0.999_999);
        assert_eq!(tanh_f32(0.0), 0.0);
    }
}
