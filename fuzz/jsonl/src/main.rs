//! Fuzz driver for radnav's JSON-lines commands (SPEC section 6): spawns the built
//! `radnav` binary once per batch, streams thousands of generated lines into it and
//! checks the contract on every answer. A generation-and-mutation fuzzer (no coverage
//! feedback), seeded and reproducible; see docs/FUZZING.md.
//!
//! Lines are built from each command's fields with physical values (ranges and their
//! residues, near-ties, plane geometry, crossing times), then mutated: tiny and huge
//! numbers, numbers out of range, wrong types, missing, duplicate and unknown fields, an
//! `"id"`, other JSON values than objects, byte flips, truncation, invalid UTF-8. The seed
//! lines of `corpus/jsonl/` (the README and `--help` examples) are mutated too.
//!
//! Checked per process: exit code 0 with no error line, 1 with some (never 101 or a
//! signal), finished within the time limit, no panic message; per line: exactly one
//! answer, a JSON object, an error line has a string "error", other lines have the
//! command's fields, `null` only where SPEC allows it, the `"id"` echoed, a line with an
//! unknown field or that is not a JSON object is an error, `"status": "fixed"` has a
//! finite range in [0, --max-range-m].
//!
//! `jsonl-fuzz --radnav PATH [--lines 10000] [--spawns 2] [--seed 1] [--only NAME]
//! [--findings DIR] [--timeout-s 120] [--corpus DIR] [--valid-utf8-only]`; exit 1 when
//! anything was found. `--valid-utf8-only` leaves out the lines that are not UTF-8 (to
//! look past a command that stops at the first of them).

use serde_json::Value;
use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode, Stdio};
use std::time::{Duration, Instant};

/// splitmix64: small, seedable, the same stream on every machine.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
    fn pick<'a, T>(&mut self, v: &'a [T]) -> &'a T {
        &v[self.below(v.len())]
    }
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.unit().max(1e-300), self.unit());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// A JSON value as text pieces, so that numbers can be written as any text (`1e400`,
/// `-0`, 40 digits) and objects can repeat keys.
#[derive(Clone)]
enum J {
    Raw(String),
    Arr(Vec<J>),
    Obj(Vec<(String, J)>),
}

impl J {
    fn num(x: f64) -> J {
        if x.is_finite() {
            J::Raw(format!("{x:?}"))
        } else {
            J::Raw("null".into())
        }
    }
    fn nums(v: &[f64]) -> J {
        J::Arr(v.iter().map(|&x| J::num(x)).collect())
    }
    fn write(&self, out: &mut String) {
        match self {
            J::Raw(s) => out.push_str(s),
            J::Arr(v) => {
                out.push('[');
                for (i, x) in v.iter().enumerate() {
                    if i > 0 {
                        out.push_str(", ");
                    }
                    x.write(out);
                }
                out.push(']');
            }
            J::Obj(v) => {
                out.push('{');
                for (i, (k, x)) in v.iter().enumerate() {
                    if i > 0 {
                        out.push_str(", ");
                    }
                    out.push_str(&serde_json::to_string(k).expect("a key serialises"));
                    out.push_str(": ");
                    x.write(out);
                }
                out.push('}');
            }
        }
    }
}

/// Number texts that stress parsing and arithmetic.
const EDGE_NUMBERS: &[&str] = &[
    "0",
    "-0",
    "-0.0",
    "1",
    "-1",
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "1e300",
    "-1e300",
    "1e160",
    "1e-160",
    "1e-200",
    "1e-300",
    "5e-324",
    "-5e-324",
    "2.2250738585072014e-308",
    "1e400",
    "-1e400",
    "1e-400",
    "123456789012345678901234567890",
    "0.30000000000000004",
    "9007199254740993",
    "18446744073709551616",
    "-9223372036854775809",
    "1E5",
    "1e+5",
    "0.5",
    "2438",
    "1829",
    "1463",
    "7300",
    "8000",
    "3000",
];

/// Values of other types than a number.
const OTHER_VALUES: &[&str] = &[
    "null",
    "true",
    "false",
    "\"1\"",
    "\"\"",
    "\"NaN\"",
    "[]",
    "{}",
    "[1]",
    "[[1]]",
    "{\"a\": 1}",
    "NaN",
    "Infinity",
    "-Infinity",
    "nan",
    "inf",
    "01",
    "1.",
    ".5",
    "+1",
    "0x10",
];

/// Whole lines that are not one JSON object.
const NOT_OBJECTS: &[&str] = &[
    "",
    " ",
    "\t",
    "[]",
    "[{}]",
    "1",
    "null",
    "true",
    "\"x\"",
    "{",
    "}",
    "{}",
    "{\"",
    "{} {}",
    "{}{}",
    "{\"a\":}",
    "// comment",
    "#",
    "\u{feff}{}",
];

/// A field name that no command knows.
const UNKNOWN_FIELDS: &[&str] = &[
    "prior",
    "sigma_m",
    "residue_m",
    "ranges",
    "Y",
    "y ",
    "x",
    "beam_range_rate_mps",
    "times",
    "extra",
    "",
    "\u{00e9}",
];

