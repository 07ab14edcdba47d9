//! The MPI transport of the domain decomposition: [`MpiComm`] implements
//! [`Comm`] on MPI's world communicator (feature `mpi` of `dem-cli`).
//!
//! Both collectives move bytes in two steps: first every rank learns how
//! many bytes it will get from each other rank (an all-to-all, or an
//! all-gather, of the counts), then the bytes themselves go in one
//! variable-count collective (`MPI_Alltoallv`, `MPI_Allgatherv`).
//!
//! Errors are MPI's default: fatal (`MPI_ERRORS_ARE_FATAL`). A rank that
//! dies, or leaves with an error while the others wait in a collective, ends
//! the job: `mpirun` sees its non-zero exit code and kills every other rank,
//! so no rank waits for ever (`.ci/mpi.sh` checks this; with Open MPI 4.1
//! on shared memory, `mpirun` ends the job about 1 s after the rank left and
//! exits with that rank's code, 2 for a `dem` error, 137 for a `kill -9`).
//! That is also why `MPI_Finalize` is called only by [`finish`], after a
//! run that every rank ended normally: in Open MPI, `MPI_Finalize` waits
//! for every rank, so a rank that finalised on its way out on an error would
//! wait there, for ever, with the others blocked in their collective (tried:
//! the job hung until killed).
//!
//! Started without `mpirun`, the program runs as an MPI singleton: one rank,
//! `size() == 1`.

use dem_core::domain::comm::{Comm, CommError};
use mpi::datatype::{Partition, PartitionMut};
use mpi::environment::Universe;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use mpi::{Count, Threading};
use std::sync::{Mutex, OnceLock};

/// The MPI transport: this process's rank in MPI's world communicator.
///
/// There is one per process, made by [`install`] and then reached through
/// [`comm`] (and, as the engine's transport, [`crate::ranks::transport`]).
/// MPI is asked for the threading level *serialized*: any thread may call
/// it, one at a time. The run loop makes every call from the one thread it
/// runs on (a worker of its rayon pool, not the main thread), and never from
/// inside a parallel loop, which is why [`MpiComm`] may be `Send` and `Sync`.
pub struct MpiComm {
    /// `MPI_COMM_WORLD`.
    world: SimpleCommunicator,
    /// This rank, `0..size`.
    rank: usize,
    /// Number of ranks in the world.
    size: usize,
}

// SAFETY: MPI runs at the serialized threading level (checked in `install`)
// and the program makes one MPI call at a time (see the type's documentation).
unsafe impl Send for MpiComm {}
// SAFETY: as for `Send`.
unsafe impl Sync for MpiComm {}

/// The MPI environment, kept until [`finish`]: dropping it calls `MPI_Finalize`.
struct Environment {
    _universe: Universe,
}

// SAFETY: only [`finish`] touches it, once, after the last MPI call.
unsafe impl Send for Environment {}

static ENVIRONMENT: Mutex<Option<Environment>> = Mutex::new(None);
static COMM: OnceLock<MpiComm> = OnceLock::new();

/// Initialises MPI (threading level serialized) and installs its world
/// communicator as the engine's transport ([`crate::ranks::install`]).
/// Works under `mpirun`/`mpiexec` and without it (a singleton of one rank).
/// Fails when MPI was already initialised in this process, or when the
/// library cannot give the serialized level.
pub fn install() -> Result<(), String> {
    let (universe, threading) = mpi::initialize_with_threading(Threading::Serialized)
        .ok_or_else(|| "MPI is already initialised in this process".to_string())?;
    let world = universe.world();
    // Kept before any return, so that an early error does not finalise.
    *ENVIRONMENT.lock().map_err(|_| "MPI environment poisoned".to_string())? =
        Some(Environment { _universe: universe });
    if threading < Threading::Serialized {
        return Err(format!("the MPI library gives threading level {threading:?}, serialized is needed"));
    }
    let rank = usize::try_from(world.rank()).map_err(|_| "negative MPI rank".to_string())?;
    let size = usize::try_from(world.size()).map_err(|_| "negative MPI size".to_string())?;
    let comm = COMM.get_or_init(|| MpiComm { world, rank, size });
    crate::ranks::install(Box::new(comm), Box::new(|code| comm.world.abort(code)));
    Ok(())
}

/// This process's MPI transport, once [`install`]ed.
pub fn comm() -> Option<&'static MpiComm> {
    COMM.get()
}

/// Ends MPI after a run that every rank ended normally: `MPI_Finalize`,
/// which waits for every rank (collective). After an error that one rank
/// alone met, the ranks are ended with [`crate::ranks::abort`] instead:
/// finalising then would wait for ever (see the module's documentation).
pub fn finish() {
    if let Ok(mut environment) = ENVIRONMENT.lock() {
        drop(environment.take());
    }
}

