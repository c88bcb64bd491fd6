//! Vectorisable `exp` and `ln` for the hot loops.
//!
//! The element-wise loops of the hot paths (Mahalanobis sums, log-sum-exp, scaling by
//! responsibilities) are compiled again for AVX-512 and AVX2+FMA and picked at run time by
//! `pointlight_simd::multiversion!`; the helpers here are `#[inline(always)]` and branch-free
//! so that LLVM vectorises them there.

/// e^x for x ≤ 0 (log-sum-exp only exponentiates `value - max`), relative error below 4e-16 (two ulps);
/// arguments below -708 are clamped there (e^-708 ≈ 3e-308, negligible next to the max term, which is 1). Branch-free so that loops over it vectorise: Cody-Waite reduction
/// x = n ln2 + r with |r| ≤ ln2/2, a degree-12 Taylor polynomial for e^r, 2^n from the exponent bits.
#[inline(always)]
pub(crate) fn exp_neg(x: f64) -> f64 {
    const LN2_HI: f64 = 6.931_471_803_691_238e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    // `if` rather than `f64::max` and ties-to-even rather than `round`: both map to single
    // vector instructions (vmaxpd, vrndscalepd); `max` and `round` have NaN and
    // half-away-from-zero rules that LLVM lowers to scalar code here.
    let x = if x > -708.0 { x } else { -708.0 };
    let n = (x * std::f64::consts::LOG2_E).round_ties_even();
    let r = (x - n * LN2_HI) - n * LN2_LO;
    let mut p = 1.0 / 479_001_600.0;
    p = p * r + 1.0 / 39_916_800.0;
    p = p * r + 1.0 / 3_628_800.0;
    p = p * r + 1.0 / 362_880.0;
    p = p * r + 1.0 / 40_320.0;
    p = p * r + 1.0 / 5_040.0;
    p = p * r + 1.0 / 720.0;
    p = p * r + 1.0 / 120.0;
    p = p * r + 1.0 / 24.0;
    p = p * r + 1.0 / 6.0;
    p = p * r + 0.5;
    p = p * r + 1.0;
    p = p * r + 1.0;
    // n is in [-1022, 0]: 2^n is a normal number built directly from its biased exponent
    // n + 1023, read off the mantissa of n + 1023 + 2^52 (an `as` cast would be scalar code).
    let biased = (n + (1023.0 + 4_503_599_627_370_496.0)).to_bits() & ((1 << 52) - 1);
    let scale = f64::from_bits(biased << 52);
    p * scale
}

/// f32 version of [`exp_neg`] for the single-precision batch scorer: relative error below 2e-7,
/// arguments clamped at -80 (e^-80 is still a normal f32: subnormal results cost a microcode assist each).
#[inline(always)]
pub(crate) fn exp_neg_f32(x: f32) -> f32 {
    const LN2_HI: f32 = 0.693_359_4;
    const LN2_LO: f32 = -2.121_944_4e-4;
    let x = if x > -80.0 { x } else { -80.0 };
    let n = (x * std::f32::consts::LOG2_E).round_ties_even();
    let r = (x - n * LN2_HI) - n * LN2_LO;
    let mut p = 1.0 / 5040.0;
    p = p * r + 1.0 / 720.0;
    p = p * r + 1.0 / 120.0;
    p = p * r + 1.0 / 24.0;
    p = p * r + 1.0 / 6.0;
    p = p * r + 0.5;
    p = p * r + 1.0;
    p = p * r + 1.0;
    let biased = (n + (127.0 + 8_388_608.0)).to_bits() & ((1 << 23) - 1);
    let scale = f32::from_bits(biased << 23);
    p * scale
}

/// ln x for finite x ≥ 1 (a log-sum-exp's sum, whose largest term is 1), absolute error below
/// 1e-6 · max(1, ln x): vectorisable where `f32::ln` is a libm call per value (136 of them were
/// 6 % of a frame's scoring). x = m 2^e with m in [√½, √2), ln m = 2 atanh s for
/// s = (m − 1)/(m + 1), |s| < 0.172, by its odd series to s⁹.
#[inline(always)]
pub(crate) fn ln_f32(x: f32) -> f32 {
    let bits = x.to_bits();
    let mantissa = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
    let high = mantissa > std::f32::consts::SQRT_2;
    let m = if high { 0.5 * mantissa } else { mantissa };
    let e = ((bits >> 23) as i32 - 127 + i32::from(high)) as f32;
    let s = (m - 1.0) / (m + 1.0);
    let s2 = s * s;
    let series = s2 * (1.0 / 3.0 + s2 * (1.0 / 5.0 + s2 * (1.0 / 7.0 + s2 * (1.0 / 9.0))));
    e * std::f32::consts::LN_2 + 2.0 * s * (1.0 + series)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against the f64 logarithm over the log-sum-exp range (1 to beyond any component count),
    /// mantissas on both sides of √2 and exact powers of two included.
    #[test]
    fn ln_f32_matches_std() {
        let mut worst = 0.0f64;
        for i in 0..=200_000 {
            let x = (1.0 + 1e4 * (i as f64 / 200_000.0).powi(3)) as f32;
            let exact = f64::from(x).ln();
            worst = worst.max((f64::from(ln_f32(x)) - exact).abs() / exact.max(1.0));
        }
        assert!(worst < 1e-6, "worst error {worst}");
        let sqrt2 = std::f32::consts::SQRT_2;
        let around_sqrt2 = [f32::from_bits(sqrt2.to_bits() - 1), sqrt2, f32::from_bits(sqrt2.to_bits() + 1)];
        for x in [1.0f32, 2.0, 4.0, 50.0, 1024.0].into_iter().chain(around_sqrt2) {
            assert!((f64::from(ln_f32(x)) - f64::from(x).ln()).abs() < 1e-6, "{x}");
        }
    }

    #[test]
    fn exp_matches_std_over_the_log_sum_exp_range() {
        let mut worst = 0.0f64;
        for i in 0..=200_000 {
            let x = -700.0 * i as f64 / 200_000.0;
            let rel = (exp_neg(x) - x.exp()).abs() / x.exp();
            worst = worst.max(rel);
        }
        assert!(worst < 4e-16, "worst relative error {worst}");
        assert_eq!(exp_neg(-1000.0), exp_neg(-708.0));
        assert_eq!(exp_neg(0.0), 1.0);
    }

    #[test]
    fn exp_f32_matches_std() {
        let mut worst = 0.0f64;
        for i in 0..=100_000 {
            let x = -80.0 * i as f32 / 100_000.0;
            let exact = (x as f64).exp();
            worst = worst.max((exp_neg_f32(x) as f64 - exact).abs() / exact);
        }
        assert!(worst < 2e-7, "worst relative error {worst}");
    }
}
