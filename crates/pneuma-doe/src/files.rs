//! Safe output folders: an exclusive lock so two commands never write one
//! folder at once, atomic replacement of summary files, and a guard that an
//! output never overwrites one of the command's own inputs.

use std::fs::{File, OpenOptions};
use std::io::{self, Seek, Write};
use std::path::{Path, PathBuf};

/// Why an output folder cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FilesError {
    #[error("{path}: {source}")]
    /// Reading or writing a file failed.
    Io {
        /// The file or folder.
        path: String,
        /// The operating system's error.
        source: io::Error,
    },
    #[error("{dir} is in use by another pneuma process{}; wait for it or choose another --out", holder.map(|p| format!(" (pid {p})")).unwrap_or_default())]
    /// Another pneuma process holds the folder.
    Locked {
        /// The folder.
        dir: String,
        /// The process id of the holder, when it is known.
        holder: Option<u32>,
    },
    #[error("output {output} would overwrite the input file {input}; choose another --out")]
    /// An output would overwrite one of the command's inputs.
    OverwritesInput {
        /// The output path.
        output: String,
        /// The input file it would overwrite.
        input: String,
    },
}

impl FilesError {
    /// Whether the error is the user's to fix (a locked folder, an output
    /// on an input) rather than a failure of the machine (I/O).
    pub fn is_input(&self) -> bool {
        !matches!(self, FilesError::Io { .. })
    }
}

fn io_at(path: &Path) -> impl FnOnce(io::Error) -> FilesError + '_ {
    move |source| FilesError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// An exclusive lock on an output folder, held until dropped. The lock file
/// `.pneuma.lock` holds the holder's pid, for the message of a second
/// process that finds it taken.
#[derive(Debug)]
pub struct DirLock {
    _file: File,
}

impl DirLock {
    /// Creates `dir` if needed and locks it, or says who holds it.
    pub fn acquire(dir: &Path) -> Result<DirLock, FilesError> {
        std::fs::create_dir_all(dir).map_err(io_at(dir))?;
        let path = dir.join(".pneuma.lock");
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(io_at(&path))?;
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                let holder = std::fs::read_to_string(&path)
                    .ok()
                    .and_then(|s| s.trim().parse().ok());
                return Err(FilesError::Locked {
                    dir: dir.display().to_string(),
                    holder,
                });
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(io_at(&path)(e)),
        }
        // Written over the old pid, then cut to length: a set_len(0) first
        // would free the file's block, which a filesystem mounted with
        // `discard` sends to the disk before it returns (see [`free_apart`]).
        let pid = std::process::id().to_string();
        let written = file
            .seek(io::SeekFrom::Start(0))
            .and_then(|_| file.write_all(pid.as_bytes()))
            .and_then(|()| file.set_len(pid.len() as u64));
        written.map_err(io_at(&path))?;
        Ok(DirLock { _file: file })
    }
}

/// Writes a file atomically: to a temporary file beside it, fsync, then
/// rename over the target, so a crash leaves the old file or the new one,
/// never a torn one.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut io::BufWriter<File>) -> io::Result<()>,
) -> Result<(), FilesError> {
    stage(path, write)?.commit()
}

/// The first half of [`write_atomic`]: the file written to its temporary
/// file beside `path`, whose fsync runs on a thread of its own (the disk's
/// wait overlaps whatever the caller does next: the next file, the
/// analysis). [`Staged::commit`] waits for it and renames the file over
/// `path`; dropped uncommitted, the temporary file is removed.
pub fn stage(
    path: &Path,
    write: impl FnOnce(&mut io::BufWriter<File>) -> io::Result<()>,
) -> Result<Staged, FilesError> {
    let tmp = temp_path(path);
    let written = (|| {
        let mut out = io::BufWriter::new(File::create(&tmp)?);
        write(&mut out)?;
        out.into_inner().map_err(io::IntoInnerError::into_error)
    })();
    let mut staged = Staged {
        tmp,
        path: path.to_path_buf(),
        sync: None,
    };
    match written {
        Ok(file) => {
            staged.sync = Some(sync_in_background(file, File::sync_all));
            Ok(staged)
        }
        Err(e) => Err(io_at(path)(e)),
    }
}

