//! The one progress reporter of the long commands (`lander montecarlo`, `transit
//! montecarlo`, `transit simulate`): the same line everywhere, on stderr,
//!
//! ```text
//! radnav: transit montecarlo: 40/100 passes (40 %), 12.3 passes/s, elapsed 3 s, ETA 5 s
//! ```
//!
//! On a terminal the line is redrawn in place (`\r`, at most four times a second) and
//! ended with a newline when the work is done. Anywhere else (a log file, a pipe) a whole
//! line is written at most once a second and never a `\r`, so a log reads as one line per
//! second of work. Work that ends within its first second writes nothing: quick runs and
//! tests stay quiet. A failed write to stderr loses the line and nothing more.

use std::io::{IsTerminal, Write};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Least time between two redraws on a terminal.
const TERMINAL_INTERVAL: Duration = Duration::from_millis(250);
/// Least time between two lines anywhere else, and the quiet start of every run.
const LOG_INTERVAL: Duration = Duration::from_secs(1);

struct State {
    sink: Box<dyn Write + Send>,
    last: Option<Instant>,
    /// Characters of the line last drawn in place (terminal only), to blank its tail.
    width: usize,
}

/// A progress reporter for `total` units of work (descents, passes, samples).
pub struct Progress {
    what: String,
    unit: String,
    total: u64,
    start: Instant,
    /// Work already done when the reporter started (a resumed trial): not counted in
    /// the rate.
    base: u64,
    terminal: bool,
    state: Mutex<State>,
}

impl Progress {
    /// A reporter on stderr, drawing in place only when stderr is a terminal.
    pub fn stderr(what: &str, total: u64, unit: &str) -> Self {
        let terminal = std::io::stderr().is_terminal();
        Self::with_sink(what, total, unit, Box::new(std::io::stderr()), terminal)
    }

    /// A reporter writing to `sink`; `terminal` chooses in-place redraws.
    pub fn with_sink(
        what: &str,
        total: u64,
        unit: &str,
        sink: Box<dyn Write + Send>,
        terminal: bool,
    ) -> Self {
        Self {
            what: what.to_string(),
            unit: unit.to_string(),
            total,
            start: Instant::now(),
            base: 0,
            terminal,
            state: Mutex::new(State {
                sink,
                last: None,
                width: 0,
            }),
        }
    }

    /// The same reporter with `done` units counted as done before it started.
    #[must_use]
    pub fn resumed_at(mut self, done: u64) -> Self {
        self.base = done;
        self
    }

    /// `done` units of the total are finished (now).
    pub fn set(&self, done: u64) {
        self.set_at(done, Instant::now());
    }

    /// `done` units are finished at `now` (the clock is a parameter for the tests).
    pub fn set_at(&self, done: u64, now: Instant) {
        let Ok(mut st) = self.state.lock() else {
            return;
        };
        let since_start = now.saturating_duration_since(self.start);
        if since_start < LOG_INTERVAL {
            return;
        }
        let interval = if self.terminal {
            TERMINAL_INTERVAL
        } else {
            LOG_INTERVAL
        };
        if st
            .last
            .is_some_and(|t| now.saturating_duration_since(t) < interval)
        {
            return;
        }
        st.last = Some(now);
        let text = self.line(done, since_start);
        self.draw(&mut st, &text, false);
    }

    /// The work is over: a last line with the final count, if any line was drawn.
    pub fn finish(&self, done: u64) {
        self.finish_at(done, Instant::now());
    }

    /// [`Progress::finish`] at `now`.
    pub fn finish_at(&self, done: u64, now: Instant) {
        let Ok(mut st) = self.state.lock() else {
            return;
        };
        if st.last.is_none() {
            return;
        }
        let text = self.line(done, now.saturating_duration_since(self.start));
        self.draw(&mut st, &text, true);
        st.last = None;
    }

    fn draw(&self, st: &mut State, text: &str, last: bool) {
        let line = if self.terminal {
            let n = text.chars().count();
            let pad = " ".repeat(st.width.saturating_sub(n));
            st.width = n;
            format!("\r{text}{pad}{}", if last { "\n" } else { "" })
        } else {
            format!("{text}\n")
        };
        let _ = st.sink.write_all(line.as_bytes());
        let _ = st.sink.flush();
    }

