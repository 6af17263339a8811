//! What a killed run left behind: staging directories (`.pioneer-arm-staging-PID-N`) and
//! temporary files (`.pioneer-arm-PID-N.tmp`) of processes that are gone. A run that
//! stages in a directory, or puts files in one, removes them there first.

use std::fs;
use std::path::Path;
use std::time::{Duration, SystemTime};

/// The process id in the name of a staging directory or temporary file of this crate.
fn owner(name: &str) -> Option<u32> {
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    let rest = name
        .strip_prefix(".pioneer-arm-staging-")
        .or_else(|| name.strip_prefix(".pioneer-arm-")?.strip_suffix(".tmp"))?;
    let (pid, n) = rest.split_once('-')?;
    (digits(pid) && digits(n)).then(|| pid.parse().ok())?
}

/// Whether the process `pid` is gone since `mtime` (when its file was last changed): no
/// such process, or one that started after `mtime` (the id was reused).
fn gone(pid: u32, mtime: SystemTime) -> bool {
    if pid == std::process::id() {
        return false;
    }
    let proc_dir = Path::new("/proc").join(pid.to_string());
    if !Path::new("/proc/self").exists() {
        // No /proc to ask: nothing can be known, nothing is removed.
        return false;
    }
    if fs::symlink_metadata(&proc_dir).is_err() {
        return true;
    }
    started(pid).is_some_and(|t| t > mtime)
}

/// When the process `pid` started: its start in clock ticks after boot
/// (`/proc/PID/stat`, field 22) over the boot time (`/proc/stat`, `btime`). The boot time
/// is in whole seconds, rounded down, so this is never later than the real start: a
/// process is never taken to have started after a file it made.
fn started(pid: u32) -> Option<SystemTime> {
    let stat = fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name (field 2) is in parentheses and may hold spaces: count after it.
    let after = stat.rsplit_once(')')?.1;
    let ticks: u64 = after.split_whitespace().nth(19)?.parse().ok()?;
    let boot: u64 = fs::read_to_string("/proc/stat")
        .ok()?
        .lines()
        .find_map(|l| l.strip_prefix("btime ")?.trim().parse().ok())?;
    // USER_HZ, the unit of /proc's clock ticks, is 100 on Linux's common ABIs.
    const TICKS_PER_S: u64 = 100;
    let since_boot = Duration::from_millis(ticks.checked_mul(1000)? / TICKS_PER_S);
    SystemTime::UNIX_EPOCH
        .checked_add(Duration::from_secs(boot))?
        .checked_add(since_boot)
}

/// Removes, in `dir`, the staging directories and temporary files of this crate whose
/// process is gone; returns how many. Errors are ignored: what cannot be removed is
/// left for another run.
pub fn sweep(dir: &Path) -> usize {
    let Ok(entries) = fs::read_dir(dir) else {
        return 0;
    };
    let mut removed = 0;
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(pid) = name.to_str().and_then(owner) else {
            continue;
        };
        let Ok(meta) = e.path().symlink_metadata() else {
            continue;
        };
        let Ok(mtime) = meta.modified() else {
            continue;
        };
        if !gone(pid, mtime) {
            continue;
        }
        let done = if meta.is_dir() {
            fs::remove_dir_all(e.path())
        } else {
            fs::remove_file(e.path())
        };
        removed += usize::from(done.is_ok());
    }
    removed
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // test code: a panic is a test failure

    use super::*;

    #[test]
    fn names_of_this_crate_give_their_process() {
        assert_eq!(owner(".pioneer-arm-staging-123-4"), Some(123));
        assert_eq!(owner(".pioneer-arm-123-4.tmp"), Some(123));
        for other in [
            ".pioneer-arm-staging-123",
            ".pioneer-arm-staging-12x-4",
            ".pioneer-arm-123-4.tmpx",
            "pioneer-arm-123-4.tmp",
            ".pioneer-arm-staging--4",
        ] {
            assert_eq!(owner(other), None, "{other}");
        }
    }

    #[test]
    fn only_what_a_gone_process_left_is_removed() {
        let dir = std::env::temp_dir().join(format!("output-sweep-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        // Above the kernel's largest process id (2^22): no such process.
        let dead = 4_194_305;
        let mine = std::process::id();
        fs::create_dir_all(dir.join(format!(".pioneer-arm-staging-{dead}-0/x"))).unwrap();
        fs::write(dir.join(format!(".pioneer-arm-{dead}-1.tmp")), b"t").unwrap();
        fs::create_dir(dir.join(format!(".pioneer-arm-staging-{mine}-99"))).unwrap();
        fs::write(dir.join(format!(".pioneer-arm-{mine}-98.tmp")), b"t").unwrap();
        // Process 1 started before this file was made: it is kept.
        fs::create_dir(dir.join(".pioneer-arm-staging-1-0")).unwrap();
        fs::write(dir.join("keep.csv"), b"k").unwrap();
        assert_eq!(sweep(&dir), 2);
        let mut left: Vec<String> = fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        let mut want = vec![
            ".pioneer-arm-staging-1-0".to_string(),
            format!(".pioneer-arm-staging-{mine}-99"),
            format!(".pioneer-arm-{mine}-98.tmp"),
            "keep.csv".to_string(),
        ];
        want.sort();
        assert_eq!(left, want);
        // A process that started after the file was last changed has reused the id.
        assert!(gone(1, SystemTime::UNIX_EPOCH));
        fs::remove_dir_all(&dir).unwrap();
    }
}
