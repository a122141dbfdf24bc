//! rosbag2 as `ros2 bag record` leaves it (issue 25, defects 5 and 6): the same 2 s
//! `simulate --record` bag rewritten by an independent writer (Python `rosbags` 0.11.9,
//! `tests/fixtures/io/make_rosbag2_fixtures.py`) as a Humble v5 sqlite3 directory, an Iron
//! v8 MCAP directory with file compression, a Jazzy v9 MCAP directory split in two files, v9
//! sqlite3 directories with message and with file compression, and each file alone or
//! renamed, gives `track`'s JSON lines of the plain MCAP byte for byte; other files are
//! refused naming what they are; a bag cut short is read up to the cut, with a warning, the
//! estimates of the steps before the cut and exit status 1.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use inhand::io::bag::sniff::{InputFormat, Storage};
use inhand::io::bag::{open, rosbag2_dir};
use inhand::io::{input_format, read_bag, BagOptions};

use super::{bundled_hand, fixture, root, scratch};

fn rosbag2(name: &str) -> PathBuf {
    fixture("rosbag2").join(name)
}

/// `inhand track` on `input` with the replay flags `simulate --record` printed for the
/// source bag (30 particles: the comparison is exact at any count, and quicker).
fn track(input: &Path) -> Output {
    let config = rosbag2("source.tracker.json");
    Command::new(env!("CARGO_BIN_EXE_inhand"))
        .args([
            "track",
            "--input",
            input.to_str().unwrap(),
            "--config",
            config.to_str().unwrap(),
            "--sensors",
            "skin",
            "--rate",
            "0",
            "--tactile-prefix",
            "/tactile",
            "--particles",
            "30",
        ])
        .current_dir(root())
        .output()
        .unwrap()
}

fn stdout(out: &Output) -> String {
    String::from_utf8(out.stdout.clone()).unwrap()
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The estimate lines of the plain MCAP the fixtures were rewritten from.
fn source_estimates() -> String {
    let out = track(&rosbag2("source.mcap"));
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    assert_eq!(text.lines().count(), 41, "2 s at 20 Hz");
    text
}

/// Every layout the recorder writes, and its files alone, renamed or not.
fn layouts(dir: &Path) -> Vec<PathBuf> {
    let mut inputs: Vec<PathBuf> = [
        "humble_v5_sqlite3",
        "iron_v8_mcap_file_zstd",
        "jazzy_v9_mcap_split",
        "jazzy_v9_sqlite3_message_zstd",
        "jazzy_v9_sqlite3_file_zstd",
        "humble_v5_sqlite3/humble_v5_sqlite3.db3",
        "iron_v8_mcap_file_zstd/iron_v8_mcap_file_zstd.mcap.zstd",
        "jazzy_v9_sqlite3_file_zstd/jazzy_v9_sqlite3_file_zstd.db3.zstd",
        "jazzy_v9_mcap_split/metadata.yaml",
    ]
    .iter()
    .map(|p| rosbag2(p))
    .collect();
    // Renamed: the format is told by content (a db3 named .mcap, an MCAP named .jsonl).
    for (from, to) in [
        ("humble_v5_sqlite3/humble_v5_sqlite3.db3", "recording.mcap"),
        ("source.mcap", "recording.jsonl"),
        (
            "iron_v8_mcap_file_zstd/iron_v8_mcap_file_zstd.mcap.zstd",
            "recording.bin",
        ),
    ] {
        let target = dir.join(to);
        std::fs::copy(rosbag2(from), &target).unwrap();
        inputs.push(target);
    }
    inputs
}

#[test]
fn every_rosbag2_layout_gives_the_estimates_of_the_plain_mcap_byte_for_byte() {
    let want = source_estimates();
    let dir = scratch("bag_formats_layouts");
    for input in layouts(&dir) {
        let out = track(&input);
        assert!(
            out.status.success(),
            "{}: {}",
            input.display(),
            stderr(&out)
        );
        assert!(
            stdout(&out) == want,
            "{}: estimates differ from the plain MCAP's",
            input.display()
        );
    }
}

#[test]
fn the_format_is_told_by_content() {
    let dir = scratch("bag_formats_sniff");
    let expect = [
        ("source.mcap", Storage::Mcap, false),
        (
            "humble_v5_sqlite3/humble_v5_sqlite3.db3",
            Storage::Sqlite3,
            false,
        ),
        (
            "iron_v8_mcap_file_zstd/iron_v8_mcap_file_zstd.mcap.zstd",
            Storage::Mcap,
            true,
        ),
        (
            "jazzy_v9_sqlite3_file_zstd/jazzy_v9_sqlite3_file_zstd.db3.zstd",
            Storage::Sqlite3,
            true,
        ),
    ];
    for (name, storage, zstd) in expect {
        let renamed = dir.join("anything.jsonl");
        std::fs::copy(rosbag2(name), &renamed).unwrap();
        assert_eq!(
            input_format(&renamed).unwrap(),
            InputFormat::BagFile { storage, zstd },
            "{name}"
        );
    }
    assert_eq!(
        input_format(&rosbag2("jazzy_v9_mcap_split")).unwrap(),
        InputFormat::Rosbag2Dir
    );
    let jsonl = dir.join("named_like_a_bag.mcap");
    std::fs::write(&jsonl, "\n  {\"t\": 0}\n").unwrap();
    assert_eq!(input_format(&jsonl).unwrap(), InputFormat::JsonLines);
}

/// The message counts per container agree with what the fixture script wrote (615), and the
/// split directory reads its files in order (stamps never go back across the split).
#[test]
fn split_files_are_read_in_order_and_whole() {
    let files = rosbag2_dir::bag_files(&rosbag2("jazzy_v9_mcap_split")).unwrap();
    let names: Vec<String> = files
        .iter()
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        ["jazzy_v9_mcap_split_0.mcap", "jazzy_v9_mcap_split_1.mcap"]
    );
    let mut stamps = Vec::new();
    let cut = open::read_messages(&rosbag2("jazzy_v9_mcap_split"), &mut |m| {
        if m.topic == "/joint_states" {
            stamps.push(m.log_time);
        }
        Ok(())
    })
    .unwrap();
    assert!(cut.is_none());
    assert_eq!(stamps.len(), 41);
    assert!(stamps.windows(2).all(|w| w[0] < w[1]), "{stamps:?}");

    // Without metadata.yaml (a recorder that died before writing it): the files by split
    // number, not by name (`_10` after `_2`).
    let dir = scratch("bag_formats_no_metadata");
    for (from, to) in [(0, "run_10.mcap"), (1, "run_2.mcap")] {
        std::fs::copy(&files[from], dir.join(to)).unwrap();
    }
    let order: Vec<String> = rosbag2_dir::bag_files(&dir)
        .unwrap()
        .iter()
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(order, ["run_2.mcap", "run_10.mcap"]);
}

