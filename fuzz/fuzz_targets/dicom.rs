#![no_main]
//! Fuzzes the DICOM reader (dicom-rs and lumivox's plane assembly); see lumivox_volume::fuzzing.
libfuzzer_sys::fuzz_target!(|data: &[u8]| lumivox_volume::fuzzing::dicom(data));