    /// The progress line (no line end).
    fn line(&self, done: u64, elapsed: Duration) -> String {
        let secs = elapsed.as_secs_f64();
        let rate = done.saturating_sub(self.base) as f64 / secs.max(1e-9);
        let pct = if self.total == 0 {
            100.0
        } else {
            100.0 * done as f64 / self.total as f64
        };
        let eta = if rate > 0.0 {
            duration_text(self.total.saturating_sub(done) as f64 / rate)
        } else {
            "unknown".to_string()
        };
        format!(
            "radnav: {}: {done}/{} {} ({pct:.0} %), {} {}/s, elapsed {}, ETA {eta}",
            self.what,
            self.total,
            self.unit,
            rate_text(rate),
            self.unit,
            duration_text(secs)
        )
    }
}

/// A rate with three significant figures.
fn rate_text(r: f64) -> String {
    if r >= 100.0 {
        format!("{r:.0}")
    } else if r >= 10.0 {
        format!("{r:.1}")
    } else {
        format!("{r:.2}")
    }
}

/// Seconds as `12 s`, `3 min 04 s` or `2 h 05 min`.
fn duration_text(s: f64) -> String {
    let s = s.max(0.0).round() as u64;
    if s < 60 {
        format!("{s} s")
    } else if s < 3600 {
        format!("{} min {:02} s", s / 60, s % 60)
    } else {
        format!("{} h {:02} min", s / 3600, (s % 3600) / 60)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    /// A sink the test can read back.
    #[derive(Clone, Default)]
    struct Shared(Arc<Mutex<Vec<u8>>>);
    impl Write for Shared {
        fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
            self.0.lock().unwrap().extend_from_slice(b);
            Ok(b.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }
    impl Shared {
        fn text(&self) -> String {
            String::from_utf8(self.0.lock().unwrap().clone()).unwrap()
        }
    }

    fn run(terminal: bool) -> String {
        let sink = Shared::default();
        let p = Progress::with_sink("demo", 100, "passes", Box::new(sink.clone()), terminal);
        let t0 = p.start;
        // Every 100 ms for 3.5 s, a pass each time.
        for k in 0..35u64 {
            p.set_at(k, t0 + Duration::from_millis(100 * k));
        }
        p.finish_at(35, t0 + Duration::from_millis(3500));
        sink.text()
    }

    #[test]
    fn a_log_gets_one_whole_line_per_second_and_no_carriage_return() {
        let text = run(false);
        assert!(!text.contains('\r'), "{text:?}");
        let lines: Vec<&str> = text.lines().collect();
        // At 1.0, 2.0 and 3.0 s, and the final line.
        assert_eq!(lines.len(), 4, "{text}");
        assert_eq!(
            lines[0],
            "radnav: demo: 10/100 passes (10 %), 10.0 passes/s, elapsed 1 s, ETA 9 s"
        );
        assert!(lines[3].starts_with("radnav: demo: 35/100 passes (35 %)"));
    }

    #[test]
    fn a_terminal_gets_the_same_line_redrawn_in_place() {
        let text = run(true);
        let draws: Vec<&str> = text
            .trim_end()
            .split('\r')
            .filter(|s| !s.is_empty())
            .collect();
        // From 1.0 s on the first tick at least 250 ms after the last draw (the 100 ms
        // ticks make it every 300 ms) up to 3.4 s: nine draws, then the final one.
        assert_eq!(draws.len(), 10, "{text:?}");
        assert_eq!(
            draws[0],
            "radnav: demo: 10/100 passes (10 %), 10.0 passes/s, elapsed 1 s, ETA 9 s"
        );
        assert_eq!(text.matches('\n').count(), 1, "one newline, at the end");
        assert!(text.ends_with('\n'));
    }

    #[test]
    fn work_done_within_a_second_writes_nothing() {
        let sink = Shared::default();
        let p = Progress::with_sink("demo", 10, "passes", Box::new(sink.clone()), false);
        let t0 = p.start;
        for k in 0..10u64 {
            p.set_at(k, t0 + Duration::from_millis(90 * k));
        }
        p.finish_at(10, t0 + Duration::from_millis(900));
        assert_eq!(sink.text(), "");
    }

    #[test]
    fn a_resumed_run_counts_only_its_own_work_in_the_rate() {
        let sink = Shared::default();
        let p = Progress::with_sink("trial", 1000, "descents", Box::new(sink.clone()), false)
            .resumed_at(500);
        p.set_at(600, p.start + Duration::from_secs(2));
        assert!(
            sink.text()
                .contains("600/1000 descents (60 %), 50.0 descents/s"),
            "{}",
            sink.text()
        );
        assert!(sink.text().contains("ETA 8 s"), "{}", sink.text());
    }

    #[test]
    fn durations_read_as_seconds_minutes_hours() {
        assert_eq!(duration_text(4.4), "4 s");
        assert_eq!(duration_text(184.0), "3 min 04 s");
        assert_eq!(duration_text(7500.0), "2 h 05 min");
    }
}
