//! Terrain models: where a beam direction meets the ground (SPEC A.3).
//!
//! - [`Terrain::Plane`] (the fast path): a plane through the datum origin with unit normal
//!   n (toward the sky, n_x > 0) in the ground frame, {p : n·p = 0}. From the instrument
//!   at p the range along a unit direction q is D = −(n·p)/(n·q) when n·q < 0 and n·p > 0;
//!   otherwise the beam misses (no return).
//! - [`Terrain::HeightMap`]: heights x = H(y, z) on a regular grid, bilinear between the
//!   nodes. A ray is walked cell by cell through the grid (a 2-D digital differential
//!   analyser) inside the slab h_min − 1 ≤ x ≤ h_max; within a cell the bilinear height
//!   along the ray is a quadratic in the ray parameter s, so f(s) = x(s) − H(y(s), z(s))
//!   is a quadratic whose first root in the cell is solved in closed form (cells whose
//!   highest node is below the ray are skipped). A lookup visits at most ny + nz cells,
//!   each in constant time, whatever the heights or slopes. Rays that leave the grid
//!   give no return. Boulders, craters and slopes are studied with it.

use crate::error::Param;
use crate::sim_error::SimError;
use crate::trajectory::GroundVector;

/// A ray that enters the height slab this close (m, vertically) to the surface hits it
/// there.
const MARCH_TOL_M: f64 = 1e-7;

/// The largest height magnitude of a height-map node, m (10 000 km).
pub const MAX_HEIGHT_M: f64 = 1e7;

/// A plane terrain through the datum origin (SPEC A.3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    normal: GroundVector,
}

impl Plane {
    /// The level plane x = 0.
    pub fn level() -> Self {
        Self {
            normal: GroundVector::new(1.0, 0.0, 0.0),
        }
    }

    /// The plane whose normal deviates from the vertical by `a_rad` in the plane XY and
    /// `b_rad` in the plane XZ: n = normalize(1, tan a, tan b) (the SPEC A.6 angle
    /// convention), |a|, |b| < 89°.
    pub fn from_slope(a_rad: f64, b_rad: f64) -> Result<Self, SimError> {
        let lim = 89.0f64.to_radians();
        if !(a_rad.is_finite() && b_rad.is_finite()) || a_rad.abs() >= lim || b_rad.abs() >= lim {
            return Err(SimError::param(
                Param::TerrainSlope,
                format!(
                    "slopes must be finite and within ±89°, got ({}, {})°",
                    a_rad.to_degrees(),
                    b_rad.to_degrees()
                ),
            ));
        }
        let normal = GroundVector::new(1.0, a_rad.tan(), b_rad.tan())
            .normalize()
            .ok_or_else(|| SimError::param(Param::TerrainSlope, "degenerate slope"))?;
        Ok(Self { normal })
    }

    /// The unit normal (ground frame, toward the sky).
    pub fn normal(&self) -> GroundVector {
        self.normal
    }

    /// Range from `p` along unit `q`, or `None` when the beam misses.
    #[inline]
    pub fn range(&self, p: GroundVector, q: GroundVector) -> Option<f64> {
        let c = self.normal.dot(q);
        let h = self.normal.dot(p);
        (c < 0.0 && h > 0.0).then(|| -h / c)
    }
}

/// A regular-grid height map, bilinear between nodes (SPEC A.3).
///
/// Node (i, j) sits at y = y0 + i·d, z = z0 + j·d and has height `heights[i·nz + j]` (m,
/// ground +X). A CSV file holds one row per i (y) and one column per j (z).
#[derive(Debug, Clone, PartialEq)]
pub struct HeightMap {
    heights: Vec<f64>,
    ny: usize,
    nz: usize,
    spacing_m: f64,
    origin_m: [f64; 2],
    h_min: f64,
    h_max: f64,
}

