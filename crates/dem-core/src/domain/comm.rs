//! What a domain-decomposed world needs from its transport: the rank, the
//! number of ranks, one personalised all-to-all and one all-gather, of bytes.
//! Every reduction of the engine is built on the all-gather and summed in a
//! fixed order, so that results never depend on the number of ranks.
//!
//! [`SingleRank`] is the transport of a run without MPI; [`LocalCluster`]
//! runs P ranks as threads of one process (the tests' stand-in for MPI,
//! with the same semantics); the MPI transport lives in the `dem` binary,
//! behind its `mpi` feature.

use std::collections::VecDeque;
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::Mutex;
use thiserror::Error;

/// A transport failure: a rank is gone or a message was lost.
#[derive(Debug, Error)]
#[error("rank {rank} of {size}: {message}")]
pub struct CommError {
    /// The rank that saw the failure.
    pub rank: usize,
    /// Number of ranks.
    pub size: usize,
    /// What failed.
    pub message: String,
}

/// The collective operations of a domain-decomposed run. Every rank calls
/// them in the same order (they are collective, as MPI's are).
pub trait Comm {
    /// This rank, `0..size()`.
    fn rank(&self) -> usize;
    /// Number of ranks.
    fn size(&self) -> usize;
    /// Sends `outgoing[r]` to rank `r` (one buffer per rank, this one's
    /// included) and returns what each rank sent to this one, by source rank.
    fn exchange(&self, outgoing: Vec<Vec<u8>>) -> Result<Vec<Vec<u8>>, CommError>;
    /// Every rank's `bytes`, by rank: the same answer on every rank.
    fn all_gather(&self, bytes: Vec<u8>) -> Result<Vec<Vec<u8>>, CommError>;
}

/// A borrowed transport is a transport (e.g. one set up once per process).
impl<T: Comm + ?Sized> Comm for &T {
    fn rank(&self) -> usize {
        (**self).rank()
    }
    fn size(&self) -> usize {
        (**self).size()
    }
    fn exchange(&self, outgoing: Vec<Vec<u8>>) -> Result<Vec<Vec<u8>>, CommError> {
        (**self).exchange(outgoing)
    }
    fn all_gather(&self, bytes: Vec<u8>) -> Result<Vec<Vec<u8>>, CommError> {
        (**self).all_gather(bytes)
    }
}

/// The transport of a run on one rank: every collective is the identity.
#[derive(Clone, Copy, Debug, Default)]
pub struct SingleRank;

impl Comm for SingleRank {
    fn rank(&self) -> usize {
        0
    }
    fn size(&self) -> usize {
        1
    }
    fn exchange(&self, outgoing: Vec<Vec<u8>>) -> Result<Vec<Vec<u8>>, CommError> {
        Ok(outgoing)
    }
    fn all_gather(&self, bytes: Vec<u8>) -> Result<Vec<Vec<u8>>, CommError> {
        Ok(vec![bytes])
    }
}

/// How long a [`LocalCluster`] rank waits for the others before it reports
/// them gone (a thread that panicked sends nothing more).
const SILENCE_LIMIT: std::time::Duration = std::time::Duration::from_secs(120);

/// One rank of P ranks that run as threads of one process, joined by
/// channels: [`LocalCluster::ranks`] makes all P, one per thread.
pub struct LocalCluster {
    rank: usize,
    senders: Vec<Sender<(usize, Vec<u8>)>>,
    inbox: Mutex<Inbox>,
}

/// Messages received, by source rank, in the order each source sent them.
struct Inbox {
    receiver: Receiver<(usize, Vec<u8>)>,
    early: Vec<VecDeque<Vec<u8>>>,
}

impl LocalCluster {
    /// The `size` ranks of one cluster (move each to its own thread).
    pub fn ranks(size: usize) -> Vec<LocalCluster> {
        let (senders, receivers): (Vec<_>, Vec<_>) = (0..size).map(|_| channel()).unzip();
        receivers
            .into_iter()
            .enumerate()
            .map(|(rank, receiver)| {
                let inbox = Inbox { receiver, early: vec![VecDeque::new(); size] };
                LocalCluster { rank, senders: senders.clone(), inbox: Mutex::new(inbox) }
            })
            .collect()
    }

    fn error(&self, message: &str) -> CommError {
        CommError { rank: self.rank, size: self.senders.len(), message: message.to_string() }
    }

    /// Receives the next message from each rank. A rank that is one round
    /// ahead may already have sent its next one: that waits in the inbox,
    /// since each source's messages arrive in the order it sent them.
    fn receive_round(&self) -> Result<Vec<Vec<u8>>, CommError> {
        let mut inbox = self.inbox.lock().map_err(|_| self.error("inbox poisoned"))?;
        let inbox = &mut *inbox;
        while inbox.early.iter().any(VecDeque::is_empty) {
            let (from, bytes) =
                inbox.receiver.recv_timeout(SILENCE_LIMIT).map_err(|_| self.error("no word from a rank in 120 s"))?;
            inbox.early[from].push_back(bytes);
        }
        Ok(inbox.early.iter_mut().map(|queue| queue.pop_front().unwrap_or_default()).collect())
    }
}

impl Comm for LocalCluster {
    fn rank(&self) -> usize {
        self.rank
    }
    fn size(&self) -> usize {
        self.senders.len()
    }
    fn exchange(&self, outgoing: Vec<Vec<u8>>) -> Result<Vec<Vec<u8>>, CommError> {
        if outgoing.len() != self.size() {
            return Err(self.error("one buffer per rank is needed"));
        }
        for (to, bytes) in outgoing.into_iter().enumerate() {
            self.senders[to].send((self.rank, bytes)).map_err(|_| self.error("a rank has stopped"))?;
        }
        self.receive_round()
    }
    fn all_gather(&self, bytes: Vec<u8>) -> Result<Vec<Vec<u8>>, CommError> {
        self.exchange(vec![bytes; self.size()])
    }
}
