//! An error with its sources, as the front ends print it: the messages from the
//! outermost error down its [`std::error::Error::source`] chain, joined by ": " (what
//! `anyhow`'s `{:#}` prints). The scenario and trial-file errors of radnav-io, the
//! Python package and the crates' tests that check a chain says each message once all
//! read it here.

use std::error::Error;

/// The messages down the source chain, outermost first.
pub fn messages(e: &dyn Error) -> Vec<String> {
    let mut out = vec![e.to_string()];
    let mut s = e.source();
    while let Some(x) = s {
        out.push(x.to_string());
        s = x.source();
    }
    out
}

/// The messages down the source chain on one line, ": " between them.
pub fn text(e: &dyn Error) -> String {
    messages(e).join(": ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug)]
    struct Outer(std::io::Error);
    impl std::fmt::Display for Outer {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("reading the scenario")
        }
    }
    impl Error for Outer {
        fn source(&self) -> Option<&(dyn Error + 'static)> {
            Some(&self.0)
        }
    }

    #[test]
    fn the_chain_is_outermost_first() {
        let e = Outer(std::io::Error::other("disk full"));
        assert_eq!(messages(&e), ["reading the scenario", "disk full"]);
        assert_eq!(text(&e), "reading the scenario: disk full");
        assert_eq!(text(&std::io::Error::other("alone")), "alone");
    }
}
