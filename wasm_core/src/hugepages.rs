//! Transparent huge pages for glibc's malloc, which the binaries turn on for themselves.
//!
//! burn's flex backend allocates a fresh buffer for nearly every tensor op. The large ones (an
//! affordance batch's EdgeConv features are 67 MB) are above glibc's mmap threshold, so each one
//! is a fresh `mmap`, given back with `munmap`, and every op faults in and zeroes its memory
//! 4 KiB at a time. With `GLIBC_TUNABLES=glibc.malloc.hugetlb=1`, glibc marks such mappings
//! `MADV_HUGEPAGE` and the kernel backs them with 2 MiB pages: 512 times fewer faults. On this
//! 2-core machine an affordance training step (`--streams edge,mhsa`, one thread, another run
//! beside it) took 2.0 s instead of 3.5 s.
//!
//! glibc reads its tunables only when a process starts, so [`reexec_with_huge_pages`] starts the
//! binary again, in place, with the tunable added. `tograsp-train`, `tograsp-data` and the
//! bridge call it first thing: it helps inference as much (the lite pipeline on 1,024 candidates,
//! `bench-pipeline`: 1.08–1.37 s → 0.65–0.77 s here). The project forbids `unsafe` code, which rules
//! out the other way (an allocator that calls `madvise` itself). Where huge pages are off
//! (`/sys/kernel/mm/transparent_hugepage/enabled` = `never`) the tunable does nothing, and on
//! systems other than glibc's Linux nothing is done.

/// The tunable that turns huge pages on.
pub const TUNABLE: &str = "glibc.malloc.hugetlb=1";

/// The environment variable glibc reads its tunables from.
pub const VAR: &str = "GLIBC_TUNABLES";

/// Set in the re-executed process, so that it never starts itself again (glibc drops
/// `GLIBC_TUNABLES` in some processes, setuid ones for example).
const DONE: &str = "TOGRASP_HUGEPAGES_REEXEC";

/// `GLIBC_TUNABLES` with huge pages turned on, given its current value; `None` when it already
/// says something about `glibc.malloc.hugetlb` (the user's choice is kept).
pub fn tunables_with_huge_pages(current: Option<&str>) -> Option<String> {
    match current {
        Some(c) if c.contains("glibc.malloc.hugetlb") => None,
        Some(c) if !c.is_empty() => Some(format!("{c}:{TUNABLE}")),
        _ => Some(TUNABLE.to_string()),
    }
}

/// On glibc's Linux, unless `GLIBC_TUNABLES` already sets `glibc.malloc.hugetlb`: replace this
/// process with the same binary and arguments, huge pages turned on. Returns when there is
/// nothing to do or when the re-exec fails (the program then goes on as it is). Call it first
/// thing in `main`.
pub fn reexec_with_huge_pages() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        use std::os::unix::process::CommandExt;
        if std::env::var_os(DONE).is_some() {
            return;
        }
        let current = std::env::var(VAR).ok();
        let Some(value) = tunables_with_huge_pages(current.as_deref()) else {
            return;
        };
        let Ok(exe) = std::env::current_exe() else {
            return;
        };
        // `exec` returns only on failure.
        let _ = std::process::Command::new(exe)
            .args(std::env::args_os().skip(1))
            .env(VAR, value)
            .env(DONE, "1")
            .exec();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn huge_pages_are_added_to_the_tunables_unless_the_user_chose() {
        assert_eq!(tunables_with_huge_pages(None).as_deref(), Some(TUNABLE));
        assert_eq!(tunables_with_huge_pages(Some("")).as_deref(), Some(TUNABLE));
        assert_eq!(
            tunables_with_huge_pages(Some("glibc.malloc.arena_max=2")).as_deref(),
            Some("glibc.malloc.arena_max=2:glibc.malloc.hugetlb=1")
        );
        assert_eq!(
            tunables_with_huge_pages(Some("glibc.malloc.hugetlb=0")),
            None
        );
        assert_eq!(tunables_with_huge_pages(Some(TUNABLE)), None);
    }
}
