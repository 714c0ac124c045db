//! Outputs that appear whole or not at all, for every command that writes a folder or a file
//! (`simulate`, `diagnose`, `paper`, `campaign`, `campaign merge`, `calibrate --out`,
//! `analyze --out`, `fmu`, `soak`).
//!
//! Everything is written into a temporary sibling of the target in the same parent folder,
//! `<target>.tmp-<pid>`, which is renamed into place only when complete ([`OutputDir::commit`],
//! [`write_file`]). An existing target is replaced in three steps: the old one is renamed
//! away (`<target>.tmp-<pid>.old`), the new one renamed in, the old one removed; if the second
//! rename fails, the old one is put back. On an error (a full disk, a failed writer) the
//! temporary is removed: dropped without commit, an [`OutputDir`] removes its folder, so the
//! target holds either the previous output, untouched, or the complete new one.
//!
//! A process that is killed (SIGKILL, Ctrl-C without unwinding, a power cut) cannot clean up:
//! it leaves only its `<target>.tmp-<pid>` sibling, never a half-written target. The next run
//! writing the same target removes such stale siblings ([`clean_stale`]): those of its own pid
//! and those whose process no longer exists (Linux: no `/proc/<pid>`; without a `/proc`, every
//! other pid counts as gone). A sibling of a process still running is left to it.

use crate::{ErrorKind, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

fn file_error(action: &'static str, path: &Path) -> impl FnOnce(std::io::Error) -> ErrorKind {
    let path = path.to_path_buf();
    move |source| ErrorKind::File {
        action,
        path,
        source,
    }
}

/// The parent folder and the file name of an output path.
fn split(target: &Path) -> Result<(PathBuf, String)> {
    let name = target
        .file_name()
        .ok_or_else(|| ErrorKind::Unnamed(target.to_path_buf()))?
        .to_string_lossy()
        .into_owned();
    let parent = match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    Ok((parent, name))
}

/// The temporary sibling of `target` that this process writes, `<target>.tmp-<pid>`.
pub fn temporary(target: &Path) -> Result<PathBuf> {
    let (parent, name) = split(target)?;
    Ok(parent.join(format!("{name}.tmp-{}", std::process::id())))
}

/// Whether the process `pid` still exists (Linux: `/proc/<pid>`; elsewhere unknown: `false`).
fn alive(pid: u32) -> bool {
    Path::new("/proc/self").exists() && Path::new("/proc").join(pid.to_string()).exists()
}

/// The pid of a temporary sibling's name `<name>.tmp-<pid>[.old]`, if it is one of `name`'s.
fn sibling_pid(entry: &str, name: &str) -> Option<u32> {
    let rest = entry.strip_prefix(name)?.strip_prefix(".tmp-")?;
    let rest = rest.strip_suffix(".old").unwrap_or(rest);
    if rest.is_empty() || !rest.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    rest.parse().ok()
}

/// Removes the stale temporary siblings of `target` (`<target>.tmp-<pid>`, `.tmp-<pid>.old`)
/// left by killed runs: those of this process and of processes that no longer exist. Returns
/// what it removed. A parent folder that cannot be listed has nothing to clean.
pub fn clean_stale(target: &Path) -> Result<Vec<PathBuf>> {
    let (parent, name) = split(target)?;
    let Ok(entries) = std::fs::read_dir(&parent) else {
        return Ok(Vec::new());
    };
    let own = std::process::id();
    let mut removed = Vec::new();
    for entry in entries.flatten() {
        let entry_name = entry.file_name();
        let Some(pid) = sibling_pid(&entry_name.to_string_lossy(), &name) else {
            continue;
        };
        if pid != own && alive(pid) {
            continue;
        }
        let path = entry.path();
        let gone = if path.is_dir() && !path.is_symlink() {
            std::fs::remove_dir_all(&path)
        } else {
            std::fs::remove_file(&path)
        };
        gone.map_err(file_error("remove the stale", &path))?;
        removed.push(path);
    }
    Ok(removed)
}

/// Writes `bytes` to `path` (a file inside an output folder being written), naming the file in
/// the error (a full disk: `cannot write OUT.tmp-PID/diagnosis.json: No space left on device`).
pub fn write_in(path: &Path, bytes: impl AsRef<[u8]>) -> Result<()> {
    std::fs::write(path, bytes).map_err(file_error("write", path))?;
    Ok(())
}

/// Creates the folder `path` (and its parents) inside an output folder being written.
pub fn create_dir_in(path: &Path) -> Result<()> {
    std::fs::create_dir_all(path).map_err(file_error("create", path))?;
    Ok(())
}

/// Copies the file `from` to `to` inside an output folder being written, naming both.
pub fn copy_in(from: &Path, to: &Path) -> Result<()> {
    std::fs::copy(from, to).map_err(file_error("copy into", to))?;
    Ok(())
}

/// Writes the file `target` whole or not at all: into `<target>.tmp-<pid>`, synced, then
/// renamed over `target` (a rename replaces a file atomically). On an error the temporary is
/// removed and the error names `target`.
pub fn write_file(target: &Path, bytes: &[u8]) -> Result<PathBuf> {
    if target.is_dir() {
        return Err(ErrorKind::File {
            action: "write",
            path: target.to_path_buf(),
            source: std::io::Error::new(std::io::ErrorKind::IsADirectory, "is a folder"),
        }
        .into());
    }
    let (parent, _) = split(target)?;
    std::fs::create_dir_all(&parent).map_err(file_error("create", &parent))?;
    clean_stale(target)?;
    let tmp = temporary(target)?;
    let written = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()
    })();
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(file_error("write", target)(e).into());
    }
    if let Err(e) = std::fs::rename(&tmp, target) {
        let _ = std::fs::remove_file(&tmp);
        return Err(file_error("replace", target)(e).into());
    }
    Ok(target.to_path_buf())
}

