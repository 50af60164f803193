//! libFuzzer target: see `radnav_fuzz::elements`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| radnav_fuzz::elements(data));
