//! Particle files for ParaView and pyvista: one XML UnstructuredGrid (`.vtu`) per output time,
//! binary and zlib-compressed, and the `.pvd` collection ([`Pvd`]) that lists them with their
//! simulated times.
//!
//! Layout of a `.vtu` written by [`write_vtu`] (`header_type="UInt64"`, little-endian):
//! - field data `TimeValue` (Float64, ASCII in shortest round-trip form): the frame's time, the
//!   name VTK readers look for when a `.vtu` is opened on its own;
//! - points: the particle positions, `Float64`, 3 components (z = 0 in 2D);
//! - cells: one `VTK_VERTEX` cell per particle, so ParaView draws the points with any
//!   representation;
//! - point arrays `pressure` (Float64, the active scalars), `velocity` (Float64, 3 components,
//!   the active vectors), `number_density` (Float64), `particle_type` (Int32, see
//!   [`crate::output::FLUID`]), `free_surface` (Int32) and `id` (Int64).
//!
//! Binary arrays use VTK's compressed inline encoding: the raw little-endian bytes are cut into
//! blocks of [`BLOCK_SIZE`] bytes, each block is zlib-compressed, and the array's text is
//! base64(header) followed by base64(compressed blocks), where the header is the UInt64 list
//! `[number of blocks, block size, size of the last block, compressed size of each block]`.
//! (VTK also allows 0 for a full last block; vtkio's reader does not, so the size is given.)
//!
//! The files are written here, not by vtkio: vtkio 0.6.3 writes compressed arrays without that
//! block header (VTK rejects them), and 0.7.0-rc2, though correct, feeds the compressor one
//! value at a time, far slower than compressing whole blocks. vtkio 0.7 is the reader
//! ([`read_vtu`]), which also checks the writer against an independent implementation.
//!
//! Every file is written atomically (see [`crate::output::write_atomic`]).

use std::fmt::Write as _;
use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use base64::engine::general_purpose::STANDARD as BASE64;
use base64::Engine as _;
use flate2::write::ZlibEncoder;
use flate2::Compression;
use vtkio::model::{Attribute, DataSet, IOBuffer, Piece, UnstructuredGridPiece, Vtk};

use super::atomic::{format_f64, write_atomic_bytes};
use super::{Frame, OutputError};

/// zlib level for `.vtu` arrays. Particle coordinates and pressures have noisy mantissas that
/// barely compress at any level, while ids, types and cell arrays compress well even at level 1;
/// so the fastest level costs little size and keeps output cheap for large runs.
pub const VTU_COMPRESSION_LEVEL: u32 = 1;

/// Uncompressed bytes per compression block (the block size ParaView writes).
pub const BLOCK_SIZE: usize = 32_768;

/// `VTK_VERTEX`, the cell type of a single point.
const VTK_VERTEX: u8 = 1;

/// Name of the field-data array holding the frame time.
const TIME_ARRAY: &str = "TimeValue";

/// Writes `frame` to `path` as a binary, zlib-compressed XML UnstructuredGrid (see the module
/// documentation for the layout), atomically.
pub fn write_vtu(path: &Path, frame: &Frame) -> Result<(), OutputError> {
    let bytes = encode_vtu(path, frame)?;
    write_atomic_bytes(path, &bytes)
}

/// Little-endian bytes of a slice of numbers.
fn le_bytes<T: Copy, const N: usize>(v: &[T], to: fn(T) -> [u8; N]) -> Vec<u8> {
    let mut out = Vec::with_capacity(v.len() * N);
    for &x in v {
        out.extend_from_slice(&to(x));
    }
    out
}

/// Appends VTK's compressed inline encoding of `raw` to `out` (see the module documentation).
fn push_compressed(out: &mut String, raw: &[u8]) -> std::io::Result<()> {
    // At least one block, and the last block's size given even when it is full: VTK reads
    // either way, but vtkio's reader (our own read-back) computes the array size as
    // `block_size * (blocks - 1) + last_size`, so it needs both.
    let blocks: Vec<&[u8]> = if raw.is_empty() {
        vec![raw]
    } else {
        raw.chunks(BLOCK_SIZE).collect()
    };
    let last = blocks.last().map_or(0, |b| b.len());
    let mut header: Vec<u64> = vec![blocks.len() as u64, BLOCK_SIZE as u64, last as u64];
    let mut compressed = Vec::with_capacity(raw.len() / 2 + 64);
    for block in &blocks {
        let before = compressed.len();
        let mut z = ZlibEncoder::new(compressed, Compression::new(VTU_COMPRESSION_LEVEL));
        z.write_all(block)?;
        compressed = z.finish()?;
        header.push((compressed.len() - before) as u64);
    }
    BASE64.encode_string(le_bytes(&header, u64::to_le_bytes), out);
    BASE64.encode_string(&compressed, out);
    Ok(())
}