impl HeightMap {
    /// Build a height map from row-major heights (`ny` rows along y, `nz` columns along z),
    /// node spacing `spacing_m` and the position (y0, z0) of node (0, 0).
    pub fn new(
        heights: Vec<f64>,
        ny: usize,
        nz: usize,
        spacing_m: f64,
        origin_m: [f64; 2],
    ) -> Result<Self, SimError> {
        if ny < 2 || nz < 2 {
            return Err(SimError::InvalidHeightMap(format!(
                "at least 2×2 nodes needed, got {ny}×{nz}"
            )));
        }
        if heights.len() != ny * nz {
            return Err(SimError::InvalidHeightMap(format!(
                "{} heights for a {ny}×{nz} grid",
                heights.len()
            )));
        }
        if !(spacing_m.is_finite() && spacing_m > 0.0) {
            return Err(SimError::param(
                Param::TerrainSpacing,
                format!("must be finite and > 0, got {spacing_m}"),
            ));
        }
        if !(origin_m[0].is_finite() && origin_m[1].is_finite()) {
            return Err(SimError::param(Param::TerrainOrigin, "must be finite"));
        }
        if let Some((k, h)) = heights.iter().enumerate().find(|(_, h)| !h.is_finite()) {
            return Err(SimError::InvalidHeightMap(format!(
                "height at row {}, column {} is not finite ({h})",
                k / nz + 1,
                k % nz + 1
            )));
        }
        if let Some((k, h)) = heights
            .iter()
            .enumerate()
            .find(|(_, h)| h.abs() > MAX_HEIGHT_M)
        {
            return Err(SimError::InvalidHeightMap(format!(
                "height at row {}, column {} is {h:e} m, beyond ±{MAX_HEIGHT_M:e} m",
                k / nz + 1,
                k % nz + 1
            )));
        }
        let h_min = heights.iter().copied().fold(f64::INFINITY, f64::min);
        let h_max = heights.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Ok(Self {
            heights,
            ny,
            nz,
            spacing_m,
            origin_m,
            h_min,
            h_max,
        })
    }

    /// Grid size (rows along y, columns along z).
    pub fn shape(&self) -> (usize, usize) {
        (self.ny, self.nz)
    }

    /// Bilinear height and gradient (∂H/∂y, ∂H/∂z) at (y, z), or `None` outside the grid.
    #[inline]
    pub fn height_and_gradient(&self, y: f64, z: f64) -> Option<(f64, f64, f64)> {
        let u = (y - self.origin_m[0]) / self.spacing_m;
        let v = (z - self.origin_m[1]) / self.spacing_m;
        let (umax, vmax) = ((self.ny - 1) as f64, (self.nz - 1) as f64);
        if !(u >= 0.0 && v >= 0.0 && u <= umax && v <= vmax) {
            return None;
        }
        let i = (u.floor() as usize).min(self.ny - 2);
        let j = (v.floor() as usize).min(self.nz - 2);
        let (s, t) = (u - i as f64, v - j as f64);
        let h = |a: usize, b: usize| self.heights[a * self.nz + b];
        let (h00, h01, h10, h11) = (h(i, j), h(i, j + 1), h(i + 1, j), h(i + 1, j + 1));
        let height =
            h00 * (1.0 - s) * (1.0 - t) + h10 * s * (1.0 - t) + h01 * (1.0 - s) * t + h11 * s * t;
        let dy = ((h10 - h00) * (1.0 - t) + (h11 - h01) * t) / self.spacing_m;
        let dz = ((h01 - h00) * (1.0 - s) + (h11 - h10) * s) / self.spacing_m;
        Some((height, dy, dz))
    }

    /// Range from `p` along unit `q`, or `None` (miss, outside the grid, or instrument
    /// below the surface). Cost: at most ny + nz cells, whatever the heights.
    #[inline]
    pub fn range(&self, p: GroundVector, q: GroundVector) -> Option<f64> {
        self.range_counted(p, q).0
    }

