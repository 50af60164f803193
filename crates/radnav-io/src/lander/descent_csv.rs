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

fn opt(v: Option<f64>) -> String {
    v.map_or_else(String::new, |x| x.to_string())
}

/// Write one slot as a CSV row. `carrier_hz` converts the range rate to a Doppler shift
/// f_D = −2·V·f_c/c (positive while approaching; SPEC A.2, A.3).
pub fn write_measurement<W: Write>(w: &mut W, r: &SlotRecord, carrier_hz: f64) -> io::Result<()> {
    let err = match (r.range_m, r.true_range_m) {
        (Some(a), Some(b)) => Some(a - b),
        _ => None,
    };
    writeln!(
        w,
        "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
        r.index,
        r.t_s,
        r.altitude_m,
        r.beam + 1,
        Schedule::label(r.freq),
        r.half_wavelength_m,
        opt(r.true_range_m),
        opt(r.axis_range_m),
        opt(r.residue_m),
        opt(r.range_m),
        opt(err),
        r.status.as_str(),
        r.n.map_or_else(String::new, |n| n.to_string()),
        r.n_true.map_or_else(String::new, |n| n.to_string()),
        r.paired_with.map_or("", Schedule::label),
        if r.margin.is_finite() {
            r.margin.to_string()
        } else {
            String::new()
        },
        u8::from(r.resolution_error),
        opt(r.true_range_rate_mps),
        opt(r.range_rate_mps),
        opt(r
            .range_rate_mps
            .map(|v| -2.0 * v * carrier_hz / SPEED_OF_LIGHT_MPS)),
    )
}

/// Write one cycle as a CSV row.
pub fn write_estimate<W: Write>(w: &mut W, c: &CycleRecord) -> io::Result<()> {
    let v = c.velocity_mps.map(|v| v.to_array());
    let tv = c.true_velocity_mps.to_array();
    let s = c.surface;
    let ta = c.true_angles_rad();
    writeln!(
        w,
        "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
        c.cycle,
        c.t_s,
        c.altitude_m,
        Schedule::label(c.freq),
        opt(v.map(|v| v[0])),
        opt(v.map(|v| v[1])),
        opt(v.map(|v| v[2])),
        tv[0],
        tv[1],
        tv[2],
        opt(c.error_velocity_mps),
        opt(s.map(|s| s.theta_xy_rad.to_degrees())),
        opt(s.map(|s| s.theta_xz_rad.to_degrees())),
        opt(ta.map(|a| a.0.to_degrees())),
        opt(ta.map(|a| a.1.to_degrees())),
        opt(s.map(|s| s.height_m)),
        opt(c.true_height_m),
        opt(s.map(|s| s.planarity)),
    )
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