/// Appends one binary `<DataArray>` element.
fn push_array(
    out: &mut String,
    vtk_type: &str,
    name: &str,
    components: usize,
    raw: &[u8],
) -> std::io::Result<()> {
    let _ = write!(out, r#"        <DataArray type="{vtk_type}" Name="{name}""#);
    if components != 1 {
        let _ = write!(out, r#" NumberOfComponents="{components}""#);
    }
    out.push_str(r#" format="binary">"#);
    push_compressed(out, raw)?;
    out.push_str("</DataArray>\n");
    Ok(())
}

/// Encodes `frame` as the bytes of a `.vtu` file; `path` only names the file in errors.
pub fn encode_vtu(path: &Path, frame: &Frame) -> Result<Vec<u8>, OutputError> {
    frame.check_lengths(path)?;
    let n = frame.len();
    let flat = |v: &[[f64; 3]]| -> Vec<f64> { v.iter().flatten().copied().collect() };
    let f64s = |v: &[f64]| le_bytes(v, f64::to_le_bytes);
    let i32s = |v: &[i32]| le_bytes(v, i32::to_le_bytes);
    let i64s = |v: &[i64]| le_bytes(v, i64::to_le_bytes);

    // Base64 is 4/3 of the compressed bytes; reserve for the incompressible worst case.
    let mut x = String::with_capacity(n * 120 + 2048);
    x.push_str(concat!(
        "<?xml version=\"1.0\"?>\n",
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" ",
        "header_type=\"UInt64\" compressor=\"vtkZLibDataCompressor\">\n",
        "  <UnstructuredGrid>\n",
        "    <FieldData>\n"
    ));
    let _ = writeln!(
        x,
        r#"      <DataArray type="Float64" Name="{TIME_ARRAY}" NumberOfTuples="1" format="ascii">{}</DataArray>"#,
        format_f64(frame.time)
    );
    x.push_str("    </FieldData>\n");
    let _ = writeln!(x, r#"    <Piece NumberOfPoints="{n}" NumberOfCells="{n}">"#);
    x.push_str("      <PointData Scalars=\"pressure\" Vectors=\"velocity\">\n");
    let io = |e: std::io::Error| OutputError::io("compress", path, e);
    push_array(&mut x, "Float64", "pressure", 1, &f64s(&frame.pressure)).map_err(io)?;
    push_array(
        &mut x,
        "Float64",
        "velocity",
        3,
        &f64s(&flat(&frame.velocity)),
    )
    .map_err(io)?;
    push_array(
        &mut x,
        "Float64",
        "number_density",
        1,
        &f64s(&frame.number_density),
    )
    .map_err(io)?;
    push_array(
        &mut x,
        "Int32",
        "particle_type",
        1,
        &i32s(&frame.particle_type),
    )
    .map_err(io)?;
    push_array(
        &mut x,
        "Int32",
        "free_surface",
        1,
        &i32s(&frame.free_surface),
    )
    .map_err(io)?;
    push_array(&mut x, "Int64", "id", 1, &i64s(&frame.id)).map_err(io)?;
    x.push_str("      </PointData>\n      <Points>\n");
    push_array(
        &mut x,
        "Float64",
        "Points",
        3,
        &f64s(&flat(&frame.positions)),
    )
    .map_err(io)?;
    x.push_str("      </Points>\n      <Cells>\n");
    let connectivity: Vec<i64> = (0..n as i64).collect();
    let offsets: Vec<i64> = (1..=n as i64).collect();
    push_array(&mut x, "Int64", "connectivity", 1, &i64s(&connectivity)).map_err(io)?;
    push_array(&mut x, "Int64", "offsets", 1, &i64s(&offsets)).map_err(io)?;
    push_array(&mut x, "UInt8", "types", 1, &vec![VTK_VERTEX; n]).map_err(io)?;
    x.push_str("      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n");
    Ok(x.into_bytes())
}

/// The point arrays of every `.vtu`, as a `.pvtu` declares them: (type, name, components).
const POINT_ARRAYS: [(&str, &str, usize); 6] = [
    ("Float64", "pressure", 1),
    ("Float64", "velocity", 3),
    ("Float64", "number_density", 1),
    ("Int32", "particle_type", 1),
    ("Int32", "free_surface", 1),
    ("Int64", "id", 1),
];

/// Writes the parallel file (`.pvtu`, VTK's PUnstructuredGrid) that joins the `pieces` (file
/// names relative to its folder, one per rank, each written by [`write_vtu`]) into one data
/// set, atomically.
pub fn write_pvtu(path: &Path, pieces: &[String]) -> Result<(), OutputError> {
    let mut x = String::from(concat!(
        "<?xml version=\"1.0\"?>\n",
        "<VTKFile type=\"PUnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" ",
        "header_type=\"UInt64\">\n",
        "  <PUnstructuredGrid GhostLevel=\"0\">\n",
        "    <PPointData Scalars=\"pressure\" Vectors=\"velocity\">\n"
    ));
    for (t, name, c) in POINT_ARRAYS {
        let _ = write!(x, r#"      <PDataArray type="{t}" Name="{name}""#);
        if c != 1 {
            let _ = write!(x, r#" NumberOfComponents="{c}""#);
        }
        x.push_str("/>\n");
    }
    x.push_str(concat!(
        "    </PPointData>\n",
        "    <PPoints>\n",
        "      <PDataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\"/>\n",
        "    </PPoints>\n"
    ));
    for p in pieces {
        let _ = writeln!(x, r#"    <Piece Source="{}"/>"#, xml_escape(p));
    }
    x.push_str("  </PUnstructuredGrid>\n</VTKFile>\n");
    write_atomic_bytes(path, x.as_bytes())
}

/// Reads a particle file: a `.vtu` ([`read_vtu`]), or a `.pvtu` and its pieces, joined in the
/// order listed (the frame's time is the first piece's).
pub fn read_frame(path: &Path) -> Result<Frame, OutputError> {
    if path.extension().and_then(|e| e.to_str()) != Some("pvtu") {
        return read_vtu(path);
    }
    let text = fs::read_to_string(path).map_err(|e| OutputError::io("read", path, e))?;
    let bad = |message: String| OutputError::VtkLayout {
        path: path.to_owned(),
        message,
    };
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut whole: Option<Frame> = None;
    for (k, chunk) in text.split("<Piece").skip(1).enumerate() {
        let tag = chunk.split_once('>').map_or(chunk, |(t, _)| t);
        let source = attribute(tag, "Source")
            .ok_or_else(|| bad(format!("piece {} names no Source", k + 1)))?;
        let piece = read_vtu(&dir.join(xml_unescape(&source)))?;
        match &mut whole {
            None => whole = Some(piece),
            Some(w) => {
                w.positions.extend(piece.positions);
                w.pressure.extend(piece.pressure);
                w.velocity.extend(piece.velocity);
                w.number_density.extend(piece.number_density);
                w.particle_type.extend(piece.particle_type);
                w.free_surface.extend(piece.free_surface);
                w.id.extend(piece.id);
            }
        }
    }
    whole.ok_or_else(|| bad("it lists no pieces".to_owned()))
}

/// Reads a `.vtu` file written by [`write_vtu`] back into a [`Frame`], bit for bit.
///
/// Errors name the file: missing or unreadable ([`OutputError::Io`]), not VTK XML, corrupt or
/// truncated ([`OutputError::Vtk`]), not one inline UnstructuredGrid piece
/// ([`OutputError::VtkLayout`]), or an array missing or of the wrong type or shape
/// ([`OutputError::MissingArray`], [`OutputError::ArrayShape`]).
pub fn read_vtu(path: &Path) -> Result<Frame, OutputError> {
    let bytes = fs::read(path).map_err(|e| OutputError::io("read", path, e))?;
    decode_vtu(path, &bytes)
}

/// Decodes the bytes of a `.vtu` file (see [`read_vtu`]); `path` only names the file in errors.
pub fn decode_vtu(path: &Path, bytes: &[u8]) -> Result<Frame, OutputError> {
    let time = read_time_value(path, bytes)?;
    // vtkio's parser is a third-party decoder of untrusted bytes; a malformed file must give an
    // error, never take the run down, so a panic inside it is turned into an error too.
    let parsed = std::panic::catch_unwind(|| Vtk::parse_xml(bytes));
    let vtk = match parsed {
        Ok(Ok(vtk)) => vtk,
        Ok(Err(e)) => {
            return Err(OutputError::Vtk {
                path: path.to_owned(),
                message: e.to_string(),
            })
        }
        Err(_) => {
            return Err(OutputError::Vtk {
                path: path.to_owned(),
                message: "the VTK XML decoder failed on malformed content".to_owned(),
            })
        }
    };
    let layout = |message: String| OutputError::VtkLayout {
        path: path.to_owned(),
        message,
    };
    let mut pieces = match vtk.data {
        DataSet::UnstructuredGrid { pieces, .. } => pieces,
        other => {
            return Err(layout(format!(
                "holds a {} data set, expected an UnstructuredGrid",
                data_set_kind(&other)
            )))
        }
    };
    if pieces.len() != 1 {
        return Err(layout(format!(
            "has {} pieces, expected exactly 1",
            pieces.len()
        )));
    }
    let piece = match pieces.pop() {
        Some(Piece::Inline(p)) => *p,
        _ => return Err(layout("its piece is not stored inline".to_owned())),
    };
    let UnstructuredGridPiece { points, data, .. } = piece;

    let mut arrays: Vec<(String, usize, IOBuffer)> = data
        .point
        .into_iter()
        .map(|a| match a {
            Attribute::DataArray(d) => {
                let comps = d.num_comp();
                (d.name, comps, d.data)
            }
            Attribute::Field { name, .. } => (name, 0, IOBuffer::default()),
        })
        .collect();
    let present = arrays
        .iter()
        .map(|a| a.0.as_str())
        .collect::<Vec<_>>()
        .join(", ");

    let positions = take_f64(path, "Points", 3, (3, points))?;
    let n = positions.len() / 3;
    let mut take =
        |name: &str| -> Result<(usize, IOBuffer), OutputError> {
            let i = arrays.iter().position(|a| a.0 == name).ok_or_else(|| {
                OutputError::MissingArray {
                    path: path.to_owned(),
                    name: name.to_owned(),
                    present: present.clone(),
                }
            })?;
            let (_, comps, buf) = arrays.swap_remove(i);
            Ok((comps, buf))
        };
    let pressure = take_f64(path, "pressure", 1, take("pressure")?)?;
    let velocity = take_f64(path, "velocity", 3, take("velocity")?)?;
    let number_density = take_f64(path, "number_density", 1, take("number_density")?)?;
    let particle_type = take_i32(path, "particle_type", take("particle_type")?)?;
    let free_surface = take_i32(path, "free_surface", take("free_surface")?)?;
    let id = match take("id")? {
        (1, IOBuffer::I64(v)) => v,
        (c, b) => return Err(shape(path, "id", "Int64 with 1 component", c, &b)),
    };
    let triples =
        |v: Vec<f64>| -> Vec<[f64; 3]> { v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect() };
    let frame = Frame {
        time,
        positions: triples(positions),
        pressure,
        velocity: triples(velocity),
        number_density,
        particle_type,
        free_surface,
        id,
    };
    debug_assert_eq!(frame.len(), n);
    frame.check_lengths(path)?;
    Ok(frame)
}

fn shape(path: &Path, name: &str, expected: &str, comps: usize, buf: &IOBuffer) -> OutputError {
    OutputError::ArrayShape {
        path: path.to_owned(),
        name: name.to_owned(),
        expected: expected.to_owned(),
        found: format!("{:?} with {comps} component(s)", buf.scalar_type()),
    }
}

fn take_f64(
    path: &Path,
    name: &str,
    comps: usize,
    array: (usize, IOBuffer),
) -> Result<Vec<f64>, OutputError> {
    match array {
        (c, IOBuffer::F64(v)) if c == comps && v.len() % comps == 0 => Ok(v),
        (c, b) => Err(shape(
            path,
            name,
            &format!("Float64 with {comps} component(s)"),
            c,
            &b,
        )),
    }
}

fn take_i32(path: &Path, name: &str, array: (usize, IOBuffer)) -> Result<Vec<i32>, OutputError> {
    match array {
        (1, IOBuffer::I32(v)) => Ok(v),
        (c, b) => Err(shape(path, name, "Int32 with 1 component", c, &b)),
    }
}

fn data_set_kind(d: &DataSet) -> &'static str {
    match d {
        DataSet::ImageData { .. } => "ImageData",
        DataSet::StructuredGrid { .. } => "StructuredGrid",
        DataSet::RectilinearGrid { .. } => "RectilinearGrid",
        DataSet::UnstructuredGrid { .. } => "UnstructuredGrid",
        DataSet::PolyData { .. } => "PolyData",
        DataSet::Field { .. } => "Field",
    }
}

/// Finds the `TimeValue` field-data array that [`encode_vtu`] writes and parses its value.
fn read_time_value(path: &Path, bytes: &[u8]) -> Result<f64, OutputError> {
    let missing = || OutputError::MissingArray {
        path: path.to_owned(),
        name: format!("{TIME_ARRAY} (field data)"),
        present: "see the file".to_owned(),
    };
    // The field data sits before the first piece; search only the head of the file.
    let head_end = find(bytes, b"<Piece").unwrap_or(bytes.len());
    let head = &bytes[..head_end];
    let key = format!(r#"Name="{TIME_ARRAY}""#);
    let at = find(head, key.as_bytes()).ok_or_else(missing)?;
    let rest = &head[at..];
    let open = find(rest, b">").ok_or_else(missing)? + 1;
    let close = find(rest, b"</DataArray>").ok_or_else(missing)?;
    if close < open {
        return Err(missing());
    }
    let text = String::from_utf8_lossy(&rest[open..close]);
    text.trim()
        .parse::<f64>()
        .map_err(|_| OutputError::ArrayShape {
            path: path.to_owned(),
            name: TIME_ARRAY.to_owned(),
            expected: "one number".to_owned(),
            found: format!("`{}`", text.trim()),
        })
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

/// One entry of a `.pvd` collection.
#[derive(Debug, Clone, PartialEq)]
pub struct PvdEntry {
    /// Simulated time (as pushed; after [`Pvd::read`], as written at the collection's precision).
    pub time: f64,
    /// File name relative to the `.pvd` file's folder.
    pub file: String,
}

/// A ParaView data collection (`particles.pvd`) listing the particle files with their times,
/// so ParaView's and pyvista's time controls show simulated time.
///
/// The whole file is rewritten atomically at every [`Pvd::push`], so it is always complete.
/// Times are written with a fixed number of decimals ([`Pvd::DEFAULT_DECIMALS`] unless changed
/// with [`Pvd::with_decimals`]); each new time must be greater than the previous one at that
/// precision.
///
/// ```
/// let dir = tempfile::tempdir().unwrap();
/// let path = dir.path().join("particles.pvd");
/// let mut pvd = mps::output::Pvd::new(&path);
/// pvd.push(0.0, "particles_00000.vtu").unwrap();
/// pvd.push(0.05, "particles_00001.vtu").unwrap();
/// let text = std::fs::read_to_string(&path).unwrap();
/// assert!(text.contains(r#"timestep="0.050000" group="" part="0" file="particles_00001.vtu""#));
/// let back = mps::output::Pvd::read(&path).unwrap();
/// assert_eq!(back.entries(), pvd.entries());
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Pvd {
    path: PathBuf,
    decimals: usize,
    entries: Vec<PvdEntry>,
}

impl Pvd {
    /// Decimals of the times written by default: microsecond resolution, far finer than any
    /// output interval of a particle simulation.
    pub const DEFAULT_DECIMALS: usize = 6;

    /// An empty collection that will be written to `path` (nothing is written until a push).
    pub fn new(path: &Path) -> Pvd {
        Pvd {
            path: path.to_owned(),
            decimals: Self::DEFAULT_DECIMALS,
            entries: Vec::new(),
        }
    }

    /// Sets the number of decimals of the written times.
    pub fn with_decimals(mut self, decimals: usize) -> Pvd {
        self.decimals = decimals;
        self
    }

    /// The collection's file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The listed files, in order.
    pub fn entries(&self) -> &[PvdEntry] {
        &self.entries
    }

    /// The index of the entry whose time is nearest `t` (`None` when there are none).
    pub fn nearest(&self, t: f64) -> Option<usize> {
        (0..self.entries.len()).min_by(|&a, &b| {
            (self.entries[a].time - t)
                .abs()
                .total_cmp(&(self.entries[b].time - t).abs())
        })
    }

    /// Lists `file` (relative to the `.pvd` file's folder) at `time` and rewrites the collection.
    pub fn push(&mut self, time: f64, file: &str) -> Result<(), OutputError> {
        self.push_unwritten(time, file)?;
        let written = self.write();
        if written.is_err() {
            self.entries.pop();
        }
        written
    }

    /// As [`Pvd::push`], without writing the collection (under MPI, the ranks that do not
    /// write it keep it so).
    pub fn push_unwritten(&mut self, time: f64, file: &str) -> Result<(), OutputError> {
        let rounded = self.round(time);
        if let Some(last) = self.entries.last() {
            if rounded.partial_cmp(&self.round(last.time)) != Some(std::cmp::Ordering::Greater) {
                return Err(OutputError::PvdTimeOrder {
                    path: self.path.clone(),
                    time,
                    previous: last.time,
                    decimals: self.decimals,
                });
            }
        } else if !time.is_finite() {
            return Err(OutputError::PvdTimeOrder {
                path: self.path.clone(),
                time,
                previous: f64::NAN,
                decimals: self.decimals,
            });
        }
        self.entries.push(PvdEntry {
            time,
            file: file.to_owned(),
        });
        Ok(())
    }

    /// Keeps the first `len` entries (on resume: as many as the checkpoint's output counter) and
    /// rewrites the collection.
    pub fn truncate(&mut self, len: usize) -> Result<(), OutputError> {
        self.truncate_unwritten(len);
        self.write()
    }

    /// As [`Pvd::truncate`], without writing the collection.
    pub fn truncate_unwritten(&mut self, len: usize) {
        self.entries.truncate(len);
    }

    fn round(&self, t: f64) -> f64 {
        // Compare as written, so two times that print alike are caught.
        format!("{t:.*}", self.decimals).parse().unwrap_or(t)
    }

    /// The collection as XML text.
    pub fn to_xml(&self) -> String {
        let mut s = String::from(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" \
             byte_order=\"LittleEndian\">\n  <Collection>\n",
        );
        for e in &self.entries {
            let _ = writeln!(
                s,
                "    <DataSet timestep=\"{:.*}\" group=\"\" part=\"0\" file=\"{}\"/>",
                self.decimals,
                e.time,
                xml_escape(&e.file)
            );
        }
        s.push_str("  </Collection>\n</VTKFile>\n");
        s
    }

    /// Writes the collection atomically.
    pub fn write(&self) -> Result<(), OutputError> {
        write_atomic_bytes(&self.path, self.to_xml().as_bytes())
    }

    /// Reads a collection (one written by [`Pvd::write`], or any PVD with `timestep` and `file`
    /// attributes on its `DataSet` elements). The decimals of the first time are kept for
    /// further pushes.
    pub fn read(path: &Path) -> Result<Pvd, OutputError> {
        let text = fs::read_to_string(path).map_err(|e| OutputError::io("read", path, e))?;
        let bad = |message: String| OutputError::Pvd {
            path: path.to_owned(),
            message,
        };
        if !text.contains("<Collection") {
            return Err(bad("no <Collection> element".to_owned()));
        }
        if !text.trim_end().ends_with("</VTKFile>") {
            return Err(bad(
                "it does not end with </VTKFile> (truncated?)".to_owned()
            ));
        }
        let mut entries = Vec::new();
        let mut decimals = None;
        for (k, chunk) in text.split("<DataSet").skip(1).enumerate() {
            let tag = chunk
                .split_once('>')
                .map(|(t, _)| t)
                .ok_or_else(|| bad(format!("DataSet {} is not closed", k + 1)))?;
            let ts = attribute(tag, "timestep")
                .ok_or_else(|| bad(format!("DataSet {} has no timestep", k + 1)))?;
            let time: f64 = ts
                .trim()
                .parse()
                .map_err(|_| bad(format!("DataSet {} has timestep `{ts}`", k + 1)))?;
            let file = attribute(tag, "file")
                .ok_or_else(|| bad(format!("DataSet {} has no file", k + 1)))?;
            decimals.get_or_insert_with(|| ts.split_once('.').map_or(0, |(_, d)| d.len()));
            entries.push(PvdEntry {
                time,
                file: xml_unescape(&file),
            });
        }
        Ok(Pvd {
            path: path.to_owned(),
            decimals: decimals.unwrap_or(Self::DEFAULT_DECIMALS),
            entries,
        })
    }
}

/// The value of `name="..."` inside a tag's text.
fn attribute(tag: &str, name: &str) -> Option<String> {
    let key = format!("{name}=\"");
    let mut from = 0;
    while let Some(i) = tag[from..].find(&key) {
        let at = from + i;
        // Must be a whole attribute name, not the tail of another (e.g. `xfile=`).
        let whole = at == 0 || tag[..at].ends_with(char::is_whitespace);
        let start = at + key.len();
        if whole {
            let end = tag[start..].find('"')?;
            return Some(tag[start..start + end].to_owned());
        }
        from = start;
    }
    None
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}

fn xml_unescape(s: &str) -> String {
    s.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
}
