//! Tests: cli_commands.
