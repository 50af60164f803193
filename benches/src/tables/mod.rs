//! The measured tables of the docs, one subcommand each of the `tables` binary:
//! `cargo run --release -p radnav-bench --bin tables -- NAME [--key value]…`
//! (`--list` names them). Each prints a Markdown document to stdout: a title, the exact
//! command that made it, what it measures, and its tables, so that a docs page
//! (`docs/tables/NAME.md`) is the command's output redirected.

mod ml;
mod transit;
mod trial;

use std::collections::BTreeMap;
use std::fmt::Write as _;

/// One option of a table: its key (`--key`), default and meaning.
pub struct Opt {
    /// The key, without the leading `--`.
    pub key: &'static str,
    /// The default value, as typed on the command line.
    pub default: &'static str,
    /// What it sets.
    pub help: &'static str,
}

/// One table: its subcommand name, title, options and generator.
pub struct Table {
    /// The subcommand (kebab case).
    pub name: &'static str,
    /// The document's title and the one-line description of `--list`.
    pub title: &'static str,
    /// What it measures and how (Markdown, printed under the command).
    pub about: &'static str,
    /// The options and their defaults.
    pub opts: &'static [Opt],
    /// Writes the tables (Markdown) for the parsed options.
    pub run: fn(&Args) -> Result<String, String>,
}

/// Every table, in the order of `--list`.
pub const TABLES: &[Table] = &[
    ml::INTEGRITY,
    ml::ASSUMED_SIGMA,
    trial::TIMING,
    transit::ERROR_PARTS,
    transit::CRB_BOUND,
    transit::ML_FIT,
    transit::DUAL_FILTER,
    transit::TUNE,
];

/// The options of one run: every option of the table, given or defaulted.
pub struct Args {
    values: BTreeMap<&'static str, String>,
}

impl Args {
    /// The value of `--key` parsed as `T`; an error names the key and the value.
    pub fn get<T: std::str::FromStr>(&self, key: &str) -> Result<T, String> {
        let v = self
            .values
            .get(key)
            .ok_or_else(|| format!("no option --{key}"))?;
        v.parse()
            .map_err(|_| format!("--{key}: cannot parse {v:?}"))
    }

    /// `--key` when given a value other than "-" (the default of an option that falls
    /// back to the scenario's own value).
    pub fn get_opt<T: std::str::FromStr>(&self, key: &str) -> Result<Option<T>, String> {
        match self.values.get(key).map(String::as_str) {
            None | Some("-") => Ok(None),
            Some(_) => self.get(key).map(Some),
        }
    }
}

/// Parses `--key value` pairs against the table's options: an unknown key or a key
/// without a value is an error naming it.
fn parse(table: &Table, words: &[String]) -> Result<Args, String> {
    let mut values: BTreeMap<&'static str, String> = table
        .opts
        .iter()
        .map(|o| (o.key, o.default.to_string()))
        .collect();
    let mut it = words.iter();
    while let Some(w) = it.next() {
        let key = w
            .strip_prefix("--")
            .ok_or_else(|| format!("{}: expected --key, got {w:?}", table.name))?;
        let opt = table.opts.iter().find(|o| o.key == key).ok_or_else(|| {
            format!(
                "{}: unknown option --{key}{}",
                table.name,
                usage_opts(table)
            )
        })?;
        let v = it
            .next()
            .ok_or_else(|| format!("{}: --{key} needs a value", table.name))?;
        values.insert(opt.key, v.clone());
    }
    Ok(Args { values })
}

fn usage_opts(table: &Table) -> String {
    let mut s = String::new();
    if !table.opts.is_empty() {
        s.push_str("\noptions:");
        for o in table.opts {
            let _ = write!(s, "\n  --{} (default {}): {}", o.key, o.default, o.help);
        }
    }
    s
}

