//! The memory budget: a particle count is refused before anything is
//! allocated when the memory it needs is above the memory available.
//!
//! The need is estimated from the count and a measured figure in bytes per
//! sphere (docs/performance.md, "Memory budget"); the available memory is
//! `MemAvailable` of /proc/meminfo. Where that cannot be read the check is
//! skipped, except that a count whose memory no allocation can hold (more
//! than `isize::MAX` bytes) is always refused.

/// Peak memory of the step loop per sphere, bytes: `dem bench` measures
/// 927–958 B per sphere on a settled bed of 1e6 spheres (spheres, candidate
/// pairs, contact states and results), rounded up. A packing compressed
/// beyond jamming has about three times the contacts of that bed and needs
/// more: the packer's figure covers it.
pub const STEP_LOOP_BYTES_PER_SPHERE: f64 = 1000.0;

/// Peak memory of `dem pack` per sphere, bytes (radius expansion, the
/// heaviest method, whose packing ends with 5–7 contacts per sphere):
/// measured 1.78–2.01 kB per sphere on 1e4 to 4e4 spheres, one size and
/// graded (docs/performance.md, "Memory budget"), rounded up.
pub const PACK_BYTES_PER_SPHERE: f64 = 2100.0;

/// Environment variable that, when set to a number of bytes, replaces the
/// available memory read from /proc/meminfo (for tests).
pub const AVAILABLE_OVERRIDE_ENV: &str = "DEM_AVAILABLE_MEMORY_BYTES";

/// What a command needs memory for: `count` spheres at `bytes_per_sphere`.
#[derive(Clone, Copy, Debug)]
pub struct Need<'a> {
    /// The flag or key that gave the count, e.g. `--particles`.
    pub flag: &'a str,
    /// The number of spheres.
    pub count: u64,
    /// Bytes per sphere (one of the constants above, or their sum).
    pub bytes_per_sphere: f64,
    /// What the memory is for, e.g. "the packer".
    pub what: &'a str,
}

impl Need<'_> {
    /// Estimated peak memory, bytes.
    pub fn bytes(&self) -> f64 {
        self.count as f64 * self.bytes_per_sphere
    }
}

/// Refuses `need` when it is above the available memory (see the module
/// documentation).
pub fn check(need: &Need) -> Result<(), String> {
    check_against(need, available_bytes())
}

/// Refuses `need` when it is above `available` bytes (`None`: unknown, only
/// counts beyond any allocation are refused).
pub fn check_against(need: &Need, available: Option<u64>) -> Result<(), String> {
    let bytes = need.bytes();
    let head = format!(
        "{} = {}: {} would need about {} ({:.0} B per sphere)",
        need.flag,
        need.count,
        need.what,
        human(bytes),
        need.bytes_per_sphere
    );
    if bytes > isize::MAX as f64 {
        return Err(format!("{head}, more than any allocation can hold; use fewer particles"));
    }
    match available {
        Some(free) if bytes > free as f64 => Err(format!(
            "{head}, more than the {} available (MemAvailable in /proc/meminfo); use fewer particles \
             (at most about {} here)",
            human(free as f64),
            (free as f64 / need.bytes_per_sphere).floor()
        )),
        _ => Ok(()),
    }
}

/// The memory available for a new process, bytes: the override of
/// [`AVAILABLE_OVERRIDE_ENV`], else `MemAvailable` of /proc/meminfo; `None`
/// where neither can be read.
pub fn available_bytes() -> Option<u64> {
    if let Ok(text) = std::env::var(AVAILABLE_OVERRIDE_ENV) {
        return text.trim().parse().ok();
    }
    parse_mem_available(&std::fs::read_to_string("/proc/meminfo").ok()?)
}

/// The `MemAvailable:  1234 kB` line of a /proc/meminfo text, in bytes.
fn parse_mem_available(meminfo: &str) -> Option<u64> {
    kib_field_bytes(meminfo, "MemAvailable:")
}

/// The value of the line `KEY  1234 kB` of a /proc text (meminfo, status), in bytes.
pub(crate) fn kib_field_bytes(text: &str, key: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with(key))?;
    let kib: u64 = line.trim_start_matches(key).trim().trim_end_matches("kB").trim().parse().ok()?;
    kib.checked_mul(1024)
}

/// Bytes as text with a decimal unit, e.g. "1.50 GB".
fn human(bytes: f64) -> String {
    if bytes >= 1e15 {
        return format!("{bytes:.2e} bytes");
    }
    for (unit, size) in [("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)] {
        if bytes >= size {
            return format!("{:.2} {unit}", bytes / size);
        }
    }
    format!("{bytes:.0} B")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn need(count: u64) -> Need<'static> {
        Need { flag: "--particles", count, bytes_per_sphere: 1000.0, what: "the step loop" }
    }

    #[test]
    fn reads_mem_available_in_bytes() {
        let text = "MemTotal:       24000000 kB\nMemFree:  100 kB\nMemAvailable:   22000000 kB\n";
        assert_eq!(parse_mem_available(text), Some(22_000_000 * 1024));
        assert_eq!(parse_mem_available("MemTotal: 5 kB\n"), None);
    }

    #[test]
    fn a_count_above_the_available_memory_is_refused_with_both_figures() {
        assert!(check_against(&need(1000), Some(2_000_000)).is_ok());
        let e = check_against(&need(1_000_000_000), Some(4_000_000_000)).unwrap_err();
        assert!(e.contains("--particles = 1000000000") && e.contains("1.00 TB"), "{e}");
        assert!(e.contains("4.00 GB available") && e.contains("at most about 4000000"), "{e}");
    }

    #[test]
    fn unknown_memory_skips_the_check_but_not_the_allocation_limit() {
        assert!(check_against(&need(1_000_000_000_000), None).is_ok());
        let e = check_against(&need(u64::MAX), None).unwrap_err();
        assert!(e.contains("18446744073709551615") && e.contains("more than any allocation"), "{e}");
    }
}
