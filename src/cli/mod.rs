//! One module per subcommand; each holds its clap `Args` and a `run` returning the exit code.

pub mod adapter;
pub mod bench;
pub mod bench_step;
pub mod crosscheck;
pub mod evaluate;
pub mod figures;
pub mod generate_assets;
pub mod inspect;
pub mod record;
pub mod simulate;
pub mod track;
