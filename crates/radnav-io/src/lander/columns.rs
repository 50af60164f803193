//! The descent's CSV tables as columns in memory: one column per field of
//! `measurements.csv` and `estimates.csv` ([`crate::lander::descent_csv`]), in the same order, under the
//! same names and with the same values (for the Python package's `lander.simulate`).
//! A cell the CSV leaves empty (no return, not resolved, no estimate) is NaN in a number
//! column and "" in a text column; `slot`, `beam`, `cycle` and `resolution_error` are
//! integers, the labels (`frequency`, `status`, `paired_with`) text.

use crate::lander::descent_csv::{ESTIMATE_HEADER, MEASUREMENT_HEADER};
use radnav_core::SPEED_OF_LIGHT_MPS;
use radnav_lander::descent::{CycleRecord, DescentSink, SlotRecord};
use radnav_lander::schedule::Schedule;

/// One column of a table.
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    /// Numbers, NaN for an empty cell.
    F64(Vec<f64>),
    /// Integers (never empty).
    I64(Vec<i64>),
    /// Labels, "" for an empty cell.
    Str(Vec<&'static str>),
}

impl Column {
    /// The number of rows.
    pub fn len(&self) -> usize {
        match self {
            Column::F64(v) => v.len(),
            Column::I64(v) => v.len(),
            Column::Str(v) => v.len(),
        }
    }

    /// True when the column has no row.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A table: named columns of equal length, in the CSV's column order.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// (name, column), in the order of the CSV header.
    pub columns: Vec<(&'static str, Column)>,
}

/// One cell of a row being added.
enum Cell {
    F(f64),
    I(i64),
    S(&'static str),
}

impl Table {
    fn new(header: &'static str, kinds: &[u8]) -> Self {
        let columns = header
            .split(',')
            .zip(kinds)
            .map(|(name, k)| {
                let c = match k {
                    b'f' => Column::F64(Vec::new()),
                    b'i' => Column::I64(Vec::new()),
                    _ => Column::Str(Vec::new()),
                };
                (name, c)
            })
            .collect();
        Self { columns }
    }

    /// The number of rows.
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, |(_, c)| c.len())
    }

    /// The column named `name`.
    pub fn column(&self, name: &str) -> Option<&Column> {
        self.columns
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, c)| c)
    }

    fn push(&mut self, row: &[Cell]) {
        debug_assert_eq!(row.len(), self.columns.len());
        for ((_, col), cell) in self.columns.iter_mut().zip(row) {
            match (col, cell) {
                (Column::F64(v), Cell::F(x)) => v.push(*x),
                (Column::I64(v), Cell::I(x)) => v.push(*x),
                (Column::Str(v), Cell::S(x)) => v.push(x),
                // The kinds of a row are fixed by the code below, column by column.
                _ => unreachable!("cell kind does not match its column"),
            }
        }
    }
}

/// Column kinds of `measurements.csv` (f number, i integer, s text).
const MEASUREMENT_KINDS: &[u8; 20] = b"iffisffffffsffsfifff";
/// Column kinds of `estimates.csv`.
const ESTIMATE_KINDS: &[u8; 18] = b"iffsffffffffffffff";

fn opt(v: Option<f64>) -> Cell {
    Cell::F(v.unwrap_or(f64::NAN))
}

/// A descent sink collecting both tables (the values of [`crate::lander::descent_csv::write_measurement`]
/// and [`crate::lander::descent_csv::write_estimate`]).
#[derive(Debug, Clone)]
pub struct ColumnSink {
    /// The rows of `measurements.csv`, one per slot.
    pub measurements: Table,
    /// The rows of `estimates.csv`, one per cycle.
    pub estimates: Table,
    carrier_hz: f64,
}

impl ColumnSink {
    /// An empty sink; `carrier_hz` converts range rates to Doppler shifts as the CSV does.
    pub fn new(carrier_hz: f64) -> Self {
        Self {
            measurements: Table::new(MEASUREMENT_HEADER, MEASUREMENT_KINDS),
            estimates: Table::new(ESTIMATE_HEADER, ESTIMATE_KINDS),
            carrier_hz,
        }
    }
}

impl DescentSink for ColumnSink {
    fn slot(&mut self, r: &SlotRecord) {
        let err = match (r.range_m, r.true_range_m) {
            (Some(a), Some(b)) => Some(a - b),
            _ => None,
        };
        let carrier_hz = self.carrier_hz;
        self.measurements.push(&[
            Cell::I(r.index as i64),
            Cell::F(r.t_s),
            Cell::F(r.altitude_m),
            Cell::I(r.beam as i64 + 1),
            Cell::S(Schedule::label(r.freq)),
            Cell::F(r.half_wavelength_m),
            opt(r.true_range_m),
            opt(r.axis_range_m),
            opt(r.residue_m),
            opt(r.range_m),
            opt(err),
            Cell::S(r.status.as_str()),
            opt(r.n.map(|n| n as f64)),
            opt(r.n_true.map(|n| n as f64)),
            Cell::S(r.paired_with.map_or("", Schedule::label)),
            Cell::F(if r.margin.is_finite() {
                r.margin
            } else {
                f64::NAN
            }),
            Cell::I(i64::from(r.resolution_error)),
            opt(r.true_range_rate_mps),
            opt(r.range_rate_mps),
            opt(r
                .range_rate_mps
                .map(|v| -2.0 * v * carrier_hz / SPEED_OF_LIGHT_MPS)),
        ]);
    }

