//! libFuzzer target: see `radnav_fuzz::transit_scenario`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| radnav_fuzz::transit_scenario(data));