/// Ids to echo: strings and numbers (SPEC), and values that are not a valid id.
const IDS: &[&str] = &[
    "1",
    "0",
    "-7",
    "42.5",
    "1e300",
    "\"a\"",
    "\"run-7/line \\\"x\\\"\"",
    "\"\"",
    "\"\u{00e9}\u{4e2d}\"",
    "18446744073709551615",
];
const BAD_IDS: &[&str] = &["null", "[1]", "{\"a\": 1}", "true"];

/// A number: mostly physical (from `typical`), sometimes an edge text.
fn number(r: &mut Rng, typical: f64) -> J {
    match r.below(10) {
        0 => J::Raw(r.pick(EDGE_NUMBERS).to_string()),
        1 => J::num(typical * 10f64.powi(r.below(40) as i32 - 20)),
        2 => J::num(-typical),
        _ => J::num(typical),
    }
}

fn numbers(r: &mut Rng, v: &[f64]) -> J {
    J::Arr(v.iter().map(|&x| number(r, x)).collect())
}

/// The lander beams of the default set (ψ = 70°, φ = 135°, 45°, −45°, −135°): u_i.
fn beam_units() -> [[f64; 3]; 4] {
    let psi = 70f64.to_radians();
    [135.0f64, 45.0, -45.0, -135.0].map(|phi: f64| {
        let phi = phi.to_radians();
        [-psi.sin(), psi.cos() * phi.cos(), -psi.cos() * phi.sin()]
    })
}

fn velocity_line(r: &mut Rng) -> Vec<(String, J)> {
    let scale = *r.pick(&[0.0, 1e-9, 2.0, 50.0, 1e4, 1e300]);
    let v = [r.normal() * scale, r.normal() * scale, r.normal() * scale];
    let mut rates: Vec<J> = beam_units()
        .iter()
        .map(|u| {
            let x = -(v[0] * u[0] + v[1] * u[1] + v[2] * u[2]) + r.normal() * 0.01;
            number(r, x)
        })
        .collect();
    for _ in 0..r.below(3) {
        let i = r.below(4);
        rates[i] = J::Raw("null".into());
    }
    if r.chance(0.05) {
        let n = r.below(7);
        rates.resize(n, J::num(1.0));
    }
    vec![("beam_range_rates_mps".into(), J::Arr(rates))]
}

fn normal_line(r: &mut Rng) -> Vec<(String, J)> {
    // Ranges to a plane x = −h + a·y + b·z along the beams.
    let h = *r.pick(&[1000.0, 1.0, 1e-9, 4500.0, 1e7]);
    let (a, b) = (r.normal() * 0.3, r.normal() * 0.3);
    let mut ranges: Vec<J> = beam_units()
        .iter()
        .map(|u| {
            let denom = u[0] - a * u[1] - b * u[2];
            let d = if denom.abs() > 1e-12 { -h / denom } else { 1e6 };
            {
                let x = d + r.normal() * 0.1;
                number(r, x)
            }
        })
        .collect();
    if r.chance(0.2) {
        let i = r.below(4);
        ranges[i] = J::Raw("null".into());
    }
    if r.chance(0.05) {
        let n = r.below(7);
        ranges.resize(n, J::num(1000.0));
    }
    vec![("ranges_m".into(), J::Arr(ranges))]
}

fn resolve_line(r: &mut Rng, l: &[f64], max_range: f64) -> Vec<(String, J)> {
    let d = match r.below(6) {
        0 => max_range * (1.0 + r.normal() * 1e-9),
        1 => r.unit() * 1e-6,
        2 => max_range * (1.0 + r.unit() * 0.3),
        _ => r.unit() * max_range,
    };
    let noise = *r.pick(&[0.0, 1e-12, 1.0, 30.0, 300.0]);
    let tie = r.chance(0.2);
    let residues: Vec<f64> = l
        .iter()
        .map(|&li| {
            let mut b = d.rem_euclid(li) + r.normal() * noise;
            if tie {
                // Half a wavelength off: the decision sits on its edge.
                b += li / 4.0 * if r.chance(0.5) { 1.0 } else { -1.0 };
            }
            b.rem_euclid(li)
        })
        .collect();
    let mut f = vec![("residues_m".to_string(), numbers(r, &residues))];
    if r.chance(0.05) {
        let n = r.below(6);
        f[0].1 = J::nums(&residues.iter().cycle().take(n).copied().collect::<Vec<_>>());
    }
    let sigmas = [
        1e-300, 1e-200, 1e-160, 1e-9, 1.0, 20.0, 300.0, 1e6, 1e160, 1e300,
    ];
    if r.chance(0.6) {
        let p = d + r.normal() * 20.0;
        f.push(("prior_m".into(), number(r, p)));
        if r.chance(0.85) {
            f.push(("prior_sigma_m".into(), J::num(*r.pick(&sigmas))));
        }
    }
    if r.chance(0.4) {
        let s = *r.pick(&sigmas);
        let n = if r.chance(0.9) { l.len() } else { r.below(5) };
        f.push(("sigmas_m".into(), J::nums(&vec![s; n])));
    }
    f
}

