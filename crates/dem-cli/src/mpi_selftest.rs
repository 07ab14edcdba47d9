//! `dem mpi-selftest` (hidden, feature `mpi`): checks the MPI transport
//! byte for byte, times messages between two ranks, and can make a rank die
//! in the middle of the collectives. `.ci/mpi.sh` runs it under `mpirun`.

use crate::error::CliError;
use crate::mpi_comm::MpiComm;
use dem_core::domain::comm::Comm;
use mpi::traits::*;
use std::io::Write;

/// Arguments of `dem mpi-selftest`.
#[derive(Debug, clap::Args)]
pub struct MpiSelftestArgs {
    /// Rounds of exchange and all-gather to check, each with other buffer lengths.
    #[arg(long, default_value_t = 12)]
    pub rounds: usize,
    /// Also time messages between ranks 0 and 1: the one-way latency of 8-byte messages and the
    /// bandwidth of 1 MiB and 8 MiB ones (needs at least 2 ranks).
    #[arg(long)]
    pub ping_pong: bool,
    /// Rank 1 leaves with an error at the start of round K (counted from 0), while the other ranks
    /// go on into the collectives (the dead-rank check: mpirun must then stop every rank).
    #[arg(long, value_name = "K")]
    pub die_at_round: Option<usize>,
}

/// The `dst` of the all-gather's patterns (no rank has this number).
const GATHERED: usize = 1 << 20;

