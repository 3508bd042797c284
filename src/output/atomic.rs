//! Crash-safe file writes.
//!
//! A whole file (`.vtu`, `.pvd`, `run.json`, a checkpoint) is written with [`write_atomic`]: the
//! bytes go to a hidden temporary file in the same folder (`.NAME.tmp-PID-N`), which is flushed,
//! `fsync`ed and then renamed over `NAME`. `rename(2)` within one file system replaces the
//! directory entry in one step, so a reader (or a run killed with SIGKILL at any instant) sees
//! either the old complete file or the new complete file, never a truncated one. A kill before
//! the rename can leave a hidden temporary behind; [`is_temporary_name`] recognises those so that
//! the output-folder policy can clean them up.
//!
//! Time histories ([`CsvHistory`]) are instead appended to, one whole line per `write(2)` call:
//! rewriting `steps.csv` at every step would cost O(steps²) bytes over a run. A single `write` of
//! a line to a regular file is not split by a signal, so a killed run leaves at most a complete
//! last line; if the disk fills up mid-line, [`CsvHistory::open_append`] drops the partial line on
//! resume. Data written with `write` survives a killed process (it is in the page cache); only a
//! power loss can lose unsynced rows, and [`CsvHistory::sync`] bounds that (call it when a
//! checkpoint is written).

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use super::OutputError;

/// Distinguishes temporaries of concurrent writes within one process.
static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Marker between the final name and the process id in temporary names.
const TEMP_MARK: &str = ".tmp-";

/// The hidden temporary name used while writing `path`: `.NAME.tmp-PID-N` in the same folder
/// (same folder, so the final `rename` never crosses file systems).
fn temporary_path(path: &Path) -> Result<PathBuf, OutputError> {
    let name = path.file_name().ok_or_else(|| {
        OutputError::io(
            "write",
            path,
            io::Error::new(io::ErrorKind::InvalidInput, "path has no file name"),
        )
    })?;
    let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
    let tmp = format!(
        ".{}{TEMP_MARK}{}-{n}",
        name.to_string_lossy(),
        std::process::id()
    );
    Ok(path.with_file_name(tmp))
}

/// Whether a file name is a temporary left by [`write_atomic`] (for example by a killed run).
///
/// ```
/// use mps::output::is_temporary_name;
/// assert!(is_temporary_name(".particles.pvd.tmp-4242-7"));
/// assert!(!is_temporary_name("particles.pvd"));
/// assert!(!is_temporary_name(".hidden"));
/// ```
pub fn is_temporary_name(name: &str) -> bool {
    let Some(rest) = name.strip_prefix('.') else {
        return false;
    };
    let Some(pos) = rest.rfind(TEMP_MARK) else {
        return false;
    };
    let tail = &rest[pos + TEMP_MARK.len()..];
    let mut parts = tail.split('-');
    let numeric =
        |s: Option<&str>| s.is_some_and(|s| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit()));
    pos > 0 && numeric(parts.next()) && numeric(parts.next()) && parts.next().is_none()
}

