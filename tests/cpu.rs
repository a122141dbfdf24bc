//! CPU-only integration tests (one binary: links once). Modules by concern.

mod cpu {
    pub mod common;
}
