//! `echoes.csv` (`radnav transit simulate`, read by `radnav transit process`): the header
//! `t_s,ch1,ch2,ch3`, then one row per sample of the three channels' envelopes at
//! uniformly spaced times.

use std::fmt::Write as _;

use super::FormatError;

/// The header line.
pub const HEADER: &str = "t_s,ch1,ch2,ch3";

/// The samples of an echoes file.
#[derive(Debug, Clone, PartialEq)]
pub struct Echoes {
    /// First sample time, s.
    pub t0_s: f64,
    /// Sampling interval, s.
    pub dt_s: f64,
    /// Envelope samples of channels 1, 2, 3.
    pub channels: [Vec<f64>; 3],
}

/// The CSV text of channels sampled from `t0_s` every `dt_s` (of equal lengths; rows stop
/// at the shortest): times with 9 decimals (ns), samples as the shortest text that reads
/// back to the same `f64`.
pub fn to_csv(t0_s: f64, dt_s: f64, channels: [&[f64]; 3]) -> String {
    let [c1, c2, c3] = channels;
    let mut csv = String::with_capacity(c1.len() * 48);
    csv.push_str(HEADER);
    csv.push('\n');
    for (k, ((a, b), c)) in c1.iter().zip(c2).zip(c3).enumerate() {
        let t = t0_s + k as f64 * dt_s;
        let _ = writeln!(csv, "{t:.9},{a},{b},{c}");
    }
    csv
}

/// Parse an echoes CSV (`t_s,ch1,ch2,ch3`, uniform sampling): the first time, the
/// sampling interval and the three channels. Errors name `name` and the line.
pub fn parse(text: &str, name: &str) -> Result<Echoes, FormatError> {
    let err = |line: Option<usize>, m: String| FormatError::new(name, line, m);
    let mut lines = text.lines().enumerate();
    let header = lines.next().map(|(_, l)| l.trim()).unwrap_or("");
    let cols: Vec<&str> = header.split(',').map(str::trim).collect();
    if cols != ["t_s", "ch1", "ch2", "ch3"] {
        return Err(err(
            Some(1),
            format!("header must be `{HEADER}`, got `{header}`"),
        ));
    }
    let mut t = Vec::new();
    let mut ch: [Vec<f64>; 3] = Default::default();
    for (i, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let vals: Vec<&str> = line.split(',').map(str::trim).collect();
        if vals.len() != 4 {
            return Err(err(
                Some(i + 1),
                format!("expected 4 values, got {}", vals.len()),
            ));
        }
        let mut row = [0.0; 4];
        for (j, v) in vals.iter().enumerate() {
            row[j] = v
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    err(
                        Some(i + 1),
                        format!("`{v}` in column {} is not a finite number", cols[j]),
                    )
                })?;
        }
        t.push(row[0]);
        for c in 0..3 {
            ch[c].push(row[c + 1]);
        }
    }
    if t.len() < 3 {
        return Err(err(None, "fewer than 3 samples".into()));
    }
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    if dt.is_nan() || dt <= 0.0 {
        return Err(err(None, "times must increase".into()));
    }
    for (k, &tk) in t.iter().enumerate() {
        let want = t[0] + k as f64 * dt;
        if (tk - want).abs() > 1e-3 * dt {
            return Err(err(
                Some(k + 2),
                format!(
                    "time {tk} is off the uniform grid (expected {want}; sampling must be uniform)"
                ),
            ));
        }
    }
    Ok(Echoes {
        t0_s: t[0],
        dt_s: dt,
        channels: ch,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn written_samples_read_back_exactly() {
        let ch = [
            vec![0.5, 1.25, 1e-300],
            vec![2.0, -0.0, 3.5],
            vec![7.0, 8.0, 9.0],
        ];
        let text = to_csv(-4.0, 0.002, [&ch[0], &ch[1], &ch[2]]);
        assert!(
            text.starts_with("t_s,ch1,ch2,ch3\n-4.000000000,0.5,2,7\n"),
            "{text}"
        );
        let e = parse(&text, "e.csv").unwrap();
        assert_eq!(e.channels, ch);
        assert_eq!(e.t0_s, -4.0);
        assert!((e.dt_s - 0.002).abs() < 1e-15);
    }

    #[test]
    fn errors_name_the_file_and_line() {
        for (text, want) in [
            (
                "t,ch1,ch2,ch3\n",
                "e.csv: line 1: header must be `t_s,ch1,ch2,ch3`, got `t,ch1,ch2,ch3`",
            ),
            (
                "t_s,ch1,ch2,ch3\n0,1,2\n",
                "e.csv: line 2: expected 4 values, got 3",
            ),
            (
                "t_s,ch1,ch2,ch3\n0,1,2,x\n",
                "e.csv: line 2: `x` in column ch3 is not a finite number",
            ),
            (
                "t_s,ch1,ch2,ch3\n0,1,2,3\n1,1,2,3\n",
                "e.csv: fewer than 3 samples",
            ),
            (
                "t_s,ch1,ch2,ch3\n0,1,2,3\n0,1,2,3\n0,1,2,3\n",
                "e.csv: times must increase",
            ),
            (
                "t_s,ch1,ch2,ch3\n0,1,2,3\n0.5,1,2,3\n2,1,2,3\n",
                "e.csv: line 3: time 0.5 is off the uniform grid",
            ),
        ] {
            let e = parse(text, "e.csv").unwrap_err().to_string();
            assert!(e.starts_with(want), "{e}");
        }
    }
}