/// The folder holding `path`, for `fsync`ing the rename (`.` for a bare file name).
fn parent_dir(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Writes a file atomically: `write` fills a buffered writer on a temporary file in the same
/// folder, which is then flushed, `fsync`ed and renamed over `path` (and the folder `fsync`ed, so
/// the rename itself is durable). On any error the temporary is removed and `path` is untouched.
///
/// ```
/// let dir = tempfile::tempdir().unwrap();
/// let path = dir.path().join("hello.txt");
/// mps::output::write_atomic(&path, |w| writeln!(w, "hello")).unwrap();
/// assert_eq!(std::fs::read_to_string(&path).unwrap(), "hello\n");
/// ```
pub fn write_atomic<F>(path: &Path, write: F) -> Result<(), OutputError>
where
    F: FnOnce(&mut dyn Write) -> io::Result<()>,
{
    let tmp = temporary_path(path)?;
    let result = write_then_rename(path, &tmp, write);
    if result.is_err() {
        // Best effort: the error being reported is the one that matters.
        let _ = fs::remove_file(&tmp);
    }
    result
}

fn write_then_rename<F>(path: &Path, tmp: &Path, write: F) -> Result<(), OutputError>
where
    F: FnOnce(&mut dyn Write) -> io::Result<()>,
{
    let file = OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(tmp)
        .map_err(|e| OutputError::io("create", tmp, e))?;
    let mut w = BufWriter::new(file);
    write(&mut w).map_err(|e| OutputError::io("write", tmp, e))?;
    let file = w
        .into_inner()
        .map_err(|e| OutputError::io("write", tmp, e.into_error()))?;
    file.sync_all()
        .map_err(|e| OutputError::io("flush to disk", tmp, e))?;
    drop(file);
    fs::rename(tmp, path).map_err(|e| OutputError::io("rename into place", path, e))?;
    sync_dir(parent_dir(path))
}

/// `fsync`s a folder so that a rename in it survives a power loss.
fn sync_dir(dir: &Path) -> Result<(), OutputError> {
    File::open(dir)
        .and_then(|d| d.sync_all())
        .map_err(|e| OutputError::io("flush folder to disk", dir, e))
}

/// Writes `bytes` to `path` atomically (see [`write_atomic`]).
pub fn write_atomic_bytes(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    write_atomic(path, |w| w.write_all(bytes))
}

/// One field of a CSV row.
#[derive(Debug, Clone, PartialEq)]
pub enum CsvValue {
    /// Written in Rust's shortest representation that parses back to the same `f64` (plain
    /// decimal for 1e-4 ≤ |x| < 1e15, scientific otherwise), so a history can be compared
    /// bit for bit with a checkpoint time.
    Float(f64),
    /// An integer such as a step number or an iteration count.
    Int(i64),
    /// Free text; must not contain a comma, a quote or a line break.
    Text(String),
}

impl From<f64> for CsvValue {
    fn from(x: f64) -> Self {
        CsvValue::Float(x)
    }
}
impl From<i64> for CsvValue {
    fn from(x: i64) -> Self {
        CsvValue::Int(x)
    }
}
impl From<i32> for CsvValue {
    fn from(x: i32) -> Self {
        CsvValue::Int(i64::from(x))
    }
}
impl From<u32> for CsvValue {
    fn from(x: u32) -> Self {
        CsvValue::Int(i64::from(x))
    }
}
impl From<usize> for CsvValue {
    fn from(x: usize) -> Self {
        // A count beyond i64::MAX cannot occur in a run; saturate rather than wrap.
        CsvValue::Int(i64::try_from(x).unwrap_or(i64::MAX))
    }
}
impl From<&str> for CsvValue {
    fn from(x: &str) -> Self {
        CsvValue::Text(x.to_owned())
    }
}
impl From<String> for CsvValue {
    fn from(x: String) -> Self {
        CsvValue::Text(x)
    }
}

/// Formats an `f64` so that it parses back to the same bits.
///
/// ```
/// use mps::output::format_f64;
/// assert_eq!(format_f64(0.1), "0.1");
/// assert_eq!(format_f64(1e-7), "1e-7");
/// assert_eq!(format_f64(-2.5e20), "-2.5e20");
/// assert_eq!(format_f64(0.0), "0");
/// let x = 0.1 + 0.2;
/// assert_eq!(format_f64(x).parse::<f64>().unwrap().to_bits(), x.to_bits());
/// ```
pub fn format_f64(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || (1e-4..1e15).contains(&a) || !x.is_finite() {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// A time-history CSV file (such as `steps.csv`) that is only ever appended to, one complete
/// line per write. See the module documentation for why appending, not rewriting.
///
/// The column named `time` is the key for [`CsvHistory::truncate_after`].
#[derive(Debug)]
pub struct CsvHistory {
    path: PathBuf,
    file: File,
    header: Vec<String>,
}

impl CsvHistory {
    /// Creates (or replaces) the file with just the header line. The header is written
    /// atomically, so an existing history is replaced only once the new one exists.
    pub fn create(path: &Path, header: &[&str]) -> Result<Self, OutputError> {
        let header: Vec<String> = header.iter().map(|s| (*s).to_owned()).collect();
        for (i, h) in header.iter().enumerate() {
            check_text(path, 1, h).map_err(|e| match e {
                OutputError::Csv {
                    path,
                    line,
                    message,
                } => OutputError::Csv {
                    path,
                    line,
                    message: format!("header column {}: {message}", i + 1),
                },
                other => other,
            })?;
        }
        write_atomic_bytes(path, format!("{}\n", header.join(",")).as_bytes())?;
        let file = OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(|e| OutputError::io("open for appending", path, e))?;
        Ok(CsvHistory {
            path: path.to_owned(),
            file,
            header,
        })
    }

    /// Opens an existing history to continue it (on resume). The header must equal
    /// `expected_header`. A partial last line (left only if the disk filled up mid-write) is cut
    /// off so that appended rows start on a fresh line.
    pub fn open_append(path: &Path, expected_header: &[&str]) -> Result<Self, OutputError> {
        let mut file = OpenOptions::new()
            .read(true)
            .append(true)
            .open(path)
            .map_err(|e| OutputError::io("open for appending", path, e))?;
        let mut text = String::new();
        file.read_to_string(&mut text)
            .map_err(|e| OutputError::io("read", path, e))?;
        let expected = expected_header.join(",");
        let found = text.lines().next().unwrap_or("");
        if found != expected || !text.contains('\n') {
            return Err(OutputError::CsvHeader {
                path: path.to_owned(),
                expected,
                found: found.to_owned(),
            });
        }
        if !text.ends_with('\n') {
            // The last line is incomplete: keep everything up to and including the last '\n'.
            let keep = text.rfind('\n').map_or(0, |i| i + 1);
            file.set_len(keep as u64)
                .map_err(|e| OutputError::io("cut the partial last line of", path, e))?;
            file.seek(SeekFrom::End(0))
                .map_err(|e| OutputError::io("seek in", path, e))?;
        }
        Ok(CsvHistory {
            path: path.to_owned(),
            file,
            header: expected_header.iter().map(|s| (*s).to_owned()).collect(),
        })
    }

    /// The file this history writes.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The column names.
    pub fn header(&self) -> &[String] {
        &self.header
    }

    /// Appends one row with a single `write` call. The number of values must match the header.
    pub fn row(&mut self, values: &[CsvValue]) -> Result<(), OutputError> {
        if values.len() != self.header.len() {
            return Err(OutputError::Csv {
                path: self.path.clone(),
                line: 0,
                message: format!(
                    "row has {} values but the header has {} columns",
                    values.len(),
                    self.header.len()
                ),
            });
        }
        let mut line = String::with_capacity(16 * values.len());
        for (i, v) in values.iter().enumerate() {
            if i > 0 {
                line.push(',');
            }
            match v {
                CsvValue::Float(x) => line.push_str(&format_f64(*x)),
                CsvValue::Int(n) => line.push_str(&n.to_string()),
                CsvValue::Text(s) => {
                    check_text(&self.path, 0, s)?;
                    line.push_str(s);
                }
            }
        }
        line.push('\n');
        self.file
            .write_all(line.as_bytes())
            .map_err(|e| OutputError::io("append to", &self.path, e))
    }

    /// Appends a row of floats (see [`CsvHistory::row`]).
    pub fn row_f64(&mut self, values: &[f64]) -> Result<(), OutputError> {
        let values: Vec<CsvValue> = values.iter().copied().map(CsvValue::Float).collect();
        self.row(&values)
    }

    /// Forces the rows written so far to disk (`fsync`); rows already survive a killed process
    /// without it, this guards against a power loss.
    pub fn sync(&self) -> Result<(), OutputError> {
        self.file
            .sync_data()
            .map_err(|e| OutputError::io("flush to disk", &self.path, e))
    }

    /// Removes every row whose `time` column is greater than `time` (the rows a resumed run will
    /// write again) and returns how many were removed. The file is rewritten atomically.
    /// Times are compared exactly: rows hold the shortest round-trip text of each `f64`.
    pub fn truncate_after(&mut self, time: f64) -> Result<usize, OutputError> {
        let col = self
            .header
            .iter()
            .position(|h| h == "time")
            .ok_or_else(|| OutputError::Csv {
                path: self.path.clone(),
                line: 1,
                message: format!(
                    "no `time` column to truncate by (columns: {})",
                    self.header.join(",")
                ),
            })?;
        let text =
            fs::read_to_string(&self.path).map_err(|e| OutputError::io("read", &self.path, e))?;
        let mut kept = String::with_capacity(text.len());
        let mut removed = 0;
        for (i, line) in text.split_inclusive('\n').enumerate() {
            if i == 0 {
                kept.push_str(line);
                continue;
            }
            if !line.ends_with('\n') {
                // A partial line (see `open_append`): never keep it.
                removed += 1;
                continue;
            }
            let field = line.trim_end().split(',').nth(col).unwrap_or("");
            let t: f64 = field.parse().map_err(|_| OutputError::Csv {
                path: self.path.clone(),
                line: i + 1,
                message: format!("`time` value `{field}` is not a number"),
            })?;
            if t > time {
                removed += 1;
            } else {
                kept.push_str(line);
            }
        }
        write_atomic_bytes(&self.path, kept.as_bytes())?;
        // The rename replaced the file: append to the new one.
        self.file = OpenOptions::new()
            .append(true)
            .open(&self.path)
            .map_err(|e| OutputError::io("open for appending", &self.path, e))?;
        Ok(removed)
    }
}

/// CSV text fields are written unquoted, so they may not contain separators or line breaks.
fn check_text(path: &Path, line: usize, s: &str) -> Result<(), OutputError> {
    if s.contains([',', '"', '\n', '\r']) {
        return Err(OutputError::Csv {
            path: path.to_owned(),
            line,
            message: format!("text `{s}` contains a comma, quote or line break"),
        });
    }
    Ok(())
}
