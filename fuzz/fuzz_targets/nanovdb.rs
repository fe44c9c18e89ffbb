#![no_main]
//! Fuzzes the nanovdb parser; see lumivox_volume::fuzzing.
libfuzzer_sys::fuzz_target!(|data: &[u8]| lumivox_volume::fuzzing::nanovdb(data));
