//! Generated, `#![no_std]` models (filled in by `build.rs` from `models/*.sprung`).
#![no_std]
