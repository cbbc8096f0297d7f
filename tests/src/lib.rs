//! Integration tests of the sprung workspace live in `tests/it/`; this library is empty.
