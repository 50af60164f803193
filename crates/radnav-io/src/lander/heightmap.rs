//! Height-map CSV files (SPEC A.3): one row per Y node, one column per Z node, heights in
//! metres; blank lines and lines starting with `#` are skipped.

use std::path::Path;

/// Read a height map: returns (row-major heights, rows, columns), or a message naming
/// the file (as `name`), line and column of the first bad value.
pub fn load_height_map_csv(path: &Path, name: &str) -> Result<(Vec<f64>, usize, usize), String> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        let why = match e.kind() {
            std::io::ErrorKind::NotFound => "no such file".to_string(),
            _ => e.to_string(),
        };
        format!("cannot read height map {name:?} (relative to the scenario file's folder): {why}")
    })?;
    parse_height_map_csv(&text, name)
}

/// Parse height-map CSV text (see [`load_height_map_csv`]).
pub fn parse_height_map_csv(text: &str, name: &str) -> Result<(Vec<f64>, usize, usize), String> {
    let mut heights = Vec::new();
    let mut cols = None;
    let mut rows = 0;
    for (i, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let mut n = 0;
        for (j, cell) in l.split(',').enumerate() {
            let v: f64 = cell.trim().parse().map_err(|_| {
                format!(
                    "{name}:{}: column {}: not a number: {:?}",
                    i + 1,
                    j + 1,
                    cell.trim()
                )
            })?;
            if !v.is_finite() {
                return Err(format!(
                    "{name}:{}: column {}: height must be finite",
                    i + 1,
                    j + 1
                ));
            }
            heights.push(v);
            n += 1;
        }
        match cols {
            None => cols = Some(n),
            Some(c) if c != n => {
                return Err(format!(
                    "{name}:{}: {n} columns, the first row has {c}",
                    i + 1
                ));
            }
            _ => {}
        }
        rows += 1;
    }
    let cols = cols.ok_or_else(|| format!("{name}: no heights"))?;
    Ok((heights, rows, cols))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_rejects() {
        let (h, r, c) = parse_height_map_csv("# heights\n0,1,2\n3,4,5\n", "m.csv").unwrap();
        assert_eq!((r, c), (2, 3));
        assert_eq!(h, vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0]);
        let e = parse_height_map_csv("0,1\n2,x\n", "m.csv").unwrap_err();
        assert_eq!(e, "m.csv:2: column 2: not a number: \"x\"");
        let e = parse_height_map_csv("0,1\n2\n", "m.csv").unwrap_err();
        assert_eq!(e, "m.csv:2: 1 columns, the first row has 2");
    }
}
