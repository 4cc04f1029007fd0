#![no_main]
use radiosity::testing::fuzz::mtl;

libfuzzer_sys::fuzz_target!(|data: &[u8]| mtl(data));
