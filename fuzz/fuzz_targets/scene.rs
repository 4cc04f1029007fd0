#![no_main]
use radiosity::testing::fuzz::scene;

libfuzzer_sys::fuzz_target!(|data: &[u8]| scene(data));
