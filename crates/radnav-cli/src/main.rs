//! The `radnav` binary: everything is in the library ([`radnav_cli::main_entry`]), except
//! the one observation that must be made before the Rust runtime starts: whether the
//! parent left standard output closed.

// Unsafe code is denied except for the one start-up constructor below (a `link_section`
// static, which the compiler counts as unsafe code).
#![deny(unsafe_code)]

fn main() -> std::process::ExitCode {
    radnav_cli::main_entry()
}

/// Record, before `main`, whether descriptor 1 is closed.
///
/// The Rust runtime reopens a standard stream that the parent left closed (`>&-`) on
/// `/dev/null` before `main` runs, so that files opened later do not take descriptor 1;
/// after that, every write "succeeds" and the output is lost, and the reopened stream
/// cannot be told from a deliberate `/dev/null`. glibc runs the executable's
/// `.init_array` constructors before the runtime's start-up code, so this one sees the
/// descriptors as the parent left them. It only asks `fcntl(1, F_GETFD)` (EBADF exactly
/// when descriptor 1 is closed) and stores the answer in an atomic.
#[cfg(target_os = "linux")]
#[allow(unsafe_code)]
mod stdout_at_start {
    // SAFETY: `.init_array` holds `extern "C" fn()` pointers that glibc calls once, with no
    // arguments, before `main`; `record` has exactly that type, touches no Rust runtime
    // state that needs initialising (a `fcntl` and an atomic store), and cannot unwind
    // (neither call panics).
    #[used]
    #[link_section = ".init_array"]
    static RECORD: extern "C" fn() = record;

    extern "C" fn record() {
        let closed = rustix::io::fcntl_getfd(rustix::stdio::stdout()).is_err();
        radnav_cli::record_stdout_closed_at_start(closed);
    }
}
