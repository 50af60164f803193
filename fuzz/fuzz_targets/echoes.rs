//! libFuzzer target: see `radnav_fuzz::echoes`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| radnav_fuzz::echoes(data));
