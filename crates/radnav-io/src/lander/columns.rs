//! The descent's CSV tables as columns in memory: one column per field of
//! `measurements.csv` and `estimates.csv` ([`crate::lander::descent_csv`]), in the same order, under the
//! same names and with the same values (for the Python package's `lander.simulate`).
//! A cell the CSV leaves empty (no return, not resolved, no estimate) is NaN in a number
//! column and "" in a text column; `slot`, `beam`, `cycle` and `resolution_error` are
//! integers, the labels (`frequency`, `status`, `paired_with`) text.

use crate::lander::descent_csv::{
    estimate_fields, measurement_fields, Field, ESTIMATE_HEADER, MEASUREMENT_HEADER,
};
use radnav_lander::descent::{CycleRecord, DescentSink, SlotRecord};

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

    fn push(&mut self, row: &[Field]) {
        debug_assert_eq!(row.len(), self.columns.len());
        for ((_, col), field) in self.columns.iter_mut().zip(row) {
            match (col, *field) {
                (Column::F64(v), Field::Num(x)) => v.push(x.unwrap_or(f64::NAN)),
                (Column::F64(v), Field::OptInt(n)) => v.push(n.map_or(f64::NAN, |n| n as f64)),
                (Column::I64(v), Field::Int(n)) => v.push(n),
                (Column::Str(v), Field::Text(t)) => v.push(t),
                // The kinds below are those of descent_csv's fields, column by column
                // (the test holds them equal).
                _ => unreachable!("field kind does not match its column"),
            }
        }
    }
}

/// Column kinds of `measurements.csv` (f number, i integer, s text).
const MEASUREMENT_KINDS: &[u8; 20] = b"iffisffffffsffsfifff";
/// Column kinds of `estimates.csv`.
const ESTIMATE_KINDS: &[u8; 18] = b"iffsffffffffffffff";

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
        self.measurements
            .push(&measurement_fields(r, self.carrier_hz));
    }

    fn cycle(&mut self, c: &CycleRecord) {
        self.estimates.push(&estimate_fields(c));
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
