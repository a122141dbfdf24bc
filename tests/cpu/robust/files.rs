//! Only regular files of bounded size are read: directories, FIFOs and devices (a link to
//! /dev/zero) are refused before they are opened, oversized files before they are read.

use std::time::{Duration, Instant};

use glam::Vec3;
use inhand::filter::TrackerConfig;
use inhand::hand::{HandModel, HandOptions};
use inhand::limits::{read_file, MAX_MESH_FILE_BYTES, MAX_URDF_FILE_BYTES};
use inhand::mesh::TriMesh;

use super::temp_dir;

/// The error text of loading `path` as a mesh, as a URDF and as a tracker config.
fn refusals(path: &std::path::Path) -> [String; 3] {
    [
        TriMesh::load(path, Vec3::ONE).unwrap_err().to_string(),
        HandModel::load_urdf(path, &HandOptions::default())
            .unwrap_err()
            .to_string(),
        TrackerConfig::from_json_file(path).unwrap_err().to_string(),
    ]
}

#[test]
fn a_directory_is_refused_as_a_directory_not_as_missing() {
    let dir = temp_dir("dir").join("folder.obj");
    std::fs::create_dir_all(&dir).unwrap();
    for msg in refusals(&dir) {
        assert!(msg.contains("is a directory"), "{msg}");
        assert!(msg.contains(&dir.display().to_string()), "{msg}");
    }
}

#[cfg(unix)]
#[test]
fn a_symlink_to_dev_zero_is_refused_without_reading() {
    let link = temp_dir("zero").join("zero.obj");
    std::os::unix::fs::symlink("/dev/zero", &link).unwrap();
    let start = Instant::now();
    for msg in refusals(&link) {
        assert!(msg.contains("not a regular file"), "{msg}");
        assert!(msg.contains("zero.obj"), "{msg}");
    }
    assert!(start.elapsed() < Duration::from_secs(5));
}

#[cfg(unix)]
#[test]
fn a_fifo_is_refused_without_blocking() {
    let fifo = temp_dir("fifo").join("pipe.obj");
    let status = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .expect("mkfifo runs");
    assert!(status.success());
    // Opening a FIFO for reading blocks until a writer comes: the check must come first.
    let (tx, rx) = std::sync::mpsc::channel();
    let path = fifo.clone();
    std::thread::spawn(move || {
        let _ = tx.send(refusals(&path));
    });
    let messages = rx
        .recv_timeout(Duration::from_secs(10))
        .expect("refused within 10 s, not blocked");
    for msg in messages {
        assert!(msg.contains("FIFO"), "{msg}");
    }
}

#[test]
fn files_beyond_the_size_limits_are_refused_before_reading() {
    let dir = temp_dir("big");
    // Sparse files: as large as the limit says, on no disk space.
    for (name, limit) in [
        ("big.obj", MAX_MESH_FILE_BYTES),
        ("big.urdf", MAX_URDF_FILE_BYTES),
    ] {
        let path = dir.join(name);
        let file = std::fs::File::create(&path).unwrap();
        file.set_len(limit + 1).unwrap();
        let msg = read_file(&path, limit, "test").unwrap_err().to_string();
        assert!(
            msg.contains("exceeds the limit") && msg.contains(name),
            "{msg}"
        );
        // At the limit it would be read (shown on a small limit: nothing special about size).
        file.set_len(10).unwrap();
        assert_eq!(read_file(&path, 10, "test").unwrap().len(), 10);
        assert!(read_file(&path, 9, "test").is_err());
    }
    let msg = TriMesh::load(&dir.join("big.obj"), Vec3::ONE)
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        !msg.contains("exceeds"),
        "10 bytes are within the limit: {msg}"
    );
}

#[test]
fn the_cli_refuses_special_files_with_one_line_naming_them() {
    let link = temp_dir("cli").join("zero.obj");
    #[cfg(unix)]
    std::os::unix::fs::symlink("/dev/zero", &link).unwrap();
    let (code, _, err) = super::inhand(&[
        "inspect",
        "--hand",
        "assets/hands/inhand_hand/inhand_hand.urdf",
        "--object",
        link.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.contains("zero.obj") && err.contains("not a regular file"),
        "{err}"
    );
}
