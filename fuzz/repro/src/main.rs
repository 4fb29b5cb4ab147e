//! emns's recording reader before the bound: every record of a file through
//! `ChunkFlattener` with mcap's default limits (none), as `Log::read_any` did.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    if !data.starts_with(mcap::MAGIC) {
        return;
    }
    let Ok(reader) =
        mcap::read::ChunkFlattener::new_with_options(data, mcap::read::Options::IgnoreEndMagic.into())
    else {
        return;
    };
    for r in reader {
        if r.is_err() {
            break;
        }
    }
});
