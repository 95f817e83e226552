//! How much memory the process can still have, so that a file or a count that would need far
//! more is refused with a message rather than aborted on (or killed for) part way.

/// The bytes this process can still have: what the system has available (its swap with it),
/// what is left under the memory limit of its control group (a container's), and what is left
/// under its address-space limit where one is set (`ulimit -v`), the smallest of those that
/// can be had. `None` where the platform tells none of them.
pub fn memory_free() -> Option<u64> {
    #[cfg(target_os = "linux")]
    {
        // A kernel before 3.14 has no MemAvailable, a sandbox may have no /proc.
        let info = std::fs::read_to_string("/proc/meminfo").unwrap_or_default();
        let system = kib(&info, "MemAvailable:")
            .map(|m| m.saturating_add(kib(&info, "SwapFree:").unwrap_or(0)));
        let swap_free = kib(&info, "SwapFree:").unwrap_or(0);
        let group = std::fs::read_to_string("/proc/self/cgroup")
            .ok()
            .and_then(|m| cgroup_room(std::path::Path::new("/sys/fs/cgroup"), &m, swap_free));
        [system, group, address_space_left()]
            .into_iter()
            .flatten()
            .min()
    }
    #[cfg(not(target_os = "linux"))]
    None
}

/// What is left under the address-space limit (`ulimit -v`), where one is set.
pub fn address_space_left() -> Option<u64> {
    #[cfg(target_os = "linux")]
    {
        let mut limit = libc::rlimit {
            rlim_cur: 0,
            rlim_max: 0,
        };
        // SAFETY: getrlimit only writes the struct it is given.
        let limited = unsafe { libc::getrlimit(libc::RLIMIT_AS, &mut limit) } == 0
            && limit.rlim_cur != libc::RLIM_INFINITY;
        if !limited {
            return None;
        }
        let status = std::fs::read_to_string("/proc/self/status").ok()?;
        Some(limit.rlim_cur.saturating_sub(kib(&status, "VmSize:")?))
    }
    #[cfg(not(target_os = "linux"))]
    None
}

/// Where `least` bytes are more than [`memory_free`]: the two as a message says them, in MiB
/// under a GiB, to as many decimals as tell them apart.
pub fn short_of_memory(least: u64) -> Option<(String, String)> {
    let free = memory_free()?;
    (least > free).then(|| sizes_apart(least, free))
}

/// `a` and `b` bytes in GiB (MiB where the larger is under one), both in the same unit (a value
/// just under a GiB read `1024.0 MiB` beside `1.0 GiB`), with the fewest decimals (up to three)
/// at which the two read differently.
fn sizes_apart(a: u64, b: u64) -> (String, String) {
    let (unit, size) = if a.max(b) < 1 << 30 {
        ("MiB", 1u64 << 20)
    } else {
        ("GiB", 1 << 30)
    };
    let say =
        |bytes: u64, decimals: usize| format!("{:.*} {unit}", decimals, bytes as f64 / size as f64);
    let (mut x, mut y) = (say(a, 1), say(b, 1));
    for decimals in 2..=3 {
        if x != y {
            break;
        }
        (x, y) = (say(a, decimals), say(b, decimals));
    }
    (x, y)
}

/// The figure of line `name` (`MemAvailable:   24128044 kB`) of a /proc file, in bytes.
#[cfg(target_os = "linux")]
fn kib(text: &str, name: &str) -> Option<u64> {
    text.lines().find_map(|l| {
        let kb = l.strip_prefix(name)?.trim().strip_suffix("kB")?;
        kb.trim()
            .parse::<u64>()
            .ok()
            .map(|k| k.saturating_mul(1024))
    })
}

