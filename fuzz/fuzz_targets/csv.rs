#![no_main]
use radiosity::testing::fuzz::csv;

libfuzzer_sys::fuzz_target!(|data: &[u8]| csv(data));
