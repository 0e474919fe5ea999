#![no_main]

use std::path::Path;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    shadec_fuzz::scene(data, &Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples"))
});