    /// [`Self::range`] and the number of grid cells the walk visited.
    pub fn range_counted(&self, p: GroundVector, q: GroundVector) -> (Option<f64>, usize) {
        let (h0, _, _) = self
            .height_and_gradient(p.y(), p.z())
            .unwrap_or((f64::NAN, 0.0, 0.0));
        if h0.is_finite() && p.x() <= h0 {
            return (None, 0);
        }
        // The s-interval in which the ray is inside the grid's bounding box.
        let mut s_lo = 0.0f64;
        let mut s_hi = f64::INFINITY;
        let y1 = self.origin_m[0] + (self.ny - 1) as f64 * self.spacing_m;
        let z1 = self.origin_m[1] + (self.nz - 1) as f64 * self.spacing_m;
        for (pc, qc, lo, hi) in [
            (p.y(), q.y(), self.origin_m[0], y1),
            (p.z(), q.z(), self.origin_m[1], z1),
            (p.x(), q.x(), self.h_min - 1.0, self.h_max),
        ] {
            if qc == 0.0 {
                if pc < lo || pc > hi {
                    return (None, 0);
                }
            } else {
                let (a, b) = ((lo - pc) / qc, (hi - pc) / qc);
                s_lo = s_lo.max(a.min(b));
                s_hi = s_hi.min(a.max(b));
            }
        }
        if s_lo.is_nan() || s_hi.is_nan() || s_lo > s_hi || !s_hi.is_finite() {
            return (None, 0);
        }
        // Where the ray enters the slab: a hit there (level ground enters at its surface),
        // or, below the surface, a wall at the grid edge (no return).
        let Some((h, _, _)) = self.height_and_gradient(p.y() + s_lo * q.y(), p.z() + s_lo * q.z())
        else {
            return (None, 0);
        };
        let f = p.x() + s_lo * q.x() - h;
        if f <= MARCH_TOL_M {
            return ((f >= -MARCH_TOL_M).then_some(s_lo), 1);
        }
        // Grid coordinates along the ray: u(s) = u0 + du·s, v(s) = v0 + dv·s.
        let d = self.spacing_m;
        let (u0, du) = ((p.y() - self.origin_m[0]) / d, q.y() / d);
        let (v0, dv) = ((p.z() - self.origin_m[1]) / d, q.z() / d);
        let cell_of = |w: f64, n: usize| (w.floor().max(0.0) as usize).min(n - 2);
        let mut i = cell_of(u0 + du * s_lo, self.ny);
        let mut j = cell_of(v0 + dv * s_lo, self.nz);
        // The s at which the ray leaves cell index k along an axis (∞ when parallel).
        let exit = |k: usize, w0: f64, dw: f64| {
            if dw > 0.0 {
                ((k + 1) as f64 - w0) / dw
            } else if dw < 0.0 {
                (k as f64 - w0) / dw
            } else {
                f64::INFINITY
            }
        };
        let mut s_a = s_lo;
        let mut cells = 0;
        let max_cells = self.ny + self.nz;
        while cells < max_cells {
            cells += 1;
            let (su, sv) = (exit(i, u0, du), exit(j, v0, dv));
            let s_b = su.min(sv).min(s_hi);
            if let Some(s) = self.hit_in_cell(p, q, i, j, s_a, s_b, (u0, du), (v0, dv)) {
                return (Some(s), cells);
            }
            if s_b >= s_hi {
                return (None, cells);
            }
            // Step into the neighbouring cell(s) the ray crosses into at s_b.
            let step = |k: usize, dw: f64, n: usize| -> Option<usize> {
                if dw > 0.0 {
                    (k + 2 < n).then_some(k + 1)
                } else {
                    k.checked_sub(1)
                }
            };
            if su <= s_b {
                match step(i, du, self.ny) {
                    Some(k) => i = k,
                    None => return (None, cells),
                }
            }
            if sv <= s_b {
                match step(j, dv, self.nz) {
                    Some(k) => j = k,
                    None => return (None, cells),
                }
            }
            s_a = s_b;
        }
        (None, cells)
    }

