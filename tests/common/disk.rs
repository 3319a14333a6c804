//! A disk that really fills, for the tests of what a full disk does to a run.

use super::temp_dir;

/// A small tmpfs: a disk that really fills. Unmounted when dropped; `None` where mounting is
/// not allowed (the tests using it say they skip).
pub struct SmallDisk(pub std::path::PathBuf);

impl SmallDisk {
    pub fn mount(name: &str, kib: u32) -> Option<SmallDisk> {
        let dir = temp_dir(name).join("disk");
        std::fs::create_dir_all(&dir).unwrap();
        let ok = std::process::Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={kib}k"), "tmpfs"])
            .arg(&dir)
            .output()
            .is_ok_and(|o| o.status.success());
        if !ok {
            println!("skipped: cannot mount a tmpfs here (needs root)");
            return None;
        }
        Some(SmallDisk(dir))
    }

    /// Fills what is left with one file (removed to make room again).
    pub fn fill(&self) -> std::path::PathBuf {
        use std::io::Write;
        let path = self.0.join("filler");
        let mut f = std::fs::File::create(&path).unwrap();
        let block = vec![0u8; 4096];
        while f.write_all(&block).is_ok() {}
        let _ = f.flush();
        path
    }
}

impl Drop for SmallDisk {
    fn drop(&mut self) {
        let _ = std::process::Command::new("umount").arg(&self.0).output();
    }
}
