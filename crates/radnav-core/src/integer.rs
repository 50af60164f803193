//! Integer helpers of the range-ambiguity arithmetic: greatest common divisor, least
//! common multiple and the modular inverse (the congruence combination of the CRT
//! resolvers and the ratio searches of the seed's grid).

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
    }
}
