//! Typed reference frames.
//!
//! A vector carries the frame it is expressed in as a type parameter, so that a vector of
//! the instrument frame cannot be added to one of a ground frame by mistake (the habit is
//! taken from `sguaba`). The frames are zero-sized markers; [`FrameVector`] is a plain
//! `[f64; 3]` underneath and costs nothing at run time.
//!
//! The instrument frame OXYZ of the landing radar (SPEC A.1): +X points away from the
//! surface (up, for a level lander); Y and Z complete a right-handed frame.

use core::fmt;
use core::marker::PhantomData;
use core::ops::{Add, Mul, Neg, Sub};

/// A marker for a reference frame.
pub trait Frame: Copy + Clone + fmt::Debug + PartialEq + Default + 'static {
    /// A short name used when printing vectors.
    const NAME: &'static str;
}

/// The landing radar's instrument frame OXYZ (SPEC A.1): +X away from the surface,
/// right-handed.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default)]
pub struct Instrument;

impl Frame for Instrument {
    const NAME: &'static str = "instrument";
}

/// A 3-vector expressed in frame `F`. Components in SI units (the meaning — position,
/// velocity, direction — is the caller's; names say which, e.g. `velocity_mps`).
#[derive(Copy, Clone, PartialEq, Default)]
pub struct FrameVector<F: Frame> {
    xyz: [f64; 3],
    frame: PhantomData<F>,
}

/// A vector in the instrument frame (SPEC A.1).
pub type InstrumentVector = FrameVector<Instrument>;

impl<F: Frame> fmt::Debug for FrameVector<F> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}({}, {}, {})",
            F::NAME,
            self.xyz[0],
            self.xyz[1],
            self.xyz[2]
        )
    }
}

impl<F: Frame> FrameVector<F> {
    /// The vector with components `(x, y, z)` in frame `F`.
    pub const fn new(x: f64, y: f64, z: f64) -> Self {
        Self {
            xyz: [x, y, z],
            frame: PhantomData,
        }
    }

    /// The vector from an array of components.
    pub const fn from_array(xyz: [f64; 3]) -> Self {
        Self {
            xyz,
            frame: PhantomData,
        }
    }

    /// The zero vector.
    pub const fn zero() -> Self {
        Self::new(0.0, 0.0, 0.0)
    }

    /// The components as an array.
    pub const fn to_array(self) -> [f64; 3] {
        self.xyz
    }

    /// X component.
    pub const fn x(self) -> f64 {
        self.xyz[0]
    }
    /// Y component.
    pub const fn y(self) -> f64 {
        self.xyz[1]
    }
    /// Z component.
    pub const fn z(self) -> f64 {
        self.xyz[2]
    }

    /// Scalar product.
    pub fn dot(self, o: Self) -> f64 {
        self.xyz[0] * o.xyz[0] + self.xyz[1] * o.xyz[1] + self.xyz[2] * o.xyz[2]
    }

    /// Vector product (right-handed).
    pub fn cross(self, o: Self) -> Self {
        let [a0, a1, a2] = self.xyz;
        let [b0, b1, b2] = o.xyz;
        Self::new(a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0)
    }

    /// Euclidean norm.
    pub fn norm(self) -> f64 {
        self.dot(self).sqrt()
    }

    /// The unit vector along `self`, or `None` for a zero or non-finite vector.
    pub fn normalize(self) -> Option<Self> {
        let n = self.norm();
        if n > 0.0 && n.is_finite() {
            Some(self * (1.0 / n))
        } else {
            None
        }
    }

    /// True when every component is finite.
    pub fn is_finite(self) -> bool {
        self.xyz.iter().all(|c| c.is_finite())
    }
}

impl<F: Frame> Add for FrameVector<F> {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self::new(
            self.xyz[0] + o.xyz[0],
            self.xyz[1] + o.xyz[1],
            self.xyz[2] + o.xyz[2],
        )
    }
}

impl<F: Frame> Sub for FrameVector<F> {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Self::new(
            self.xyz[0] - o.xyz[0],
            self.xyz[1] - o.xyz[1],
            self.xyz[2] - o.xyz[2],
        )
    }
}

impl<F: Frame> Neg for FrameVector<F> {
    type Output = Self;
    fn neg(self) -> Self {
        Self::new(-self.xyz[0], -self.xyz[1], -self.xyz[2])
    }
}

impl<F: Frame> Mul<f64> for FrameVector<F> {
    type Output = Self;
    fn mul(self, s: f64) -> Self {
        Self::new(self.xyz[0] * s, self.xyz[1] * s, self.xyz[2] * s)
    }
}

impl<F: Frame> Mul<FrameVector<F>> for f64 {
    type Output = FrameVector<F>;
    fn mul(self, v: FrameVector<F>) -> FrameVector<F> {
        v * self
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn cross_is_right_handed() {
        let x = InstrumentVector::new(1.0, 0.0, 0.0);
        let y = InstrumentVector::new(0.0, 1.0, 0.0);
        assert_eq!(x.cross(y), InstrumentVector::new(0.0, 0.0, 1.0));
        assert_eq!(y.cross(x), InstrumentVector::new(0.0, 0.0, -1.0));
    }

    #[test]
    fn normalize_rejects_zero_and_nan() {
        assert!(InstrumentVector::zero().normalize().is_none());
        assert!(InstrumentVector::new(f64::NAN, 0.0, 0.0)
            .normalize()
            .is_none());
        let u = InstrumentVector::new(3.0, 4.0, 0.0).normalize().unwrap();
        assert_abs_diff_eq!(u.norm(), 1.0, epsilon = 1e-15);
        assert_abs_diff_eq!(u.x(), 0.6, epsilon = 1e-15);
    }
}
