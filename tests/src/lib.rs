//! End-to-end and golden-file tests live in `tests/tests/`; this crate holds their helpers.