/// The `--list` text: every table's name, title and options.
pub fn usage() -> String {
    let mut s = String::from(
        "usage: cargo run --release -p radnav-bench --bin tables -- NAME [--key value]...\n\ntables:\n",
    );
    for t in TABLES {
        let _ = writeln!(s, "  {:<22} {}", t.name, t.title);
        for o in t.opts {
            let _ = writeln!(s, "      --{} (default {}): {}", o.key, o.default, o.help);
        }
    }
    s
}

/// Runs the table named by `words[0]` with the options that follow, returning the
/// Markdown document: the title, the command, the description, then the tables.
/// `--list` (or `--help`) returns the usage text; no name, an unknown name or a bad
/// option is an error carrying it.
pub fn run(words: &[String]) -> Result<String, String> {
    let Some(name) = words.first() else {
        return Err(usage());
    };
    if name == "--list" || name == "--help" || name == "-h" {
        return Ok(usage());
    }
    let table = TABLES
        .iter()
        .find(|t| t.name == name)
        .ok_or_else(|| format!("unknown table {name:?}\n\n{}", usage()))?;
    let args = parse(table, &words[1..])?;
    let body = (table.run)(&args)?;
    let mut cmd = format!(
        "cargo run --release -p radnav-bench --bin tables -- {}",
        table.name
    );
    // Every option is written out (so the document states its sizes and seeds) except
    // those left at "-", the scenario's own value.
    for o in table.opts {
        let v = &args.values[o.key];
        if v != "-" {
            let _ = write!(cmd, " --{} {v}", o.key);
        }
    }
    Ok(format!(
        "# {}\n\nGenerated by\n\n```sh\n{cmd}\n```\n\n{}\n\n{body}",
        table.title,
        table.about.trim()
    ))
}

/// A Markdown table's header and separator rows.
pub(crate) fn header(cols: &[&str]) -> String {
    format!("| {} |\n|{}\n", cols.join(" | "), "---|".repeat(cols.len()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn words(w: &[&str]) -> Vec<String> {
        w.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn names_are_unique_kebab_case_and_listed() {
        let list = usage();
        for (i, t) in TABLES.iter().enumerate() {
            assert!(
                t.name.chars().all(|c| c.is_ascii_lowercase() || c == '-'),
                "{}",
                t.name
            );
            assert!(
                TABLES[i + 1..].iter().all(|u| u.name != t.name),
                "{}",
                t.name
            );
            assert!(list.contains(t.name), "{}", t.name);
        }
    }

    #[test]
    fn options_default_and_bad_ones_are_errors_naming_them() {
        let t = TABLES.iter().find(|t| t.name == "ml-integrity").unwrap();
        let a = parse(t, &words(&["--trials", "7"])).unwrap();
        assert_eq!(a.get::<usize>("trials").unwrap(), 7);
        assert_eq!(a.get::<u64>("seed").unwrap(), 99);
        let e = parse(t, &words(&["--trails", "7"])).err().unwrap();
        assert!(e.contains("--trails"), "{e}");
        let e = parse(t, &words(&["--trials"])).err().unwrap();
        assert!(e.contains("needs a value"), "{e}");
        let e = parse(t, &words(&["7"])).err().unwrap();
        assert!(e.contains("expected --key"), "{e}");
        let a = parse(t, &words(&["--trials", "many"])).unwrap();
        assert!(a.get::<usize>("trials").err().unwrap().contains("many"));
        assert!(run(&words(&["no-such-table"])).is_err());
        assert!(run(&[]).is_err());
        assert!(run(&words(&["--list"])).unwrap().contains("ml-integrity"));
    }

    #[test]
    fn the_document_starts_with_its_command() {
        let doc = run(&words(&["ml-assumed-sigma", "--trials", "50"])).unwrap();
        let cmd = "cargo run --release -p radnav-bench --bin tables -- ml-assumed-sigma --trials 50 --seed 99";
        assert!(doc.starts_with("# "), "{doc}");
        assert!(doc.contains(&format!("```sh\n{cmd}\n```")), "{doc}");
        // Twelve rows after the header and separator.
        assert_eq!(
            doc.lines().filter(|l| l.starts_with("| ")).count(),
            13,
            "{doc}"
        );
    }
}