/// [`stage`] of `bytes`, whose writing too is done on the fsync's
/// thread: the caller only starts it. For a file written before work
/// that does not need it yet (a sweep's study copy, before its first
/// run: creating and writing it took 0.9-1.9 ms there under load,
/// uprobe timestamps). Its errors come at [`Staged::commit`].
pub fn stage_apart(path: &Path, bytes: Vec<u8>) -> Staged {
    let tmp = temp_path(path);
    let job = std::sync::Arc::new((tmp.clone(), bytes));
    let theirs = std::sync::Arc::clone(&job);
    let spawned = std::thread::Builder::new()
        .name("pneuma-fsync".into())
        .spawn(move || write_synced(&theirs.0, &theirs.1));
    let sync = match spawned {
        Ok(handle) => Syncing::Running(handle),
        Err(_) => Syncing::Done(write_synced(&job.0, &job.1)),
    };
    Staged {
        tmp,
        path: path.to_path_buf(),
        sync: Some(sync),
    }
}

/// Creates `path` with `bytes` in it and fsyncs it.
fn write_synced(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut file = File::create(path)?;
    file.write_all(bytes)?;
    file.sync_all()
}

/// Runs `sync` (fsync or fdatasync) of `file` on a thread of its own, or
/// here when no thread can be started.
pub(crate) fn sync_in_background(file: File, sync: fn(&File) -> io::Result<()>) -> Syncing {
    let file = std::sync::Arc::new(file);
    let theirs = std::sync::Arc::clone(&file);
    let spawned = std::thread::Builder::new()
        .name("pneuma-fsync".into())
        .spawn(move || sync(&theirs));
    match spawned {
        Ok(handle) => Syncing::Running(handle),
        Err(_) => Syncing::Done(sync(&file)),
    }
}

/// An fsync under way ([`sync_in_background`]), or its result.
pub(crate) enum Syncing {
    /// On its own thread.
    Running(std::thread::JoinHandle<io::Result<()>>),
    /// Done (here, when no thread could be started).
    Done(io::Result<()>),
    /// An earlier sync and a later one, both under way ([`Syncing::after`]).
    Both(Box<[Syncing; 2]>),
}

impl Syncing {
    /// Whether the sync has ended (then [`wait`](Self::wait) does not wait).
    pub(crate) fn is_finished(&self) -> bool {
        match self {
            Syncing::Running(handle) => handle.is_finished(),
            Syncing::Done(_) => true,
            Syncing::Both(both) => both.iter().all(Syncing::is_finished),
        }
    }

    /// This sync and `earlier` as one: [`wait`](Self::wait) waits for
    /// both and gives the earlier's error first. So a new sync need not
    /// wait for the one before it to begin.
    pub(crate) fn after(self, earlier: Option<Syncing>) -> Syncing {
        match earlier {
            Some(earlier) => Syncing::Both(Box::new([earlier, self])),
            None => self,
        }
    }

    /// Waits for the sync and gives its result.
    pub(crate) fn wait(self) -> io::Result<()> {
        match self {
            Syncing::Running(handle) => handle
                .join()
                .unwrap_or_else(|_| Err(io::Error::other("the fsync thread panicked"))),
            Syncing::Done(result) => result,
            Syncing::Both(both) => {
                let [earlier, later] = *both;
                let earlier = earlier.wait();
                earlier.and(later.wait())
            }
        }
    }
}

/// A file written by [`stage`], its fsync under way.
pub struct Staged {
    tmp: PathBuf,
    path: PathBuf,
    sync: Option<Syncing>,
}

impl Staged {
    /// Whether its fsync has ended ([`commit`](Self::commit) then does not wait).
    pub fn is_synced(&self) -> bool {
        self.sync.as_ref().is_none_or(Syncing::is_finished)
    }

    /// Waits for the fsync, then renames the file over its target (whose
    /// blocks are freed apart: [`free_apart`]).
    pub fn commit(mut self) -> Result<(), FilesError> {
        let synced = self.sync.take().map_or(Ok(()), Syncing::wait);
        let old = hold(&self.path);
        let result = synced.and_then(|()| std::fs::rename(&self.tmp, &self.path));
        if result.is_ok() {
            // Nothing left to remove.
            self.tmp = PathBuf::new();
            free_apart(old);
        }
        result.map_err(io_at(&self.path))
    }
}

/// The regular file at `path`, if there is one, held open so that
/// replacing it (a rename over it, or removing it) does not free its
/// blocks yet: that waits for [`free_apart`].
pub(crate) fn hold(path: &Path) -> Option<File> {
    let regular = std::fs::symlink_metadata(path).is_ok_and(|m| m.is_file());
    regular.then(|| File::open(path).ok()).flatten()
}

