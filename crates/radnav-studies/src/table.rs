//! A study's rows: typed at their source, one table for every consumer.
//!
//! Each study declares its row as a Rust struct and lists its columns with [`row!`](crate::row!)
//! (the column names are the field names). The study computes its verdict and its
//! sentences from the typed rows; the [`Table`] it keeps is what the CSV file, the
//! `--json` rows, the report's HTML table and the command line's text table are printed
//! from, so the four always show the same numbers under the same names.

use serde_json::{json, Value};

/// One cell of a [`Table`].
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// A count or an index.
    Int(i64),
    /// A measured or computed number; NaN and infinities are [`Cell::Missing`] instead.
    Float(f64),
    /// A label.
    Text(String),
    /// A yes/no property.
    Bool(bool),
    /// A list of numbers (e.g. the half-wavelengths of a frequency set).
    Floats(Vec<f64>),
    /// No value (not applicable, not measured, or not finite).
    Missing,
}

impl Cell {
    /// The cell as a number, when it is one.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Cell::Int(i) => Some(*i as f64),
            Cell::Float(x) => Some(*x),
            _ => None,
        }
    }

    /// The cell in JSON: numbers as numbers, [`Cell::Missing`] as `null`.
    pub fn to_json(&self) -> Value {
        match self {
            Cell::Int(i) => json!(i),
            Cell::Float(x) => json!(x),
            Cell::Text(t) => json!(t),
            Cell::Bool(b) => json!(b),
            Cell::Floats(v) => json!(v),
            Cell::Missing => Value::Null,
        }
    }

    /// The cell in a CSV file: numbers in Rust's shortest round-trip form (what
    /// `serde_json` writes), text quoted when it holds a comma or a quote, an empty
    /// field when missing.
    pub fn to_csv(&self) -> String {
        match self {
            Cell::Text(t) if t.contains([',', '"', '\n']) => {
                format!("\"{}\"", t.replace('"', "\"\""))
            }
            Cell::Text(t) => t.clone(),
            Cell::Missing => String::new(),
            other => other.to_json().to_string(),
        }
    }

    /// The cell for a reader: about six significant digits, scientific when tiny or
    /// huge, "—" when missing.
    pub fn to_text(&self) -> String {
        match self {
            Cell::Int(i) => i.to_string(),
            Cell::Float(x) => fmt_sig(*x),
            Cell::Text(t) => t.clone(),
            Cell::Bool(b) => b.to_string(),
            Cell::Floats(v) => format!(
                "[{}]",
                v.iter().map(|x| fmt_sig(*x)).collect::<Vec<_>>().join(", ")
            ),
            Cell::Missing => "—".into(),
        }
    }
}

/// A number with up to six significant decimals, trailing zeros dropped; scientific
/// below 1e-3 and from 1e6; "—" when not finite (nothing prints NaN).
pub fn fmt_sig(x: f64) -> String {
    if !x.is_finite() {
        "—".into()
    } else if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e6) {
        format!("{x:.4e}")
    } else {
        let s = format!("{x:.6}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

macro_rules! cell_from_int {
    ($($t:ty),*) => {$(
        impl From<&$t> for Cell {
            fn from(v: &$t) -> Self {
                i64::try_from(*v).map_or(Cell::Float(*v as f64), Cell::Int)
            }
        }
    )*};
}
cell_from_int!(u64, usize, i64, u32, i32);

impl From<&f64> for Cell {
    fn from(v: &f64) -> Self {
        if v.is_finite() {
            Cell::Float(*v)
        } else {
            Cell::Missing
        }
    }
}

impl From<&bool> for Cell {
    fn from(v: &bool) -> Self {
        Cell::Bool(*v)
    }
}

impl From<&String> for Cell {
    fn from(v: &String) -> Self {
        Cell::Text(v.clone())
    }
}

impl From<&&str> for Cell {
    fn from(v: &&str) -> Self {
        Cell::Text((*v).to_string())
    }
}

impl From<&Vec<f64>> for Cell {
    fn from(v: &Vec<f64>) -> Self {
        Cell::Floats(v.clone())
    }
}

macro_rules! cell_from_option {
    ($($t:ty),*) => {$(
        impl From<&Option<$t>> for Cell {
            fn from(v: &Option<$t>) -> Self {
                v.as_ref().map_or(Cell::Missing, Cell::from)
            }
        }
    )*};
}
cell_from_option!(f64, u64, usize, i64, &str, String);

/// A typed row: its column names and its cells in that order. Implement it with
/// [`row!`](crate::row!).
pub trait Row {
    /// The column names, in table order.
    const COLUMNS: &'static [&'static str];
    /// The cells, one per column.
    fn cells(&self) -> Vec<Cell>;
}

/// `row!(Type { field, field, … })`: implement [`Row`] for `Type`, one column per
/// listed field, named after it.
#[macro_export]
macro_rules! row {
    ($t:ty { $($field:ident),* $(,)? }) => {
        impl $crate::table::Row for $t {
            const COLUMNS: &'static [&'static str] = &[$(stringify!($field)),*];
            fn cells(&self) -> Vec<$crate::table::Cell> {
                vec![$($crate::table::Cell::from(&self.$field)),*]
            }
        }
    };
}

