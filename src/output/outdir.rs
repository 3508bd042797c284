//! The output folder: the names of the files a run writes, and the policy for reusing a folder.
//!
//! A folder holds at most one run. [`prepare_output_dir`] creates it if needed, refuses one that
//! already holds a run's output unless asked to overwrite (and then removes only the files a run
//! writes, never anything else), and checks up front that files can be written there, so a bad
//! folder is reported before the run starts rather than at the first output.

use std::fs::{self, OpenOptions};
use std::io::{self, Write};
use std::path::Path;

use super::atomic::is_temporary_name;
use super::checkpoint::is_checkpoint_name;
use super::{OutputError, OutputLock};

/// The run record.
pub const RUN_JSON: &str = "run.json";
/// The particle-file collection.
pub const PVD_FILE: &str = "particles.pvd";
/// The per-step history.
pub const STEPS_CSV: &str = "steps.csv";

/// Files whose presence means the folder holds a run's output.
pub const RUN_MARKERS: &[&str] = &[RUN_JSON, PVD_FILE, STEPS_CSV];

/// The particle file of output number `counter`.
///
/// ```
/// assert_eq!(mps::output::vtu_name(7), "particles_00007.vtu");
/// assert!(mps::output::is_vtu_name("particles_00007.vtu"));
/// assert!(mps::output::is_vtu_name("particles_1234567.vtu"));
/// assert!(!mps::output::is_vtu_name("particles_notes.vtu"));
/// ```
pub fn vtu_name(counter: u64) -> String {
    format!("particles_{counter:05}.vtu")
}

/// The piece of output number `counter` that rank `rank` writes under MPI (joined by the
/// [`pvtu_name`] file).
///
/// ```
/// assert_eq!(mps::output::piece_name(7, 2), "particles_00007_2.vtu");
/// assert!(mps::output::is_piece_name("particles_00007_2.vtu"));
/// assert!(!mps::output::is_piece_name("particles_00007.vtu"));
/// ```
pub fn piece_name(counter: u64, rank: usize) -> String {
    format!("particles_{counter:05}_{rank}.vtu")
}

/// The parallel particle file of output number `counter` (`.pvtu`), which lists the ranks'
/// pieces.
///
/// ```
/// assert_eq!(mps::output::pvtu_name(7), "particles_00007.pvtu");
/// assert!(mps::output::is_run_output_name("particles_00007.pvtu"));
/// ```
pub fn pvtu_name(counter: u64) -> String {
    format!("particles_{counter:05}.pvtu")
}

fn is_digits(d: &str) -> bool {
    !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit())
}

/// Whether `name` is a particle file name written by [`vtu_name`].
pub fn is_vtu_name(name: &str) -> bool {
    name.strip_prefix("particles_")
        .and_then(|s| s.strip_suffix(".vtu"))
        .is_some_and(is_digits)
}

/// Whether `name` is a piece written by [`piece_name`].
pub fn is_piece_name(name: &str) -> bool {
    name.strip_prefix("particles_")
        .and_then(|s| s.strip_suffix(".vtu"))
        .and_then(|s| s.split_once('_'))
        .is_some_and(|(a, b)| is_digits(a) && is_digits(b))
}

/// Whether `name` is a parallel particle file written by [`pvtu_name`].
pub fn is_pvtu_name(name: &str) -> bool {
    name.strip_prefix("particles_")
        .and_then(|s| s.strip_suffix(".pvtu"))
        .is_some_and(is_digits)
}

/// Whether `name` is a file a run writes (and so may be removed when overwriting): the markers,
/// particle files, checkpoints and temporaries left by a killed run.
pub fn is_run_output_name(name: &str) -> bool {
    RUN_MARKERS.contains(&name)
        || is_vtu_name(name)
        || is_piece_name(name)
        || is_pvtu_name(name)
        || is_checkpoint_name(name)
        || is_temporary_name(name)
}

/// Prepares `dir` for a new run and locks it for this process (see [`OutputLock`]; hold the
/// lock for the whole run).
///
/// - creates it (and its parents) if missing;
/// - takes its lock, before anything in it is looked at or touched: refuses with
///   [`OutputError::Locked`] if another run holds it;
/// - if it holds a run's output (one of [`RUN_MARKERS`] or a checkpoint exists):
///   refuses with [`OutputError::DirInUse`], or with `overwrite` removes the run's files
///   ([`is_run_output_name`]) and leaves every other file alone;
/// - checks that a file can be created, written and removed there.
pub fn prepare_output_dir(dir: &Path, overwrite: bool) -> Result<OutputLock, OutputError> {
    match fs::metadata(dir) {
        Ok(m) if !m.is_dir() => {
            return Err(OutputError::NotADirectory {
                path: dir.to_owned(),
            })
        }
        Ok(_) => {}
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            fs::create_dir_all(dir).map_err(|source| OutputError::CannotCreateDir {
                path: dir.to_owned(),
                source,
            })?;
        }
        Err(source) => {
            return Err(OutputError::CannotCreateDir {
                path: dir.to_owned(),
                source,
            })
        }
    }

    let lock = OutputLock::acquire(dir)?;
    let mut names = Vec::new();
    for entry in fs::read_dir(dir).map_err(|e| OutputError::io("list", dir, e))? {
        let entry = entry.map_err(|e| OutputError::io("list", dir, e))?;
        if let Some(name) = entry.file_name().to_str() {
            names.push(name.to_owned());
        }
    }
    names.sort();
    // Name the most telling marker: a run file first, else a checkpoint.
    let marker = RUN_MARKERS
        .iter()
        .find(|m| names.iter().any(|n| n == *m))
        .map(|m| (*m).to_owned())
        .or_else(|| names.iter().find(|n| is_checkpoint_name(n)).cloned());
    if let Some(marker) = marker {
        if !overwrite {
            return Err(OutputError::DirInUse {
                path: dir.to_owned(),
                marker,
            });
        }
    }
    if overwrite {
        for name in names.iter().filter(|n| is_run_output_name(n)) {
            let path = dir.join(name);
            // Only plain files: a folder that happens to match a name is not ours.
            if fs::symlink_metadata(&path).is_ok_and(|m| m.is_file()) {
                fs::remove_file(&path).map_err(|e| OutputError::io("remove", &path, e))?;
            }
        }
    }
    check_writable(dir)?;
    Ok(lock)
}

