#![no_main]
use radiosity::io::model::ModelFormat;
use radiosity::testing::fuzz::model;

libfuzzer_sys::fuzz_target!(|data: &[u8]| model(data, ModelFormat::Obj));