fn solve_line(r: &mut Rng) -> Vec<(String, J)> {
    // The help example (track along OX at 1000 m/s, R = 800 m), scaled and jittered.
    let base = [
        -0.341619, 1.141619, -0.341619, 1.141619, -1.141619, 0.341619,
    ];
    let scale = *r.pick(&[1.0, 1.0, 1e-9, 1e6, -1.0]);
    let jitter = *r.pick(&[0.0, 1e-6, 1e-3, 0.1]);
    let times: Vec<f64> = base
        .iter()
        .map(|t| t * scale + r.normal() * jitter)
        .collect();
    let mut f = vec![("times_s".to_string(), numbers(r, &times))];
    if r.chance(0.05) {
        let n = r.below(9);
        f[0].1 = J::nums(&times.iter().cycle().take(n).copied().collect::<Vec<_>>());
    }
    if r.chance(0.3) {
        let vd = r.normal() * 500.0;
        f.push(("radial_velocity_mps".into(), number(r, vd)));
    }
    if r.chance(0.3) {
        let s = *r.pick(&[1e-300, 1e-6, 1e-3, 1.0, 1e300]);
        let n = if r.chance(0.9) { 6 } else { r.below(8) };
        f.push(("sigmas_t_s".into(), J::nums(&vec![s; n])));
    }
    if r.chance(0.3) {
        f.push(("slant_range_m".into(), number(r, 1e6)));
        if r.chance(0.5) {
            f.push(("epoch_s".into(), number(r, 0.5)));
        }
        if r.chance(0.5) {
            f.push(("sigma_range_m".into(), number(r, 10.0)));
        }
        if r.chance(0.5) {
            f.push(("sigma_radial_velocity_mps".into(), number(r, 1.0)));
        }
    }
    f
}

fn filter_line(r: &mut Rng, step: usize) -> Vec<(String, J)> {
    let y = match r.below(20) {
        0 => 1e160,
        1 => -1e300,
        2 => 1e-300,
        _ => (step as f64 * 0.01).sin() + r.normal() * 0.1,
    };
    vec![("y".into(), number(r, y))]
}

/// How one command's lines are made and checked.
#[derive(Clone, Copy)]
enum Kind {
    Velocity,
    Normal,
    Resolve,
    Solve,
    Kalman,
    Dual,
    Imm,
}

struct Target {
    name: &'static str,
    args: &'static [&'static str],
    kind: Kind,
    /// Input fields the command knows (besides "id").
    known: &'static [&'static str],
    /// Output fields a successful answer has.
    fields: &'static [&'static str],
    /// The seed corpus file of `corpus/jsonl/`.
    corpus: &'static str,
    half_wavelengths: &'static [f64],
    max_range: f64,
}

const RESOLVE_IN: &[&str] = &["residues_m", "prior_m", "prior_sigma_m", "sigmas_m"];
const RESOLVE_OUT: &[&str] = &["range_m", "n", "status", "margin"];
const SOLVE_IN: &[&str] = &[
    "times_s",
    "radial_velocity_mps",
    "sigmas_t_s",
    "slant_range_m",
    "epoch_s",
    "sigma_range_m",
    "sigma_radial_velocity_mps",
];
const SOLVE_OUT: &[&str] = &[
    "l_mps", "m_mps", "x0_m", "y0_m", "t0_s", "r_m", "v_f_mps", "mu_deg",
];