#[test]
fn other_files_are_refused_naming_what_they_are() {
    let dir = scratch("bag_formats_refused");
    let cases: [(&str, &[u8], &str); 4] = [
        (
            "x.bin",
            &[0x25, 0x91, 0x37, 0x16, 0, 1, 2, 3],
            "25 91 37 16",
        ),
        ("run.mcap.gz", &[0x1f, 0x8b, 8, 0, 0, 0], "gzip"),
        ("old.bag", b"#ROSBAG V2.0\nxxxx", "a ROS 1 bag"),
        (
            "empty.mcap.zstd",
            &[0x28, 0xb5, 0x2f, 0xfd, 0, 0],
            "zstd-compressed",
        ),
    ];
    for (name, bytes, what) in cases {
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        let out = track(&path);
        assert_eq!(out.status.code(), Some(2), "{name}");
        let err = stderr(&out);
        assert!(
            err.contains(&format!("{name}: not a rosbag2 bag")) && err.contains(what),
            "{name}: {err}"
        );
        assert!(!err.contains("UTF-8"), "{err}");
    }
    // A directory without metadata.yaml or bag files, and a metadata.yaml naming a file
    // that is not there.
    let empty = scratch("bag_formats_empty_dir");
    std::fs::write(empty.join("notes.txt"), "x").unwrap();
    let err = stderr(&track(&empty));
    assert!(
        err.contains("without metadata.yaml and without bag files"),
        "{err}"
    );
    let missing = scratch("bag_formats_missing_split");
    let text = std::fs::read_to_string(rosbag2("jazzy_v9_mcap_split/metadata.yaml")).unwrap();
    std::fs::write(missing.join("metadata.yaml"), text).unwrap();
    std::fs::copy(
        rosbag2("jazzy_v9_mcap_split/jazzy_v9_mcap_split_0.mcap"),
        missing.join("jazzy_v9_mcap_split_0.mcap"),
    )
    .unwrap();
    let out = track(&missing);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(
        err.contains("lists 'jazzy_v9_mcap_split_1.mcap', which is not there")
            && err.contains("jazzy_v9_mcap_split_0.mcap"),
        "{err}"
    );
}

