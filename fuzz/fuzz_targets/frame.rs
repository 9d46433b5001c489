//! `cargo +nightly fuzz run frame`: see fuzz/harness.rs.
#![no_main]
#![allow(dead_code)] // each target uses part of the harness

include!("../harness.rs");

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = frame(data);
});