/// What is left under the memory limits of the control group (v2) that `membership` (the text
/// of /proc/self/cgroup) names under the hierarchy mounted at `root`, and of every group above
/// it: the tightest memory room, and the tightest swap room, no more than the system's
/// `swap_free`. `None` where no group limits memory, or the hierarchy is v1 (not read). Inside
/// a container the group is often `/`, the container's own, at the mount's root.
#[cfg(any(target_os = "linux", test))]
fn cgroup_room(root: &std::path::Path, membership: &str, swap_free: u64) -> Option<u64> {
    let own = membership.lines().find_map(|l| l.strip_prefix("0::"))?;
    // A group outside this process's cgroup namespace is shown with `..`: not under the mount.
    let own = std::path::Path::new(own.trim().trim_start_matches('/'));
    if own
        .components()
        .any(|c| c == std::path::Component::ParentDir)
    {
        return None;
    }
    let mut dir = root.join(own);
    let (mut memory, mut swap): (Option<u64>, u64) = (None, swap_free);
    loop {
        let (m, s) = group_room(&dir);
        if let Some(m) = m {
            memory = Some(memory.map_or(m, |t| t.min(m)));
        }
        swap = s.map_or(swap, |s| swap.min(s));
        if dir == root || !dir.pop() || !dir.starts_with(root) {
            return memory.map(|m| m.saturating_add(swap));
        }
    }
}

/// What is left under one group's `memory.max`, its page cache counted as free (the kernel
/// takes it back before it kills), and under its `memory.swap.max`; `None` for either without
/// a limit.
#[cfg(any(target_os = "linux", test))]
fn group_room(dir: &std::path::Path) -> (Option<u64>, Option<u64>) {
    let read = |name: &str| std::fs::read_to_string(dir.join(name)).ok();
    let number = |name: &str| read(name)?.trim().parse::<u64>().ok();
    let memory = number("memory.max").map(|max| {
        let stat = read("memory.stat").unwrap_or_default();
        let cache = stat.lines().find_map(|l| {
            let (key, value) = l.split_once(' ')?;
            (key == "file").then(|| value.trim().parse::<u64>().ok())?
        });
        let used = number("memory.current")
            .unwrap_or(0)
            .saturating_sub(cache.unwrap_or(0));
        max.saturating_sub(used)
    });
    let swap = number("memory.swap.max")
        .map(|max| max.saturating_sub(number("memory.swap.current").unwrap_or(0)));
    (memory, swap)
}

#[cfg(test)]
mod tests {
    use super::{cgroup_room, sizes_apart};
    use std::path::{Path, PathBuf};

    /// Sizes are said in one unit, MiB where both are under a GiB, and with decimals enough to
    /// tell them apart (up to three): 0.5 against 0.5 GiB read as the need no more than what
    /// there is, and 1.0 GiB against 1024.0 MiB the same.
    #[test]
    fn sizes_read_apart() {
        let s = |a, b| {
            let (x, y) = sizes_apart(a, b);
            format!("{x} / {y}")
        };
        assert_eq!(s(5 << 30, 3 << 30), "5.0 GiB / 3.0 GiB");
        assert_eq!(s(500 << 20, 300 << 20), "500.0 MiB / 300.0 MiB");
        assert_eq!(s(3 << 30, 500 << 20), "3.0 GiB / 0.5 GiB");
        assert_eq!(s(1 << 30, (1 << 30) - (1 << 10)), "1.000 GiB / 1.000 GiB");
        assert_eq!(s(1 << 30, (1 << 30) - (1 << 22)), "1.000 GiB / 0.996 GiB");
        assert_eq!(s((1 << 30) + (1 << 24), 1 << 30), "1.02 GiB / 1.00 GiB");
        assert_eq!(s((1 << 30) + (1 << 20), 1 << 30), "1.001 GiB / 1.000 GiB");
        assert_eq!(s((1 << 30) + 1, 1 << 30), "1.000 GiB / 1.000 GiB");
    }

