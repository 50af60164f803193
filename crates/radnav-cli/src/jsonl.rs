//! JSON-lines plumbing for the pure-algorithm commands (SPEC section 6): one JSON line in,
//! one JSON line out, in order. A bad line gives `{"error": "...", "line": N}` on that
//! line, the other lines are still answered, and the exit code is 1 at the end.

use serde::de::DeserializeOwned;
use serde::Serialize;
use std::io::{self, BufRead, BufWriter, IsTerminal, Write};
use std::process::ExitCode;

/// Answer every line of stdin with `answer`, writing one JSON line each to stdout.
///
/// `answer` gets the parsed input and returns the output object or an error message.
/// Returns exit code 0 when every line was answered, 1 when any line failed.
pub fn run<I, O, F>(mut answer: F) -> anyhow::Result<ExitCode>
where
    I: DeserializeOwned,
    O: Serialize,
    F: FnMut(I) -> anyhow::Result<O>,
{
    let stdin = io::stdin();
    let interactive = stdin.is_terminal();
    let mut out = BufWriter::new(io::stdout().lock());
    let mut failed = 0usize;
    for (n, line) in stdin.lock().lines().enumerate() {
        let line_no = n + 1;
        let line = line.map_err(|e| anyhow::anyhow!("reading stdin line {line_no}: {e}"))?;
        let result = if line.trim().is_empty() {
            Err(anyhow::anyhow!("empty line: expected one JSON object"))
        } else {
            serde_json::from_str::<I>(&line)
                .map_err(|e| anyhow::anyhow!("invalid input: {e}"))
                .and_then(&mut answer)
        };
        match result {
            Ok(o) => serde_json::to_writer(&mut out, &o)?,
            Err(e) => {
                failed += 1;
                serde_json::to_writer(
                    &mut out,
                    &serde_json::json!({"error": format!("line {line_no}: {e:#}"), "line": line_no}),
                )?;
            }
        }
        out.write_all(b"\n")?;
        if interactive {
            out.flush()?;
        }
    }
    out.flush()?;
    if failed > 0 {
        note!("radnav: {failed} input line(s) could not be answered");
        Ok(ExitCode::from(1))
    } else {
        Ok(ExitCode::SUCCESS)
    }
}
