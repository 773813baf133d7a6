//! Output sets: all the files of one run, replaced together.
//!
//! A run writes every file into a fresh staging folder beside its target,
//! `<parent>/.<name>.pulloff-staging-<pid>-<random>`, and [`Staging::commit`] then puts the
//! whole folder in the target's place with one rename. So the target holds one whole set, the
//! old one or the new one, whenever it is looked at and whenever the run stops (SIGKILL
//! included): never files of two runs side by side, and never a file that a re-run with fewer
//! humidities no longer writes.
//!
//! - **One sync per set.** Files are written without syncing; at commit one syncfs(2) of the
//!   staging folder makes all of them and their names durable (on systems without it, every
//!   file is fsynced once, then the folder), and after the swap the parent folder is fsynced.
//! - **The swap.** On Linux `renameat2(RENAME_EXCHANGE)` exchanges the staging folder and the
//!   target in one step; the old set is then under the staging name and is deleted. A target that
//!   does not exist yet is a plain rename. Where the exchange is not supported (another OS, or a
//!   file system that answers EINVAL/ENOSYS) the target is renamed aside and the staging folder
//!   renamed into its place: between the two renames there is a short window where the target is
//!   absent, but never a mix (and `begin` puts an old set left aside by a killed run back).
//! - **Nothing left behind.** Dropping an uncommitted [`Staging`] removes its folder; a folder
//!   left by a killed run is removed by the next [`OutputSet::begin`] of the same target once its
//!   owning process (the pid in its name) is gone.
//! - **Never delete what pulloff did not write.** A set carries [`MANIFEST`], which lists its
//!   files. An existing target is replaced only if it is empty or a pulloff set holding nothing
//!   but the files of its manifest; any other folder is refused ([`OutputError::NotAnOutputSet`],
//!   [`OutputError::ForeignFiles`]) and left as it is. A set into which a user dropped a file is
//!   refused too, rather than deleting that file with the set. (A file that the manifest lists
//!   but that is missing does not matter: the set is pulloff's either way.) The target is
//!   checked at `begin`, again just before the swap, and once more when the old folder has been
//!   moved under a name only this run uses: a file that arrived in the instant between is
//!   moved back with its folder and the commit refused. A replaced set is deleted file by file
//!   from its own manifest, the manifest last, then the empty folder (never recursively).
//! - **Interruption.** [`catch_interrupts`] installs SIGINT and SIGTERM handlers that only
//!   record the signal; [`interrupted`] reads it. Staged writes and `commit` check it and fail
//!   with [`OutputError::Interrupted`], and the caller checks it between its own steps; the
//!   staging folder is then removed by the ordinary drop. The check just before the swap is the
//!   last one: a signal after it lets the run finish, so a run that reports an interruption has
//!   left the target as it was.
//! - **Concurrent runs** into one target each swap their whole set in, one after the other; the
//!   last one stands, whole, and each deletes the set it replaced.

use std::cell::RefCell;
use std::collections::hash_map::RandomState;
use std::collections::HashSet;
use std::fmt;
use std::fs::{self, File};
use std::hash::{BuildHasher, Hasher};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicI32, AtomicU64, Ordering};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};

/// The manifest of a set: its format marker and the names of its files.
pub(crate) const MANIFEST: &str = ".pulloff-manifest.json";
/// The manifest's format marker.
pub(crate) const FORMAT: &str = "pulloff-output-set";
/// The version of the manifest's format.
pub(crate) const VERSION: u32 = 1;

const STAGING: &str = "pulloff-staging";
const ASIDE: &str = "pulloff-aside";
/// How often a swap is tried again when other runs keep replacing the target meanwhile.
const SWAP_ATTEMPTS: usize = 16;
/// How often a refusal is checked again (a concurrent swap can change the target between
/// reading its manifest and listing it).
const INSPECT_ATTEMPTS: usize = 4;

/// What can go wrong with an output set.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// A non-empty folder pulloff did not write.
    #[error(
        "{}: not a pulloff output folder (it is not empty and has no {MANIFEST}); left \
         untouched: empty it or choose another output folder",
        .dir.display()
    )]
    NotAnOutputSet {
        /// The non-empty folder that is not an output set.
        dir: PathBuf,
    },
    /// A pulloff output folder holding files pulloff did not write.
    #[error(
        "{}: a pulloff output folder, but it holds files pulloff did not write ({}); left \
         untouched: move them out or choose another output folder",
        .dir.display(),
        .files.join(", ")
    )]
    ForeignFiles {
        /// The output folder holding the foreign files.
        dir: PathBuf,
        /// The files pulloff did not write.
        files: Vec<String>,
    },
    /// The target exists and is not a folder.
    #[error("{}: exists and is not a folder", .path.display())]
    NotADirectory {
        /// The target path, which is not a folder.
        path: PathBuf,
    },
    /// The target is a symbolic link to nothing.
    #[error(
        "{}: a symbolic link to {}, which does not exist: remove the link or choose another \
         output folder",
        .path.display(),
        .to.display()
    )]
    DanglingLink {
        /// The symbolic link given as the target.
        path: PathBuf,
        /// Where it points.
        to: PathBuf,
    },
    /// The target has no name of its own (`.`, `/`).
    #[error("{}: not a usable output folder (it needs a name of its own)", .path.display())]
    InvalidTarget {
        /// The target path as given.
        path: PathBuf,
    },
    /// A file name that is not a plain name.
    #[error("{name:?}: not a plain file name for an output set")]
    InvalidName {
        /// The file name refused.
        name: String,
    },
    /// A file written twice.
    #[error("{name}: written twice into one output set")]
    Duplicate {
        /// The file name written twice.
        name: String,
    },
    /// A writer dropped before `finish()`.
    #[error("{name}: its writer was dropped before finish(), so it may be incomplete")]
    Unfinished {
        /// The name of the file whose writer was dropped.
        name: String,
    },
    /// Other runs kept replacing the target.
    #[error("{}: other runs kept replacing it; gave up after {SWAP_ATTEMPTS} attempts", .dir.display())]
    Contended {
        /// The target folder others kept replacing.
        dir: PathBuf,
    },
    /// Files arrived in the target while it was replaced: the folder is kept aside.
    #[error(
        "{}: files arrived in it while it was being replaced ({reason}); it is kept as {}",
        .dir.display(),
        .kept.display()
    )]
    Kept {
        /// The target output folder that was being replaced.
        dir: PathBuf,
        /// Where the folder with the new files was kept.
        kept: PathBuf,
        /// What the folder moved out was found to hold (why it could not be deleted).
        reason: Box<OutputError>,
    },
    /// SIGINT or SIGTERM arrived.
    #[error("interrupted by signal {signal}")]
    Interrupted {
        /// The signal's number.
        signal: i32,
    },
    /// The signal handlers could not be installed.
    #[error("installing the signal handlers: {source}")]
    SignalHandler {
        /// The I/O error the installation returned.
        #[source]
        source: io::Error,
    },
    /// A file operation failed.
    #[error("{}: {source}", .path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: io::Error,
    },
}

