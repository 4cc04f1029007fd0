#![no_main]
use radiosity::testing::fuzz::photometric;
use radiosity::photometry::Format;

libfuzzer_sys::fuzz_target!(|data: &[u8]| photometric(data, Format::Ies));
