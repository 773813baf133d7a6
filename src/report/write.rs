//! Writing one file atomically (for `pulloff bench`): the file goes to a temporary name in the
//! same folder and is then renamed over the old one, so a reader never sees half a file. There
//! is no fsync: the file is whole or absent after an interruption, not necessarily durable
//! after a power loss. Scene outputs are written as whole sets instead (`output_set`).

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `contents` to `dir/name` atomically.
pub(crate) fn write_atomic(dir: &Path, name: &str, contents: &[u8]) -> std::io::Result<PathBuf> {
    let target = dir.join(name);
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(contents)?;
        fs::rename(&tmp, &target)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result.map(|_| target)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaces_the_old_file_and_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("pulloff-write-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        write_atomic(&dir, "a.txt", b"old").unwrap();
        write_atomic(&dir, "a.txt", b"new").unwrap();
        assert_eq!(fs::read_to_string(dir.join("a.txt")).unwrap(), "new");
        let names: Vec<_> = fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        assert_eq!(names, vec!["a.txt".to_string()]);
        fs::remove_dir_all(&dir).unwrap();
    }
}