    /// The first s in [s_a, s_b] at which the ray meets the bilinear patch of cell (i, j),
    /// the ray being above it at s_a. Along the ray the patch height is a quadratic in
    /// t = s − s_a, so f(t) = x − H = C + B·t + A·t² is solved in closed form.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn hit_in_cell(
        &self,
        p: GroundVector,
        q: GroundVector,
        i: usize,
        j: usize,
        s_a: f64,
        s_b: f64,
        (u0, du): (f64, f64),
        (v0, dv): (f64, f64),
    ) -> Option<f64> {
        let h = |a: usize, b: usize| self.heights[a * self.nz + b];
        let (h00, h01, h10, h11) = (h(i, j), h(i, j + 1), h(i + 1, j), h(i + 1, j + 1));
        let (x_a, x_b) = (p.x() + s_a * q.x(), p.x() + s_b * q.x());
        if x_a.min(x_b) > h00.max(h01).max(h10).max(h11) {
            return None;
        }
        let (e_a, e_b, e_ab) = (h10 - h00, h01 - h00, h00 - h10 - h01 + h11);
        let (a_a, b_a) = (u0 + du * s_a - i as f64, v0 + dv * s_a - j as f64);
        let c = x_a - (h00 + e_a * a_a + e_b * b_a + e_ab * a_a * b_a);
        if c <= MARCH_TOL_M {
            return Some(s_a);
        }
        let b = q.x() - (e_a * du + e_b * dv + e_ab * (a_a * dv + b_a * du));
        let a = -e_ab * du * dv;
        let t_max = s_b - s_a;
        // Smallest root in (0, t_max] of C + B·t + A·t² (C > 0).
        let t = if a == 0.0 || (a * t_max * t_max).abs() <= 1e-12 * (c + (b * t_max).abs()) {
            (b < 0.0).then(|| -c / b)?
        } else {
            let disc = b * b - 4.0 * a * c;
            if disc < 0.0 {
                return None;
            }
            let qq = -0.5 * (b + b.signum() * disc.sqrt());
            let (r1, r2) = (qq / a, if qq != 0.0 { c / qq } else { f64::NAN });
            [r1, r2]
                .into_iter()
                .filter(|r| *r > 0.0)
                .fold(f64::INFINITY, f64::min)
        };
        (t <= t_max).then_some(s_a + t)
    }

    /// Unit surface normal (toward the sky) and the height of `p` above the tangent plane
    /// at the point below it, or `None` outside the grid.
    pub fn truth_below(&self, p: GroundVector) -> Option<(GroundVector, f64)> {
        let (h, dy, dz) = self.height_and_gradient(p.y(), p.z())?;
        let n = GroundVector::new(1.0, -dy, -dz).normalize()?;
        Some((n, (p.x() - h) * n.x()))
    }
}

/// The terrain of a descent.
#[derive(Debug, Clone, PartialEq)]
pub enum Terrain {
    /// A plane (fast path).
    Plane(Plane),
    /// A bilinear height map, walked cell by cell.
    HeightMap(HeightMap),
}

impl Terrain {
    /// Range from `p` along unit `q` (ground frame), or `None` when the beam misses.
    #[inline]
    pub fn range(&self, p: GroundVector, q: GroundVector) -> Option<f64> {
        match self {
            Terrain::Plane(pl) => pl.range(p, q),
            Terrain::HeightMap(hm) => hm.range(p, q),
        }
    }

