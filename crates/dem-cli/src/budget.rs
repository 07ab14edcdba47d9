//! The memory budget: a particle count is refused before anything is
//! allocated when the memory it needs is above the memory available.
//!
//! The need is estimated from the count and a measured figure in bytes per
//! sphere (docs/performance.md, "Memory budget"); the available memory is
//! `MemAvailable` of /proc/meminfo. Where that cannot be read the check is
//! skipped, except that a count whose memory no allocation can hold (more
//! than `isize::MAX` bytes) is always refused.
//!
//! On several ranks (`mpirun`) the need is per rank, and the ranks of one
//! node (named by its host name) share its memory ([`check_on_ranks`]):
//! for most runs, rank 0 builds and holds the whole world, and every rank
//! receives and holds its part; for a packing and a compression test, no
//! rank holds the whole world: every rank holds its part, and rank 0 what
//! only it keeps of the sample (its loose cloud, its packing).

use serde::{Deserialize, Serialize};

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

/// Peak memory of a rank's part per sphere it owns, bytes, on several ranks:
/// its spheres, their ghost copies and pairs, and, when the world is shared
/// out, the records and message bytes of its spheres in transit, which is
/// when it peaks. Measured 4.05 kB per owned sphere on rank 1 of the
/// 1.085e6-grain slice on 2 ranks (docs/performance.md), rounded up.
pub const PART_BYTES_PER_OWNED_SPHERE: f64 = 4100.0;

/// Peak memory of a rank's part per sphere it owns when a packing is made
/// on several ranks, bytes (its spheres, ghost copies, pairs and, at a
/// rebuild, the records in transit): measured 2.7 kB per owned sphere on
/// each of 2 ranks packing 40 000 spheres (73.8 MB peak, less 17.5 MB for
/// the process with MPI and 4 MB for the cloud; docs/performance.md,
/// "Packing on ranks"), rounded up. One rank alone needs 1.9 kB per sphere
/// there: the ghost copies and their pairs are the difference.
pub const PACK_PART_BYTES_PER_OWNED_SPHERE: f64 = 3000.0;

/// Memory that rank 0 holds per sphere of the whole sample when a packing
/// is made on several ranks, beside its part, bytes: the sampled sizes,
/// the loose cloud and the final radii, the spheres in transit to their
/// ranks, and the packing gathered at the end. Measured: rank 0 peaked 15.9
/// MB above rank 1 on 2 ranks packing 40 000 spheres, 397 B per sphere
/// (docs/performance.md, "Packing on ranks"), rounded up.
pub const PACK_RANK_ZERO_BYTES_PER_SPHERE: f64 = 400.0;

/// Peak memory of rank 0 per sphere of the whole world when a checkpoint
/// saved in pieces on several ranks is resumed on another number of ranks,
/// bytes: the pieces read, the whole world put together from them and, on
/// several ranks, shared out again. Measured on a cemented real-size disk of
/// 26 253 grains (80 784 bonds) saved on 2 ranks: 4.14 kB per sphere on
/// rank 0 of 3 (123.1 MB peak, less 17.5 MB for the process with MPI), and
/// 3.6 kB on one rank (docs/performance.md), rounded up.
pub const RESUME_WHOLE_BYTES_PER_SPHERE: f64 = 4200.0;

/// How a command on several ranks holds its spheres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Holding {
    /// Rank 0 builds and holds the whole world, at [`Need::bytes_per_sphere`];
    /// every rank holds its part, at [`PART_BYTES_PER_OWNED_SPHERE`] per sphere it owns.
    WholeOnRankZero,
    /// No rank holds the whole world: every rank holds its part, at
    /// [`Need::bytes_per_sphere`] per sphere it owns, and rank 0 also
    /// `rank_zero_bytes` per sphere of the whole world.
    Parts {
        /// Bytes per sphere of the whole world, on rank 0.
        rank_zero_bytes: f64,
    },
}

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
/// documentation). On several ranks every rank must call it at the same
/// point (it gathers each rank's node and memory), and all get the same answer.
pub fn check(need: &Need) -> Result<(), String> {
    check_held(need, Holding::WholeOnRankZero)
}

