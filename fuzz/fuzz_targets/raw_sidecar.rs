#![no_main]
//! Fuzzes the raw_sidecar parser; see lumivox_volume::fuzzing.
libfuzzer_sys::fuzz_target!(|data: &[u8]| lumivox_volume::fuzzing::raw_sidecar(data));
