//! libFuzzer target: see `radnav_fuzz::heightmap`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| radnav_fuzz::heightmap(data));