/// Byte `i` of what rank `src` sends to rank `dst` in `round`: different at
/// every position and for every (round, src, dst), so that a block that
/// lands in the wrong place or shifted is seen.
fn pattern_byte(round: usize, src: usize, dst: usize, i: usize) -> u8 {
    let key = ((round as u64) << 42) ^ ((src as u64) << 21) ^ dst as u64;
    let mut x = (i as u64).wrapping_add(key.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    (x >> 56) as u8
}

/// The buffer rank `src` sends to rank `dst` (or gathers, `dst` =
/// [`GATHERED`]) in `round`, `len` bytes.
fn pattern(round: usize, src: usize, dst: usize, len: usize) -> Vec<u8> {
    (0..len).map(|i| pattern_byte(round, src, dst, i)).collect()
}

/// Bytes that rank `src` sends to rank `dst` in an exchange of `round` among
/// `size` ranks: nothing at all in round 0, one buffer of 3 MiB and a bit in
/// rounds 1, 4, 7, …, and otherwise a mix of empty, one-byte, small and
/// tens-of-kB buffers that differs from pair to pair.
fn exchange_len(round: usize, src: usize, dst: usize, size: usize) -> usize {
    if round == 0 {
        return 0;
    }
    if round % 3 == 1 && src == 0 && dst == size - 1 {
        return 3 * 1024 * 1024 + 17;
    }
    match (round + 2 * src + 3 * dst) % 5 {
        0 => 0,
        1 => 1,
        2 => 13 + src + 5 * dst,
        3 => 4096 + 97 * round,
        _ => 65_537 + 1000 * src,
    }
}

/// Bytes that rank `src` contributes to the all-gather of `round`: nothing
/// in round 0, 2 MiB and a bit from the last rank in rounds 2, 5, 8, …,
/// otherwise a mix of lengths.
fn gather_len(round: usize, src: usize, size: usize) -> usize {
    if round == 0 {
        return 0;
    }
    if round % 3 == 2 && src == size - 1 {
        return 2 * 1024 * 1024 + 3;
    }
    match (round + src) % 4 {
        0 => 0,
        1 => 3,
        2 => 1000 + src,
        _ => 70_000,
    }
}

/// Wrong bytes of `got` against the `want` bytes from `src` in `round`
/// (a length mismatch counts every missing or extra byte), with a note of the
/// first difference.
fn check(got: &[u8], want_len: usize, round: usize, src: usize, dst: usize, what: &str) -> (u64, Option<String>) {
    let mut wrong = got.len().abs_diff(want_len) as u64;
    let mut first = None;
    if got.len() != want_len {
        first = Some(format!("{what}, round {round}, from rank {src}: {} bytes, {want_len} expected", got.len()));
    }
    for (i, &b) in got.iter().enumerate().take(want_len) {
        let want = pattern_byte(round, src, dst, i);
        if b != want {
            wrong += 1;
            if first.is_none() {
                first = Some(format!("{what}, round {round}, from rank {src}: byte {i} is {b}, {want} expected"));
            }
        }
    }
    (wrong, first)
}

/// Runs the self-test on this process's rank; prints one line per rank
/// (and, with `--ping-pong`, the timings on rank 0). An error when a byte
/// was wrong on any rank, or on rank 1 at `--die-at-round`.
pub fn run(args: &MpiSelftestArgs) -> Result<(), CliError> {
    let comm = crate::mpi_comm::comm().ok_or_else(|| CliError::Message("MPI is not initialised".into()))?;
    let (rank, size) = (comm.rank(), comm.size());
    if args.die_at_round.is_some() && size < 2 {
        return Err(CliError::Message("mpi-selftest --die-at-round needs at least 2 ranks (rank 1 dies)".into()));
    }
    let fail = |e: dem_core::domain::comm::CommError| CliError::Message(format!("mpi-selftest: {e}"));
    let mut wrong: u64 = 0;
    let mut received: u64 = 0;
    let mut first_error: Option<String> = None;
    let started = comm.time();
    for round in 0..args.rounds {
        if args.die_at_round == Some(round) && rank == 1 {
            let _ = std::io::stdout().flush();
            return Err(CliError::Ranks(format!(
                "mpi-selftest: rank 1 of {size} leaves at round {round} as asked (--die-at-round), \
                 while the other ranks are in the collectives"
            )));
        }
        let outgoing = (0..size).map(|dst| pattern(round, rank, dst, exchange_len(round, rank, dst, size))).collect();
        let incoming = comm.exchange(outgoing).map_err(fail)?;
        if incoming.len() != size {
            wrong += 1;
            first_error.get_or_insert(format!("exchange, round {round}: {} buffers, {size} expected", incoming.len()));
        }
        for (src, got) in incoming.iter().enumerate() {
            let (w, note) = check(got, exchange_len(round, src, rank, size), round, src, rank, "exchange");
            wrong += w;
            received += got.len() as u64;
            if let Some(note) = note {
                first_error.get_or_insert(note);
            }
        }
        let gathered = comm.all_gather(pattern(round, rank, GATHERED, gather_len(round, rank, size))).map_err(fail)?;
        if gathered.len() != size {
            wrong += 1;
            first_error
                .get_or_insert(format!("all_gather, round {round}: {} buffers, {size} expected", gathered.len()));
        }
        for (src, got) in gathered.iter().enumerate() {
            let (w, note) = check(got, gather_len(round, src, size), round, src, GATHERED, "all_gather");
            wrong += w;
            received += got.len() as u64;
            if let Some(note) = note {
                first_error.get_or_insert(note);
            }
        }
    }
    let elapsed = comm.time() - started;
    let everyone = comm.all_gather(wrong.to_le_bytes().to_vec()).map_err(fail)?;
    let wrong_anywhere: u64 =
        everyone.iter().map(|b| u64::from_le_bytes(b.as_slice().try_into().unwrap_or([0xFF; 8]))).sum();
    let verdict = if wrong == 0 { "ok".to_string() } else { format!("FAILED: {wrong} wrong bytes") };
    println!(
        "mpi-selftest: rank {rank} of {size}: {} rounds of exchange and all_gather, {received} bytes received and \
         checked in {:.3} s: {verdict}{}",
        args.rounds,
        elapsed,
        first_error.map(|e| format!(" (first: {e})")).unwrap_or_default()
    );
    let _ = std::io::stdout().flush();

    if args.ping_pong {
        ping_pong(comm);
    }
    if wrong_anywhere > 0 {
        return Err(CliError::Message(format!("mpi-selftest: {wrong_anywhere} wrong bytes over all ranks")));
    }
    Ok(())
}

/// One-way times, s, of `reps` round trips of `bytes`-byte messages between
/// ranks 0 and 1 (half of each round trip), after `warmup` untimed ones; on
/// rank 1 an empty list.
fn round_trips(comm: &MpiComm, bytes: usize, warmup: usize, reps: usize) -> Vec<f64> {
    let world = comm.world();
    let mut buffer = vec![0x5Au8; bytes];
    let mut times = Vec::with_capacity(reps);
    for rep in 0..warmup + reps {
        if comm.rank() == 0 {
            let t0 = comm.time();
            world.process_at_rank(1).send(&buffer[..]);
            world.process_at_rank(1).receive_into(&mut buffer[..]);
            if rep >= warmup {
                times.push((comm.time() - t0) / 2.0);
            }
        } else {
            world.process_at_rank(0).receive_into(&mut buffer[..]);
            world.process_at_rank(0).send(&buffer[..]);
        }
    }
    times
}

/// The median of `values` (NaN when empty).
fn median(mut values: Vec<f64>) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

/// Times messages between ranks 0 and 1 and prints, on rank 0, the one-way
/// latency of 8-byte messages (µs, median of 20 000) and the bandwidth of
/// 1 MiB and 8 MiB messages (GB/s = 10^9 bytes/s, from the median one-way
/// time). The other ranks wait at a barrier.
fn ping_pong(comm: &MpiComm) {
    if comm.size() < 2 {
        println!("mpi-selftest: ping-pong needs 2 ranks, this run has 1: skipped");
        return;
    }
    if comm.rank() <= 1 {
        const LATENCY_REPS: usize = 20_000;
        let latency = median(round_trips(comm, 8, 1000, LATENCY_REPS));
        let mut bandwidths = Vec::new();
        for (mib, reps) in [(1usize, 200usize), (8, 50)] {
            let bytes = mib << 20;
            let one_way = median(round_trips(comm, bytes, 5, reps));
            bandwidths.push((mib, reps, bytes as f64 / one_way / 1e9));
        }
        if comm.rank() == 0 {
            let bw: Vec<String> = bandwidths
                .iter()
                .map(|(mib, reps, gbs)| format!("{mib} MiB {gbs:.2} GB/s (median of {reps})"))
                .collect();
            println!(
                "mpi-selftest: ping-pong rank 0 <-> 1 of {}: latency {:.2} µs one-way (8 B, median of {LATENCY_REPS}); \
                 bandwidth {}",
                comm.size(),
                latency * 1e6,
                bw.join(", ")
            );
        }
    }
    comm.world().barrier();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_patterns_tell_pairs_rounds_and_places_apart() {
        let a = pattern(3, 0, 1, 64);
        assert_ne!(a, pattern(3, 1, 0, 64));
        assert_ne!(a, pattern(4, 0, 1, 64));
        assert_ne!(a[..63], a[1..]);
        assert_eq!(check(&a, 64, 3, 0, 1, "t").0, 0);
        assert!(check(&a[..60], 64, 3, 0, 1, "t").0 >= 4);
        assert!(check(&pattern(3, 1, 0, 64), 64, 3, 0, 1, "t").0 > 0);
    }

    #[test]
    fn the_lengths_include_empty_and_large_buffers() {
        let size = 3;
        let lens: Vec<usize> = (0..12)
            .flat_map(|r| (0..size).flat_map(move |s| (0..size).map(move |d| exchange_len(r, s, d, size))))
            .collect();
        assert!(lens.contains(&0) && lens.iter().any(|&l| l > 1 << 21));
        assert!(lens.iter().any(|&l| l > 0 && l < 100));
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
    }
}