const TARGETS: &[Target] = &[
    Target {
        name: "lander-velocity",
        args: &["lander", "velocity"],
        kind: Kind::Velocity,
        known: &["beam_range_rates_mps"],
        fields: &["velocity_mps", "error_velocity_mps"],
        corpus: "velocity.jsonl",
        half_wavelengths: &[],
        max_range: 0.0,
    },
    Target {
        name: "lander-normal-seed",
        args: &["lander", "normal", "--method", "seed"],
        kind: Kind::Normal,
        known: &["ranges_m"],
        fields: &["normal", "theta_xy_deg", "theta_xz_deg"],
        corpus: "normal.jsonl",
        half_wavelengths: &[],
        max_range: 0.0,
    },
    Target {
        name: "lander-normal-seed-literal",
        args: &["lander", "normal", "--method", "seed-literal"],
        kind: Kind::Normal,
        known: &["ranges_m"],
        fields: &["normal", "theta_xy_deg", "theta_xz_deg"],
        corpus: "normal.jsonl",
        half_wavelengths: &[],
        max_range: 0.0,
    },
    Target {
        name: "lander-normal-lsq",
        args: &["lander", "normal", "--method", "lsq"],
        kind: Kind::Normal,
        known: &["ranges_m"],
        fields: &["normal", "theta_xy_deg", "theta_xz_deg", "height_m"],
        corpus: "normal.jsonl",
        half_wavelengths: &[],
        max_range: 0.0,
    },
    Target {
        name: "lander-resolve-seed",
        args: &[
            "lander",
            "resolve",
            "--method",
            "seed",
            "--half-wavelengths-m",
            "2438,1829",
        ],
        kind: Kind::Resolve,
        known: RESOLVE_IN,
        fields: RESOLVE_OUT,
        corpus: "resolve.jsonl",
        half_wavelengths: &[2438.0, 1829.0],
        max_range: 7300.0,
    },
    Target {
        name: "lander-resolve-crt",
        args: &[
            "lander",
            "resolve",
            "--method",
            "crt",
            "--half-wavelengths-m",
            "2438,1829,1463",
        ],
        kind: Kind::Resolve,
        known: RESOLVE_IN,
        fields: RESOLVE_OUT,
        corpus: "resolve.jsonl",
        half_wavelengths: &[2438.0, 1829.0, 1463.0],
        max_range: 7300.0,
    },
    Target {
        name: "lander-resolve-ml",
        args: &[
            "lander",
            "resolve",
            "--method",
            "ml",
            "--half-wavelengths-m",
            "2438,1829,1463",
        ],
        kind: Kind::Resolve,
        known: RESOLVE_IN,
        fields: RESOLVE_OUT,
        corpus: "resolve.jsonl",
        half_wavelengths: &[2438.0, 1829.0, 1463.0],
        max_range: 7300.0,
    },
    Target {
        name: "transit-solve",
        args: &["transit", "solve", "--a-m", "300", "--b-m", "400"],
        kind: Kind::Solve,
        known: SOLVE_IN,
        fields: SOLVE_OUT,
        corpus: "solve.jsonl",
        half_wavelengths: &[],
        max_range: 0.0,
    },
    Target {
        name: "transit-solve-sigma",
        args: &[
            "transit",
            "solve",
            "--a-m",
            "300",
            "--b-m",
            "400",
            "--sigma-t-s",
            "0.001",
            "--site-lat-deg",
            "45",
            "--site-lon-deg",
            "10",
            "--axis-az-deg",
            "0",
            "--axis-el-deg",
            "60",
        ],
        kind: Kind::Solve,
        known: SOLVE_IN,
        fields: SOLVE_OUT,
        corpus: "solve.jsonl",
        half_wavelengths: &[],
        max_range: 0.0,
    },
    Target {
        name: "filter-kalman",
        args: &[
            "filter", "kalman", "--dt", "0.01", "--q", "1", "--r", "0.1", "--x0", "0,0", "--p0",
            "1",
        ],
        kind: Kind::Kalman,
        known: &["y"],
        fields: &["x", "p", "innovation", "innovation_var"],
        corpus: "filter.jsonl",
        half_wavelengths: &[],
        max_range: 0.0,
    },
    Target {
        name: "filter-dual",
        args: &[
            "filter",
            "dual",
            "--dt",
            "0.001",
            "--q-narrow",
            "1",
            "--q-wide",
            "1e6",
            "--r",
            "0.01",
            "--alpha",
            "0.01",
            "--beta",
            "0.01",
            "--x0",
            "0,0",
            "--p0",
            "1",
        ],
        kind: Kind::Dual,
        known: &["y"],
        fields: &["x", "choice", "llr", "sum", "switches"],
        corpus: "filter.jsonl",
        half_wavelengths: &[],
        max_range: 0.0,
    },
    Target {
        name: "filter-imm",
        args: &[
            "filter",
            "imm",
            "--dt",
            "0.001",
            "--q-narrow",
            "1",
            "--q-wide",
            "1e6",
            "--r",
            "0.01",
            "--switch-prob",
            "0.01",
            "--x0",
            "0,0",
            "--p0",
            "1",
        ],
        kind: Kind::Imm,
        known: &["y"],
        fields: &["x", "p", "mu", "log_likelihood"],
        corpus: "filter.jsonl",
        half_wavelengths: &[],
        max_range: 0.0,
    },
];

/// What the driver expects of the answer to one line.
#[derive(Default)]
struct Expect {
    /// The line must be answered by an error (not an object, unknown field, bad bytes).
    error: Option<String>,
    /// The id to echo, as JSON.
    id: Option<Value>,
    /// Beams given (velocity): 3 means no error velocity.
    beams: Option<usize>,
    /// Ranges given (normal): 3 means no planarity.
    ranges: Option<usize>,
}

/// The keys of a JSON object in the order written, repeats kept (serde_json's `Value`
/// keeps only the last of a repeated key).
fn object_keys(text: &str) -> Option<Vec<String>> {
    struct Keys(Vec<String>);
    impl<'de> serde::Deserialize<'de> for Keys {
        fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            struct V;
            impl<'de> serde::de::Visitor<'de> for V {
                type Value = Keys;
                fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                    f.write_str("an object")
                }
                fn visit_map<A: serde::de::MapAccess<'de>>(
                    self,
                    mut m: A,
                ) -> Result<Keys, A::Error> {
                    let mut k = Vec::new();
                    while let Some((key, _)) = m.next_entry::<String, serde::de::IgnoredAny>()? {
                        k.push(key);
                    }
                    Ok(Keys(k))
                }
            }
            d.deserialize_map(V)
        }
    }
    serde_json::from_str::<Keys>(text).ok().map(|k| k.0)
}

