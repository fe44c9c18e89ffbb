//! Criterion benchmarks live in `raycast.rs`; `lumivox bench` prints the same cases as JSON.
