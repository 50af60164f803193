//! libFuzzer target: see `radnav_fuzz::lander_scenario`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| radnav_fuzz::lander_scenario(data));
