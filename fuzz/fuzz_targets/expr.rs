#![no_main]
use radiosity::testing::fuzz::expr;

libfuzzer_sys::fuzz_target!(|data: &[u8]| expr(data));