/// The span and byte of the warning `read A-B s of the recording, truncated at byte N`.
fn warning_of(err: &str) -> (f64, f64, u64) {
    let at = err
        .find("read ")
        .unwrap_or_else(|| panic!("no truncation warning: {err}"));
    let rest = &err[at + 5..];
    let (span, rest) = rest
        .split_once(" s of the recording, truncated at byte ")
        .unwrap();
    let (a, b) = span.split_once('-').unwrap();
    let n: String = rest.chars().take_while(char::is_ascii_digit).collect();
    (a.parse().unwrap(), b.parse().unwrap(), n.parse().unwrap())
}

/// A bag cut at half its length (an MCAP written by rosbags: one uncompressed chunk, cut
/// inside it; Humble's db3, cut inside its pages) is read up to the cut: a warning with the
/// times read and the byte, the estimates of the steps before the cut (those of the whole
/// recording's first steps, byte for byte: the step at the last instant read, whose truth
/// and tactile messages lie beyond the cut, is dropped), exit status 1.
#[test]
fn a_bag_cut_short_is_read_up_to_the_cut() {
    let want: Vec<String> = source_estimates().lines().map(str::to_owned).collect();
    let dir = scratch("bag_formats_cut");
    for name in [
        "jazzy_v9_mcap_split/jazzy_v9_mcap_split_0.mcap",
        "humble_v5_sqlite3/humble_v5_sqlite3.db3",
    ] {
        let data = std::fs::read(rosbag2(name)).unwrap();
        let cut = dir.join(Path::new(name).file_name().unwrap());
        std::fs::write(&cut, &data[..data.len() / 2]).unwrap();
        let out = track(&cut);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(1), "{name}: {err}");
        let (first, last, byte) = warning_of(&err);
        assert_eq!(byte, (data.len() / 2) as u64, "{err}");
        let got: Vec<String> = stdout(&out).lines().map(str::to_owned).collect();
        assert!(
            got.len() >= 5 && got.len() < want.len(),
            "{name}: {} steps",
            got.len()
        );
        // Not assert_eq: a line is 2 kB.
        assert!(got[..] == want[..got.len()], "{name}: estimates differ");
        assert_eq!(first, 0.0);
        assert!(
            (last - 0.05 * (got.len() - 1) as f64).abs() < 0.006,
            "{name}: last {last} for {} steps",
            got.len()
        );
    }
}

/// Through the library: the cut's report names the file and the byte, and the steps read
/// are those of the whole bag's first steps; an intact bag reports no cut.
#[test]
fn read_bag_reports_the_cut() {
    let hand =
        inhand::sim::run::SimSetup::with_tactile(bundled_hand(), inhand::sim::TactileMode::Skin)
            .unwrap();
    let options = BagOptions {
        tactile: inhand::io::record::tactile_topics(&hand, "/tactile").unwrap(),
        rate_hz: 0.0,
        ..BagOptions::default()
    };
    let whole = rosbag2("humble_v5_sqlite3/humble_v5_sqlite3.db3");
    let (all, report) = read_bag(&whole, &hand, &options).unwrap();
    assert!(report.truncated.is_none());
    let data = std::fs::read(&whole).unwrap();
    let dir = scratch("bag_formats_cut_lib");
    let cut = dir.join("cut.db3");
    std::fs::write(&cut, &data[..data.len() * 2 / 3]).unwrap();
    let (some, report) = read_bag(&cut, &hand, &options).unwrap();
    let truncated = report.truncated.expect("a cut");
    assert_eq!(truncated.cut.file, cut);
    assert_eq!(truncated.cut.at_byte, (data.len() * 2 / 3) as u64);
    assert!(!some.is_empty() && some.len() < all.len());
    assert!(some[..] == all[..some.len()], "the readings differ");
    assert_eq!(truncated.last_s, some.last().unwrap().t);
    let text = truncated.to_string();
    assert!(
        text.starts_with(&format!(
            "read 0.00-{:.2} s of the recording, truncated at byte {}",
            truncated.last_s, truncated.cut.at_byte
        )),
        "{text}"
    );
}
