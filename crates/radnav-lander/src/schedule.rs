//! The measurement schedule (SPEC A.2).
//!
//! One beam is measured per slot of 40.992 ms, beams 1, 2, …, N in turn, all on the same
//! frequency; after beam N the frequency steps through the rotation f1 → f2 → f3 → f1 …
//! (one cycle of N slots per frequency). Once the largest of the latest resolved beam
//! ranges is below the switch range (600 m) the instrument switches to the final
//! frequency f4 for good. radnav tests the switch condition at the end of each cycle (the
//! moment the instrument steps its frequency), so the switch takes effect at the next
//! cycle. Slot k starts — and is time-stamped — at t_k = k·T_slot.

use crate::error::Param;
use crate::sim_error::SimError;

/// The largest number of modulation frequencies (rotation plus final).
pub const MAX_FREQS: usize = 8;

/// The schedule's parameters. SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct ScheduleParams {
    /// Slot length, s (SPEC A.2: 40.992 ms).
    pub slot_s: f64,
    /// Half-wavelengths of the rotation frequencies f1, f2, f3 …, m (at least 2).
    pub rotation_half_wavelengths_m: Vec<f64>,
    /// Half-wavelength of the final frequency (f4), m; `None`: never switch.
    pub final_half_wavelength_m: Option<f64>,
    /// The switch range, m (SPEC A.2: 600 m).
    pub switch_range_m: f64,
}

impl ScheduleParams {
    /// The seed's schedule with its printed (c = 3e8) half-wavelengths 2438, 1829, 1463
    /// and 800 m.
    pub fn seed_printed() -> Self {
        Self {
            slot_s: 0.040992,
            rotation_half_wavelengths_m: vec![2438.0, 1829.0, 1463.0],
            final_half_wavelength_m: Some(800.0),
            switch_range_m: 600.0,
        }
    }
}

/// A validated schedule for a beam set of `n_beams` beams.
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    slot_s: f64,
    n_beams: usize,
    half_wavelengths_m: [f64; MAX_FREQS],
    n_rotation: usize,
    has_final: bool,
    switch_range_m: f64,
}

impl Schedule {
    /// Check the parameters and build the schedule.
    pub fn new(p: &ScheduleParams, n_beams: usize) -> Result<Self, SimError> {
        if !(p.slot_s.is_finite() && p.slot_s > 0.0) {
            return Err(SimError::param(
                Param::SlotS,
                format!("must be finite and > 0, got {} ms", p.slot_s * 1e3),
            ));
        }
        let m = p.rotation_half_wavelengths_m.len();
        if !(2..MAX_FREQS).contains(&m) {
            return Err(SimError::param(
                Param::RotationHalfWavelengths,
                format!("need 2 to {} rotation frequencies, got {m}", MAX_FREQS - 1),
            ));
        }
        let mut half_wavelengths_m = [0.0; MAX_FREQS];
        for (i, &l) in p.rotation_half_wavelengths_m.iter().enumerate() {
            if !(l.is_finite() && l > 0.0) {
                return Err(SimError::param(
                    Param::RotationHalfWavelengths,
                    format!(
                        "half-wavelength {} must be finite and > 0, got {l} m",
                        i + 1
                    ),
                ));
            }
            half_wavelengths_m[i] = l;
        }
        if let Some(l) = p.final_half_wavelength_m {
            if !(l.is_finite() && l > 0.0) {
                return Err(SimError::param(
                    Param::FinalHalfWavelength,
                    format!("must be finite and > 0, got {l} m"),
                ));
            }
            half_wavelengths_m[m] = l;
        }
        if !(p.switch_range_m.is_finite() && p.switch_range_m >= 0.0) {
            return Err(SimError::param(
                Param::SwitchRange,
                format!("must be finite and ≥ 0, got {} m", p.switch_range_m),
            ));
        }
        if n_beams == 0 {
            return Err(SimError::param(Param::Beams, "no beams"));
        }
        Ok(Self {
            slot_s: p.slot_s,
            n_beams,
            half_wavelengths_m,
            n_rotation: m,
            has_final: p.final_half_wavelength_m.is_some(),
            switch_range_m: p.switch_range_m,
        })
    }

