//! The `radnav` binary: everything is in the library ([`radnav_cli::main_entry`]).

fn main() -> std::process::ExitCode {
    radnav_cli::main_entry()
}
