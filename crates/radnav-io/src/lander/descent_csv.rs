//! CSV writers of a descent: one row per slot (`measurements.csv`) and one per cycle
//! (`estimates.csv`). Numbers are written in Rust's shortest round-trip form; a missing
//! value (no return, not resolved, no estimate) is an empty cell. Beams are numbered from
//! 1 and frequencies named f1…f4, as in the SPEC.

use radnav_core::SPEED_OF_LIGHT_MPS;
use radnav_lander::descent::{CycleRecord, SlotRecord};
use radnav_lander::schedule::Schedule;
use std::io::{self, Write};

/// Header of `measurements.csv`.
pub const MEASUREMENT_HEADER: &str = "slot,t_s,altitude_m,beam,frequency,half_wavelength_m,true_range_m,axis_range_m,residue_m,range_m,range_error_m,status,n,n_true,paired_with,margin,resolution_error,true_range_rate_mps,range_rate_mps,doppler_hz";

/// Header of `estimates.csv`.
pub const ESTIMATE_HEADER: &str = "cycle,t_s,altitude_m,frequency,vx_mps,vy_mps,vz_mps,true_vx_mps,true_vy_mps,true_vz_mps,error_velocity_mps,theta_xy_deg,theta_xz_deg,true_theta_xy_deg,true_theta_xz_deg,height_m,true_height_m,planarity";

/// One cell of a descent table, typed: the CSV writes it as text
/// ([`write_measurement`], [`write_estimate`]) and [`crate::lander::columns`] keeps it
/// as a number, an integer or a label. Both read the row from [`measurement_fields`] and
/// [`estimate_fields`], so the two hold the same values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Field {
    /// A number; `None` is an empty cell.
    Num(Option<f64>),
    /// An integer that may be missing (the CSV writes it without a decimal point).
    OptInt(Option<i64>),
    /// An integer.
    Int(i64),
    /// A label; "" is an empty cell.
    Text(&'static str),
}

impl Field {
    fn write<W: Write>(&self, w: &mut W) -> io::Result<()> {
        match self {
            Field::Num(Some(x)) => write!(w, "{x}"),
            Field::OptInt(Some(n)) | Field::Int(n) => write!(w, "{n}"),
            Field::Num(None) | Field::OptInt(None) => Ok(()),
            Field::Text(t) => w.write_all(t.as_bytes()),
        }
    }
}

/// The cells of one slot's row of `measurements.csv`, in the order of
/// [`MEASUREMENT_HEADER`]. `carrier_hz` converts the range rate to a Doppler shift
/// f_D = −2·V·f_c/c (positive while approaching; SPEC A.2, A.3).
pub fn measurement_fields(r: &SlotRecord, carrier_hz: f64) -> [Field; 20] {
    let err = match (r.range_m, r.true_range_m) {
        (Some(a), Some(b)) => Some(a - b),
        _ => None,
    };
    [
        Field::Int(r.index as i64),
        Field::Num(Some(r.t_s)),
        Field::Num(Some(r.altitude_m)),
        Field::Int(r.beam as i64 + 1),
        Field::Text(Schedule::label(r.freq)),
        Field::Num(Some(r.half_wavelength_m)),
        Field::Num(r.true_range_m),
        Field::Num(r.axis_range_m),
        Field::Num(r.residue_m),
        Field::Num(r.range_m),
        Field::Num(err),
        Field::Text(r.status.as_str()),
        Field::OptInt(r.n),
        Field::OptInt(r.n_true),
        Field::Text(r.paired_with.map_or("", Schedule::label)),
        Field::Num(r.margin.is_finite().then_some(r.margin)),
        Field::Int(i64::from(r.resolution_error)),
        Field::Num(r.true_range_rate_mps),
        Field::Num(r.range_rate_mps),
        Field::Num(
            r.range_rate_mps
                .map(|v| -2.0 * v * carrier_hz / SPEED_OF_LIGHT_MPS),
        ),
    ]
}

/// The cells of one cycle's row of `estimates.csv`, in the order of [`ESTIMATE_HEADER`].
pub fn estimate_fields(c: &CycleRecord) -> [Field; 18] {
    let v = c.velocity_mps.map(|v| v.to_array());
    let tv = c.true_velocity_mps.to_array();
    let s = c.surface;
    let ta = c.true_angles_rad();
    [
        Field::Int(c.cycle as i64),
        Field::Num(Some(c.t_s)),
        Field::Num(Some(c.altitude_m)),
        Field::Text(Schedule::label(c.freq)),
        Field::Num(v.map(|v| v[0])),
        Field::Num(v.map(|v| v[1])),
        Field::Num(v.map(|v| v[2])),
        Field::Num(Some(tv[0])),
        Field::Num(Some(tv[1])),
        Field::Num(Some(tv[2])),
        Field::Num(c.error_velocity_mps),
        Field::Num(s.map(|s| s.theta_xy_rad.to_degrees())),
        Field::Num(s.map(|s| s.theta_xz_rad.to_degrees())),
        Field::Num(ta.map(|a| a.0.to_degrees())),
        Field::Num(ta.map(|a| a.1.to_degrees())),
        Field::Num(s.map(|s| s.height_m)),
        Field::Num(c.true_height_m),
        Field::Num(s.map(|s| s.planarity)),
    ]
}

fn write_row<W: Write>(w: &mut W, fields: &[Field]) -> io::Result<()> {
    for (k, f) in fields.iter().enumerate() {
        if k > 0 {
            w.write_all(b",")?;
        }
        f.write(w)?;
    }
    w.write_all(b"\n")
}

/// Write one slot as a CSV row ([`measurement_fields`]).
pub fn write_measurement<W: Write>(w: &mut W, r: &SlotRecord, carrier_hz: f64) -> io::Result<()> {
    write_row(w, &measurement_fields(r, carrier_hz))
}

/// Write one cycle as a CSV row ([`estimate_fields`]).
pub fn write_estimate<W: Write>(w: &mut W, c: &CycleRecord) -> io::Result<()> {
    write_row(w, &estimate_fields(c))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headers_have_the_spec_columns() {
        for col in [
            "t_s",
            "altitude_m",
            "beam",
            "frequency",
            "true_range_m",
            "residue_m",
            "range_m",
            "status",
            "range_rate_mps",
        ] {
            assert!(MEASUREMENT_HEADER.split(',').any(|c| c == col), "{col}");
        }
        for col in [
            "t_s",
            "altitude_m",
            "vx_mps",
            "vy_mps",
            "vz_mps",
            "true_vx_mps",
            "true_vy_mps",
            "true_vz_mps",
            "theta_xy_deg",
            "theta_xz_deg",
            "true_theta_xy_deg",
            "true_theta_xz_deg",
            "height_m",
            "true_height_m",
        ] {
            assert!(ESTIMATE_HEADER.split(',').any(|c| c == col), "{col}");
        }
        assert_eq!(MEASUREMENT_HEADER.split(',').count(), 20);
        assert_eq!(ESTIMATE_HEADER.split(',').count(), 18);
    }
}
