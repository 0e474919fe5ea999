#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| shadec_fuzz::obj(data));
