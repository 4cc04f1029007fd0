#![no_main]
use radiosity::testing::fuzz::shard;

libfuzzer_sys::fuzz_target!(|data: &[u8]| shard(data));