    /// The true surface normal (unit, ground frame, toward the sky) below `p` and the
    /// height of `p` above the (tangent) plane there; `None` off a height map.
    pub fn truth_below(&self, p: GroundVector) -> Option<(GroundVector, f64)> {
        match self {
            Terrain::Plane(pl) => Some((pl.normal, pl.normal.dot(p))),
            Terrain::HeightMap(hm) => hm.truth_below(p),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;
    use proptest::prelude::*;

    #[test]
    fn level_plane_range() {
        let pl = Plane::level();
        let q = GroundVector::new(-70f64.to_radians().sin(), 0.2, -0.1)
            .normalize()
            .unwrap();
        let p = GroundVector::new(1000.0, 5.0, 3.0);
        assert_abs_diff_eq!(pl.range(p, q).unwrap(), 1000.0 / -q.x(), epsilon = 1e-9);
        assert!(pl.range(p, -q).is_none());
        assert!(pl.range(GroundVector::new(-1.0, 0.0, 0.0), q).is_none());
    }

    #[test]
    fn bad_height_maps_rejected() {
        assert!(HeightMap::new(vec![0.0; 3], 1, 3, 1.0, [0.0, 0.0]).is_err());
        assert!(HeightMap::new(vec![0.0; 4], 2, 3, 1.0, [0.0, 0.0]).is_err());
        assert!(HeightMap::new(vec![0.0; 4], 2, 2, 0.0, [0.0, 0.0]).is_err());
        let e = HeightMap::new(vec![0.0, f64::NAN, 0.0, 0.0], 2, 2, 1.0, [0.0, 0.0]).unwrap_err();
        assert!(e.to_string().contains("row 1, column 2"), "{e}");
        let e = HeightMap::new(vec![0.0, 0.0, 1e300, 0.0], 2, 2, 1.0, [0.0, 0.0]).unwrap_err();
        assert!(e.to_string().contains("row 2, column 1 is 1e300 m"), "{e}");
    }

    /// A sloped plane sampled on a grid is reproduced exactly by bilinear interpolation,
    /// so the ray march must agree with the closed-form plane range.
    fn plane_as_map(a: f64, b: f64) -> (Plane, HeightMap) {
        let pl = Plane::from_slope(a, b).unwrap();
        let n = pl.normal();
        let (ny, nz, d, o) = (81, 81, 50.0, [-2000.0, -2000.0]);
        let mut h = Vec::with_capacity(ny * nz);
        for i in 0..ny {
            for j in 0..nz {
                let (y, z) = (o[0] + i as f64 * d, o[1] + j as f64 * d);
                h.push(-(n.y() * y + n.z() * z) / n.x());
            }
        }
        (pl, HeightMap::new(h, ny, nz, d, o).unwrap())
    }

    proptest! {
        #[test]
        fn height_map_of_a_plane_matches_plane(a in -0.4..0.4f64, b in -0.4..0.4f64,
                                                qy in -0.4..0.4f64, qz in -0.4..0.4f64,
                                                alt in 10.0..3000.0f64) {
            let (pl, hm) = plane_as_map(a, b);
            let q = GroundVector::new(-1.0, qy, qz).normalize().unwrap();
            let p = GroundVector::new(alt, 30.0, -20.0);
            // A low start over a steep slope can put the instrument below the plane: then
            // neither model may return.
            let Some(d_plane) = pl.range(p, q) else {
                prop_assert!(hm.range(p, q).is_none());
                return Ok(());
            };
            match hm.range(p, q) {
                Some(d) => prop_assert!((d - d_plane).abs() < 1e-5 * (1.0 + d_plane), "{d} vs {d_plane}"),
                None => {
                    // Only allowed when the hit point lies outside the grid.
                    let hit = p + q * d_plane;
                    prop_assert!(hit.y().abs() > 1999.0 || hit.z().abs() > 1999.0);
                }
            }
            let (n, h) = hm.truth_below(p).unwrap();
            prop_assert!((n - pl.normal()).norm() < 1e-9);
            prop_assert!((h - pl.normal().dot(p)).abs() < 1e-6);
        }
    }

    /// A flat map, 1 m spacing, with one 9000 m node far from the beams: the slope bound
    /// is 9000 per metre, which a Lipschitz-step march pays for on every ray. The ranges
    /// over the flat part must still be found, and each lookup must cost a number of
    /// cells bounded by the grid, whatever the heights.
    #[test]
    fn one_tall_node_leaves_lookups_exact_and_bounded() {
        let (ny, nz) = (401, 401);
        let mut h = vec![0.0; ny * nz];
        h[10 * nz + 390] = 9000.0;
        let hm = HeightMap::new(h, ny, nz, 1.0, [-200.0, -200.0]).unwrap();
        for (qy, qz) in [(0.0, 0.0), (0.1, -0.05), (-0.3, 0.2), (0.34, 0.34)] {
            let q = GroundVector::new(-1.0, qy, qz).normalize().unwrap();
            let p = GroundVector::new(300.0, 20.0, 30.0);
            let want = 300.0 / -q.x();
            let d = hm.range(p, q).expect("the flat part returns");
            assert_abs_diff_eq!(d, want, epsilon = 1e-6);
        }
        // A ray that skims the whole grid diagonally and lands on the far corner.
        let p = GroundVector::new(500.0, -199.5, -199.5);
        let q = GroundVector::new(-500.0, 399.0, 399.0).normalize().unwrap();
        let (d, cells) = hm.range_counted(p, q);
        let d = d.expect("lands inside the grid");
        assert!(cells <= ny + nz, "{cells} cells visited");
        assert!((p + q * d).x().abs() < 1e-6, "{d}");
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        /// Against a brute-force scan of f(s) = x(s) − H(y(s), z(s)) in 1 cm steps: the
        /// walk's hit lies on the surface, no sampled point before it is below the
        /// surface, and it is no later than the first sampled crossing (every ray here
        /// crosses the surface inside the grid).
        #[test]
        fn walk_matches_a_brute_force_scan(
            heights in proptest::collection::vec(-40.0..40.0f64, 36),
            tall in proptest::option::of((0usize..36, 100.0..9000.0f64)),
            y in -24.0..24.0f64, z in -24.0..24.0f64, alt in 1.0..400.0f64,
            ty in -24.0..24.0f64, tz in -24.0..24.0f64,
        ) {
            let mut h = heights;
            if let Some((k, v)) = tall {
                h[k] = v;
            }
            let top = h.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let bottom = h.iter().copied().fold(f64::INFINITY, f64::min);
            let hm = HeightMap::new(h, 6, 6, 10.0, [-25.0, -25.0]).unwrap();
            // From above the highest node toward a point below the lowest one, both inside
            // the grid: the ray must cross the surface.
            let p = GroundVector::new(top + alt, y, z);
            let q = GroundVector::new(bottom - 1.0 - p.x(), ty - y, tz - z)
                .normalize()
                .unwrap();
            let f = |s: f64| {
                hm.height_and_gradient(p.y() + s * q.y(), p.z() + s * q.z())
                    .map(|(hh, _, _)| p.x() + s * q.x() - hh)
            };
            let ds = 0.01;
            let mut first = None;
            let mut k = 0u32;
            while let Some(v) = f(k as f64 * ds) {
                if v <= 0.0 {
                    first = Some(k as f64 * ds);
                    break;
                }
                k += 1;
            }
            let (got, cells) = hm.range_counted(p, q);
            prop_assert!(cells <= 12, "{cells} cells");
            match got {
                Some(d) => {
                    let fd = f(d).unwrap();
                    prop_assert!(fd.abs() < 1e-6, "f(d) = {fd}");
                    if let Some(b) = first {
                        prop_assert!(d <= b + 1e-9, "hit {d} after the scan's {b}");
                    }
                    let mut s = 0.0;
                    while s < d - 1e-6 {
                        prop_assert!(f(s).unwrap() > -1e-6, "below the surface at {s} < {d}");
                        s += ds;
                    }
                }
                None => prop_assert!(false, "missed the crossing at {first:?}"),
            }
        }
    }

    #[test]
    fn boulder_is_seen_and_outside_misses() {
        // A flat map with one 20 m high node at the centre.
        let (ny, nz) = (21, 21);
        let mut h = vec![0.0; ny * nz];
        h[10 * nz + 10] = 20.0;
        let hm = HeightMap::new(h, ny, nz, 1.0, [-10.0, -10.0]).unwrap();
        let down = GroundVector::new(-1.0, 0.0, 0.0);
        let d = hm.range(GroundVector::new(100.0, 0.0, 0.0), down).unwrap();
        assert_abs_diff_eq!(d, 80.0, epsilon = 1e-6);
        let d = hm.range(GroundVector::new(100.0, 0.5, 0.0), down).unwrap();
        assert_abs_diff_eq!(d, 90.0, epsilon = 1e-6);
        assert!(hm
            .range(GroundVector::new(100.0, 50.0, 0.0), down)
            .is_none());
        assert!(hm
            .range(GroundVector::new(100.0, 0.0, 0.0), -down)
            .is_none());
    }
}
