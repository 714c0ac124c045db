//! An output folder that appears whole or not at all: everything is written into a hidden
//! sibling folder, which [`OutputDir::commit`] renames into place (replacing an older run's
//! folder). Dropped without commit (an error, a panic, Ctrl-C unwinding), the partial folder is
//! removed, so a failed run leaves nothing behind.

use crate::{ErrorKind, Result};
use std::path::{Path, PathBuf};

fn file_error(action: &'static str, path: &Path) -> impl FnOnce(std::io::Error) -> ErrorKind {
    let path = path.to_path_buf();
    move |source| ErrorKind::File {
        action,
        path,
        source,
    }
}

/// A folder being written.
#[derive(Debug)]
pub struct OutputDir {
    target: PathBuf,
    partial: PathBuf,
    committed: bool,
}

impl OutputDir {
    /// Starts writing the folder `target`.
    pub fn create(target: &Path) -> Result<Self> {
        let name = target
            .file_name()
            .ok_or_else(|| ErrorKind::Unnamed(target.to_path_buf()))?
            .to_string_lossy()
            .into_owned();
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if target.exists() && !target.is_dir() {
            return Err(ErrorKind::NotAFolder(target.to_path_buf()).into());
        }
        std::fs::create_dir_all(&parent).map_err(file_error("create", &parent))?;
        let partial = parent.join(format!(".{name}.partial-{}", std::process::id()));
        if partial.exists() {
            std::fs::remove_dir_all(&partial).ok();
        }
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

    /// Moves the finished folder into place.
    pub fn commit(mut self) -> Result<PathBuf> {
        if self.target.exists() {
            let old = self.partial.with_extension("old");
            std::fs::rename(&self.target, &old).map_err(file_error("replace", &self.target))?;
            std::fs::remove_dir_all(&old).ok();
        }
        std::fs::rename(&self.partial, &self.target)
            .map_err(file_error("move output into", &self.target))?;
        self.committed = true;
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

    #[test]
    fn an_uncommitted_folder_leaves_nothing_and_a_committed_one_replaces_the_old() {
        let root = std::env::temp_dir().join(format!("wd-out-{}", std::process::id()));
        std::fs::create_dir_all(&root).unwrap();
        let target = root.join("run");
        {
            let out = OutputDir::create(&target).unwrap();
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
}
