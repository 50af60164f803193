//! libFuzzer target: see `radnav_fuzz::partial`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| radnav_fuzz::partial(data));
