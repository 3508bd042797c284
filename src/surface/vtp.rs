//! VTK XML PolyData (`.vtp`) writer for ParaView: inline base64 binary, little endian,
//! 64-bit headers.

use super::{Mesh, SurfaceError};
use crate::output::write_atomic;
use rayon::prelude::*;
use std::path::Path;

const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/// Standard base64 (RFC 4648, with `=` padding).
///
/// ```
/// assert_eq!(mps::surface::vtp::base64(b"Man"), "TWFu");
/// assert_eq!(mps::surface::vtp::base64(b"Ma"), "TWE=");
/// assert_eq!(mps::surface::vtp::base64(b"M"), "TQ==");
/// ```
pub fn base64(data: &[u8]) -> String {
    let mut out = Vec::with_capacity(data.len().div_ceil(3) * 4);
    for c in data.chunks(3) {
        let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        out.push(ALPHABET[(n >> 18) as usize & 63]);
        out.push(ALPHABET[(n >> 12) as usize & 63]);
        out.push(if c.len() > 1 {
            ALPHABET[(n >> 6) as usize & 63]
        } else {
            b'='
        });
        out.push(if c.len() > 2 {
            ALPHABET[n as usize & 63]
        } else {
            b'='
        });
    }
    String::from_utf8(out).expect("base64 is ASCII")
}

/// A VTK inline binary block: base64 of (UInt64 byte count ‖ data), encoded as one stream.
fn block(data: Vec<u8>) -> String {
    let mut all = Vec::with_capacity(data.len() + 8);
    all.extend_from_slice(&(data.len() as u64).to_le_bytes());
    all.extend_from_slice(&data);
    // chunks of a multiple of 3 bytes encode independently
    all.par_chunks(3 << 16)
        .map(base64)
        .collect::<Vec<_>>()
        .concat()
}

/// Writes `mesh` as VTK XML PolyData with point normals (`Normals`), atomically.
pub fn write_vtp(mesh: &Mesh, path: &Path) -> Result<(), SurfaceError> {
    let mut points = Vec::with_capacity(mesh.vertices.len() * 24);
    for v in mesh.vertices.iter().flatten() {
        points.extend_from_slice(&v.to_le_bytes());
    }
    let mut normals = Vec::with_capacity(mesh.normals.len() * 12);
    for v in mesh.normals.iter().flatten() {
        normals.extend_from_slice(&(*v as f32).to_le_bytes());
    }
    let mut connectivity = Vec::with_capacity(mesh.triangles.len() * 24);
    for i in mesh.triangles.iter().flatten() {
        connectivity.extend_from_slice(&(*i as i64).to_le_bytes());
    }
    let mut offsets = Vec::with_capacity(mesh.triangles.len() * 8);
    for k in 1..=mesh.triangles.len() as u64 {
        offsets.extend_from_slice(&(3 * k as i64).to_le_bytes());
    }
    let (points, normals, connectivity, offsets) = (
        block(points),
        block(normals),
        block(connectivity),
        block(offsets),
    );
    write_atomic(path, |w| {
        write!(
            w,
            "<?xml version=\"1.0\"?>\n\
<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n\
  <PolyData>\n\
    <Piece NumberOfPoints=\"{}\" NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"{}\">\n\
      <PointData Normals=\"Normals\">\n\
        <DataArray type=\"Float32\" Name=\"Normals\" NumberOfComponents=\"3\" format=\"binary\">\n{}\n        </DataArray>\n\
      </PointData>\n\
      <Points>\n\
        <DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"binary\">\n{}\n        </DataArray>\n\
      </Points>\n\
      <Polys>\n\
        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"binary\">\n{}\n        </DataArray>\n\
        <DataArray type=\"Int64\" Name=\"offsets\" format=\"binary\">\n{}\n        </DataArray>\n\
      </Polys>\n\
    </Piece>\n\
  </PolyData>\n\
</VTKFile>\n",
            mesh.vertices.len(),
            mesh.triangles.len(),
            normals,
            points,
            connectivity,
            offsets
        )
    })
    .map_err(SurfaceError::from)
}