    /// A fresh folder standing for the cgroup mount, with `files` (path, text) in it.
    fn hierarchy(name: &str, files: &[(&str, &str)]) -> PathBuf {
        let root =
            std::env::temp_dir().join(format!("meshseg-cgroup-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        for (path, text) in files {
            let file = root.join(path);
            std::fs::create_dir_all(file.parent().unwrap_or(Path::new("."))).expect("dir");
            std::fs::write(file, text).expect("write");
        }
        root
    }

    const GIB: u64 = 1 << 30;

    #[test]
    fn a_groups_limit_less_its_use_and_no_more_than_its_parents() {
        // The process's group: 4 GiB, 3 GiB used of which 1 GiB page cache, no swap.
        let mut files = vec![
            ("app/job/memory.max", "4294967296\n".to_string()),
            ("app/job/memory.current", "3221225472\n".to_string()),
            (
                "app/job/memory.stat",
                "anon 2147483648\nfile 1073741824\n".to_string(),
            ),
            ("app/job/memory.swap.max", "0\n".to_string()),
        ];
        let membership = "0::/app/job\n";
        let own = |files: &[(&str, String)], name| {
            let files: Vec<(&str, &str)> = files.iter().map(|(p, t)| (*p, t.as_str())).collect();
            cgroup_room(&hierarchy(name, &files), membership, 4 * GIB)
        };
        assert_eq!(own(&files, "own"), Some(2 * GIB));
        // A parent with a tighter room bounds it; one without a limit ("max") does not.
        files.push(("app/memory.max", "max\n".to_string()));
        files.push(("app/memory.current", "0\n".to_string()));
        assert_eq!(own(&files, "unlimited-parent"), Some(2 * GIB));
        files.push(("memory.max", (5 * GIB).to_string()));
        files.push(("memory.current", (4 * GIB).to_string()));
        assert_eq!(own(&files, "tight-root"), Some(GIB));
        // Swap the group may use adds to its room, as far as the system has swap (4 GiB).
        files.retain(|(p, _)| !p.starts_with("memory"));
        files.push(("app/job/memory.swap.max", GIB.to_string()));
        files.push(("app/job/memory.swap.current", (GIB / 4).to_string()));
        assert_eq!(own(&files, "swap"), Some(2 * GIB + 3 * GIB / 4));
        files.push(("app/job/memory.swap.max", "max\n".to_string()));
        assert_eq!(own(&files, "swap-max"), Some(6 * GIB));
        let files: Vec<(&str, &str)> = files.iter().map(|(p, t)| (*p, t.as_str())).collect();
        let no_swap = cgroup_room(&hierarchy("no-swap", &files), membership, 0);
        assert_eq!(no_swap, Some(2 * GIB));
        // A parent that allows no swap bounds its child's, though its own memory room is
        // larger: the rooms are the tightest of each, added (the tightest sum was 6 GiB).
        let mut files = files;
        files.push(("app/memory.max", "8589934592\n"));
        files.push(("app/memory.current", "2147483648\n"));
        files.push(("app/memory.swap.max", "0\n"));
        let bounded = cgroup_room(&hierarchy("no-swap-above", &files), membership, 4 * GIB);
        assert_eq!(bounded, Some(2 * GIB));
    }

    #[test]
    fn no_limit_or_no_v2_group_is_none() {
        let root = hierarchy(
            "none",
            &[("memory.max", "max\n"), ("memory.current", "1\n")],
        );
        assert_eq!(cgroup_room(&root, "0::/\n", 0), None);
        // A v1 hierarchy names its controllers; it is not read.
        let root = hierarchy("v1", &[("memory.max", "1000\n"), ("memory.current", "1\n")]);
        assert_eq!(cgroup_room(&root, "4:memory:/\n1:cpu:/\n", 0), None);
        // A container's own group, `/`, is the mount's root.
        assert_eq!(cgroup_room(&root, "0::/\n", 0), Some(999));
        // A group outside the namespace is not looked for.
        assert_eq!(cgroup_room(&root, "0::/../other\n", 0), None);
        // A group above its limit (it reclaims or kills) has no room.
        let root = hierarchy(
            "over",
            &[("memory.max", "1000\n"), ("memory.current", "4000\n")],
        );
        assert_eq!(cgroup_room(&root, "0::/\n", 0), Some(0));
    }
}