/// A folder being written.
#[derive(Debug)]
pub struct OutputDir {
    target: PathBuf,
    partial: PathBuf,
    committed: bool,
}

impl OutputDir {
    /// Starts writing the folder `target`: removes stale temporary siblings of it
    /// ([`clean_stale`]) and creates `<target>.tmp-<pid>`.
    pub fn create(target: &Path) -> Result<Self> {
        if target.exists() && !target.is_dir() {
            return Err(ErrorKind::NotAFolder(target.to_path_buf()).into());
        }
        let (parent, _) = split(target)?;
        std::fs::create_dir_all(&parent).map_err(file_error("create", &parent))?;
        clean_stale(target)?;
        let partial = temporary(target)?;
        std::fs::create_dir(&partial).map_err(file_error("create", &partial))?;
        Ok(OutputDir {
            target: target.to_path_buf(),
            partial,
            committed: false,
        })
    }

    /// Where to write files now.
    pub fn path(&self) -> &Path {
        &self.partial
    }

    /// The final folder.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Moves the finished folder into place: an existing target is renamed away, the new
    /// folder renamed in, the old one removed; if the new one cannot be moved in, the old one
    /// is put back and the new one removed (by drop).
    pub fn commit(mut self) -> Result<PathBuf> {
        let old = self.partial.with_file_name(format!(
            "{}.old",
            self.partial
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default()
        ));
        let replaced = self.target.exists();
        if replaced {
            std::fs::rename(&self.target, &old).map_err(file_error("replace", &self.target))?;
        }
        if let Err(e) = std::fs::rename(&self.partial, &self.target) {
            if replaced {
                let _ = std::fs::rename(&old, &self.target);
            }
            return Err(file_error("move output into", &self.target)(e).into());
        }
        self.committed = true;
        if replaced {
            std::fs::remove_dir_all(&old).ok();
        }
        Ok(self.target.clone())
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if !self.committed {
            std::fs::remove_dir_all(&self.partial).ok();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn root(tag: &str) -> PathBuf {
        let root = std::env::temp_dir().join(format!("wd-out-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        std::fs::create_dir_all(&root).unwrap();
        root
    }

    #[test]
    fn an_uncommitted_folder_leaves_nothing_and_a_committed_one_replaces_the_old() {
        let root = root("dir");
        let target = root.join("run");
        {
            let out = OutputDir::create(&target).unwrap();
            assert_eq!(
                out.path(),
                root.join(format!("run.tmp-{}", std::process::id()))
            );
            std::fs::write(out.path().join("a.txt"), "x").unwrap();
        }
        assert!(!target.exists());
        assert_eq!(std::fs::read_dir(&root).unwrap().count(), 0);
        for content in ["first", "second"] {
            let out = OutputDir::create(&target).unwrap();
            std::fs::write(out.path().join("a.txt"), content).unwrap();
            out.commit().unwrap();
        }
        assert_eq!(
            std::fs::read_to_string(target.join("a.txt")).unwrap(),
            "second"
        );
        assert_eq!(std::fs::read_dir(&root).unwrap().count(), 1);
        std::fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn stale_siblings_of_dead_processes_are_removed_and_live_ones_kept() {
        let root = root("stale");
        let target = root.join("run");
        // A pid above the kernel's maximum (4194304) cannot be alive.
        let dead = root.join("run.tmp-4999999");
        let dead_old = root.join("run.tmp-4999998.old");
        let own = root.join(format!("run.tmp-{}", std::process::id()));
        let other_name = root.join("runner.tmp-4999999");
        let not_ours = root.join("run.tmp-x1");
        for d in [&dead, &dead_old, &own, &other_name, &not_ours] {
            std::fs::create_dir_all(d.join("half")).unwrap();
        }
        // pid 1 always exists on Linux: its sibling is another run's, in progress.
        let live = root.join("run.tmp-1");
        std::fs::write(&live, "in progress").unwrap();
        let removed = clean_stale(&target).unwrap();
        assert_eq!(removed.len(), 3, "{removed:?}");
        for d in [&dead, &dead_old] {
            assert!(!d.exists());
        }
        for d in [&other_name, &not_ours] {
            assert!(d.exists(), "{}", d.display());
        }
        assert_eq!(live.exists(), Path::new("/proc/self").exists());
        // A new folder cleans before it starts, and the commit leaves no sibling of its own.
        let out = OutputDir::create(&target).unwrap();
        std::fs::write(out.path().join("a"), "a").unwrap();
        out.commit().unwrap();
        assert!(target.join("a").is_file());
        std::fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn a_file_is_replaced_whole_and_a_folder_in_its_way_is_an_error_naming_it() {
        let root = root("file");
        let target = root.join("cal.toml");
        write_file(&target, b"one").unwrap();
        write_file(&target, b"two").unwrap();
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "two");
        assert_eq!(std::fs::read_dir(&root).unwrap().count(), 1);
        let dir = root.join("d");
        std::fs::create_dir(&dir).unwrap();
        let e = write_file(&dir, b"x").unwrap_err().to_string();
        assert!(e.contains(&dir.display().to_string()), "{e}");
        let e = OutputDir::create(&target).unwrap_err().to_string();
        assert!(e.contains("cal.toml"), "{e}");
        std::fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn sibling_names_are_parsed_strictly() {
        assert_eq!(sibling_pid("run.tmp-12", "run"), Some(12));
        assert_eq!(sibling_pid("run.tmp-12.old", "run"), Some(12));
        assert_eq!(sibling_pid("run.tmp-", "run"), None);
        assert_eq!(sibling_pid("run.tmp-12a", "run"), None);
        assert_eq!(sibling_pid("run2.tmp-12", "run"), None);
        assert_eq!(sibling_pid("run", "run"), None);
    }
}
