//! Tests: `inhand simulate --help` lists its flags under the six headings of their concern,
//! and the set of long flag names is exactly the one before they were grouped (issue 21: the
//! grouping changes no flag).

use std::process::Command;

/// Today's long flags of `inhand simulate` (without `--help`), sorted; recorded from
/// `inhand simulate --help` before the flags were grouped, plus `--mesh-tolerance-mm` (issue
/// 25, shared by every command taking `--object`).
const FLAGS: &[&str] = &[
    "--backend",
    "--dropouts",
    "--finger-offset-mm",
    "--friction",
    "--grip-torque-nm",
    "--hand",
    "--init-error-deg",
    "--init-error-mm",
    "--joint-bias-deg",
    "--joint-noise-deg",
    "--json",
    "--lift-mm",
    "--mesh-tolerance-mm",
    "--motion-period",
    "--no-self-calibration",
    "--normal-offset-mm",
    "--object",
    "--object-density",
    "--object-mass-kg",
    "--particles",
    "--physics-config",
    "--physics-rate",
    "--plot",
    "--rate",
    "--record",
    "--removal-at",
    "--restitution",
    "--runs",
    "--scenario",
    "--seconds",
    "--seed",
    "--slide-mm",
    "--table-friction",
    "--tactile",
    "--tactile-flip",
    "--tactile-force-n",
    "--tactile-threshold-mm",
    "--tilt-deg",
    "--timing-jitter",
    "--tracker-config",
    "--trajectory",
    "--vision-bias-deg",
    "--vision-bias-mm",
    "--vision-error-deg",
    "--vision-error-mm",
    "--vision-flip",
    "--vision-latency-ms",
    "--vision-occlusion",
    "--vision-outlier-fraction",
    "--vision-outlier-mm",
    "--vision-rate-hz",
    "--vision-sigma-deg",
    "--vision-sigma-mm",
    "--width-offset-mm",
    "--yaw-deg",
];

/// The headings of the flag groups, in the order `--help` shows them.
const HEADINGS: &[&str] = &[
    "Scenario and motion",
    "Measurement faults",
    "Tactile",
    "Physics",
    "Vision",
    "Tracker",
    "Output",
];

/// `inhand simulate --help`'s text.
fn simulate_help() -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_inhand"))
        .args(["simulate", "--help"])
        .output()
        .expect("the inhand binary runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("help is UTF-8")
}

/// The long flags of `help`, each with the heading it is listed under: a flag line is
/// indented and starts with `--NAME` (or `-X, --NAME`), a heading line is `Heading:`.
fn flags_by_heading(help: &str) -> Vec<(String, String)> {
    let mut heading = String::new();
    let mut flags = Vec::new();
    for line in help.lines() {
        if let Some(name) = line.strip_suffix(':').filter(|_| !line.starts_with(' ')) {
            heading = name.to_owned();
            continue;
        }
        let flag = line.trim_start();
        let flag = flag.strip_prefix("-h, ").unwrap_or(flag);
        if line.starts_with("  ") && flag.starts_with("--") {
            let name = flag.split([' ', '=']).next().expect("a flag name");
            flags.push((heading.clone(), name.to_owned()));
        }
    }
    flags
}

#[test]
fn simulate_help_groups_flags_under_headings() {
    let help = simulate_help();
    let headings: Vec<&str> = help
        .lines()
        .filter(|l| !l.starts_with(' ') && l.ends_with(':'))
        .map(|l| l.trim_end_matches(':'))
        .collect();
    let mut expected = vec!["Options"];
    expected.extend_from_slice(HEADINGS);
    assert_eq!(headings, expected, "{help}");
    for (heading, flag) in flags_by_heading(&help) {
        if flag == "--help" {
            assert_eq!(heading, "Options");
        } else {
            assert!(
                HEADINGS.contains(&heading.as_str()),
                "{flag} is under '{heading}', not a concern's heading"
            );
        }
    }
}

#[test]
fn simulate_long_flags_are_unchanged() {
    let help = simulate_help();
    let mut flags: Vec<String> = flags_by_heading(&help)
        .into_iter()
        .map(|(_, flag)| flag)
        .filter(|flag| flag != "--help")
        .collect();
    flags.sort();
    let before: Vec<String> = FLAGS.iter().map(|f| f.to_string()).collect();
    assert_eq!(flags, before);
    assert_eq!(flags.len(), 55);
}
