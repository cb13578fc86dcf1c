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
//! Freed memory then has to stay with the process: otherwise every op still gets fresh pages,
//! which the kernel zeroes before handing them over (14% of an affordance training step's
//! samples under `perf`, in `clear_page_erms`, with huge pages on). So the tunables also fix
//! glibc's mmap threshold at its largest (32 MiB: smaller buffers come from the heap and are
//! reused) and raise its trim threshold past any heap this project grows (the heap is not
//! shrunk, so the next step reuses it). That cut an affordance step's page faults from 146k
//! to 17k over 12 steps and the step from 2.34 s to 2.02 s here. The cost: a process keeps its
//! peak heap until it exits, which for these binaries is about what it uses at any time anyway.
//!
//! glibc reads its tunables only when a process starts, so [`reexec_with_huge_pages`] starts the
//! binary again, in place, with the tunables added. `tograsp-train`, `tograsp-data` and the
//! bridge call it first thing: it helps inference as much (the lite pipeline on 1,024 candidates,
//! `bench-pipeline`: 1.08–1.37 s → 0.65–0.77 s here, with huge pages alone). The project forbids
//! `unsafe` code, which rules out the other way (an allocator that calls `madvise` itself). Where
//! huge pages are off (`/sys/kernel/mm/transparent_hugepage/enabled` = `never`) that tunable does
//! nothing, and on systems other than glibc's Linux nothing is done.

/// The tunables added: huge pages, buffers below 32 MiB from the heap, and a heap that is not
/// trimmed (16 GiB threshold).
pub const TUNABLES: [&str; 3] = [
    "glibc.malloc.hugetlb=1",
    "glibc.malloc.mmap_threshold=33554432",
    "glibc.malloc.trim_threshold=17179869184",
];

/// The environment variable glibc reads its tunables from.
pub const VAR: &str = "GLIBC_TUNABLES";

/// Set in the re-executed process, so that it never starts itself again (glibc drops
/// `GLIBC_TUNABLES` in some processes, setuid ones for example).
const DONE: &str = "TOGRASP_HUGEPAGES_REEXEC";

/// `GLIBC_TUNABLES` with [`TUNABLES`] added, given its current value; each one the current value
/// already names is left as the user set it. `None` when it names them all (nothing to add).
pub fn tunables_with_huge_pages(current: Option<&str>) -> Option<String> {
    let current = current.unwrap_or("");
    let name = |t: &str| t.split('=').next().unwrap_or(t).to_string();
    let set: Vec<String> = current.split(':').map(name).collect();
    let added: Vec<&str> = TUNABLES
        .iter()
        .copied()
        .filter(|t| !set.contains(&name(t)))
        .collect();
    if added.is_empty() {
        return None;
    }
    Some(
        std::iter::once(current)
            .filter(|c| !c.is_empty())
            .chain(added)
            .collect::<Vec<_>>()
            .join(":"),
    )
}

/// On glibc's Linux, unless `GLIBC_TUNABLES` already sets every one of [`TUNABLES`]: replace
/// this process with the same binary and arguments, the missing tunables added. Returns when
/// there is nothing to do or when the re-exec fails (the program then goes on as it is). Call
/// it first thing in `main`.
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
    fn the_tunables_are_added_unless_the_user_chose_them() {
        let all = TUNABLES.join(":");
        assert_eq!(tunables_with_huge_pages(None), Some(all.clone()));
        assert_eq!(tunables_with_huge_pages(Some("")), Some(all.clone()));
        assert_eq!(
            tunables_with_huge_pages(Some("glibc.malloc.arena_max=2")),
            Some(format!("glibc.malloc.arena_max=2:{all}"))
        );
        // The user's own setting of one is kept; the others are added.
        assert_eq!(
            tunables_with_huge_pages(Some("glibc.malloc.hugetlb=0")),
            Some(format!(
                "glibc.malloc.hugetlb=0:{}",
                TUNABLES[1..].join(":")
            ))
        );
        // A tunable whose name another's starts with is not taken for it.
        assert_eq!(
            tunables_with_huge_pages(Some("glibc.malloc.hugetlb_x=1")),
            Some(format!("glibc.malloc.hugetlb_x=1:{all}"))
        );
        assert_eq!(tunables_with_huge_pages(Some(&all)), None);
    }
}