/// The rows of a study: column names and cells, in order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    /// Column names.
    pub columns: Vec<String>,
    /// Rows, each with one cell per column.
    pub rows: Vec<Vec<Cell>>,
}

impl Table {
    /// The table of typed rows.
    pub fn of<R: Row>(rows: &[R]) -> Self {
        Self {
            columns: R::COLUMNS.iter().map(|c| c.to_string()).collect(),
            rows: rows.iter().map(Row::cells).collect(),
        }
    }

    /// The rows of two tables of the same columns, one after the other.
    pub fn append(&mut self, other: Table) {
        debug_assert!(self.columns.is_empty() || self.columns == other.columns);
        if self.columns.is_empty() {
            self.columns = other.columns;
        }
        self.rows.extend(other.rows);
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether the table has no row.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// The index of a column.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// Row `i`'s cell in column `name` ([`Cell::Missing`] if there is no such column).
    pub fn get(&self, i: usize, name: &str) -> &Cell {
        const MISSING: Cell = Cell::Missing;
        self.column(name)
            .and_then(|c| self.rows.get(i).and_then(|r| r.get(c)))
            .unwrap_or(&MISSING)
    }

    /// The rows as JSON objects, keyed by column.
    pub fn to_json(&self) -> Vec<Value> {
        self.rows
            .iter()
            .map(|r| {
                Value::Object(
                    self.columns
                        .iter()
                        .zip(r)
                        .map(|(c, v)| (c.clone(), v.to_json()))
                        .collect(),
                )
            })
            .collect()
    }

    /// The table as CSV, every column (header line first).
    pub fn to_csv(&self) -> String {
        let mut s = self.columns.join(",");
        s.push('\n');
        for r in &self.rows {
            s.push_str(&r.iter().map(Cell::to_csv).collect::<Vec<_>>().join(","));
            s.push('\n');
        }
        s
    }

    /// The named columns as aligned text for a terminal (header first); an unknown
    /// column prints as missing.
    pub fn to_text(&self, columns: &[&str]) -> String {
        let idx: Vec<Option<usize>> = columns.iter().map(|c| self.column(c)).collect();
        let table: Vec<Vec<String>> =
            std::iter::once(columns.iter().map(|c| c.to_string()).collect())
                .chain(self.rows.iter().map(|r| {
                    idx.iter()
                        .map(|i| i.and_then(|i| r.get(i)).map_or("—".into(), Cell::to_text))
                        .collect()
                }))
                .collect();
        let widths: Vec<usize> = (0..columns.len())
            .map(|i| {
                table
                    .iter()
                    .map(|r| r[i].chars().count())
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        let mut out = String::new();
        for r in &table {
            let line: Vec<String> = r
                .iter()
                .zip(&widths)
                .map(|(c, w)| format!("{c:>w$}"))
                .collect();
            out.push_str(line.join("  ").trim_end());
            out.push('\n');
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Demo {
        name: &'static str,
        n: u64,
        x: f64,
        maybe: Option<f64>,
    }
    row!(Demo { name, n, x, maybe });

    fn demo() -> Table {
        Table::of(&[
            Demo {
                name: "a,b",
                n: 3,
                x: 0.25,
                maybe: None,
            },
            Demo {
                name: "c",
                n: 0,
                x: f64::NAN,
                maybe: Some(1e-9),
            },
        ])
    }

    #[test]
    fn csv_quotes_commas_and_leaves_missing_cells_empty() {
        assert_eq!(
            demo().to_csv(),
            "name,n,x,maybe\n\"a,b\",3,0.25,\nc,0,,1e-9\n"
        );
    }

    #[test]
    fn json_rows_are_keyed_by_column_and_missing_is_null() {
        let j = demo().to_json();
        assert_eq!(j[0]["n"], 3);
        assert_eq!(j[0]["maybe"], Value::Null);
        assert_eq!(j[1]["x"], Value::Null);
        assert_eq!(j[1]["maybe"], 1e-9);
    }

    #[test]
    fn text_never_prints_nan() {
        let t = demo().to_text(&["name", "x", "nonexistent"]);
        assert!(!t.contains("NaN") && !t.contains("inf"), "{t}");
        assert!(t.contains('—'));
        assert_eq!(fmt_sig(f64::INFINITY), "—");
        assert_eq!(fmt_sig(2e-9), "2.0000e-9");
        assert_eq!(fmt_sig(1.5), "1.5");
    }

    #[test]
    fn get_reads_a_cell_by_column_name() {
        let t = demo();
        assert_eq!(t.get(0, "n").as_f64(), Some(3.0));
        assert_eq!(t.get(1, "nope"), &Cell::Missing);
    }
}