/// Closes `old`, a [`hold`] on a file whose name is gone, on a thread of
/// its own: the file's blocks are freed at that close. A filesystem
/// mounted with `discard` (ext4 here) sends the freed blocks to the disk
/// and waits for it before the close returns; replacing the outputs of
/// a previous sweep (runs.csv, study.toml, analysis.json, report.md) took
/// 0.3-4 ms a file that way on the thread that replaced them, the
/// sweep's critical path, under load. A process that exits meanwhile
/// waits for the close, so no file is left behind either way.
pub(crate) fn free_apart(old: Option<File>) {
    if let Some(old) = old {
        // When no thread can be started, the closure and the file are
        // dropped here.
        let _ = std::thread::Builder::new()
            .name("pneuma-free".into())
            .spawn(move || drop(old));
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        // A file still being written ([`stage_apart`]) is removed after.
        if let Some(sync) = self.sync.take() {
            let _ = sync.wait();
        }
        if !self.tmp.as_os_str().is_empty() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

fn temp_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".tmp");
    path.with_file_name(name)
}

/// Refuses output paths that are one of the command's input files (after
/// resolving links and relative paths). Outputs that do not exist yet
/// cannot be an input.
pub fn check_outputs_spare_inputs(outputs: &[PathBuf], inputs: &[&Path]) -> Result<(), FilesError> {
    let inputs: Vec<(PathBuf, &Path)> = inputs
        .iter()
        .filter_map(|p| std::fs::canonicalize(p).ok().map(|c| (c, *p)))
        .collect();
    for out in outputs {
        let Ok(out_c) = std::fs::canonicalize(out) else {
            continue;
        };
        if let Some((_, input)) = inputs.iter().find(|(c, _)| *c == out_c) {
            return Err(FilesError::OverwritesInput {
                output: out.display().to_string(),
                input: input.display().to_string(),
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("pneuma-files-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn a_second_lock_on_a_folder_is_refused_until_the_first_is_dropped() {
        let d = scratch("lock");
        let first = DirLock::acquire(&d).unwrap();
        match DirLock::acquire(&d) {
            Err(FilesError::Locked { holder, .. }) => assert_eq!(holder, Some(std::process::id())),
            other => panic!("second lock: {other:?}"),
        }
        drop(first);
        assert!(DirLock::acquire(&d).is_ok());
    }

    #[test]
    fn a_sync_after_another_waits_for_both_and_gives_the_earlier_error_first() {
        let failed = |what: &str| Syncing::Done(Err(io::Error::other(what.to_string())));
        let ok = || Syncing::Done(Ok(()));
        let both = failed("later").after(Some(failed("earlier")));
        assert!(both.is_finished());
        assert_eq!(both.wait().unwrap_err().to_string(), "earlier");
        let later_only = failed("later").after(Some(ok()));
        assert_eq!(later_only.wait().unwrap_err().to_string(), "later");
        assert!(ok().after(None).wait().is_ok());
        // One under way: not finished until it is, and waited for.
        let (tx, rx) = std::sync::mpsc::channel::<()>();
        let running = Syncing::Running(std::thread::spawn(move || {
            rx.recv().ok();
            Err(io::Error::other("slow"))
        }));
        let both = ok().after(Some(running));
        assert!(!both.is_finished());
        tx.send(()).unwrap();
        assert_eq!(both.wait().unwrap_err().to_string(), "slow");
    }

    #[test]
    fn a_file_staged_apart_is_in_place_at_commit_and_gone_when_dropped() {
        let d = scratch("apart");
        std::fs::create_dir_all(&d).unwrap();
        let p = d.join("copy.toml");
        std::fs::write(&p, "old").unwrap();
        stage_apart(&p, b"new".to_vec()).commit().unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "new");
        drop(stage_apart(&p, b"newer".to_vec()));
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "new");
        assert!(!temp_path(&p).exists());
        // Its write's error comes at the commit.
        let nowhere = d.join("no-such-folder").join("copy.toml");
        assert!(stage_apart(&nowhere, b"x".to_vec()).commit().is_err());
    }

    #[test]
    fn atomic_writes_replace_whole_files_and_outputs_never_hit_inputs() {
        let d = scratch("atomic");
        std::fs::create_dir_all(&d).unwrap();
        let p = d.join("a.json");
        write_atomic(&p, |w| w.write_all(b"one")).unwrap();
        write_atomic(&p, |w| w.write_all(b"two")).unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "two");
        let failed = write_atomic(&p, |_| Err(io::Error::other("disk full")));
        assert!(failed.is_err());
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "two");
        assert!(!temp_path(&p).exists());
        let input = d.join("study.toml");
        std::fs::write(&input, "x").unwrap();
        let via_dot = d.join(".").join("study.toml");
        assert!(check_outputs_spare_inputs(&[via_dot], &[&input]).is_err());
        assert!(check_outputs_spare_inputs(&[p], &[&input]).is_ok());
    }
}
