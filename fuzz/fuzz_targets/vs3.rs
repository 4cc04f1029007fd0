#![no_main]
use radiosity::testing::fuzz::vs3;

libfuzzer_sys::fuzz_target!(|data: &[u8]| vs3(data));