/// Invalid UTF-8 byte sequences.
const BAD_UTF8: &[&[u8]] = &[
    b"\xff",
    b"\xc3",
    b"\x80",
    b"\xed\xa0\x80",
    b"\xc0\x80",
    b"\xf5\x80\x80\x80",
    b"\xfe\xfe",
];

fn fields_of(t: &Target, r: &mut Rng, step: usize) -> Vec<(String, J)> {
    match t.kind {
        Kind::Velocity => velocity_line(r),
        Kind::Normal => normal_line(r),
        Kind::Resolve => resolve_line(r, t.half_wavelengths, t.max_range),
        Kind::Solve => solve_line(r),
        Kind::Kalman | Kind::Dual | Kind::Imm => filter_line(r, step),
    }
}

fn other_value(r: &mut Rng) -> J {
    J::Raw(r.pick(OTHER_VALUES).to_string())
}

/// One input line (no newline inside) and what its answer must satisfy.
fn make_line(t: &Target, r: &mut Rng, step: usize, seeds: &[Vec<u8>]) -> (Vec<u8>, Expect) {
    let roll = r.below(100);
    let mut bytes: Vec<u8> = if roll < 4 {
        r.pick(NOT_OBJECTS).as_bytes().to_vec()
    } else if roll < 10 && !seeds.is_empty() {
        r.pick(seeds).clone()
    } else {
        let mut f = fields_of(t, r, step);
        // Structural mutations, a few per line at most.
        if r.chance(0.25) {
            for _ in 0..1 + r.below(2) {
                match r.below(6) {
                    0 if !f.is_empty() => {
                        let i = r.below(f.len());
                        f.remove(i);
                    }
                    1 if !f.is_empty() => {
                        let i = r.below(f.len());
                        f[i].1 = other_value(r);
                    }
                    2 => {
                        let k = r.pick(UNKNOWN_FIELDS).to_string();
                        let i = r.below(f.len() + 1);
                        f.insert(i, (k, J::num(1.0)));
                    }
                    3 if !f.is_empty() => {
                        let i = r.below(f.len());
                        let dup = f[i].clone();
                        f.push(dup);
                    }
                    4 if !f.is_empty() => {
                        let i = r.below(f.len());
                        if let J::Arr(v) = &mut f[i].1 {
                            if !v.is_empty() {
                                let j = r.below(v.len());
                                v[j] = other_value(r);
                            }
                        }
                    }
                    _ => {
                        let i = r.below(f.len() + 1);
                        f.insert(i, ("id".into(), J::Raw(r.pick(BAD_IDS).to_string())));
                    }
                }
            }
        }
        if r.chance(0.3) {
            let i = r.below(f.len() + 1);
            f.insert(i, ("id".into(), J::Raw(r.pick(IDS).to_string())));
        }
        let mut s = String::new();
        J::Obj(f).write(&mut s);
        s.into_bytes()
    };
    // Byte mutations.
    if r.chance(0.08) {
        for _ in 0..1 + r.below(3) {
            match r.below(5) {
                0 if !bytes.is_empty() => {
                    let i = r.below(bytes.len());
                    bytes[i] ^= 1 << r.below(8);
                }
                1 => {
                    let i = r.below(bytes.len() + 1);
                    let bad = r.pick(BAD_UTF8);
                    bytes.splice(i..i, bad.iter().copied());
                }
                2 if !bytes.is_empty() => {
                    let i = r.below(bytes.len());
                    bytes.truncate(i);
                }
                3 if !bytes.is_empty() => {
                    let i = r.below(bytes.len());
                    bytes.remove(i);
                }
                _ => {
                    let i = r.below(bytes.len() + 1);
                    let c = *r.pick(b" \t\r\x00{}[],:\"0e-.");
                    bytes.insert(i, c);
                }
            }
        }
    }
    // A line is one line: a newline would split it; a CR before the newline is part of
    // the line ending.
    bytes.retain(|&b| b != b'\n');
    while bytes.last() == Some(&b'\r') {
        bytes.pop();
    }
    let expect = expect_of(t, &bytes);
    (bytes, expect)
}