    fn cycle(&mut self, c: &CycleRecord) {
        let v = c.velocity_mps.map(|v| v.to_array());
        let tv = c.true_velocity_mps.to_array();
        let s = c.surface;
        let ta = c.true_angles_rad();
        self.estimates.push(&[
            Cell::I(c.cycle as i64),
            Cell::F(c.t_s),
            Cell::F(c.altitude_m),
            Cell::S(Schedule::label(c.freq)),
            opt(v.map(|v| v[0])),
            opt(v.map(|v| v[1])),
            opt(v.map(|v| v[2])),
            Cell::F(tv[0]),
            Cell::F(tv[1]),
            Cell::F(tv[2]),
            opt(c.error_velocity_mps),
            opt(s.map(|s| s.theta_xy_rad.to_degrees())),
            opt(s.map(|s| s.theta_xz_rad.to_degrees())),
            opt(ta.map(|a| a.0.to_degrees())),
            opt(ta.map(|a| a.1.to_degrees())),
            opt(s.map(|s| s.height_m)),
            opt(c.true_height_m),
            opt(s.map(|s| s.planarity)),
        ]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lander::descent_csv::{write_estimate, write_measurement};
    use crate::lander::presets::preset;
    use crate::lander::scenario::Scenario;
    use radnav_lander::descent::{standard_resolver, Descent};
    use std::path::Path;

    /// Writes the CSV rows and collects the columns of the same records.
    struct Both {
        cols: ColumnSink,
        meas: Vec<u8>,
        est: Vec<u8>,
        carrier_hz: f64,
    }

    impl DescentSink for Both {
        fn slot(&mut self, r: &SlotRecord) {
            write_measurement(&mut self.meas, r, self.carrier_hz).unwrap();
            self.cols.slot(r);
        }
        fn cycle(&mut self, c: &CycleRecord) {
            write_estimate(&mut self.est, c).unwrap();
            self.cols.cycle(c);
        }
    }

    /// Every cell of the CSV text equals the column's value (NaN and "" for an empty cell).
    fn same(table: &Table, csv: &[u8]) {
        let text = std::str::from_utf8(csv).unwrap();
        let mut rows = 0;
        for (i, line) in text.lines().enumerate() {
            rows += 1;
            for ((name, col), cell) in table.columns.iter().zip(line.split(',')) {
                let at = format!("row {i} column {name}: csv {cell:?}");
                match col {
                    Column::F64(v) => {
                        if cell.is_empty() {
                            assert!(v[i].is_nan(), "{at}, column {}", v[i]);
                        } else {
                            let x: f64 = cell.parse().unwrap();
                            assert_eq!(x.to_bits(), v[i].to_bits(), "{at}, column {}", v[i]);
                        }
                    }
                    Column::I64(v) => assert_eq!(cell.parse::<i64>().unwrap(), v[i], "{at}"),
                    Column::Str(v) => assert_eq!(cell, v[i], "{at}"),
                }
            }
            assert_eq!(line.split(',').count(), table.columns.len(), "row {i}");
        }
        assert_eq!(rows, table.rows());
    }

    #[test]
    fn columns_hold_the_csv_values_of_both_presets() {
        for name in ["paper-2mps", "paper-50mps"] {
            let p = preset(name).unwrap();
            let sc = Scenario::parse(p.text, name).unwrap();
            let params = sc.to_params(p.text, name, Path::new(".")).unwrap();
            let d = Descent::new(params, &standard_resolver).unwrap();
            let carrier_hz = sc.instrument.carrier_mhz * 1e6;
            let mut both = Both {
                cols: ColumnSink::new(carrier_hz),
                meas: Vec::new(),
                est: Vec::new(),
                carrier_hz,
            };
            d.run(7, 0, &mut both).unwrap();
            assert!(both.cols.measurements.rows() > 1000);
            same(&both.cols.measurements, &both.meas);
            same(&both.cols.estimates, &both.est);
            let names: Vec<&str> = both.cols.measurements.columns.iter().map(|c| c.0).collect();
            assert_eq!(names.join(","), MEASUREMENT_HEADER);
            let names: Vec<&str> = both.cols.estimates.columns.iter().map(|c| c.0).collect();
            assert_eq!(names.join(","), ESTIMATE_HEADER);
        }
    }
}
