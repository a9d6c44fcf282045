//! The process's resident memory, read from Linux's `/proc/self/status`, for the run
//! report's peak-memory figures (peak bytes per stored photon, with photons that are also
//! ECS entities while they are cast).
//!
//! `VmHWM` is the peak resident set since the process started or since the peak was last
//! reset; writing `5` to `/proc/self/clear_refs` resets it (Linux ≥ 4.0,
//! Documentation/filesystems/proc.rst), so every run of a sweep measures its own peak.
//! Elsewhere (no procfs) every reading is `None` and the report leaves the figures out.

/// One reading of `/proc/self/status`, in bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ProcessMemory {
    /// Resident set now (`VmRSS`).
    pub rss: u64,
    /// Peak resident set since the last reset (`VmHWM`).
    pub peak_rss: u64,
}

/// Parses the `VmRSS` / `VmHWM` lines (`VmHWM:   123456 kB`) of a status file.
pub fn parse_status(text: &str) -> Option<ProcessMemory> {
    let field = |name: &str| -> Option<u64> {
        let line = text.lines().find(|l| l.starts_with(name))?;
        let kib: u64 = line[name.len()..].trim().trim_end_matches("kB").trim().parse().ok()?;
        Some(kib * 1024)
    };
    Some(ProcessMemory { rss: field("VmRSS:")?, peak_rss: field("VmHWM:")? })
}

/// The current reading, or `None` without procfs.
pub fn read() -> Option<ProcessMemory> {
    parse_status(&std::fs::read_to_string("/proc/self/status").ok()?)
}

/// Resets the peak to the current resident set, and returns the reading after the reset.
/// Where the reset is refused, the peak stays the process's lifetime peak; the returned
/// reading then has `peak_rss > rss` and callers know the peak may predate the run.
pub fn reset_peak() -> Option<ProcessMemory> {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
    read()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_status_lines() {
        let text = "Name:\tphotonlab\nVmPeak:\t  999 kB\nVmHWM:\t    2048 kB\nVmRSS:\t    1024 kB\n";
        assert_eq!(parse_status(text), Some(ProcessMemory { rss: 1024 * 1024, peak_rss: 2048 * 1024 }));
        assert_eq!(parse_status("Name: x\n"), None);
    }

    #[test]
    fn peak_sees_an_allocation() {
        let Some(before) = reset_peak() else { return }; // no procfs: nothing to check
        // Touch 64 MiB so it becomes resident, then free it: the peak must remember it.
        let mut v = vec![0u8; 64 << 20];
        for i in (0..v.len()).step_by(4096) {
            v[i] = 1;
        }
        std::hint::black_box(&v);
        // Other tests of this process allocate and free concurrently, so compare with the
        // RSS seen while the block is resident, not with the RSS at the reset.
        let during = read().expect("procfs was readable a moment ago");
        drop(v);
        let after = read().expect("procfs was readable a moment ago");
        assert!(during.rss >= 60 << 20, "64 MiB touched but RSS {}", during.rss);
        // VmHWM follows the per-thread RSS counters lazily (the kernel batches them), so it
        // may trail VmRSS by a few MiB.
        assert!(after.peak_rss + (8 << 20) >= during.rss, "peak {} below the RSS {} seen after the reset (start {})", after.peak_rss, during.rss, before.rss);
    }
}