/// What the contract says about the answer to `bytes`.
fn expect_of(t: &Target, bytes: &[u8]) -> Expect {
    let mut e = Expect::default();
    let Ok(text) = std::str::from_utf8(bytes) else {
        e.error = Some("not UTF-8".into());
        return e;
    };
    let v: Value = match serde_json::from_str(text) {
        Ok(v) => v,
        Err(_) => {
            e.error = Some("not JSON".into());
            return e;
        }
    };
    let Some(obj) = v.as_object() else {
        e.error = Some("not an object".into());
        return e;
    };
    let keys = object_keys(text).unwrap_or_default();
    let repeated = keys.iter().enumerate().any(|(i, k)| keys[..i].contains(k));
    if let Some(id) = obj.get("id") {
        if id.is_string() || id.is_number() {
            e.id = Some(id.clone());
        } else {
            e.error = Some("an id that is not a string or a number".into());
        }
    }
    if repeated {
        // SPEC: a repeated key is an error; which of a repeated id would be echoed is not
        // defined, so none is required.
        e.error = Some("a repeated key".into());
        e.id = None;
    }
    if let Some(k) = obj
        .keys()
        .find(|k| k.as_str() != "id" && !t.known.contains(&k.as_str()))
    {
        e.error = Some(format!("unknown field {k:?}"));
    }
    if let Some(Value::Array(a)) = obj.get("beam_range_rates_mps") {
        e.beams = Some(a.iter().filter(|x| !x.is_null()).count());
    }
    if let Some(Value::Array(a)) = obj.get("ranges_m") {
        e.ranges = Some(a.iter().filter(|x| !x.is_null()).count());
    }
    e
}

/// Every JSON null in `v`, as JSON pointers.
fn nulls(v: &Value, path: &str, out: &mut Vec<String>) {
    match v {
        Value::Null => out.push(path.to_string()),
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                nulls(x, &format!("{path}/{i}"), out);
            }
        }
        Value::Object(o) => {
            for (k, x) in o {
                nulls(x, &format!("{path}/{k}"), out);
            }
        }
        _ => {}
    }
}

/// Nulls SPEC allows in a successful answer.
fn null_allowed(t: &Target, path: &str, out: &Value, e: &Expect) -> bool {
    match t.kind {
        // A lost beam's residual; the error velocity with three beams.
        Kind::Velocity => {
            path.starts_with("/residuals_mps/")
                || (path == "/error_velocity_mps" && e.beams == Some(3))
        }
        // No decision yet.
        Kind::Dual => path == "/decision",
        // Three ranges: no planarity (no redundancy).
        Kind::Normal => path == "/planarity" && e.ranges == Some(3),
        // A failed resolution without a candidate has no range; without a second
        // candidate there is no margin (docs/SPEC.md section 6).
        Kind::Resolve => {
            let failed = out.get("status").and_then(Value::as_str) == Some("failed");
            matches!(path, "/margin" | "/cost_second")
                || (failed && matches!(path, "/range_m" | "/cost_best"))
        }
        _ => false,
    }
}

/// Check one answer; the kinds of contract violation found.
fn check_line(t: &Target, out: &[u8], e: &Expect) -> Vec<String> {
    let mut bad = Vec::new();
    let Ok(v) = serde_json::from_slice::<Value>(out) else {
        return vec!["answer is not JSON (a non-finite number, or broken output)".into()];
    };
    let Some(o) = v.as_object() else {
        return vec!["answer is not a JSON object".into()];
    };
    if let Some(id) = &e.id {
        if o.get("id") != Some(id) {
            bad.push(if o.contains_key("error") {
                "id not echoed on an error line".into()
            } else {
                "id not echoed".into()
            });
        }
    }
    if let Some(err) = o.get("error") {
        if !err.is_string() {
            bad.push("\"error\" is not a string".into());
        }
        return bad;
    }
    if let Some(why) = &e.error {
        let why = if why.starts_with("unknown field") {
            "unknown field"
        } else {
            why
        };
        bad.push(format!("answered instead of an error: {why}"));
    }
    for f in t.fields {
        if !o.contains_key(*f) {
            bad.push(format!("answer without {f:?}"));
        }
    }
    let mut ns = Vec::new();
    nulls(&v, "", &mut ns);
    for p in ns {
        if !null_allowed(t, &p, &v, e) {
            // One kind per field: array indices as `*`.
            let p: Vec<&str> = p
                .split('/')
                .map(|c| {
                    if !c.is_empty() && c.bytes().all(|b| b.is_ascii_digit()) {
                        "*"
                    } else {
                        c
                    }
                })
                .collect();
            bad.push(format!("null at {}", p.join("/")));
        }
    }
    if let Kind::Velocity = t.kind {
        if e.beams == Some(3) && o.get("error_velocity_mps").is_some_and(|x| !x.is_null()) {
            bad.push("three beams: error velocity is a number, SPEC says null".into());
        }
    }
    if let Kind::Resolve = t.kind {
        if o.get("status").and_then(Value::as_str) == Some("fixed") {
            match o.get("range_m").and_then(Value::as_f64) {
                Some(d) if d.is_finite() && (-1e-9..=t.max_range * (1.0 + 1e-12)).contains(&d) => {}
                _ => bad.push("\"fixed\" without a finite range in [0, --max-range-m]".into()),
            }
        }
    }
    bad
}

/// A finding: its kind, how often, the first example.
#[derive(Default)]
struct Finding {
    count: u64,
    target: String,
    input: Vec<u8>,
    output: String,
}

