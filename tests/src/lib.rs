//! Cross-crate tests of Junior Arena. See `cases.rs` and `README.md`.
#![forbid(unsafe_code)]
