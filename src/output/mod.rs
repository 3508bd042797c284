//! Run output: particle files for ParaView and pyvista, time histories, run records,
//! checkpoints and the output-folder policy.
//!
//! Every whole file is written atomically (temporary name in the same folder, `fsync`, rename),
//! so a run killed at any moment leaves only complete files behind; histories are appended one
//! whole line at a time. See [`atomic`] for the reasoning.
//!
//! | file | writer | reader |
//! |---|---|---|
//! | `particles_NNNNN.vtu` | [`write_vtu`] | [`read_vtu`] |
//! | `particles_NNNNN.pvtu` + `particles_NNNNN_R.vtu` (MPI) | [`write_pvtu`], [`write_vtu`] | [`read_frame`] |
//! | `particles.pvd` | [`Pvd::push`] | [`Pvd::read`] |
//! | `steps.csv` (and other histories) | [`CsvHistory`] | any CSV reader |
//! | `checkpoint_NNNNNNNNNN.bin` | [`write_checkpoint`] | [`latest_valid`] |
//! | `run.json` | [`RunRecord::write`] | [`RunRecord::read`] |
//! | `.mps.lock` | [`OutputLock::acquire`] | (the kernel's `flock`) |

pub mod atomic;
pub mod checkpoint;
mod error;
pub mod frame;
pub mod lock;
pub mod outdir;
pub mod run_record;
pub mod vtk;

pub use atomic::{
    format_f64, is_temporary_name, write_atomic, write_atomic_bytes, CsvHistory, CsvValue,
};
pub use checkpoint::{
    checkpoint_files, checkpoint_name, fingerprint, is_checkpoint_name, latest_valid,
    write_checkpoint, Checkpoint, CheckpointError, Field,
};
pub use error::OutputError;
pub use frame::{Frame, DUMMY, FLUID, WALL};
pub use lock::{OutputLock, LOCK_FILE};
pub use outdir::{
    check_writable, is_piece_name, is_pvtu_name, is_run_output_name, is_vtu_name, piece_name,
    prepare_output_dir, pvtu_name, verify_output_dir, vtu_name, OutputSummary, PVD_FILE, RUN_JSON,
    RUN_MARKERS, STEPS_CSV,
};
pub use run_record::{rfc3339_utc, RunRecord, RunStatus};
pub use vtk::{
    decode_vtu, encode_vtu, read_frame, read_vtu, write_pvtu, write_vtu, Pvd, PvdEntry,
    VTU_COMPRESSION_LEVEL,
};
