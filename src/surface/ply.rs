//! Stanford PLY writer (binary little endian), for Blender and MeshLab.

use super::{Mesh, SurfaceError};
use crate::output::write_atomic;
use std::path::Path;

/// Writes `mesh` as binary little-endian PLY: `float x y z nx ny nz` per vertex, `uchar`-counted
/// `uint` index lists per face (counter-clockwise from outside). Written atomically.
pub fn write_ply(mesh: &Mesh, path: &Path) -> Result<(), SurfaceError> {
    write_atomic(path, |w| {
        write!(
            w,
            "ply\nformat binary_little_endian 1.0\ncomment mps free surface (marching cubes)\n\
             element vertex {}\nproperty float x\nproperty float y\nproperty float z\n\
             property float nx\nproperty float ny\nproperty float nz\n\
             element face {}\nproperty list uchar uint vertex_indices\nend_header\n",
            mesh.vertices.len(),
            mesh.triangles.len()
        )?;
        let mut buf = Vec::with_capacity(mesh.vertices.len() * 24);
        for (p, n) in mesh.vertices.iter().zip(&mesh.normals) {
            for v in p.iter().chain(n) {
                buf.extend_from_slice(&(*v as f32).to_le_bytes());
            }
        }
        w.write_all(&buf)?;
        buf.clear();
        buf.reserve(mesh.triangles.len() * 13);
        for t in &mesh.triangles {
            buf.push(3);
            for i in t {
                buf.extend_from_slice(&i.to_le_bytes());
            }
        }
        w.write_all(&buf)
    })
    .map_err(SurfaceError::from)
}
