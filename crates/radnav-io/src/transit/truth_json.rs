//! `truth.json` (`radnav transit simulate`, read by `radnav transit process --truth`):
//! the simulated pass's [`Truth`] (its serialised fields) with the scenario's name, the
//! seed and the pass index.

use radnav_transit::montecarlo::TrackTruth;
use radnav_transit::pass::Truth;
use serde_json::{json, Value};

use super::FormatError;

/// The truth of pass `pass` of scenario `scenario` simulated with `seed`, as JSON.
pub fn to_json(truth: &Truth, scenario: &str, seed: u64, pass: u64) -> serde_json::Result<Value> {
    let mut v = serde_json::to_value(truth)?;
    v["scenario"] = json!(scenario);
    v["seed"] = json!(seed);
    v["pass"] = json!(pass);
    Ok(v)
}

/// The text of a truth.json: [`to_json`] pretty-printed, with a final newline.
pub fn to_string(
    truth: &Truth,
    scenario: &str,
    seed: u64,
    pass: u64,
) -> serde_json::Result<String> {
    Ok(serde_json::to_string_pretty(&to_json(truth, scenario, seed, pass)?)? + "\n")
}

/// A truth.json read back: its fields by key, each error naming the file and the field.
#[derive(Debug, Clone, PartialEq)]
pub struct TruthJson {
    file: String,
    value: Value,
}

impl TruthJson {
    /// Parse the text of a truth.json named `file` (in errors).
    pub fn parse(text: &str, file: &str) -> Result<Self, FormatError> {
        let value = serde_json::from_str(text)
            .map_err(|e| FormatError::new(file, None, format!("not JSON: {e}")))?;
        Ok(Self {
            file: file.to_string(),
            value,
        })
    }

    /// The finite number in field `key`.
    pub fn number(&self, key: &str) -> Result<f64, FormatError> {
        match self.value.get(key) {
            None => Err(self.err(format!("field `{key}` is missing"))),
            Some(x) => x
                .as_f64()
                .filter(|x| x.is_finite())
                .ok_or_else(|| self.err(format!("field `{key}` is not a finite number: {x}"))),
        }
    }

    /// The six crossing times t_A … t_F of field `times_s`, s.
    pub fn times_s(&self) -> Result<[f64; 6], FormatError> {
        let times = self
            .value
            .get("times_s")
            .ok_or_else(|| self.err("field `times_s` is missing"))?
            .as_array()
            .filter(|a| a.len() == 6)
            .ok_or_else(|| self.err("field `times_s` must be an array of 6 numbers"))?;
        let mut times_s = [0.0; 6];
        for (k, x) in times.iter().enumerate() {
            times_s[k] = x.as_f64().filter(|x| x.is_finite()).ok_or_else(|| {
                self.err(format!("field `times_s[{k}]` is not a finite number: {x}"))
            })?;
        }
        Ok(times_s)
    }

    /// Field `scenario` as written (any JSON value), if present.
    pub fn scenario(&self) -> Option<&Value> {
        self.value.get("scenario")
    }

    /// The track's true values: `times_s`, `l_mps`, `m_mps`, `v_f_mps`, `mu_deg`, `r_m`.
    pub fn track_truth(&self) -> Result<TrackTruth, FormatError> {
        Ok(TrackTruth {
            times_s: self.times_s()?,
            l_mps: self.number("l_mps")?,
            m_mps: self.number("m_mps")?,
            v_f_mps: self.number("v_f_mps")?,
            mu_deg: self.number("mu_deg")?,
            r_m: self.number("r_m")?,
        })
    }

    fn err(&self, message: impl Into<String>) -> FormatError {
        FormatError::new(&self.file, None, message)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::transit::presets::preset;
    use radnav_transit::pass::simulate_scenario;

    #[test]
    fn written_truth_reads_back() {
        let s = preset("paper").unwrap();
        let p = simulate_scenario(&s, 1, 0).unwrap();
        let text = to_string(&p.truth, &s.name, 1, 0).unwrap();
        assert!(text.ends_with("}\n"));
        let t = TruthJson::parse(&text, "truth.json").unwrap();
        assert_eq!(t.track_truth().unwrap(), TrackTruth::from(&p.truth));
        assert_eq!(t.scenario(), Some(&json!("paper")));
        assert_eq!(t.number("threshold").unwrap(), p.truth.threshold);
    }

    #[test]
    fn errors_name_the_file_and_field() {
        let e = TruthJson::parse("{", "t.json").unwrap_err().to_string();
        assert!(e.starts_with("t.json: not JSON: "), "{e}");
        let t = TruthJson::parse(
            r#"{"a_m": "x", "times_s": [1, 2, 3, 4, 5, null]}"#,
            "t.json",
        )
        .unwrap();
        assert_eq!(
            t.number("b_m").unwrap_err().to_string(),
            "t.json: field `b_m` is missing"
        );
        assert_eq!(
            t.number("a_m").unwrap_err().to_string(),
            "t.json: field `a_m` is not a finite number: \"x\""
        );
        assert_eq!(
            t.times_s().unwrap_err().to_string(),
            "t.json: field `times_s[5]` is not a finite number: null"
        );
        let t = TruthJson::parse(r#"{"times_s": [1]}"#, "t.json").unwrap();
        assert_eq!(
            t.times_s().unwrap_err().to_string(),
            "t.json: field `times_s` must be an array of 6 numbers"
        );
    }
}
