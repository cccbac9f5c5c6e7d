//! Atomic files and folders: written under a temporary name beside the
//! target, fsynced, and renamed into place only when complete.

use std::fs::{self, File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::error::{Result, io};

/// What a temporary output's name ends with: `out.parquet.mtdata-tmp`.
pub const TEMP_SUFFIX: &str = ".mtdata-tmp";

/// Where an old folder waits while its replacement is renamed in.
const OLD_SUFFIX: &str = ".mtdata-old";

/// The temporary path of `target`: its name with [`TEMP_SUFFIX`], beside it.
pub fn temp_path(target: &Path) -> PathBuf {
    with_suffix(target, TEMP_SUFFIX)
}

fn with_suffix(target: &Path, suffix: &str) -> PathBuf {
    let mut name = target
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_else(|| "output".into());
    name.push(suffix);
    target.with_file_name(name)
}

fn parent_of(target: &Path) -> &Path {
    match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Makes a rename durable: the folder's entry is on disk once this returns.
fn sync_dir(dir: &Path) -> Result<()> {
    File::open(dir)
        .and_then(|d| d.sync_all())
        .map_err(io("sync the folder", dir))
}

/// Removes what a killed earlier run left at `path` (file or folder).
fn remove_stale(path: &Path) -> Result<()> {
    match fs::symlink_metadata(path) {
        Ok(m) if m.is_dir() => fs::remove_dir_all(path).map_err(io("remove the stale", path)),
        Ok(_) => fs::remove_file(path).map_err(io("remove the stale", path)),
        Err(_) => Ok(()),
    }
}

/// A file written under its temporary name and renamed over the target by
/// [`AtomicFile::commit`]. Dropped without a commit (an error, a panic), it
/// removes the temporary file, and the target is untouched.
#[derive(Debug)]
pub struct AtomicFile {
    target: PathBuf,
    tmp: PathBuf,
    file: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Starts writing `target`. Missing parent folders are created; a stale
    /// temporary file of the same target is removed. The new file gets the
    /// umask's mode, or the mode of the file it will replace.
    pub fn create(target: &Path) -> Result<AtomicFile> {
        let parent = parent_of(target);
        fs::create_dir_all(parent).map_err(io("create the folder", parent))?;
        let tmp = temp_path(target);
        remove_stale(&tmp)?;
        let file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
            .map_err(io("create", target))?;
        if let Ok(meta) = fs::metadata(target) {
            file.set_permissions(meta.permissions())
                .map_err(io("set the permissions of", target))?;
        }
        Ok(AtomicFile {
            target: target.to_path_buf(),
            tmp,
            file: Some(BufWriter::new(file)),
        })
    }

    /// The file being written to, for errors and tests.
    pub fn temp_path(&self) -> &Path {
        &self.tmp
    }

    /// Flushes, fsyncs and renames the file into place, then fsyncs the folder.
    pub fn commit(mut self) -> Result<()> {
        let Some(writer) = self.file.take() else {
            return Ok(());
        };
        let file = writer
            .into_inner()
            .map_err(|e| io("write", &self.target)(e.into_error()))?;
        file.sync_all().map_err(io("sync", &self.target))?;
        drop(file);
        fs::rename(&self.tmp, &self.target).map_err(io("replace", &self.target))?;
        sync_dir(parent_of(&self.target))
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match &mut self.file {
            Some(f) => f.write(buf),
            None => Err(std::io::Error::other("the file was committed")),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        match &mut self.file {
            Some(f) => f.flush(),
            None => Ok(()),
        }
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.file.take().is_some() {
            let _ = fs::remove_file(&self.tmp);
        }
    }
}

/// Writes `bytes` to `target` atomically (see [`AtomicFile`]).
pub fn write_atomic(target: &Path, bytes: &[u8]) -> Result<()> {
    let mut file = AtomicFile::create(target)?;
    file.write_all(bytes).map_err(io("write", target))?;
    file.commit()
}

/// A folder built under its temporary name and renamed into place by
/// [`AtomicDir::commit`]; dropped without a commit, it is removed.
#[derive(Debug)]
pub struct AtomicDir {
    target: PathBuf,
    tmp: PathBuf,
    done: bool,
}

impl AtomicDir {
    /// Starts building `target` (a stale temporary folder of the same target
    /// is removed). Write the contents under [`AtomicDir::path`].
    pub fn create(target: &Path) -> Result<AtomicDir> {
        let parent = parent_of(target);
        fs::create_dir_all(parent).map_err(io("create the folder", parent))?;
        let tmp = temp_path(target);
        remove_stale(&tmp)?;
        remove_stale(&with_suffix(target, OLD_SUFFIX))?;
        fs::create_dir(&tmp).map_err(io("create", target))?;
        Ok(AtomicDir {
            target: target.to_path_buf(),
            tmp,
            done: false,
        })
    }

    /// The folder to write into.
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// Moves the finished folder into place. An existing target (which the
    /// caller has checked may be replaced) is moved aside first, put back if
    /// the move fails, and deleted after it.
    pub fn commit(mut self) -> Result<()> {
        let parent = parent_of(&self.target).to_path_buf();
        sync_tree(&self.tmp)?;
        if fs::symlink_metadata(&self.target).is_err() {
            fs::rename(&self.tmp, &self.target).map_err(io("create", &self.target))?;
            self.done = true;
            return sync_dir(&parent);
        }
        if let Ok(meta) = fs::metadata(&self.target) {
            fs::set_permissions(&self.tmp, meta.permissions())
                .map_err(io("set the permissions of", &self.target))?;
        }
        let old = with_suffix(&self.target, OLD_SUFFIX);
        fs::rename(&self.target, &old).map_err(io("move aside", &self.target))?;
        if let Err(error) = fs::rename(&self.tmp, &self.target) {
            let _ = fs::rename(&old, &self.target);
            return Err(io("replace", &self.target)(error));
        }
        self.done = true;
        sync_dir(&parent)?;
        fs::remove_dir_all(&old).map_err(io("remove the replaced", &old))
    }
}

/// Fsyncs every file of a finished folder (and the folders), so that the
/// rename publishes complete contents.
fn sync_tree(dir: &Path) -> Result<()> {
    for entry in fs::read_dir(dir).map_err(io("read", dir))? {
        let path = entry.map_err(io("read", dir))?.path();
        let meta = fs::symlink_metadata(&path).map_err(io("read", &path))?;
        if meta.is_dir() {
            sync_tree(&path)?;
        } else if meta.is_file() {
            File::open(&path)
                .and_then(|f| f.sync_all())
                .map_err(io("sync", &path))?;
        }
    }
    sync_dir(dir)
}

impl Drop for AtomicDir {
    fn drop(&mut self) {
        if !self.done {
            let _ = fs::remove_dir_all(&self.tmp);
        }
    }
}