#[derive(Default)]
struct Findings(BTreeMap<String, Finding>);

impl Findings {
    fn add(&mut self, kind: String, t: &Target, input: &[u8], output: &str) {
        let f = self.0.entry(format!("{}: {kind}", t.name)).or_default();
        if f.count == 0 {
            f.target = t.name.to_string();
            f.input = input.to_vec();
            f.output = output.to_string();
        }
        f.count += 1;
    }
}

fn shown(b: &[u8]) -> String {
    let s = String::from_utf8_lossy(b);
    let mut out = String::new();
    for c in s.chars().take(300) {
        out.push(c);
    }
    if std::str::from_utf8(b).is_err() {
        out.push_str(&format!("   (bytes: {})", hex(b)));
    }
    out
}

fn hex(b: &[u8]) -> String {
    b.iter()
        .take(200)
        .map(|x| format!("{x:02x}"))
        .collect::<Vec<_>>()
        .join("")
}

/// Run one batch through one process and check it.
fn run_batch(
    radnav: &Path,
    t: &Target,
    lines: &[(Vec<u8>, Expect)],
    timeout: Duration,
    found: &mut Findings,
) -> anyhow::Result<()> {
    let mut child = Command::new(radnav)
        .args(t.args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()?;
    let mut stdin = child.stdin.take().expect("piped");
    let mut input = Vec::new();
    for (l, _) in lines {
        input.extend_from_slice(l);
        input.push(b'\n');
    }
    let writer = std::thread::spawn(move || {
        // The process may stop reading (a defect the checks report): ignore the pipe.
        let _ = stdin.write_all(&input);
    });
    let mut stdout = child.stdout.take().expect("piped");
    let mut stderr = child.stderr.take().expect("piped");
    let reader = std::thread::spawn(move || {
        let mut b = Vec::new();
        let _ = stdout.read_to_end(&mut b);
        b
    });
    let ereader = std::thread::spawn(move || {
        let mut b = Vec::new();
        let _ = stderr.read_to_end(&mut b);
        b
    });
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait()? {
            break Some(s);
        }
        if start.elapsed() > timeout {
            child.kill()?;
            child.wait()?;
            break None;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let _ = writer.join();
    let out = reader.join().expect("reader");
    let err = ereader.join().expect("reader");
    let err_text = String::from_utf8_lossy(&err);
    let Some(status) = status else {
        found.add(
            format!("no answer within {} s (hang)", timeout.as_secs()),
            t,
            b"",
            "",
        );
        return Ok(());
    };
    let mut answers: Vec<&[u8]> = out.split(|&b| b == b'\n').collect();
    // The last piece is what follows the last newline: empty when the output ends with one.
    if answers.last().is_some_and(|l| l.is_empty()) {
        answers.pop();
    } else {
        found.add("output does not end with a newline".into(), t, b"", "");
    }
    if err_text.contains("panicked") {
        let first = err_text
            .lines()
            .find(|l| l.contains("panicked"))
            .unwrap_or("");
        found.add("panic".into(), t, b"", first);
    }
    let mut errors = 0;
    for (i, (line, e)) in lines.iter().enumerate() {
        let Some(a) = answers.get(i) else {
            found.add(
                format!(
                    "stream stopped: no answer from this line on ({} of {} answered)",
                    answers.len(),
                    lines.len()
                ),
                t,
                line,
                err_text.lines().last().unwrap_or(""),
            );
            break;
        };
        let shown_out = String::from_utf8_lossy(a);
        if serde_json::from_slice::<Value>(a)
            .ok()
            .is_some_and(|v| v.get("error").is_some())
        {
            errors += 1;
        }
        for kind in check_line(t, a, e) {
            found.add(kind, t, line, &shown_out);
        }
    }
    if answers.len() > lines.len() {
        found.add(
            format!(
                "more answers than lines ({} for {})",
                answers.len(),
                lines.len()
            ),
            t,
            b"",
            "",
        );
    }
    match status.code() {
        Some(0) if errors == 0 => {}
        Some(1) if errors > 0 => {}
        Some(c @ (0 | 1)) => found.add(
            format!("exit code {c} with {errors} error line(s)"),
            t,
            b"",
            err_text.lines().last().unwrap_or(""),
        ),
        Some(c) => found.add(
            format!("exit code {c}"),
            t,
            b"",
            err_text.lines().last().unwrap_or(""),
        ),
        None => found.add("killed by a signal".into(), t, b"", ""),
    }
    Ok(())
}

struct Opts {
    radnav: PathBuf,
    lines: usize,
    spawns: usize,
    seed: u64,
    only: Option<String>,
    findings: Option<PathBuf>,
    timeout_s: u64,
    corpus: PathBuf,
    valid_utf8_only: bool,
}

fn opts() -> anyhow::Result<Opts> {
    let mut o = Opts {
        radnav: PathBuf::from("target/debug/radnav"),
        lines: 10_000,
        spawns: 2,
        seed: 1,
        only: None,
        findings: None,
        timeout_s: 120,
        corpus: PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../corpus/jsonl")),
        valid_utf8_only: false,
    };
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut val = || {
            args.next()
                .ok_or_else(|| anyhow::anyhow!("{a} needs a value"))
        };
        match a.as_str() {
            "--radnav" => o.radnav = val()?.into(),
            "--lines" => o.lines = val()?.parse()?,
            "--spawns" => o.spawns = val()?.parse()?,
            "--seed" => o.seed = val()?.parse()?,
            "--only" => o.only = Some(val()?),
            "--findings" => o.findings = Some(val()?.into()),
            "--timeout-s" => o.timeout_s = val()?.parse()?,
            "--corpus" => o.corpus = val()?.into(),
            "--valid-utf8-only" => o.valid_utf8_only = true,
            "--list" => {
                for t in TARGETS {
                    println!("{}: radnav {}", t.name, t.args.join(" "));
                }
                std::process::exit(0);
            }
            _ => anyhow::bail!(
                "unknown argument {a:?}; usage: jsonl-fuzz --radnav PATH [--lines N] \
                 [--spawns N] [--seed S] [--only NAME] [--findings DIR] [--timeout-s S] \
                 [--corpus DIR] [--valid-utf8-only] | --list"
            ),
        }
    }
    if !o.radnav.is_file() {
        anyhow::bail!("--radnav {}: no such file", o.radnav.display());
    }
    Ok(o)
}

fn main() -> anyhow::Result<ExitCode> {
    let o = opts()?;
    let targets: Vec<&Target> = TARGETS
        .iter()
        .filter(|t| o.only.as_deref().is_none_or(|n| t.name == n))
        .collect();
    if targets.is_empty() {
        anyhow::bail!("--only: no target {:?} (--list shows them)", o.only);
    }
    let mut found = Findings::default();
    let mut total = 0u64;
    let started = Instant::now();
    for (ti, t) in targets.iter().enumerate() {
        let seeds: Vec<Vec<u8>> = std::fs::read(o.corpus.join(t.corpus))
            .map(|b| {
                b.split(|&c| c == b'\n')
                    .filter(|l| !l.is_empty())
                    .map(<[u8]>::to_vec)
                    .collect()
            })
            .unwrap_or_default();
        let t0 = Instant::now();
        let before = found.0.values().map(|f| f.count).sum::<u64>();
        for s in 0..o.spawns {
            // One stream per (seed, target, spawn): any batch can be regenerated alone.
            let mut r = Rng(o.seed ^ ((ti as u64) << 40) ^ ((s as u64) << 20));
            let lines: Vec<(Vec<u8>, Expect)> = (0..o.lines)
                .map(|i| loop {
                    let l = make_line(t, &mut r, i, &seeds);
                    if !o.valid_utf8_only || std::str::from_utf8(&l.0).is_ok() {
                        break l;
                    }
                })
                .collect();
            run_batch(
                &o.radnav,
                t,
                &lines,
                Duration::from_secs(o.timeout_s),
                &mut found,
            )?;
            total += lines.len() as u64;
        }
        let after = found.0.values().map(|f| f.count).sum::<u64>();
        println!(
            "jsonl-fuzz {}: {} lines in {} process(es), {:.1} s, {} violation(s)",
            t.name,
            o.lines * o.spawns,
            o.spawns,
            t0.elapsed().as_secs_f64(),
            after - before
        );
    }
    println!(
        "jsonl-fuzz: {total} lines through {} command(s) in {:.1} s, seed {}",
        targets.len(),
        started.elapsed().as_secs_f64(),
        o.seed
    );
    if found.0.is_empty() {
        println!("jsonl-fuzz: no contract violation found");
        return Ok(ExitCode::SUCCESS);
    }
    println!(
        "jsonl-fuzz: {} kind(s) of contract violation found:",
        found.0.len()
    );
    let mut report = String::new();
    for (i, (kind, f)) in found.0.iter().enumerate() {
        let t = TARGETS.iter().find(|t| t.name == f.target).expect("known");
        let entry = format!(
            "[{i}] {kind} ({} line(s) or process(es))\n    command: radnav {}\n    input:   {}\n    answer:  {}\n",
            f.count,
            t.args.join(" "),
            shown(&f.input),
            f.output.chars().take(300).collect::<String>()
        );
        print!("{entry}");
        report.push_str(&entry);
        if let Some(dir) = &o.findings {
            std::fs::create_dir_all(dir)?;
            if !f.input.is_empty() {
                let mut line = f.input.clone();
                line.push(b'\n');
                std::fs::write(dir.join(format!("{i}-{}.jsonl", f.target)), line)?;
            }
        }
    }
    if let Some(dir) = &o.findings {
        std::fs::create_dir_all(dir)?;
        std::fs::write(dir.join("findings.txt"), report)?;
        println!(
            "jsonl-fuzz: examples written to {} (replay: radnav ARGS < N-TARGET.jsonl)",
            dir.display()
        );
    }
    Ok(ExitCode::from(1))
}
