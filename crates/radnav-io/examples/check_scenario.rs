//! Check scenario files and print each one's error (or "ok"):
//! `cargo run -p radnav-io --example check_scenario -- FILE...`
use radnav_io::lander::scenario::Scenario;
use std::path::Path;

fn main() {
    for arg in std::env::args().skip(1) {
        let p = Path::new(&arg);
        let name = p
            .file_name()
            .map_or(arg.clone(), |n| n.to_string_lossy().into_owned());
        let res = std::fs::read_to_string(p)
            .map_err(|e| e.to_string())
            .and_then(|t| {
                let sc = Scenario::parse(&t, &name).map_err(|e| e.to_string())?;
                let base = p.parent().unwrap_or(Path::new("."));
                sc.to_params(&t, &name, base)
                    .map_err(|e| e.to_string())
                    .map(|_| ())
            });
        match res {
            Ok(()) => println!("{name} => ok"),
            Err(e) => println!("{name} => {e}"),
        }
    }
}
