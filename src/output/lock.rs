//! One writer per output folder: an exclusive `flock(2)` on the folder's lock file
//! [`LOCK_FILE`], taken before anything in the folder is touched and held for the whole run.
//!
//! The kernel releases the lock when the process ends, however it ends (`kill -9` included), so
//! a stale lock cannot outlive its run. The holder writes its process id into the file, so a
//! refused run can name it. The file itself stays: removing it would let a third run lock a
//! new file of the same name while a second one still waits on the old one. It is hidden, no
//! run output ([`super::is_run_output_name`]), and left alone by `--overwrite`.

use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use std::time::{Duration, Instant};

use rustix::fs::{flock, FlockOperation};

use super::OutputError;

/// The lock file in an output folder.
pub const LOCK_FILE: &str = ".mps.lock";

/// How long a lock held under this process's own id is waited for; see [`OutputLock::acquire`].
const OWN_LOCK_WAIT: Duration = Duration::from_secs(2);

/// The exclusive lock on an output folder; released when dropped (or when the process ends).
#[derive(Debug)]
pub struct OutputLock {
    _file: File,
    path: PathBuf,
}

impl OutputLock {
    /// Locks `dir` (which must exist) for this process, or says which process holds it:
    /// [`OutputError::Locked`] with the holder's pid. A folder where the lock file cannot be
    /// created is [`OutputError::NotWritable`].
    pub fn acquire(dir: &Path) -> Result<OutputLock, OutputError> {
        let path = dir.join(LOCK_FILE);
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(|source| OutputError::NotWritable {
                path: dir.to_owned(),
                source,
            })?;
        // A process that spawns a child while it has the lock file open (another thread of a
        // test, a study launching its runs) lends the child a copy of the descriptor until the
        // child's `exec` closes it, and the lock lives as long as any copy. So a lock that
        // names this very process is only refused once it has outlived such a window.
        let started = Instant::now();
        loop {
            match flock(&file, FlockOperation::NonBlockingLockExclusive) {
                Ok(()) => break,
                Err(rustix::io::Errno::WOULDBLOCK) => {
                    let pid = holder(&mut file);
                    if pid == Some(std::process::id()) && started.elapsed() < OWN_LOCK_WAIT {
                        std::thread::sleep(Duration::from_millis(5));
                        continue;
                    }
                    return Err(OutputError::Locked {
                        path: dir.to_owned(),
                        pid,
                    });
                }
                Err(e) => return Err(OutputError::io("lock", &path, e.into())),
            }
        }
        file.set_len(0)
            .and_then(|()| file.seek(SeekFrom::Start(0)))
            .and_then(|_| writeln!(file, "{}", std::process::id()))
            .map_err(|e| OutputError::io("write", &path, e))?;
        Ok(OutputLock { _file: file, path })
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// The process id written in the lock file, if it can be read.
fn holder(file: &mut File) -> Option<u32> {
    let mut text = String::new();
    file.seek(SeekFrom::Start(0)).ok()?;
    file.read_to_string(&mut text).ok()?;
    text.trim().parse().ok()
}
