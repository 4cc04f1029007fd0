#![no_main]
use radiosity_web::edits::fuzz_edit;

libfuzzer_sys::fuzz_target!(|data: &[u8]| fuzz_edit(data));