impl MpiComm {
    /// MPI's world communicator, for what [`Comm`] does not offer (the
    /// point-to-point messages of `dem mpi-selftest --ping-pong`).
    pub fn world(&self) -> &SimpleCommunicator {
        &self.world
    }

    /// MPI's wall clock (`MPI_Wtime`), s since an arbitrary origin.
    pub fn time(&self) -> f64 {
        mpi::time()
    }

    fn error(&self, message: impl Into<String>) -> CommError {
        CommError { rank: self.rank, size: self.size, message: message.into() }
    }

    /// An MPI count (a C `int`) of `n` bytes, or an error past 2^31 − 1.
    fn count(&self, n: usize, what: &str) -> Result<Count, CommError> {
        Count::try_from(n).map_err(|_| {
            self.error(format!("{what}: {n} bytes, more than the 2^31 - 1 that one MPI collective can move"))
        })
    }

    /// The displacements (bytes from the start) of consecutive blocks of
    /// `counts` bytes, and their total, checked to fit MPI's C `int`.
    fn displacements(&self, counts: &[Count], what: &str) -> Result<(Vec<Count>, usize), CommError> {
        let mut displs = Vec::with_capacity(counts.len());
        let mut total: usize = 0;
        for &c in counts {
            displs.push(self.count(total, what)?);
            total += usize::try_from(c).map_err(|_| self.error(format!("{what}: negative count {c}")))?;
        }
        self.count(total, what)?;
        Ok((displs, total))
    }
}

/// An empty vector with room for `n` bytes, and always an allocation of its
/// own, even for `n = 0`. An empty `Vec<u8>` that never allocated points at
/// address 1, and Open MPI's `MPI_IN_PLACE` *is* address 1: handed to
/// `MPI_Alltoallv` as a buffer, it makes the call fail (`MPI_ERR_ARG`) or,
/// worse, run in place on the other buffer. Every buffer given to MPI here
/// comes from this function.
fn allocated(n: usize) -> Vec<u8> {
    Vec::with_capacity(n.max(1))
}

/// Cuts `bytes` into the blocks of `counts` bytes each, in order.
fn split(bytes: &[u8], counts: &[Count]) -> Vec<Vec<u8>> {
    let mut start = 0;
    counts
        .iter()
        .map(|&c| {
            let end = start + c as usize;
            let block = bytes[start..end].to_vec();
            start = end;
            block
        })
        .collect()
}

impl Comm for MpiComm {
    fn rank(&self) -> usize {
        self.rank
    }

    fn size(&self) -> usize {
        self.size
    }

    /// `MPI_Alltoall` of the byte counts, then `MPI_Alltoallv` of the bytes.
    /// At most 2^31 − 1 bytes sent, and as many received, per call and rank.
    fn exchange(&self, outgoing: Vec<Vec<u8>>) -> Result<Vec<Vec<u8>>, CommError> {
        if outgoing.len() != self.size {
            return Err(self.error(format!("exchange: {} buffers for {} ranks", outgoing.len(), self.size)));
        }
        let send_counts =
            outgoing.iter().map(|b| self.count(b.len(), "exchange, sent")).collect::<Result<Vec<Count>, _>>()?;
        let (send_displs, send_total) = self.displacements(&send_counts, "exchange, sent")?;
        let mut recv_counts = vec![0 as Count; self.size];
        self.world.all_to_all_into(&send_counts[..], &mut recv_counts[..]);
        let (recv_displs, recv_total) = self.displacements(&recv_counts, "exchange, received")?;

        let mut send = allocated(send_total);
        for buffer in &outgoing {
            send.extend_from_slice(buffer);
        }
        drop(outgoing);
        let mut recv = allocated(recv_total);
        recv.resize(recv_total, 0);
        {
            let send = Partition::new(&send[..], &send_counts[..], &send_displs[..]);
            let mut into = PartitionMut::new(&mut recv[..], &recv_counts[..], &recv_displs[..]);
            self.world.all_to_all_varcount_into(&send, &mut into);
        }
        Ok(split(&recv, &recv_counts))
    }

    /// `MPI_Allgather` of the byte counts, then `MPI_Allgatherv` of the
    /// bytes. At most 2^31 − 1 bytes gathered in all, per call.
    fn all_gather(&self, mut bytes: Vec<u8>) -> Result<Vec<Vec<u8>>, CommError> {
        if bytes.capacity() == 0 {
            bytes = allocated(0);
        }
        let count = self.count(bytes.len(), "all_gather")?;
        let mut counts = vec![0 as Count; self.size];
        self.world.all_gather_into(&count, &mut counts[..]);
        let (displs, total) = self.displacements(&counts, "all_gather, gathered")?;
        let mut gathered = allocated(total);
        gathered.resize(total, 0);
        {
            let mut into = PartitionMut::new(&mut gathered[..], &counts[..], &displs[..]);
            self.world.all_gather_varcount_into(&bytes[..], &mut into);
        }
        Ok(split(&gathered, &counts))
    }
}