/// [`check`], the spheres held on several ranks as `holding` says.
pub fn check_held(need: &Need, holding: Holding) -> Result<(), String> {
    let here = RankMemory { node: node_name(), available: available_bytes() };
    match crate::ranks::all_ranks(&here) {
        None => check_against(need, here.available),
        Some(Err(e)) => Err(e.to_string()),
        Some(Ok(ranks)) => check_on_ranks(need, holding, &ranks),
    }
}

/// Where a rank runs, and the memory available there.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RankMemory {
    /// The node's host name.
    pub node: String,
    /// Its available memory, bytes ([`available_bytes`]).
    pub available: Option<u64>,
}

/// This machine's host name (`/proc/sys/kernel/hostname`), or "this node".
fn node_name() -> String {
    let name = std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap_or_default();
    match name.trim() {
        "" => "this node".to_string(),
        name => name.to_string(),
    }
}

/// Refuses `need` on the ranks `ranks` (by rank) when a node cannot hold
/// what its ranks need, as `holding` says (with the whole world on rank 0:
/// that world, [`Need::bytes`], and every rank its part, its share of the
/// spheres at [`PART_BYTES_PER_OWNED_SPHERE`]). A node's memory is the
/// least its ranks report (unknown: not checked).
pub fn check_on_ranks(need: &Need, holding: Holding, ranks: &[RankMemory]) -> Result<(), String> {
    let share = need.count as f64 / ranks.len().max(1) as f64;
    let (part_bytes_per_sphere, on_rank_zero) = match holding {
        Holding::WholeOnRankZero => (PART_BYTES_PER_OWNED_SPHERE, need.bytes()),
        Holding::Parts { rank_zero_bytes } => (need.bytes_per_sphere, rank_zero_bytes * need.count as f64),
    };
    let part = share * part_bytes_per_sphere;
    let mut nodes: Vec<(&str, Vec<usize>, Option<u64>)> = Vec::new();
    for (rank, r) in ranks.iter().enumerate() {
        match nodes.iter_mut().find(|(node, _, _)| *node == r.node) {
            Some((_, members, available)) => {
                members.push(rank);
                *available = match (*available, r.available) {
                    (Some(a), Some(b)) => Some(a.min(b)),
                    (a, b) => a.or(b),
                };
            }
            None => nodes.push((&r.node, vec![rank], r.available)),
        }
    }
    for (node, members, available) in nodes {
        let with_rank_zero = members.contains(&0);
        let whole = if with_rank_zero { on_rank_zero } else { 0.0 };
        let bytes = whole + members.len() as f64 * part;
        let what_for = match (with_rank_zero, holding) {
            (true, Holding::Parts { rank_zero_bytes }) => format!(
                "rank 0 holds what only it keeps of the whole sample: its sizes, loose cloud and packing, and what \
                 it gathers of it ({}, {rank_zero_bytes:.0} B per sphere); and {} of the {} parts ({} each, {:.0} B \
                 per sphere a rank owns)",
                human(whole),
                members.len(),
                ranks.len(),
                human(part),
                part_bytes_per_sphere
            ),
            (true, Holding::WholeOnRankZero) => format!(
                "rank 0 builds and holds the whole world ({}, {:.0} B per sphere) and {} of the {} parts ({} each, {:.0} B per sphere a rank owns)",
                human(whole),
                need.bytes_per_sphere,
                members.len(),
                ranks.len(),
                human(part),
                PART_BYTES_PER_OWNED_SPHERE
            ),
            (false, _) => format!(
                "{} of the {} parts ({} each, {:.0} B per sphere a rank owns)",
                members.len(),
                ranks.len(),
                human(part),
                part_bytes_per_sphere
            ),
        };
        let head = format!(
            "{} = {}: {} on {} ranks would need about {} on node `{node}` (ranks {members:?}): {what_for}",
            need.flag,
            need.count,
            need.what,
            ranks.len(),
            human(bytes)
        );
        if bytes > isize::MAX as f64 {
            return Err(format!("{head}, more than any allocation can hold; use fewer particles"));
        }
        if let Some(free) = available.filter(|&free| bytes > free as f64) {
            return Err(format!(
                "{head}, more than the {} available there (MemAvailable in /proc/meminfo); use fewer particles, \
                 or fewer ranks on that node",
                human(free as f64)
            ));
        }
    }
    Ok(())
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

    fn on(node: &str, available: u64) -> RankMemory {
        RankMemory { node: node.to_string(), available: Some(available) }
    }

    #[test]
    fn on_ranks_each_node_must_hold_what_its_ranks_need() {
        // 1e6 spheres at 1000 B on 4 ranks: rank 0 holds the whole world
        // (1 GB) and each rank its part (250 000 × 4100 B = 1.025 GB).
        let need = need(1_000_000);
        let two_nodes =
            [on("a", 3_100_000_000), on("a", 3_100_000_000), on("b", 2_100_000_000), on("b", 2_100_000_000)];
        assert!(
            check_on_ranks(&need, Holding::WholeOnRankZero, &two_nodes).is_ok(),
            "node a: 3.05 GB, node b: 2.05 GB"
        );
        let short = [on("a", 3_000_000_000), on("a", 3_100_000_000), on("b", 2_100_000_000), on("b", 2_100_000_000)];
        let e = check_on_ranks(&need, Holding::WholeOnRankZero, &short).unwrap_err();
        assert!(
            e.contains("node `a` (ranks [0, 1])") && e.contains("3.05 GB") && e.contains("3.00 GB available"),
            "{e}"
        );
        assert!(
            e.contains("rank 0 builds and holds the whole world (1.00 GB")
                && e.contains("2 of the 4 parts (1.02 GB each"),
            "{e}"
        );
        let e = check_on_ranks(&need, Holding::WholeOnRankZero, &[on("a", 4_000_000_000), on("b", 1_000_000_000)])
            .unwrap_err();
        assert!(e.contains("node `b` (ranks [1])") && e.contains("1 of the 2 parts (2.05 GB each"), "{e}");
        // One node for all four: 1 GB and 4 parts.
        let e = check_on_ranks(
            &need,
            Holding::WholeOnRankZero,
            &[on("a", 5_000_000_000), on("a", 5_000_000_000), on("a", 5_000_000_000), on("a", 5_000_000_000)],
        )
        .unwrap_err();
        assert!(e.contains("about 5.10 GB on node `a`"), "{e}");
        let unknown = RankMemory { node: "a".into(), available: None };
        assert!(
            check_on_ranks(&need, Holding::WholeOnRankZero, &[unknown.clone(), unknown]).is_ok(),
            "unknown memory is not checked"
        );
    }

    #[test]
    fn a_packing_on_ranks_needs_a_part_on_every_rank_and_the_cloud_on_rank_0_and_no_whole_world() {
        // 1e6 spheres at 1000 B per owned sphere on 4 ranks (250 MB a rank),
        // and 200 B per sphere of the sample on rank 0 (200 MB).
        let need = need(1_000_000);
        let parts = Holding::Parts { rank_zero_bytes: 200.0 };
        let short = [on("a", 700_000_000), on("a", 700_000_000), on("b", 500_000_000), on("b", 1)];
        let e = check_on_ranks(&need, parts, &short).unwrap_err();
        assert!(e.contains("about 500.00 MB on node `b` (ranks [2, 3])"), "{e}");
        assert!(e.contains("2 of the 4 parts (250.00 MB each, 1000 B per sphere a rank owns)"), "{e}");
        let short = [on("a", 699_000_000), on("a", 700_000_000), on("b", 500_000_000), on("b", 500_000_000)];
        let e = check_on_ranks(&need, parts, &short).unwrap_err();
        assert!(e.contains("about 700.00 MB on node `a` (ranks [0, 1])"), "{e}");
        let rank_zero = "its sizes, loose cloud and packing, and what it gathers of it (200.00 MB, 200 B per sphere)";
        assert!(e.contains(rank_zero), "{e}");
        assert!(!e.contains("whole world"), "{e}");
        let fits = [on("a", 700_000_000), on("a", 700_000_000), on("b", 500_000_000), on("b", 500_000_000)];
        assert!(check_on_ranks(&need, parts, &fits).is_ok());
    }

    #[test]
    fn unknown_memory_skips_the_check_but_not_the_allocation_limit() {
        assert!(check_against(&need(1_000_000_000_000), None).is_ok());
        let e = check_against(&need(u64::MAX), None).unwrap_err();
        assert!(e.contains("18446744073709551615") && e.contains("more than any allocation"), "{e}");
    }
}