impl OutputError {
    /// An I/O error on `path`; an error a staged writer raised for an interruption becomes
    /// [`OutputError::Interrupted`].
    pub(crate) fn io(path: &Path, source: io::Error) -> Self {
        if let Some(Cancelled(signal)) = source.get_ref().and_then(|e| e.downcast_ref()) {
            return OutputError::Interrupted { signal: *signal };
        }
        OutputError::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    /// The target is a folder this module will not replace (the CLI's invalid input).
    pub fn is_refusal(&self) -> bool {
        matches!(
            self,
            OutputError::NotAnOutputSet { .. }
                | OutputError::ForeignFiles { .. }
                | OutputError::NotADirectory { .. }
                | OutputError::DanglingLink { .. }
                | OutputError::InvalidTarget { .. }
        )
    }
}

/// A plain, visible file name (a manifest's names are checked too before they are deleted).
fn valid_name(name: &str) -> bool {
    !name.is_empty()
        && !name.starts_with('.')
        && name.len() <= 200
        && !name.contains(['/', '\\', '\0'])
}

fn io_at(path: &Path) -> impl FnOnce(io::Error) -> OutputError + '_ {
    move |e| OutputError::io(path, e)
}

// ---------------------------------------------------------------------------------------------
// Interruption

/// The last SIGINT/SIGTERM received (0: none).
static SIGNAL: AtomicI32 = AtomicI32::new(0);

/// The payload of the I/O error a staged writer raises once a signal was received.
#[derive(Debug)]
struct Cancelled(i32);

impl fmt::Display for Cancelled {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "interrupted by signal {}", self.0)
    }
}

impl std::error::Error for Cancelled {}

#[cfg(unix)]
extern "C" fn record_signal(signal: libc::c_int) {
    // Only an atomic store: async-signal-safe.
    SIGNAL.store(signal, Ordering::SeqCst);
}

/// Installs handlers for SIGINT, SIGTERM and SIGHUP (a closed terminal) that only record the
/// signal (read it with [`interrupted`]); SIGHUP only where it is not ignored (under `nohup` it
/// stays ignored). Each handler is one-shot (SA_RESETHAND): a second signal of the same kind
/// ends the process at once, and the staging folder it leaves is removed by the next `begin`.
pub(crate) fn catch_interrupts() -> Result<(), OutputError> {
    #[cfg(unix)]
    for signal in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
        // SAFETY: a zeroed sigaction is a valid value (no handler, empty flags) that is then
        // filled in; the handler only performs an atomic store, which is async-signal-safe.
        let status = unsafe {
            let mut current: libc::sigaction = std::mem::zeroed();
            if signal == libc::SIGHUP
                && libc::sigaction(signal, std::ptr::null(), &mut current) == 0
                && current.sa_sigaction == libc::SIG_IGN
            {
                continue;
            }
            let mut action: libc::sigaction = std::mem::zeroed();
            action.sa_sigaction = record_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
            action.sa_flags = libc::SA_RESETHAND | libc::SA_RESTART;
            libc::sigemptyset(&mut action.sa_mask);
            libc::sigaction(signal, &action, std::ptr::null_mut())
        };
        if status != 0 {
            return Err(OutputError::SignalHandler {
                source: io::Error::last_os_error(),
            });
        }
    }
    Ok(())
}

/// The SIGINT/SIGTERM received since [`catch_interrupts`], if any.
pub(crate) fn interrupted() -> Option<i32> {
    match SIGNAL.load(Ordering::SeqCst) {
        0 => None,
        s => Some(s),
    }
}

fn check_interrupt() -> Result<(), OutputError> {
    match interrupted() {
        Some(signal) => Err(OutputError::Interrupted { signal }),
        None => Ok(()),
    }
}

// ---------------------------------------------------------------------------------------------
// Sets

#[derive(Serialize, Deserialize)]
struct Manifest {
    format: String,
    version: u32,
    files: Vec<String>,
}

/// A committed set: its folder and its files (without the manifest).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Committed {
    /// The target folder, now holding the set.
    pub dir: PathBuf,
    /// The set's files (without the manifest).
    pub files: Vec<String>,
}

/// Output sets: start one with [`OutputSet::begin`].
pub struct OutputSet;

impl OutputSet {
    /// Starts a set that will replace `target` (created with its parents if needed; a symbolic
    /// link is followed): removes stale staging folders of this target, refuses a target that
    /// is not empty and not a pulloff set, and creates the staging folder.
    pub fn begin(target: &Path) -> Result<Staging, OutputError> {
        let (parent, name) = resolve(target)?;
        let target = parent.join(&name);
        clear_stale(&parent, &name, &target);
        inspect(&target)?;
        let pid = std::process::id();
        for _ in 0..16 {
            let dir = parent.join(format!(".{name}.{STAGING}-{pid}-{:016x}", random()));
            match fs::create_dir(&dir) {
                Ok(()) => {
                    return Ok(Staging {
                        target,
                        parent,
                        name,
                        dir,
                        files: RefCell::new(Vec::new()),
                        names: RefCell::new(HashSet::new()),
                        armed: true,
                        memory: None,
                    })
                }
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(OutputError::io(&dir, e)),
            }
        }
        Err(OutputError::io(
            &parent,
            io::Error::new(io::ErrorKind::AlreadyExists, "no free staging name"),
        ))
    }
}

