//! Tests: mesh, by concern: `load` (OBJ, STL ASCII and binary, every malformed-file refusal
//! naming the file and cause, round trips), `topology` (welding, validation counts,
//! pseudo-normals, the real Allegro and YCB models, ObjectModel refusals) and `shapes`
//! (surface sampling guarantees, primitives against analytic volumes, transforms), `scanned`
//! (issue 25: self-intersection tolerance, thin solids, holes, `inspect`).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use glam::Vec3;
use inhand::mesh::TriMesh;
use inhand::Error;

mod load;
mod scanned;
mod shapes;
mod topology;

/// Allegro visual meshes (closed only after welding).
const ALLEGRO_VISUAL: &str = "assets/third_party/allegro_hand/meshes/visual";
/// YCB objects (closed, outward; `textured.mtl` missing).
const YCB: &str = "assets/third_party/ycb";

/// A fresh file path in a per-process temp folder; `name` keeps its extension.
pub fn temp_path(name: &str) -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!("inhand_mesh_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    dir.join(format!("{n}_{name}"))
}

/// Writes `bytes` to a fresh temp file called (…)`name`.
pub fn write_temp(name: &str, bytes: &[u8]) -> PathBuf {
    let path = temp_path(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

/// Loads `path` at unit scale expecting a MeshFormat error; returns (line, message).
pub fn format_error(path: &Path) -> (Option<usize>, String) {
    match TriMesh::load(path, Vec3::ONE) {
        Err(e @ Error::MeshFormat { .. }) => {
            let message = e.to_string();
            let Error::MeshFormat {
                path: named, line, ..
            } = e
            else {
                unreachable!()
            };
            assert_eq!(named, path, "error must name the file");
            assert!(message.contains(&path.display().to_string()), "{message}");
            (line, message)
        }
        other => panic!("{}: expected MeshFormat, got {other:?}", path.display()),
    }
}
