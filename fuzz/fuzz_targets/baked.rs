//! `cargo +nightly fuzz run baked`: see fuzz/harness.rs.
#![no_main]
#![allow(dead_code)] // each target uses part of the harness

include!("../harness.rs");

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    baked(data);
});
