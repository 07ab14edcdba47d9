//! Values that rank 0 alone holds, sent to the other ranks or gathered from
//! them, before a [`super::DomainWorld`] exists or beside one (a packing's
//! cloud, which only rank 0 makes, and the packing, which only it writes).
//! Collective: every rank calls each at the same point.

use super::{decode, encode, DomainError};
use crate::domain::comm::Comm;
use serde::{de::DeserializeOwned, Serialize};

/// Rank 0's `value` (`Some` there, `None` elsewhere), on every rank.
pub fn broadcast<T: Serialize + DeserializeOwned, C: Comm>(comm: &C, value: Option<&T>) -> Result<T, DomainError> {
    let bytes = comm.all_gather(value.map(encode).unwrap_or_default())?;
    decode(comm.rank(), &bytes[0])
}

/// Each rank's share of `shares` (one per rank, by rank: `Some` on rank 0,
/// `None` elsewhere).
pub fn scatter<T: Serialize + DeserializeOwned + Default, C: Comm>(
    comm: &C,
    shares: Option<Vec<T>>,
) -> Result<T, DomainError> {
    let outgoing = match shares {
        Some(shares) => shares.iter().map(encode).collect(),
        None => vec![Vec::new(); comm.size()],
    };
    let incoming = comm.exchange(outgoing)?;
    decode(comm.rank(), &incoming[0])
}

/// Every rank's `value`, by rank, on rank 0 (`None` elsewhere).
pub fn gather<T: Serialize + DeserializeOwned, C: Comm>(comm: &C, value: &T) -> Result<Option<Vec<T>>, DomainError> {
    let mut outgoing = vec![Vec::new(); comm.size()];
    outgoing[0] = encode(value);
    let incoming = comm.exchange(outgoing)?;
    if comm.rank() != 0 {
        return Ok(None);
    }
    incoming.iter().map(|b| decode(0, b)).collect::<Result<Vec<T>, _>>().map(Some)
}