struct Entry {
    name: String,
    finished: bool,
}

/// A set being written: files go into its staging folder until [`Staging::commit`]. Dropped
/// uncommitted, it removes its staging folder.
pub struct Staging {
    target: PathBuf,
    parent: PathBuf,
    name: String,
    dir: PathBuf,
    files: RefCell<Vec<Entry>>,
    /// The names of `files`, for a duplicate check in constant time (a path sweep stages a
    /// million files).
    names: RefCell<HashSet<String>>,
    armed: bool,
    /// A set held in memory ([`Staging::in_memory`]): its finished files, in the order
    /// finished; `None` for a set written to disk.
    memory: Option<RefCell<Vec<NamedBytes>>>,
}

/// A file's name and contents.
pub(crate) type NamedBytes = (String, Vec<u8>);

impl fmt::Debug for Staging {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Staging")
            .field("target", &self.target)
            .field("dir", &self.dir)
            .finish()
    }
}

impl Staging {
    /// A set kept in memory instead of a folder (where there is no file system, as in a
    /// browser): the same files, byte for byte, handed over by [`Staging::into_files`]. It has
    /// no folder ([`Staging::dir`] is empty) and is never committed.
    pub(crate) fn in_memory() -> Staging {
        Staging {
            target: PathBuf::new(),
            parent: PathBuf::new(),
            name: String::new(),
            dir: PathBuf::new(),
            files: RefCell::new(Vec::new()),
            names: RefCell::new(HashSet::new()),
            armed: false,
            memory: Some(RefCell::new(Vec::new())),
        }
    }

    /// The files of an in-memory set, in the order they were finished; an unfinished one is an
    /// error, as at commit. A set on disk has none here (commit it).
    pub(crate) fn into_files(self) -> Result<Vec<NamedBytes>, OutputError> {
        if let Some(e) = self.files.borrow().iter().find(|e| !e.finished) {
            return Err(OutputError::Unfinished {
                name: e.name.clone(),
            });
        }
        Ok(self
            .memory
            .as_ref()
            .map(|m| std::mem::take(&mut *m.borrow_mut()))
            .unwrap_or_default())
    }