/// Checks that files can be created in `dir` (which must exist) by creating, writing, syncing
/// and removing a probe file; [`prepare_output_dir`] does this for a new run, call it directly
/// (after taking the folder's [`OutputLock`]) before resuming a run in `dir`.
pub fn check_writable(dir: &Path) -> Result<(), OutputError> {
    let probe = dir.join(format!(".mps-write-probe-{}", std::process::id()));
    let not_writable = |source| OutputError::NotWritable {
        path: dir.to_owned(),
        source,
    };
    let result = OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .open(&probe)
        .and_then(|mut f| {
            f.write_all(b"mps")?;
            f.sync_all()
        });
    match result {
        Ok(()) => fs::remove_file(&probe).map_err(not_writable),
        Err(e) => {
            let _ = fs::remove_file(&probe);
            Err(not_writable(e))
        }
    }
}

/// What [`verify_output_dir`] found.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct OutputSummary {
    /// Entries of `particles.pvd` (0 if it does not exist).
    pub pvd_entries: usize,
    /// Particle files that were read back.
    pub vtu_files: usize,
    /// Data rows of `steps.csv` (0 if it does not exist).
    pub step_rows: usize,
    /// Steps of the checkpoints present, newest first.
    pub checkpoint_steps: Vec<u64>,
    /// Whether `run.json` exists (and parsed).
    pub run_record: bool,
}

/// Reads back every file a run leaves in `dir` (`run.json`, `particles.pvd`, every particle
/// file, `steps.csv`, every checkpoint) and fails on the first one that does not parse, or on a
/// `.pvd` entry whose file is missing. Temporaries of interrupted writes are ignored: they are
/// never visible under a real name. Meant for checking the folder a killed run left behind.
pub fn verify_output_dir(dir: &Path) -> Result<OutputSummary, OutputError> {
    let mut summary = OutputSummary::default();
    let run_json = dir.join(RUN_JSON);
    if run_json.exists() {
        super::RunRecord::read(&run_json)?;
        summary.run_record = true;
    }
    let pvd_path = dir.join(PVD_FILE);
    if pvd_path.exists() {
        let pvd = super::Pvd::read(&pvd_path)?;
        summary.pvd_entries = pvd.entries().len();
        for e in pvd.entries() {
            let f = dir.join(&e.file);
            if !f.is_file() {
                return Err(OutputError::Pvd {
                    path: pvd_path.clone(),
                    message: format!("it lists `{}`, which does not exist", e.file),
                });
            }
        }
    }
    let mut names: Vec<String> = fs::read_dir(dir)
        .map_err(|e| OutputError::io("list", dir, e))?
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .collect();
    names.sort();
    for name in names.iter().filter(|n| is_vtu_name(n) || is_piece_name(n)) {
        super::read_vtu(&dir.join(name))?;
        summary.vtu_files += 1;
    }
    let steps = dir.join(STEPS_CSV);
    if steps.exists() {
        let text = fs::read_to_string(&steps).map_err(|e| OutputError::io("read", &steps, e))?;
        let mut lines = text.split_inclusive('\n');
        let columns = lines.next().map_or(0, |h| h.split(',').count());
        for (i, line) in lines.enumerate() {
            let fields = line.trim_end_matches('\n').split(',').count();
            if !line.ends_with('\n') || fields != columns {
                return Err(OutputError::Csv {
                    path: steps.clone(),
                    line: i + 2,
                    message: format!(
                        "incomplete row ({fields} of {columns} fields{})",
                        if line.ends_with('\n') {
                            ""
                        } else {
                            ", no line end"
                        }
                    ),
                });
            }
            summary.step_rows += 1;
        }
    }
    fn boxed(e: super::CheckpointError) -> OutputError {
        OutputError::Checkpoint(Box::new(e))
    }
    for (step, path) in super::checkpoint_files(dir).map_err(boxed)? {
        super::Checkpoint::read(&path).map_err(boxed)?;
        summary.checkpoint_steps.push(step);
    }
    Ok(summary)
}
