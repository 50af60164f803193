//! Integer helpers of the range-ambiguity arithmetic: the greatest common divisor, the
//! modular inverse (the congruence combination of the CRT resolvers) and near-integer
//! ratios of two half-wavelengths (their common step).

/// The greatest common divisor of a and b, non-negative (gcd(0, 0) = 0).
///
/// ```
/// use radnav_core::integer::gcd;
/// assert_eq!(gcd(20, -15), 5);
/// assert_eq!(gcd(0, 7), 7);
/// ```
pub fn gcd(mut a: i64, mut b: i64) -> i64 {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a.abs()
}

/// x ∈ [0, m) with a·x ≡ 1 (mod m), for m ≥ 1 and gcd(a, m) = 1 (0 when m = 1).
///
/// ```
/// use radnav_core::integer::mod_inv;
/// assert_eq!(mod_inv(3, 5), 2);
/// assert_eq!(mod_inv(-2, 5), 2);
/// ```
pub fn mod_inv(a: i64, m: i64) -> i64 {
    let (mut r0, mut r1) = (a.rem_euclid(m), m);
    let (mut s0, mut s1) = (1i64, 0i64);
    while r1 != 0 {
        let q = r0 / r1;
        (r0, r1) = (r1, r0 - q * r1);
        (s0, s1) = (s1, s0 - q * s1);
    }
    s0.rem_euclid(m)
}

/// The near-integer ratio a : b ≈ p : q of two positive lengths: the smallest q ≤ `max_q`
/// for which p = round(a/b·q) ≥ 1, gcd(p, q) = 1 and the two steps a/p and b/q agree to
/// `rel_tol` of a/p; with the mean step (a/p + b/q)/2. None when no q ≤ `max_q` qualifies.
///
/// ```
/// use radnav_core::integer::near_ratio;
/// // the seed's (f1, f2) half-wavelengths: 4 : 3, step ≈ 609.6 m
/// let (p, q, m) = near_ratio(2438.0, 1829.0, 12, 1e-3).unwrap();
/// assert_eq!((p, q), (4, 3));
/// assert!((m - 609.58).abs() < 0.01);
/// ```
pub fn near_ratio(a: f64, b: f64, max_q: i64, rel_tol: f64) -> Option<(i64, i64, f64)> {
    for q in 1..=max_q {
        let p = (a / b * q as f64).round() as i64;
        if p < 1 {
            continue;
        }
        let (m1, m2) = (a / p as f64, b / q as f64);
        if (m1 - m2).abs() < rel_tol * m1 && gcd(p, q) == 1 {
            return Some((p, q, 0.5 * (m1 + m2)));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn gcd_divides_both_and_is_the_largest(a in -10_000i64..10_000, b in -10_000i64..10_000) {
            let g = gcd(a, b);
            prop_assert!(g >= 0);
            if g == 0 {
                prop_assert!(a == 0 && b == 0);
            } else {
                prop_assert_eq!(a % g, 0);
                prop_assert_eq!(b % g, 0);
                prop_assert_eq!(gcd(a / g, b / g), 1);
            }
        }

        #[test]
        fn mod_inv_inverts(a in -10_000i64..10_000, m in 1i64..5_000) {
            prop_assume!(gcd(a, m) == 1);
            let x = mod_inv(a, m);
            prop_assert!((0..m).contains(&x));
            prop_assert_eq!((a.rem_euclid(m) * x) % m, 1 % m);
        }

        #[test]
        fn near_ratio_is_coprime_and_within_tolerance(a in 1.0f64..5000.0, b in 1.0f64..5000.0) {
            if let Some((p, q, m)) = near_ratio(a, b, 12, 1e-3) {
                prop_assert!(p >= 1 && (1..=12).contains(&q));
                prop_assert_eq!(gcd(p, q), 1);
                let (m1, m2) = (a / p as f64, b / q as f64);
                prop_assert!((m1 - m2).abs() < 1e-3 * m1);
                prop_assert!(m >= m1.min(m2) && m <= m1.max(m2));
            }
        }
    }

    #[test]
    fn near_ratio_of_the_seed_pairs() {
        for (a, b, want) in [
            (2438.0, 1829.0, (4, 3)),
            (1829.0, 1463.0, (5, 4)),
            (1463.0, 2438.0, (3, 5)),
        ] {
            let (p, q, _) = near_ratio(a, b, 12, 1e-3).unwrap();
            assert_eq!((p, q), want, "{a} : {b}");
        }
        // 1000 : 997 is no ratio of integers up to 12 at 1e-3
        assert_eq!(near_ratio(1000.0, 997.0, 12, 1e-3), None);
    }
}
