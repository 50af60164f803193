//! Branch-free rounding for the hot loops (the ambiguity resolvers,
//! the descent engine's residues, the statistical trial).
//!
//! Baseline x86-64 (the default target) has no `roundsd`: `f64::floor` is a libm call, and
//! `v as i64 as f64` costs two int↔float conversions and a data-dependent compare. Here ⌊v⌋
//! is two additions and a 0/1 subtraction. Every function is exact where stated: the
//! callers' decisions (the seed scan's near ties, the trial's bit-identity with the
//! general engine) depend on it.

/// 2⁵² + 2⁵¹: adding it rounds any |v| < 2⁵¹ to an integer (the spacing of f64 in
/// [2⁵², 2⁵³) is 1).
const MAGIC: f64 = 6_755_399_441_055_744.0;

/// rint(v) (nearest, ties to even) exactly for |v| < 2⁵¹ (NaN stays NaN), by the
/// 2⁵²+2⁵¹ trick: the sum lies in [2⁵², 2⁵³), where the spacing of f64 is 1.
#[inline(always)]
pub(crate) fn rint_small(v: f64) -> f64 {
    (v + MAGIC) - MAGIC
}

/// rint(v) (nearest, ties to even) as an integer, exactly for |v| < 2⁵¹, without a
/// float→int conversion: v + (2⁵² + 2⁵¹) lies in [2⁵², 2⁵³), where the f64 spacing is 1,
/// so its bit pattern minus the constant's is the rounded value. (Outside that range or
/// for NaN the answer is unspecified — some integer, no panic.)
#[inline(always)]
pub(crate) fn rint_to_int(v: f64) -> i64 {
    ((v + MAGIC).to_bits() as i64).wrapping_sub(MAGIC.to_bits() as i64)
}

/// ⌊v⌋ exactly for |v| < 2⁵¹ (NaN stays NaN), without a libm call: [`rint_small`]
/// corrected by one when it rounded up — a 0/1 subtraction, not a branch (the rounding
/// direction is random data, a branch would be mispredicted half the time). Never −0.
#[inline(always)]
pub(crate) fn floor_small(v: f64) -> f64 {
    let r = rint_small(v);
    r - f64::from(u8::from(r > v))
}

/// ⌊v⌋ exactly for every v: [`floor_small`] for |v| < 2⁵¹, `floor` beyond (and for NaN).
#[inline(always)]
pub(crate) fn floor_exact(v: f64) -> f64 {
    if v.abs() < 2_251_799_813_685_248.0 {
        floor_small(v)
    } else {
        v.floor()
    }
}

/// x.round() (half away from zero) exactly for |x| < 2⁵¹ without libm (baseline x86-64
/// has no rounding instruction: `round` is a call): ±(⌊a⌋ + [a − ⌊a⌋ ≥ ½]), a = |x|; the
/// difference a − ⌊a⌋ is exact. Larger |x| and NaN give some value or NaN (callers
/// check the range).
#[inline(always)]
pub(crate) fn round_half_away_small(x: f64) -> f64 {
    let a = x.abs();
    let fl = floor_small(a);
    let r = fl + if a - fl >= 0.5 { 1.0 } else { 0.0 };
    if x < 0.0 {
        -r
    } else {
        r
    }
}

/// The nearest integer (halves away from zero, as `f64::round`), for |v| < 2⁵³.
#[inline]
pub(crate) fn round_fast(v: f64) -> i64 {
    let r = floor_exact(v.abs() + 0.5);
    (if v < 0.0 { -r } else { r }) as i64
}

/// x mod L in [0, L) with a precomputed 1/L (the same residue as
/// [`crate::noise::wrap`] to rounding).
#[inline]
pub(crate) fn wrap_fast(x: f64, l: f64, inv_l: f64) -> f64 {
    let b = x - floor_exact(x * inv_l) * l;
    if b < 0.0 {
        b + l
    } else if b >= l {
        b - l
    } else {
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn floor_and_rint_are_exact() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let specials = [
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.5,
            2.5,
            -2.5,
            0.999_999_999_999_999_9,
            -1e-300,
            4503599627370495.5,
            -4503599627370495.5,
            2.0f64.powi(51) - 0.5,
            1e300,
            -1e300,
        ];
        for v in specials.into_iter().chain((0..100_000).map(|i| {
            let e = (i % 60) - 10;
            (rng.random::<f64>() - 0.5) * 2.0f64.powi(e)
        })) {
            assert_eq!(floor_exact(v), v.floor(), "{v}");
            if v.abs() < 2.0f64.powi(51) {
                assert_eq!(floor_small(v), v.floor(), "{v}");
                assert_eq!(rint_small(v), v.round_ties_even(), "{v}");
                assert_eq!(rint_to_int(v), v.round_ties_even() as i64, "{v}");
            }
        }
        assert!(floor_exact(f64::NAN).is_nan());
    }
}
