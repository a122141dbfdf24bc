//! One module per subcommand; each holds its clap `Args` and a `run` returning the exit code.
//! Beside them: `common` (what every subcommand shares: bundled assets, JSON configuration
//! files, the backend flag, the progress bar), `bench_args` (the flags of both `bench` modes)
//! and `record` (`simulate --record`).

pub mod adapter;
pub mod bench;
pub mod bench_args;
pub mod bench_step;
pub mod common;
pub mod crosscheck;
pub mod evaluate;
pub mod figures;
pub mod generate_assets;
pub mod inspect;
pub mod record;
pub mod simulate;
pub mod track;