    /// Slot length, s.
    pub fn slot_s(&self) -> f64 {
        self.slot_s
    }
    /// Number of beams (slots per cycle).
    pub fn n_beams(&self) -> usize {
        self.n_beams
    }
    /// Number of rotation frequencies.
    pub fn n_rotation(&self) -> usize {
        self.n_rotation
    }
    /// Index of the final frequency (f4), if any.
    pub fn final_index(&self) -> Option<usize> {
        self.has_final.then_some(self.n_rotation)
    }
    /// Number of frequencies (rotation plus final).
    pub fn n_freqs(&self) -> usize {
        self.n_rotation + usize::from(self.has_final)
    }
    /// Half-wavelength of frequency `f` (0-based: f1 is 0), m.
    #[inline]
    pub fn half_wavelength_m(&self, f: usize) -> f64 {
        self.half_wavelengths_m[f]
    }
    /// The switch range, m.
    pub fn switch_range_m(&self) -> f64 {
        self.switch_range_m
    }
    /// Time stamp of slot k: t_k = k·T_slot, s.
    #[inline]
    pub fn slot_time_s(&self, k: u64) -> f64 {
        k as f64 * self.slot_s
    }
    /// The beam (0-based) and cycle of slot k.
    #[inline]
    pub fn beam_and_cycle(&self, k: u64) -> (usize, u64) {
        let n = self.n_beams as u64;
        ((k % n) as usize, k / n)
    }
    /// The frequency (0-based) of a cycle: the rotation before the switch, the final
    /// frequency from the switch cycle on.
    #[inline]
    pub fn frequency(&self, cycle: u64, switch_cycle: Option<u64>) -> usize {
        match (switch_cycle, self.final_index()) {
            (Some(sc), Some(f)) if cycle >= sc => f,
            _ => (cycle % self.n_rotation as u64) as usize,
        }
    }
    /// Number of slots whose time stamp lies before `end_time_s`: ⌈end/T⌉.
    pub fn slot_count(&self, end_time_s: f64) -> u64 {
        (end_time_s / self.slot_s).ceil().max(0.0) as u64
    }
    /// The frequency's label, "f1", "f2", …
    pub fn label(f: usize) -> &'static str {
        ["f1", "f2", "f3", "f4", "f5", "f6", "f7", "f8"][f.min(MAX_FREQS - 1)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_schedule() {
        let s = Schedule::new(&ScheduleParams::seed_printed(), 4).unwrap();
        // 4500 m at 2 m/s: 2250 s / 40.992 ms = 54 888.76 → 54 889 slots (SPEC A.7).
        assert_eq!(s.slot_count(2250.0), 54_889);
        assert_eq!(s.beam_and_cycle(0), (0, 0));
        assert_eq!(s.beam_and_cycle(5), (1, 1));
        assert_eq!(s.frequency(0, None), 0);
        assert_eq!(s.frequency(1, None), 1);
        assert_eq!(s.frequency(2, None), 2);
        assert_eq!(s.frequency(3, None), 0);
        assert_eq!(s.frequency(3, Some(3)), 3);
        assert_eq!(s.frequency(2, Some(3)), 2);
        assert!((4.0 * s.slot_s() - 0.163968).abs() < 1e-15);
        assert_eq!(s.half_wavelength_m(3), 800.0);
    }

    #[test]
    fn bad_schedules() {
        let mut p = ScheduleParams::seed_printed();
        p.slot_s = 0.0;
        assert!(Schedule::new(&p, 4).is_err());
        let mut p = ScheduleParams::seed_printed();
        p.rotation_half_wavelengths_m = vec![2438.0];
        assert!(Schedule::new(&p, 4).is_err());
        let mut p = ScheduleParams::seed_printed();
        p.rotation_half_wavelengths_m[1] = -1.0;
        let e = Schedule::new(&p, 4).unwrap_err().to_string();
        assert!(e.contains("half-wavelength 2"), "{e}");
    }
}
