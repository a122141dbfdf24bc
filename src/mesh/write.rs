//! Writing meshes: Wavefront OBJ (`v` and `f` lines) and STL (ASCII or binary).

use std::io::Write;
use std::path::Path;

use super::TriMesh;
use crate::{Error, Result};

impl TriMesh {
    /// Writes `v x y z` lines then `f a b c` lines (1-based), shortest round-trip decimals:
    /// loading the file back gives bit-identical positions.
    ///
    /// # Errors
    /// [`Error::Io`] naming `path` if it cannot be created or written.
    pub fn write_obj(&self, path: &Path) -> Result<()> {
        let mut text = String::with_capacity(40 * (self.positions.len() + self.triangles.len()));
        text.push_str(&format!("# {}\n", self.name.replace('\n', " ")));
        for p in &self.positions {
            text.push_str(&format!("v {} {} {}\n", p.x, p.y, p.z));
        }
        for [a, b, c] in &self.triangles {
            text.push_str(&format!("f {} {} {}\n", a + 1, b + 1, c + 1));
        }
        std::fs::write(path, text).map_err(|e| Error::io(path, e))
    }

    /// Writes an ASCII STL (`solid` / `facet normal` / `outer loop` / `vertex` ...).
    ///
    /// # Errors
    /// [`Error::Io`] naming `path` if it cannot be created or written.
    pub fn write_stl_ascii(&self, path: &Path) -> Result<()> {
        let mut text = String::from("solid inhand\n");
        for (t, tri) in self.triangles.iter().enumerate() {
            let n = self.stored_normal(t);
            text.push_str(&format!(
                "  facet normal {} {} {}\n    outer loop\n",
                n.x, n.y, n.z
            ));
            for &i in tri {
                let p = self.positions[i as usize];
                text.push_str(&format!("      vertex {} {} {}\n", p.x, p.y, p.z));
            }
            text.push_str("    endloop\n  endfacet\n");
        }
        text.push_str("endsolid inhand\n");
        std::fs::write(path, text).map_err(|e| Error::io(path, e))
    }

    /// Writes a binary STL (80-byte header, u32 count, 50 bytes per triangle, little endian).
    ///
    /// # Errors
    /// [`Error::Io`] naming `path` if it cannot be created or written; [`Error::InvalidInput`]
    /// if the mesh has more triangles than a u32 counts.
    pub fn write_stl_binary(&self, path: &Path) -> Result<()> {
        let count = u32::try_from(self.triangles.len()).map_err(|_| {
            Error::invalid(
                "triangles",
                "more than 2^32 triangles do not fit a binary STL",
            )
        })?;
        let mut bytes = Vec::with_capacity(84 + 50 * self.triangles.len());
        let mut header = [b' '; 80];
        header[..18].copy_from_slice(b"inhand binary STL ");
        bytes.extend_from_slice(&header);
        bytes.extend_from_slice(&count.to_le_bytes());
        for (t, tri) in self.triangles.iter().enumerate() {
            let corners = tri.map(|i| self.positions[i as usize]);
            for v in std::iter::once(self.stored_normal(t)).chain(corners) {
                for c in v.to_array() {
                    bytes.extend_from_slice(&c.to_le_bytes());
                }
            }
            bytes.extend_from_slice(&[0, 0]);
        }
        let mut file = std::fs::File::create(path).map_err(|e| Error::io(path, e))?;
        file.write_all(&bytes).map_err(|e| Error::io(path, e))
    }

    /// The unit normal an STL stores for triangle `t` (zero when degenerate).
    fn stored_normal(&self, t: usize) -> glam::Vec3 {
        let [a, b, c] = self.triangles[t].map(|i| self.positions[i as usize]);
        (b - a).cross(c - a).normalize_or_zero()
    }
}
