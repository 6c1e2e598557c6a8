//! Shared fixtures of the criterion benchmarks in `benches/benches/`.
