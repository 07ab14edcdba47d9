//! Domain decomposition: one world split over several ranks (MPI processes,
//! or threads standing in for them), each stepping the spheres it owns with
//! ghost copies of their neighbours, with the same bits as one world.

pub mod comm;