    /// The staging folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Starts the file `name` (a plain file name, not hidden) and returns a buffered writer
    /// for it; call [`StagedFile::finish`] when it is complete. Several files can be open at
    /// once. Fails with [`OutputError::Interrupted`] once a signal was received.
    pub(crate) fn create(&self, name: &str) -> Result<StagedFile<'_>, OutputError> {
        check_interrupt()?;
        if !valid_name(name) {
            return Err(OutputError::InvalidName { name: name.into() });
        }
        let mut files = self.files.borrow_mut();
        if !self.names.borrow_mut().insert(name.to_string()) {
            return Err(OutputError::Duplicate { name: name.into() });
        }
        let path = self.dir.join(name);
        let out = if self.memory.is_some() {
            Out::Memory(Vec::with_capacity(1 << 16))
        } else {
            let file = File::options()
                .write(true)
                .create_new(true)
                .open(&path)
                .map_err(io_at(&path))?;
            Out::File(BufWriter::with_capacity(1 << 16, file))
        };
        files.push(Entry {
            name: name.into(),
            finished: false,
        });
        Ok(StagedFile {
            staging: self,
            index: files.len() - 1,
            path,
            out,
        })
    }

    /// Writes the whole file `name`.
    pub(crate) fn write(&self, name: &str, contents: &[u8]) -> Result<(), OutputError> {
        let mut f = self.create(name)?;
        match &mut f.out {
            // Straight to the file: the buffer is empty, and copying a whole file through it
            // first would only cost a memcpy.
            Out::File(out) => out.get_mut().write_all(contents),
            Out::Memory(out) => out.write_all(contents),
        }
        .map_err(io_at(&f.path))?;
        f.finish()
    }

    /// Writes the manifest, syncs the set (one syncfs), puts it in the target's place and
    /// fsyncs the parent; the replaced set is deleted.
    /// Fails, leaving the target as it was, if a file is unfinished, a signal was received, or
    /// the target became a folder that is not a pulloff set meanwhile.
    pub fn commit(self) -> Result<Committed, OutputError> {
        self.commit_with(&mut |_, _| {})
    }

    /// [`Staging::commit`], calling `progress(done, total)` as the files are synced (a set of a
    /// million files takes a while).
    pub(crate) fn commit_with(
        mut self,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<Committed, OutputError> {
        check_interrupt()?;
        let mut files = Vec::new();
        for e in self.files.borrow().iter() {
            if !e.finished {
                return Err(OutputError::Unfinished {
                    name: e.name.clone(),
                });
            }
            files.push(e.name.clone());
        }
        files.sort();
        let manifest = Manifest {
            format: FORMAT.into(),
            version: VERSION,
            files: files.clone(),
        };
        let path = self.dir.join(MANIFEST);
        let json =
            serde_json::to_vec_pretty(&manifest).map_err(|e| OutputError::io(&path, e.into()))?;
        fs::write(&path, json).map_err(io_at(&path))?;
        // One sync for the whole set: its files and the folder that names them.
        let total = files.len() + 1;
        check_interrupt()?;
        progress(0, total);
        sync_set(&self.dir, &files)?;
        progress(total, total);
        // The last moment a signal cancels the run: once swapped, the new set stands.
        check_interrupt()?;
        self.swap(true, &|| {})?;
        sync_dir(&self.parent)?;
        Ok(Committed {
            dir: self.target.clone(),
            files,
        })
    }

    /// A sibling folder name of the target: `.<name>.<kind>-<pid>-<random>`.
    fn sibling(&self, kind: &str) -> PathBuf {
        self.parent.join(format!(
            ".{}.{kind}-{}-{:016x}",
            self.name,
            std::process::id(),
            random()
        ))
    }

    /// Puts the staging folder in the target's place (see the module's notes) and deletes the
    /// replaced set. The target is checked before each try and what it held is checked again
    /// once moved under a name only this run uses; if a file pulloff did not write arrived in
    /// between, it is moved back and the commit refused. `before_swap` runs between the check
    /// and the swap (tests use it to make a file arrive there).
    fn swap(&mut self, mut exchange: bool, before_swap: &dyn Fn()) -> Result<(), OutputError> {
        for _ in 0..SWAP_ATTEMPTS {
            let existing = inspect(&self.target)?;
            before_swap();
            if let Existing::Absent = existing {
                match fs::rename(&self.dir, &self.target) {
                    Ok(()) => {
                        self.armed = false;
                        return Ok(());
                    }
                    // Another run's set arrived meanwhile: replace that one.
                    Err(e) if is_occupied(&e) => continue,
                    Err(e) => return Err(OutputError::io(&self.target, e)),
                }
            }
            if exchange {
                match exchange_dirs(&self.dir, &self.target) {
                    Ok(()) => {
                        // The old target is under the staging name now.
                        if let Err(e) = check_moved(&self.dir, &self.target) {
                            // Swap back: the old folder returns untouched, ours is dropped.
                            if exchange_dirs(&self.dir, &self.target).is_err() {
                                self.armed = false;
                                return Err(self.keep(&self.dir.clone(), e));
                            }
                            return Err(e);
                        }
                        self.armed = false;
                        remove_set(&self.dir);
                        return Ok(());
                    }
                    // The target went away meanwhile (another run's two renames).
                    Err(e) if e.kind() == io::ErrorKind::NotFound => continue,
                    Err(e) if is_unsupported(&e) => exchange = false,
                    Err(e) => return Err(OutputError::io(&self.target, e)),
                }
            }
            // Two renames. Between them the target is absent for a moment, but never a mix.
            let aside = self.sibling(ASIDE);
            match fs::rename(&self.target, &aside) {
                Ok(()) => {}
                Err(e) if e.kind() == io::ErrorKind::NotFound => continue,
                Err(e) => return Err(OutputError::io(&self.target, e)),
            }
            if let Err(e) = check_moved(&aside, &self.target) {
                if fs::rename(&aside, &self.target).is_err() {
                    return Err(self.keep(&aside, e));
                }
                return Err(e);
            }
            match fs::rename(&self.dir, &self.target) {
                Ok(()) => {
                    self.armed = false;
                    remove_set(&aside);
                    return Ok(());
                }
                // Another run's set took the place: ours replaces it on the next try.
                Err(e) if is_occupied(&e) => remove_set(&aside),
                Err(e) => {
                    let _ = fs::rename(&aside, &self.target);
                    return Err(OutputError::io(&self.target, e));
                }
            }
        }
        Err(OutputError::Contended {
            dir: self.target.clone(),
        })
    }

    /// Keeps a folder that must not be deleted and cannot go back in the target's place under
    /// a visible name beside it.
    fn keep(&self, dir: &Path, reason: OutputError) -> OutputError {
        let kept = self.parent.join(format!(
            "{}.pulloff-kept-{}-{:016x}",
            self.name,
            std::process::id(),
            random()
        ));
        let kept = if fs::rename(dir, &kept).is_ok() {
            kept
        } else {
            dir.to_path_buf()
        };
        OutputError::Kept {
            dir: self.target.clone(),
            kept,
            reason: Box::new(reason),
        }
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if self.armed {
            // Best effort: what cannot be removed now is removed by a later `begin`.
            let _ = fs::remove_dir_all(&self.dir);
        }
    }
}

/// A file being written into a [`Staging`] set (buffered). Each write fails once a signal was
/// received.
pub(crate) struct StagedFile<'a> {
    staging: &'a Staging,
    index: usize,
    path: PathBuf,
    out: Out,
}

/// Where a staged file's bytes go.
enum Out {
    File(BufWriter<File>),
    Memory(Vec<u8>),
}

impl StagedFile<'_> {
    /// Flushes and closes the file and marks it complete (it is fsynced at commit); in memory,
    /// hands its bytes to the set.
    pub(crate) fn finish(mut self) -> Result<(), OutputError> {
        let mut files = self.staging.files.borrow_mut();
        match &mut self.out {
            Out::File(out) => out.flush().map_err(io_at(&self.path))?,
            Out::Memory(out) => {
                if let (Some(memory), Some(e)) = (&self.staging.memory, files.get(self.index)) {
                    memory
                        .borrow_mut()
                        .push((e.name.clone(), std::mem::take(out)));
                }
            }
        }
        if let Some(e) = files.get_mut(self.index) {
            e.finished = true;
        }
        Ok(())
    }
}

