//! The command line against misuse: output paths checked before the run, absurd flags and
//! counts refused by name, misspelt configuration fields refused naming the field and file.

use std::time::{Duration, Instant};

use super::{inhand, temp_dir};

/// Runs `inhand args`, expecting exit 2 with one error line containing every `needle`, fast.
fn refused(args: &[&str], needles: &[&str]) {
    let start = Instant::now();
    let (code, out, err) = inhand(args);
    let elapsed = start.elapsed();
    assert_eq!(code, Some(2), "{args:?}: {out}{err}");
    assert_eq!(err.trim().lines().count(), 1, "{args:?}: one line: {err}");
    for needle in needles {
        assert!(err.contains(needle), "{args:?}: '{needle}' in {err}");
    }
    // Refused before the simulation (a default one takes tens of seconds).
    assert!(elapsed < Duration::from_secs(10), "{args:?}: {elapsed:?}");
}

#[test]
fn output_paths_are_checked_before_the_run() {
    refused(
        &["simulate", "--trajectory", "/nonexistent/dir/t.jsonl"],
        &["/nonexistent/dir/t.jsonl", "cannot write"],
    );
    refused(
        &["simulate", "--plot", "x.svg"],
        &["--plot", "x.svg", ".png"],
    );
    refused(
        &["simulate", "--plot", "/nonexistent/dir/p.png"],
        &["/nonexistent/dir/p.png", "cannot write"],
    );
    // A failed run leaves no plot file it created behind.
    let plot = temp_dir("plot").join("p.png");
    refused(
        &[
            "simulate",
            "--object",
            "/nonexistent/o.obj",
            "--plot",
            plot.to_str().unwrap(),
        ],
        &["/nonexistent/o.obj"],
    );
    assert!(!plot.exists());
}

#[test]
fn absurd_flags_and_counts_are_refused_by_name_not_inf_or_a_panic() {
    for (flag, value) in [
        ("--init-error-mm", "1e30"),
        ("--slide-mm", "1e30"),
        ("--lift-mm", "-1e30"),
        ("--tilt-deg", "1e9"),
        ("--joint-bias-deg", "1e6"),
    ] {
        refused(&["simulate", flag, value], &[flag]);
    }
    refused(
        &[
            "crosscheck",
            "--hand",
            "assets/hands/inhand_hand/inhand_hand.urdf",
            "--object",
            "assets/objects/box.obj",
            "--pairs",
            "18446744073709551615",
        ],
        &["--pairs", "32-bit"],
    );
}

#[test]
fn misspelt_config_fields_are_refused_naming_the_field_and_the_file() {
    let dir = temp_dir("config");
    let top = dir.join("top.json");
    std::fs::write(&top, "{\n  \"particles\": 10,\n  \"procss_noise\": {}\n}\n").unwrap();
    refused(
        &["simulate", "--tracker-config", top.to_str().unwrap()],
        &[
            "top.json:3:",
            "unknown field `procss_noise`",
            "process_noise",
        ],
    );
    let nested = dir.join("nested.json");
    std::fs::write(
        &nested,
        "{\"process_noise\": {\"position_m\": 0.001, \"rotaton_rad\": 0.01, \"scaling\": \"PerStep\"}}",
    )
    .unwrap();
    refused(
        &["simulate", "--tracker-config", nested.to_str().unwrap()],
        &["nested.json:1:", "unknown field `rotaton_rad`"],
    );
    // A value that would break every step is refused naming its field.
    let huge = dir.join("huge.json");
    std::fs::write(
        &huge,
        "{\"process_noise\": {\"position_m\": 0.001, \"rotation_rad\": 1e30, \"scaling\": \"PerStep\"}}",
    )
    .unwrap();
    refused(
        &["simulate", "--tracker-config", huge.to_str().unwrap()],
        &["huge.json", "process_noise"],
    );
}
