//! End-to-end physics tests live in `tests/tests/*.rs`; this crate has no library code of its own.