impl Write for StagedFile<'_> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        if let Some(signal) = interrupted() {
            return Err(io::Error::other(Cancelled(signal)));
        }
        match &mut self.out {
            Out::File(out) => out.write(buf),
            Out::Memory(out) => out.write(buf),
        }
    }

    fn flush(&mut self) -> io::Result<()> {
        match &mut self.out {
            Out::File(out) => out.flush(),
            Out::Memory(_) => Ok(()),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The target

/// The target's parent (created, canonical) and name.
fn resolve(target: &Path) -> Result<(PathBuf, String), OutputError> {
    let invalid = || OutputError::InvalidTarget {
        path: target.to_path_buf(),
    };
    let full = if let Ok(meta) = fs::symlink_metadata(target) {
        // A link to nothing is no folder to write into (nor one to create at its far end).
        if meta.file_type().is_symlink() && fs::metadata(target).is_err() {
            return Err(OutputError::DanglingLink {
                path: target.to_path_buf(),
                to: fs::read_link(target).unwrap_or_default(),
            });
        }
        // Existing (a link is followed, `.` and `..` resolved).
        fs::canonicalize(target).map_err(io_at(target))?
    } else {
        let name = target.file_name().ok_or_else(invalid)?;
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        // A folder cannot be made below a file: name the file.
        if let Some(file) = parent
            .ancestors()
            .find(|a| fs::metadata(a).is_ok_and(|m| !m.is_dir()))
        {
            return Err(OutputError::NotADirectory {
                path: file.to_path_buf(),
            });
        }
        fs::create_dir_all(parent).map_err(io_at(parent))?;
        fs::canonicalize(parent).map_err(io_at(parent))?.join(name)
    };
    let name = full
        .file_name()
        .and_then(|n| n.to_str())
        .ok_or_else(invalid)?;
    let parent = full.parent().ok_or_else(invalid)?;
    Ok((parent.to_path_buf(), name.to_string()))
}

enum Existing {
    Absent,
    Empty,
    Set,
}

/// What the target is, or why it must not be replaced.
fn inspect(target: &Path) -> Result<Existing, OutputError> {
    let mut attempt = 0;
    loop {
        match inspect_once(target) {
            Err(e) if e.is_refusal() && attempt + 1 < INSPECT_ATTEMPTS => {
                attempt += 1;
                std::thread::sleep(Duration::from_millis(10));
            }
            other => return other,
        }
    }
}

fn inspect_once(target: &Path) -> Result<Existing, OutputError> {
    let meta = match fs::symlink_metadata(target) {
        Ok(m) => m,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(Existing::Absent),
        Err(e) => return Err(OutputError::io(target, e)),
    };
    if !meta.is_dir() {
        return Err(OutputError::NotADirectory {
            path: target.to_path_buf(),
        });
    }
    let mut entries = Vec::new();
    for entry in fs::read_dir(target).map_err(io_at(target))? {
        let entry = entry.map_err(io_at(target))?;
        let is_file = entry.file_type().map_err(io_at(target))?.is_file();
        entries.push((entry.file_name().to_string_lossy().into_owned(), is_file));
    }
    if entries.is_empty() {
        return Ok(Existing::Empty);
    }
    let manifest = read_manifest(target).ok_or_else(|| OutputError::NotAnOutputSet {
        dir: target.to_path_buf(),
    })?;
    let mut foreign: Vec<String> = entries
        .into_iter()
        .filter(|(name, is_file)| {
            !(*is_file && (name == MANIFEST || manifest.files.contains(name)))
        })
        .map(|(name, _)| name)
        .collect();
    if !foreign.is_empty() {
        foreign.sort();
        return Err(OutputError::ForeignFiles {
            dir: target.to_path_buf(),
            files: foreign,
        });
    }
    Ok(Existing::Set)
}

fn read_manifest(dir: &Path) -> Option<Manifest> {
    let text = fs::read(dir.join(MANIFEST)).ok()?;
    let m: Manifest = serde_json::from_slice(&text).ok()?;
    (m.format == FORMAT).then_some(m)
}

/// A whole set: a manifest, each of its files, nothing else.
fn is_whole(dir: &Path) -> bool {
    let Some(m) = read_manifest(dir) else {
        return false;
    };
    let Ok(entries) = fs::read_dir(dir) else {
        return false;
    };
    let mut names: Vec<String> = entries
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let mut expected = m.files;
    expected.push(MANIFEST.into());
    expected.sort();
    names == expected
}

/// Checks a former target, moved to `moved`, before it is deleted: empty or a pulloff set.
/// A refusal names the target.
fn check_moved(moved: &Path, target: &Path) -> Result<(), OutputError> {
    let dir = target.to_path_buf();
    match inspect_once(moved) {
        Ok(_) => Ok(()),
        Err(OutputError::NotAnOutputSet { .. }) => Err(OutputError::NotAnOutputSet { dir }),
        Err(OutputError::ForeignFiles { files, .. }) => {
            Err(OutputError::ForeignFiles { dir, files })
        }
        Err(OutputError::NotADirectory { .. }) => Err(OutputError::NotADirectory { path: dir }),
        Err(e) => Err(e),
    }
}

/// Deletes a checked set: the files its manifest lists, then the manifest, then the folder
/// (never a file it does not list; a folder left is removed by a later `begin`). Killed midway,
/// it leaves a smaller set that is still recognised as pulloff's.
fn remove_set(dir: &Path) {
    // A set made read-only (chmod a-w) is still pulloff's to delete: make its folder writable
    // for its owner first (which fails harmlessly for another user's).
    #[cfg(unix)]
    if let Ok(meta) = fs::metadata(dir) {
        use std::os::unix::fs::PermissionsExt;
        let mode = meta.permissions().mode();
        if mode & 0o200 == 0 {
            let _ = fs::set_permissions(dir, fs::Permissions::from_mode(mode | 0o700));
        }
    }
    if let Some(m) = read_manifest(dir) {
        for name in &m.files {
            if valid_name(name) {
                let _ = fs::remove_file(dir.join(name));
            }
        }
        let _ = fs::remove_file(dir.join(MANIFEST));
    }
    if fs::remove_dir(dir).is_ok() {
        return;
    }
    // Still there (another user's files, a read-only file system): never a hidden folder for
    // ever, but the old set under a visible name beside the new one.
    let hidden = dir
        .file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| n.starts_with('.'));
    if let (true, Some(parent), Some(name)) = (
        hidden,
        dir.parent(),
        dir.file_name().and_then(|n| n.to_str()),
    ) {
        let visible = name.trim_start_matches('.');
        let _ = fs::rename(dir, parent.join(format!("{visible}.pulloff-undeletable")));
    }
}

/// A rename failed because the destination is a folder that is not empty.
fn is_occupied(e: &io::Error) -> bool {
    #[cfg(unix)]
    if matches!(e.raw_os_error(), Some(libc::ENOTEMPTY | libc::EEXIST)) {
        return true;
    }
    e.kind() == io::ErrorKind::AlreadyExists
}

fn is_unsupported(e: &io::Error) -> bool {
    #[cfg(unix)]
    if matches!(e.raw_os_error(), Some(libc::EINVAL | libc::ENOSYS)) {
        return true;
    }
    e.kind() == io::ErrorKind::Unsupported
}

/// Exchanges two folders atomically.
#[cfg(target_os = "linux")]
fn exchange_dirs(a: &Path, b: &Path) -> io::Result<()> {
    use std::ffi::CString;
    use std::os::unix::ffi::OsStrExt;
    let a = CString::new(a.as_os_str().as_bytes())?;
    let b = CString::new(b.as_os_str().as_bytes())?;
    // SAFETY: both arguments are NUL-terminated strings that live across the call, which only
    // reads them; the syscall (not the libc wrapper) works with any glibc or musl.
    let status = unsafe {
        libc::syscall(
            libc::SYS_renameat2,
            libc::AT_FDCWD,
            a.as_ptr(),
            libc::AT_FDCWD,
            b.as_ptr(),
            libc::RENAME_EXCHANGE,
        )
    };
    if status == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

#[cfg(not(target_os = "linux"))]
fn exchange_dirs(_: &Path, _: &Path) -> io::Result<()> {
    Err(io::Error::from(io::ErrorKind::Unsupported))
}

fn sync_dir(dir: &Path) -> Result<(), OutputError> {
    #[cfg(unix)]
    File::open(dir)
        .and_then(|f| f.sync_all())
        .map_err(io_at(dir))?;
    #[cfg(not(unix))]
    let _ = dir;
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Stale folders

#[derive(Debug, PartialEq, Eq)]
enum Leftover {
    Staging,
    Aside,
}

/// The kind and owning pid of a staging or aside folder of the target `name`.
fn parse_leftover(file: &str, name: &str) -> Option<(Leftover, u32)> {
    let rest = file
        .strip_prefix('.')?
        .strip_prefix(name)?
        .strip_prefix('.')?;
    let (kind, rest) = if let Some(r) = rest.strip_prefix(STAGING) {
        (Leftover::Staging, r)
    } else {
        (Leftover::Aside, rest.strip_prefix(ASIDE)?)
    };
    let (pid, random) = rest.strip_prefix('-')?.split_once('-')?;
    let hex = random.len() == 16 && random.bytes().all(|b| b.is_ascii_hexdigit());
    let pid: u32 = pid.parse().ok()?;
    (hex && pid > 0).then_some((kind, pid))
}

/// Whether process `pid` may still be running (then its folders are left alone).
fn process_alive(pid: u32) -> bool {
    #[cfg(unix)]
    {
        let Ok(pid) = libc::pid_t::try_from(pid) else {
            return false;
        };
        // SAFETY: signal 0 only checks that the process exists; nothing is sent.
        let status = unsafe { libc::kill(pid, 0) };
        status == 0 || io::Error::last_os_error().raw_os_error() != Some(libc::ESRCH)
    }
    #[cfg(not(unix))]
    {
        let _ = pid;
        true
    }
}

/// Removes the staging and aside folders of `target` whose process is gone. A staging folder
/// holds files that run wrote or the set it replaced (checked before the swap). An aside folder
/// is a former target, left by a run killed between its two renames: it goes back in place if
/// it is whole and the target is absent; holding anything pulloff did not write, it is kept
/// under a visible name beside the target.
fn clear_stale(parent: &Path, name: &str, target: &Path) {
    let Ok(entries) = fs::read_dir(parent) else {
        return;
    };
    for entry in entries.flatten() {
        let file = entry.file_name();
        let Some((kind, pid)) = file.to_str().and_then(|f| parse_leftover(f, name)) else {
            continue;
        };
        if process_alive(pid) {
            continue;
        }
        let path = entry.path();
        if kind == Leftover::Aside {
            let state = inspect_once(&path);
            let restorable = is_whole(&path) || matches!(state, Ok(Existing::Empty));
            if restorable
                && fs::symlink_metadata(target).is_err()
                && fs::rename(&path, target).is_ok()
            {
                continue;
            }
            if state.is_err() {
                let kept = parent.join(format!("{name}.pulloff-kept-{pid}-{:016x}", random()));
                let _ = fs::rename(&path, kept);
                continue;
            }
        }
        // Best effort: another run may be removing it too.
        let _ = fs::remove_dir_all(&path);
    }
}

/// 64 random bits (for folder names).
fn random() -> u64 {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let mut h = RandomState::new().build_hasher();
    h.write_u64(COUNTER.fetch_add(1, Ordering::Relaxed));
    h.write_u128(
        SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos()),
    );
    h.write_u32(std::process::id());
    h.finish()
}

/// Makes the staged set durable with one call where the system has one: Linux's syncfs(2) on
/// the staging folder flushes the data and names of every file in it at once (and whatever else
/// waits on that file system); elsewhere each file and the folder are fsynced in turn.
fn sync_set(dir: &Path, files: &[String]) -> Result<(), OutputError> {
    #[cfg(target_os = "linux")]
    {
        let _ = files;
        let d = File::open(dir).map_err(io_at(dir))?;
        // SAFETY: syncfs takes a file descriptor, which `d` keeps open for the call.
        let rc = unsafe { libc::syncfs(std::os::fd::AsRawFd::as_raw_fd(&d)) };
        if rc == 0 {
            Ok(())
        } else {
            Err(io_at(dir)(io::Error::last_os_error()))
        }
    }
    #[cfg(not(target_os = "linux"))]
    {
        for name in files.iter().map(String::as_str).chain([MANIFEST]) {
            check_interrupt()?;
            let p = dir.join(name);
            File::open(&p)
                .and_then(|f| f.sync_all())
                .map_err(io_at(&p))?;
        }
        sync_dir(dir)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("pulloff-output-set-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut n: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        n.sort();
        n
    }

    fn set(target: &Path, files: &[(&str, &str)]) -> Committed {
        let s = OutputSet::begin(target).unwrap();
        for (name, text) in files {
            s.write(name, text.as_bytes()).unwrap();
        }
        s.commit().unwrap()
    }

    #[test]
    fn a_new_set_replaces_the_old_one_whole() {
        let root = scratch("replace");
        let out = root.join("out");
        let c = set(
            &out,
            &[("a.csv", "1"), ("b.csv", "2"), ("results.json", "{}")],
        );
        assert_eq!(c.files, ["a.csv", "b.csv", "results.json"]);
        assert_eq!(c.dir, fs::canonicalize(&out).unwrap());
        assert!(is_whole(&out));
        set(&out, &[("a.csv", "3"), ("results.json", "{\"new\": 1}")]);
        assert_eq!(names(&out), [MANIFEST, "a.csv", "results.json"]);
        assert_eq!(fs::read_to_string(out.join("a.csv")).unwrap(), "3");
        assert_eq!(names(&root), ["out"], "no staging folder left");
        fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn streamed_files_can_be_open_together() {
        let root = scratch("stream");
        let out = root.join("out");
        let s = OutputSet::begin(&out).unwrap();
        let mut a = s.create("a.txt").unwrap();
        let mut b = s.create("b.txt").unwrap();
        for i in 0..1000 {
            writeln!(a, "{i}").unwrap();
            writeln!(b, "{}", 2 * i).unwrap();
        }
        a.finish().unwrap();
        b.finish().unwrap();
        s.commit().unwrap();
        let text = fs::read_to_string(out.join("b.txt")).unwrap();
        assert_eq!(text.lines().count(), 1000);
        assert_eq!(text.lines().last(), Some("1998"));
        fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn a_folder_pulloff_did_not_write_is_refused_and_untouched() {
        let root = scratch("foreign");
        let out = root.join("out");
        fs::create_dir_all(&out).unwrap();
        fs::write(out.join("thesis.tex"), "mine").unwrap();
        let e = OutputSet::begin(&out).unwrap_err();
        assert!(matches!(e, OutputError::NotAnOutputSet { .. }), "{e}");
        assert!(e.is_refusal());
        assert!(e.to_string().contains("not a pulloff output folder"), "{e}");
        assert_eq!(names(&out), ["thesis.tex"]);
        assert_eq!(names(&root), ["out"]);
        // A file where the folder should be.
        let file = root.join("file");
        fs::write(&file, "x").unwrap();
        let e = OutputSet::begin(&file).unwrap_err();
        assert!(matches!(e, OutputError::NotADirectory { .. }), "{e}");
        fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn a_set_with_a_users_file_is_refused_and_untouched() {
        let root = scratch("extra");
        let out = root.join("out");
        set(&out, &[("a.csv", "1")]);
        fs::write(out.join("notes.txt"), "mine").unwrap();
        let e = OutputSet::begin(&out).unwrap_err();
        match &e {
            OutputError::ForeignFiles { files, .. } => assert_eq!(files, &["notes.txt"]),
            other => panic!("{other}"),
        }
        assert_eq!(names(&out), [MANIFEST, "a.csv", "notes.txt"]);
        // Also when the file arrives during the run: commit refuses and cleans up.
        fs::remove_file(out.join("notes.txt")).unwrap();
        let s = OutputSet::begin(&out).unwrap();
        s.write("b.csv", b"2").unwrap();
        fs::write(out.join("notes.txt"), "mine").unwrap();
        assert!(matches!(
            s.commit().unwrap_err(),
            OutputError::ForeignFiles { .. }
        ));
        assert_eq!(names(&out), [MANIFEST, "a.csv", "notes.txt"]);
        assert_eq!(names(&root), ["out"]);
        fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn an_empty_folder_is_replaced_and_a_link_followed() {
        let root = scratch("empty");
        let out = root.join("out");
        fs::create_dir_all(&out).unwrap();
        set(&out, &[("a.csv", "1")]);
        assert_eq!(names(&out), [MANIFEST, "a.csv"]);
        #[cfg(unix)]
        {
            let real = root.join("real");
            fs::create_dir_all(&real).unwrap();
            let link = root.join("link");
            std::os::unix::fs::symlink(&real, &link).unwrap();
            let c = set(&link, &[("b.csv", "2")]);
            assert_eq!(c.dir, fs::canonicalize(&real).unwrap());
            assert!(fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink());
            assert_eq!(names(&link), [MANIFEST, "b.csv"]);
        }
        fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn an_uncommitted_set_leaves_nothing() {
        let root = scratch("drop");
        let out = root.join("out");
        set(&out, &[("old.csv", "1")]);
        let s = OutputSet::begin(&out).unwrap();
        s.write("new.csv", b"2").unwrap();
        let mut half = s.create("half.csv").unwrap();
        half.write_all(b"3").unwrap();
        drop(half);
        assert!(matches!(
            s.commit().unwrap_err(),
            OutputError::Unfinished { name } if name == "half.csv"
        ));
        let s = OutputSet::begin(&out).unwrap();
        s.write("new.csv", b"2").unwrap();
        drop(s);
        assert_eq!(names(&root), ["out"]);
        assert_eq!(names(&out), [MANIFEST, "old.csv"]);
        fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn bad_names_are_refused() {
        let root = scratch("names");
        let s = OutputSet::begin(&root.join("out")).unwrap();
        for bad in ["", ".hidden", MANIFEST, "a/b", "../x", "..", "a\0b"] {
            assert!(
                matches!(s.create(bad), Err(OutputError::InvalidName { .. })),
                "{bad:?}"
            );
        }
        s.write("a.csv", b"1").unwrap();
        assert!(matches!(
            s.write("a.csv", b"2"),
            Err(OutputError::Duplicate { .. })
        ));
        drop(s);
        assert!(matches!(
            OutputSet::begin(Path::new("/")),
            Err(OutputError::InvalidTarget { .. })
        ));
        fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn leftovers_of_dead_runs_are_cleared_and_live_ones_kept() {
        let root = scratch("stale");
        let out = root.join("out");
        set(&out, &[("a.csv", "1")]);
        // pid_max is at most 2^22: this process cannot exist.
        let dead = 999_999_999u32;
        let stale = root.join(format!(".out.{STAGING}-{dead}-{:016x}", 7));
        fs::create_dir_all(&stale).unwrap();
        fs::write(stale.join("half.csv"), "1,2").unwrap();
        let live = root.join(format!(".out.{STAGING}-{}-{:016x}", std::process::id(), 8));
        fs::create_dir_all(&live).unwrap();
        let other = root.join(format!(".other.{STAGING}-{dead}-{:016x}", 9));
        fs::create_dir_all(&other).unwrap();
        let s = OutputSet::begin(&out).unwrap();
        assert!(!stale.exists());
        assert!(live.exists(), "a live process's folder is kept");
        assert!(other.exists(), "another target's folder is kept");
        drop(s);
        fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn an_old_set_left_aside_goes_back() {
        let root = scratch("aside");
        let out = root.join("out");
        set(&out, &[("a.csv", "1")]);
        let aside = root.join(format!(".out.{ASIDE}-{}-{:016x}", 999_999_999u32, 1));
        fs::rename(&out, &aside).unwrap();
        let s = OutputSet::begin(&out).unwrap();
        assert_eq!(names(&out), [MANIFEST, "a.csv"]);
        drop(s);
        assert_eq!(names(&root), ["out"]);
        fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn the_two_rename_fallback_replaces_whole() {
        let root = scratch("fallback");
        let out = root.join("out");
        set(&out, &[("a.csv", "1"), ("b.csv", "2")]);
        let mut s = OutputSet::begin(&out).unwrap();
        s.write("c.csv", b"3").unwrap();
        fs::write(
            s.dir().join(MANIFEST),
            br#"{"format": "pulloff-output-set", "version": 1, "files": ["c.csv"]}"#,
        )
        .unwrap();
        s.swap(false, &|| {}).unwrap();
        assert_eq!(names(&out), [MANIFEST, "c.csv"]);
        drop(s);
        assert_eq!(names(&root), ["out"], "the old set deleted");
        fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn a_file_arriving_just_before_the_swap_is_never_deleted() {
        for exchange in [true, false] {
            let root = scratch(&format!("race-{exchange}"));
            let out = root.join("out");
            set(&out, &[("a.csv", "1")]);
            let mut s = OutputSet::begin(&out).unwrap();
            s.write("b.csv", b"2").unwrap();
            let e = s
                .swap(exchange, &|| {
                    fs::write(out.join("notes.txt"), "mine").unwrap()
                })
                .unwrap_err();
            assert!(
                matches!(&e, OutputError::ForeignFiles { dir, files } if *dir == s.target && files == &["notes.txt"]),
                "{e}"
            );
            drop(s);
            assert_eq!(names(&out), [MANIFEST, "a.csv", "notes.txt"]);
            assert_eq!(names(&root), ["out"]);
            fs::remove_dir_all(&root).unwrap();
        }
    }

    #[test]
    fn a_deleted_set_loses_only_its_own_files() {
        let root = scratch("remove");
        let out = root.join("out");
        set(&out, &[("a.csv", "1")]);
        fs::write(out.join("notes.txt"), "mine").unwrap();
        remove_set(&out);
        assert_eq!(names(&out), ["notes.txt"]);
        // A manifest cannot reach outside its folder.
        fs::write(root.join("victim"), "x").unwrap();
        fs::write(
            out.join(MANIFEST),
            br#"{"format": "pulloff-output-set", "version": 1, "files": ["../victim"]}"#,
        )
        .unwrap();
        remove_set(&out);
        assert!(root.join("victim").exists());
        fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn an_aside_folder_with_a_users_file_is_kept_visible() {
        let root = scratch("kept");
        let out = root.join("out");
        set(&out, &[("a.csv", "1")]);
        fs::write(out.join("notes.txt"), "mine").unwrap();
        let aside = root.join(format!(".out.{ASIDE}-{}-{:016x}", 999_999_999u32, 2));
        fs::rename(&out, &aside).unwrap();
        drop(OutputSet::begin(&out).unwrap());
        let left = names(&root);
        assert_eq!(left.len(), 1, "{left:?}");
        assert!(left[0].starts_with("out.pulloff-kept-"), "{left:?}");
        assert_eq!(
            names(&root.join(&left[0])),
            [MANIFEST, "a.csv", "notes.txt"]
        );
        fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn leftover_names_are_parsed_strictly() {
        let r = "0123456789abcdef";
        assert_eq!(
            parse_leftover(&format!(".out.{STAGING}-42-{r}"), "out"),
            Some((Leftover::Staging, 42))
        );
        assert_eq!(
            parse_leftover(&format!(".out.{ASIDE}-42-{r}"), "out"),
            Some((Leftover::Aside, 42))
        );
        for bad in [
            format!(".out.{STAGING}-42-{r}x"),
            format!(".out.{STAGING}-x-{r}"),
            format!(".out.{STAGING}-0-{r}"),
            format!(".outer.{STAGING}-42-{r}"),
            format!("out.{STAGING}-42-{r}"),
            "results.json".into(),
        ] {
            assert_eq!(parse_leftover(&bad, "out"), None, "{bad}");
        }
    }

    #[test]
    fn concurrent_commits_leave_one_whole_set() {
        let root = scratch("concurrent");
        let out = root.join("out");
        for round in 0..10 {
            let handles: Vec<_> = (0..3)
                .map(|k| {
                    let out = out.clone();
                    std::thread::spawn(move || {
                        let s = OutputSet::begin(&out).unwrap();
                        for i in 0..=k + round % 3 {
                            s.write(&format!("t{k}_{i}.csv"), format!("{k}").as_bytes())
                                .unwrap();
                        }
                        s.commit().unwrap();
                    })
                })
                .collect();
            for h in handles {
                h.join().unwrap();
            }
            assert!(is_whole(&out), "round {round}: {:?}", names(&out));
            let files = names(&out);
            let k = &files[1][1..2];
            assert!(files[1..].iter().all(|f| f[1..2] == *k), "{files:?}");
            assert_eq!(names(&root), ["out"]);
        }
        fs::remove_dir_all(&root).unwrap();
    }
}
