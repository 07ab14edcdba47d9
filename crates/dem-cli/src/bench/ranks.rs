//! `mpirun -n P dem bench`: the same bed stepped on P ranks
//! ([`dem_core::domain`]), each rank building it (it is the same on all),
//! with what each rank owned, held as ghosts and sent per step, the
//! figures of the cluster projection in docs/performance.md.

use crate::error::CliError;
use crate::ranks::Transport;
use dem_contact::law::CohesiveFrictional;
use dem_core::domain::DomainWorld;
use dem_core::World;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// What each rank held and sent, by rank.
#[derive(Debug, Serialize, Deserialize)]
pub struct RankCounts {
    /// Number of ranks.
    pub ranks: usize,
    /// Spheres owned, by rank (at the end).
    pub owned: Vec<usize>,
    /// Ghost copies held, by rank (at the end).
    pub ghosts: Vec<usize>,
    /// Bytes of motion each rank sent per step (at the end).
    pub motion_bytes_per_step: Vec<usize>,
    /// Wall time of the timed steps on each rank, s.
    pub wall_time_s: Vec<f64>,
}

/// Steps `world` `warmup` times on every rank, then `steps` times timed
/// (between two all-gathers, so the slowest rank sets the time). Rank 0
/// gets the whole world at the end (`None` elsewhere), the time, s, and
/// every rank's counts.
pub fn time_steps(
    world: World<CohesiveFrictional>,
    transport: &'static Transport,
    warmup: u64,
    steps: u64,
) -> Result<(Option<World<CohesiveFrictional>>, f64, RankCounts), CliError> {
    let mut domain = DomainWorld::scatter(world, transport)?;
    for _ in 0..warmup {
        domain.step()?;
    }
    let barrier = || transport.all_gather(Vec::new()).map_err(|e| CliError::Ranks(e.to_string()));
    domain.reset_timings();
    barrier()?;
    let start = Instant::now();
    for _ in 0..steps {
        domain.step()?;
    }
    let mine = start.elapsed().as_secs_f64();
    barrier()?;
    let wall_time_s = start.elapsed().as_secs_f64();
    let counts = (domain.owned_count(), domain.ghost_count(), domain.motion_bytes_sent_per_step(), mine);
    let all = transport
        .all_gather(serde_json::to_vec(&counts).expect("counts serialise"))
        .map_err(|e| CliError::Ranks(e.to_string()))?;
    let all: Vec<(usize, usize, usize, f64)> = all
        .iter()
        .map(|b| serde_json::from_slice(b).map_err(|e| CliError::Ranks(e.to_string())))
        .collect::<Result<_, _>>()?;
    let counts = RankCounts {
        ranks: all.len(),
        owned: all.iter().map(|c| c.0).collect(),
        ghosts: all.iter().map(|c| c.1).collect(),
        motion_bytes_per_step: all.iter().map(|c| c.2).collect(),
        wall_time_s: all.iter().map(|c| c.3).collect(),
    };
    // Rank 0's stage timings come with the whole world.
    Ok((domain.gather_whole()?, wall_time_s, counts))
}
