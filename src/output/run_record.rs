//! The run record, `run.json`: what was run, with what, where and for how long.

use std::collections::BTreeMap;
use std::fs;
use std::path::Path;
use std::time::{SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};

use super::atomic::write_atomic_bytes;
use super::OutputError;

/// How a run ended (or that it is still going).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RunStatus {
    /// The record was written at the start and the run has not ended (or was killed).
    Running,
    /// The run reached its end time.
    Finished,
    /// The run was stopped by a signal after writing a checkpoint.
    Interrupted,
    /// The run stopped on an error (see [`RunRecord::error`]).
    Failed,
    /// The run stopped after the number of steps it was given (`mps run --max-steps`), with a
    /// checkpoint to go on from.
    #[serde(rename = "step_limit")]
    StepLimit,
}

/// The contents of `run.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Version of mps that ran (this crate's version).
    pub mps_version: String,
    /// Version of the PETSc library in use, e.g. "3.18.5".
    pub petsc_version: String,
    /// Logical cores available to the process (`std::thread::available_parallelism`).
    pub host_cores: usize,
    /// Start of the run, RFC 3339 in UTC.
    pub start_time: String,
    /// End of the run, RFC 3339 in UTC; `None` while running.
    pub end_time: Option<String>,
    pub status: RunStatus,
    /// Simulated time at the end (or so far), in seconds.
    pub simulated_time: f64,
    /// Steps taken (in total, across resumes).
    pub steps: u64,
    /// Wall-clock time of the whole run, in seconds.
    pub wall_seconds: f64,
    /// Wall-clock time per phase (e.g. "neighbours", "pressure_solve", "output"), in seconds.
    pub phase_seconds: BTreeMap<String, f64>,
    /// Preconditioners built by the pressure solver (in total, across resumes): one per step
    /// unless it keeps them (`-mps_pc_reuse_steps`).
    #[serde(default)]
    pub pc_setups: u64,
    /// PETSc options in force (command line and case), in order, e.g. `["-ksp_type", "cg"]`.
    pub petsc_options: Vec<String>,
    /// Start times (RFC 3339) of earlier segments of this run, when it was resumed.
    pub resumed_from: Vec<String>,
    /// The case as resolved, with every default filled in.
    pub case: serde_json::Value,
    /// Why the run failed (status `failed`): the error as reported, with the step and time.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

impl RunRecord {
    /// A record for a run starting now, with status [`RunStatus::Running`].
    pub fn start(case: serde_json::Value, petsc_options: Vec<String>, petsc_version: &str) -> Self {
        RunRecord {
            mps_version: env!("CARGO_PKG_VERSION").to_owned(),
            petsc_version: petsc_version.to_owned(),
            host_cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
            start_time: rfc3339_utc(SystemTime::now()),
            end_time: None,
            status: RunStatus::Running,
            simulated_time: 0.0,
            steps: 0,
            wall_seconds: 0.0,
            phase_seconds: BTreeMap::new(),
            pc_setups: 0,
            petsc_options,
            resumed_from: Vec::new(),
            case,
            error: None,
        }
    }

    /// Marks the run ended now with `status`.
    pub fn finish(&mut self, status: RunStatus) {
        self.status = status;
        self.end_time = Some(rfc3339_utc(SystemTime::now()));
    }

    /// Writes the record as pretty-printed JSON, atomically.
    pub fn write(&self, path: &Path) -> Result<(), OutputError> {
        let mut text = serde_json::to_string_pretty(self).map_err(|source| OutputError::Json {
            path: path.to_owned(),
            source,
        })?;
        text.push('\n');
        write_atomic_bytes(path, text.as_bytes())
    }

    /// Reads a record written by [`RunRecord::write`].
    pub fn read(path: &Path) -> Result<RunRecord, OutputError> {
        let text = fs::read_to_string(path).map_err(|e| OutputError::io("read", path, e))?;
        serde_json::from_str(&text).map_err(|source| OutputError::Json {
            path: path.to_owned(),
            source,
        })
    }
}

/// Formats a time as RFC 3339 in UTC with millisecond precision (times before 1970 are shown
/// as the epoch: a run record never needs them).
///
/// The calendar date follows from the day count by the proleptic Gregorian "days from civil"
/// inverse (H. Hinnant): eras of 400 years = 146097 days.
///
/// ```
/// use std::time::{Duration, UNIX_EPOCH};
/// use mps::output::rfc3339_utc;
/// assert_eq!(rfc3339_utc(UNIX_EPOCH), "1970-01-01T00:00:00.000Z");
/// // 2000-02-29 (a leap day of a century leap year) 12:34:56.789
/// let t = UNIX_EPOCH + Duration::from_millis(951_827_696_789);
/// assert_eq!(rfc3339_utc(t), "2000-02-29T12:34:56.789Z");
/// let t = UNIX_EPOCH + Duration::from_secs(1_798_761_599);
/// assert_eq!(rfc3339_utc(t), "2026-12-31T23:59:59.000Z");
/// ```
pub fn rfc3339_utc(t: SystemTime) -> String {
    let d = t.duration_since(UNIX_EPOCH).unwrap_or_default();
    let secs = d.as_secs();
    let millis = d.subsec_millis();
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let (h, m, s) = (rem / 3600, (rem % 3600) / 60, rem % 60);
    // Shift the epoch to 0000-03-01 so leap days fall at the end of a year.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097); // day of era [0, 146096]
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365; // year of era [0, 399]
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100); // day of year from March 1 [0, 365]
    let mp = (5 * doy + 2) / 153; // month from March [0, 11]
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}-{month:02}-{day:02}T{h:02}:{m:02}:{s:02}.{millis:03}Z")
}
