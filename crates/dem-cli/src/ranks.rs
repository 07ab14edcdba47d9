//! `mpirun -n P dem run SCENE.toml`: a run on several ranks.
//!
//! Rank 0 runs the run loop of [`crate::run_loop`] as on one rank, with a
//! copy of the whole world (the *view*) that it brings up to date from the
//! ranks' parts ([`dem_core::domain`]) only when something reads its
//! spheres: the progress line, a case's step hook, the end (series rows,
//! stop thresholds and frames are reduced or written in pieces). Each step
//! it orders the other ranks to step with it; they do nothing but follow
//! its orders ([`part_ways`]) until it releases them. Rank 0 reads and
//! writes the output folder, but for the VTK frames and the checkpoints,
//! which every rank writes its piece of (so the folder must be one that
//! every rank reaches, as on a cluster's shared file system).
//!
//! The transport is installed once per process ([`install`], by the MPI
//! build of the binary); without it, or on one rank, runs are as ever.

use crate::error::CliError;
use crate::run_folder;
use dem_contact::law::NamedLaw;
use dem_contact::{ContactLaw, Vec3};
use dem_core::checkpoint::{self, Stamp};
use dem_core::domain::comm::Comm;
use dem_core::domain::{DomainError, DomainWorld, SavedPart};
use dem_core::health::{BlowUp, HealthLimits};
use dem_core::measures::Figures;
use dem_core::measures::SphereTotals;
use dem_core::record::FinalSphere;
use dem_core::record::SphereBounds;
use dem_core::sample::SampleMeasures;
use dem_core::{Wall, World};
use serde::{de::DeserializeOwned, Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;

/// A transport that any thread may use (MPI initialised for that).
pub type Transport = dyn Comm + Send + Sync;

/// The process's transport and how to end every rank at once.
struct Installed {
    transport: Box<Transport>,
    abort: Box<dyn Fn(i32) + Send + Sync>,
}

static INSTALLED: OnceLock<Installed> = OnceLock::new();

/// Installs this process's transport, and `abort`, which ends every rank
/// with an exit code (MPI_Abort); once, before any command runs.
pub fn install(transport: Box<Transport>, abort: Box<dyn Fn(i32) + Send + Sync>) {
    if INSTALLED.set(Installed { transport, abort }).is_err() {
        panic!("the transport is installed once");
    }
}

/// The transport, when this process is one of several ranks.
pub fn transport() -> Option<&'static Transport> {
    INSTALLED.get().map(|i| &*i.transport).filter(|t| t.size() > 1)
}

/// True on every rank but 0 of a run on several ranks.
pub fn is_follower() -> bool {
    transport().is_some_and(|t| t.rank() != 0)
}

/// Every rank's `value`, by rank, when this process is one of several
/// ranks (collective: every rank calls it at the same point, before the
/// ranks part ways); `None` on one.
pub fn all_ranks<T: Serialize + DeserializeOwned>(value: &T) -> Option<Result<Vec<T>, CliError>> {
    transport().map(|t| gathered(t, value))
}

/// Every rank's `value`, by rank (collective).
fn gathered<T: Serialize + DeserializeOwned>(t: &Transport, value: &T) -> Result<Vec<T>, CliError> {
    let bytes = serde_json::to_vec(value).expect("a rank's value serialises");
    let all = t.all_gather(bytes).map_err(|e| CliError::Ranks(e.to_string()))?;
    all.iter().map(|b| serde_json::from_slice(b).map_err(|e| CliError::Ranks(e.to_string()))).collect()
}

/// The first of every rank's `found` (by rank) that is something, with
/// its rank (collective).
fn first_found<T: Serialize + DeserializeOwned>(
    t: &Transport,
    found: Option<T>,
) -> Result<Option<(usize, T)>, CliError> {
    Ok(gathered(t, &found)?.into_iter().enumerate().find_map(|(rank, f)| f.map(|f| (rank, f))))
}

/// Runs `task` on rank 0 only, and gives its outcome on every rank, when
/// this process is one of several ranks (collective: every rank calls it
/// at the same point, before the ranks part ways); on one, `task`'s.
pub fn on_rank_zero(task: impl FnOnce() -> Result<(), String>) -> Result<(), String> {
    first_error(if is_follower() { Ok(()) } else { task() })
}

/// The first error of every rank's `result` (by rank), on every rank,
/// when this process is one of several ranks (collective); on one, `result`.
fn first_error(result: Result<(), String>) -> Result<(), String> {
    let Some(t) = transport() else { return result };
    match first_found(t, result.err()) {
        Ok(None) => Ok(()),
        Ok(Some((0, message))) => Err(message),
        Ok(Some((rank, message))) => Err(format!("rank {rank}: {message}")),
        Err(e) => Err(e.to_string()),
    }
}

/// Ends every rank with `code` (an error that a rank cannot report to the others).
pub fn abort(code: i32) {
    if let Some(installed) = INSTALLED.get().filter(|i| i.transport.size() > 1) {
        (installed.abort)(code);
    }
}

/// What rank 0 orders the others to do next (each order is one collective
/// operation of every rank).
#[derive(Debug, Serialize, Deserialize)]
enum Order {
    /// Take your part of the world rank 0 sends ([`DomainWorld::scatter_from_root`]).
    Share,
    /// One step ([`DomainWorld::advance`]).
    Step,
    /// Send your spheres to rank 0 ([`DomainWorld::gather_whole`]).
    Gather,
    /// Send your spheres' centres to rank 0 ([`DomainWorld::gather_positions`]).
    Positions,
    /// Add up your part's figures with the others' ([`DomainWorld::figures`]).
    Figures,
    /// Add up your part's sums of the sample in this box
    /// ([`DomainWorld::sample_measures`]; corners as the bits of x, y, z, m).
    Sample {
        /// The lower corner.
        min: [u64; 3],
        /// The upper corner.
        max: [u64; 3],
    },
    /// Look for a blow-up in your part and send what you found.
    Health,
    /// Add up your spheres' mass and height with the others' ([`DomainWorld::sphere_totals`]).
    Totals,
    /// Take these walls, the whole world's after a change ([`DomainWorld::set_walls`]).
    Walls(Vec<Wall>),
    /// Send what `final_state.csv` holds of your spheres to rank 0
    /// ([`DomainWorld::gather_final_spheres`]).
    FinalSpheres,
    /// Write your pieces of this VTK frame into this folder ([`DomainWorld::write_frame_pieces`]).
    Pieces {
        /// The output folder.
        dir: PathBuf,
        /// The frame's number.
        frame: u64,
        /// Contacts too.
        with_contacts: bool,
    },
    /// Save your piece of the checkpoint of this step into this folder
    /// ([`DomainWorld::saved_part`]), stamped with this stamp.
    SavePiece {
        /// The output folder.
        dir: PathBuf,
        /// The step (in the piece's name).
        step: u64,
        /// What the checkpoint is stamped with.
        stamp: Stamp,
    },
    /// Take up your part again from your piece of the checkpoint in this
    /// folder, one of these (by rank), stamped with this stamp, and the
    /// frame rank 0 sends ([`DomainWorld::from_saved`]).
    Resume {
        /// The output folder.
        dir: PathBuf,
        /// Every rank's piece, by rank.
        pieces: Vec<String>,
        /// What the checkpoint is stamped with.
        stamp: Stamp,
    },
    /// Stop, with this exit code.
    Release(u8),
}

fn send_order(t: &Transport, order: &Order) -> Result<(), CliError> {
    let bytes = serde_json::to_vec(order).expect("an order serialises");
    t.all_gather(bytes).map_err(|e| CliError::Ranks(e.to_string()))?;
    Ok(())
}

fn receive_order(t: &Transport) -> Result<Order, CliError> {
    let bytes = t.all_gather(Vec::new()).map_err(|e| CliError::Ranks(e.to_string()))?;
    serde_json::from_slice(&bytes[0])
        .map_err(|e| CliError::Ranks(format!("rank {}: an order of rank 0: {e}", t.rank())))
}

impl From<DomainError> for CliError {
    fn from(e: DomainError) -> Self {
        CliError::Ranks(e.to_string())
    }
}

/// Set on rank 0 once the other ranks follow its orders.
static FOLLOWED: AtomicBool = AtomicBool::new(false);

/// Where rank 0 and the others part: rank 0 goes on (`Ok`), alone to build
/// the world and to touch the output folder, and the others follow its
/// orders until released (the error they end with, [`CliError::Released`]).
/// Every rank calls it at the same point, once the input is read and
/// checked the same way on all (an error before it is every rank's,
/// reported by rank 0). On one rank it does nothing.
pub fn part_ways<L: NamedLaw>() -> Result<(), CliError> {
    part_ways_with::<L>(None).map(|_| ())
}

/// This rank's part of a world split over the ranks.
pub type Part<L> = DomainWorld<L, &'static Transport>;

/// [`part_ways`] when every rank already holds its `part` of the world
/// (built on the ranks, [`Root::from_part`]): rank 0 gets its own back,
/// and the others follow rank 0's orders on theirs.
pub fn part_ways_with<L: NamedLaw>(part: Option<Part<L>>) -> Result<Option<Part<L>>, CliError> {
    let Some(t) = transport() else { return Ok(part) };
    if t.rank() == 0 {
        FOLLOWED.store(true, Ordering::SeqCst);
        return Ok(part);
    }
    Err(follow::<L>(part))
}

/// Releases the other ranks with `code` when this is rank 0 of several and
/// they follow its orders. Errors are not reported: the ranks are stopping.
pub fn release_followers(code: u8) {
    if let Some(t) = transport().filter(|t| t.rank() == 0) {
        if FOLLOWED.swap(false, Ordering::SeqCst) {
            let _ = send_order(t, &Order::Release(code));
        }
    }
}

/// The part of rank 0 in a run on several ranks.
pub struct Root<L: ContactLaw> {
    transport: &'static Transport,
    domain: DomainWorld<L, &'static Transport>,
    /// The view matches the parts (nothing has stepped since the last gather).
    view_current: bool,
}

impl<L: NamedLaw> Root<L> {
    /// Rank 0's side of a world whose parts the ranks built themselves
    /// (this is rank 0's part): no rank holds the whole world, and a view
    /// of it is gathered only if something asks for it ([`Root::sync`]).
    pub fn from_part(domain: Part<L>) -> Self {
        let transport = transport().expect("a part exists on several ranks");
        Root { transport, domain, view_current: false }
    }

    /// Rank 0's side of a run taken up again from a checkpoint saved in
    /// `pieces` (by rank, as many as the ranks) in `dir`, stamped `stamp`,
    /// beside `frame` (the world without spheres): every rank takes up
    /// its own piece, and no rank puts the whole world together.
    pub fn resume(dir: &Path, pieces: &[String], stamp: &Stamp, frame: &World<L>) -> Result<Self, CliError> {
        let transport = transport().expect("a resume on several ranks");
        let order = Order::Resume { dir: dir.to_path_buf(), pieces: pieces.to_vec(), stamp: stamp.clone() };
        send_order(transport, &order)?;
        Ok(Self::from_part(take_up_piece(transport, dir, pieces, stamp, Some(frame))?))
    }

    /// Shares `view` out to the ranks (when there are several).
    pub fn share(view: &World<L>) -> Result<Option<Self>, CliError> {
        let Some(t) = transport() else { return Ok(None) };
        send_order(t, &Order::Share)?;
        let mut domain = DomainWorld::scatter_from_root(Some(view), t)?;
        domain.continue_timings(*view.timings());
        Ok(Some(Root { transport: t, domain, view_current: true }))
    }

    /// One step of every rank; `view` gets the clock, walls and breaks.
    pub fn step(&mut self, view: &mut World<L>) -> Result<(), CliError> {
        send_order(self.transport, &Order::Step)?;
        let breaks = self.domain.advance()?;
        self.domain.update_view(view, breaks);
        self.view_current = false;
        Ok(())
    }

    /// Brings `view` up to date: every sphere and pair as the parts have them.
    pub fn sync(&mut self, view: &mut World<L>) -> Result<(), CliError> {
        if self.view_current {
            return Ok(());
        }
        send_order(self.transport, &Order::Gather)?;
        self.domain.gather_into(Some(view))?;
        self.view_current = true;
        Ok(())
    }

    /// The centres of the whole world's spheres, in its order (a gather
    /// of them alone, not of the whole world).
    pub fn positions(&mut self) -> Result<Vec<Vec3>, CliError> {
        send_order(self.transport, &Order::Positions)?;
        let positions = self.domain.gather_positions()?;
        positions.ok_or_else(|| CliError::Ranks("rank 0 got no positions".into()))
    }

    /// The whole world's figures, reduced over the ranks (no gather).
    pub fn figures(&mut self) -> Result<Figures, CliError> {
        send_order(self.transport, &Order::Figures)?;
        Ok(self.domain.figures()?)
    }

    /// Shares `view` out again after it was changed (e.g. cemented).
    pub fn reshare(&mut self, view: &World<L>) -> Result<(), CliError> {
        send_order(self.transport, &Order::Share)?;
        self.domain = DomainWorld::scatter_from_root(Some(view), self.transport)?;
        self.domain.continue_timings(*view.timings());
        self.view_current = true;
        Ok(())
    }

    /// The measures of the sample in the box [`min`, `max`], reduced over
    /// the ranks (no gather); `None` when the box has no volume.
    pub fn sample_measures(&mut self, min: Vec3, max: Vec3) -> Result<Option<SampleMeasures>, CliError> {
        send_order(self.transport, &Order::Sample { min: bits_of(&min), max: bits_of(&max) })?;
        Ok(self.domain.sample_measures(min, max)?)
    }

    /// How many ranks.
    pub fn ranks(&self) -> usize {
        self.transport.size()
    }

    /// Every rank writes its pieces of VTK frame `frame` into `dir`; the
    /// box of all ranks' spheres.
    pub fn write_pieces(&mut self, dir: &Path, frame: u64, with_contacts: bool) -> Result<SphereBounds, CliError> {
        send_order(self.transport, &Order::Pieces { dir: dir.to_path_buf(), frame, with_contacts })?;
        Ok(self.domain.write_frame_pieces(dir, frame, with_contacts)?)
    }

    /// Every rank saves its piece of the checkpoint of `step` into `dir`
    /// ([`run_folder::checkpoint_piece`]): no rank gathers the world for it.
    pub fn save_pieces(&mut self, dir: &Path, step: u64, stamp: &Stamp) -> Result<(), CliError> {
        send_order(self.transport, &Order::SavePiece { dir: dir.to_path_buf(), step, stamp: stamp.clone() })?;
        save_piece(&self.domain, dir, step, stamp)
    }

    /// The whole world's sphere mass and height, reduced over the ranks (no gather).
    pub fn sphere_totals(&mut self) -> Result<SphereTotals, CliError> {
        send_order(self.transport, &Order::Totals)?;
        Ok(self.domain.sphere_totals()?)
    }

    /// Gives every rank the walls of `view`, changed (no gather, no sharing out).
    pub fn set_walls(&mut self, view: &World<L>) -> Result<(), CliError> {
        let walls = view.walls().to_vec();
        send_order(self.transport, &Order::Walls(walls.clone()))?;
        self.domain.set_walls(walls);
        Ok(())
    }

    /// What `final_state.csv` holds of every sphere, in the whole world's
    /// order (a gather of that alone).
    pub fn final_spheres(&mut self) -> Result<Vec<FinalSphere>, CliError> {
        send_order(self.transport, &Order::FinalSpheres)?;
        let spheres = self.domain.gather_final_spheres()?;
        spheres.ok_or_else(|| CliError::Ranks("rank 0 got no spheres".into()))
    }

    /// The first blow-up any rank finds in its part (by rank).
    pub fn blow_up(&mut self) -> Result<Option<BlowUp>, CliError> {
        send_order(self.transport, &Order::Health)?;
        health_of(&self.domain)
    }
}

/// The bits of a point's coordinates (an order carries them exactly).
fn bits_of(point: &Vec3) -> [u64; 3] {
    [point.x.to_bits(), point.y.to_bits(), point.z.to_bits()]
}

/// The point of [`bits_of`].
fn point_of(bits: [u64; 3]) -> Vec3 {
    Vec3::new(f64::from_bits(bits[0]), f64::from_bits(bits[1]), f64::from_bits(bits[2]))
}

/// Saves this rank's piece of the checkpoint of `step` into `dir`; every
/// rank's outcome is gathered, and the first failure (by rank) is every
/// rank's error.
fn save_piece<L: NamedLaw>(
    domain: &DomainWorld<L, &'static Transport>,
    dir: &Path,
    step: u64,
    stamp: &Stamp,
) -> Result<(), CliError> {
    let path = dir.join(run_folder::checkpoint_piece(step, domain.comm().rank()));
    let failed = checkpoint::save(&domain.saved_part(), stamp, &path).err().map(|e| e.to_string());
    match first_found(*domain.comm(), failed)? {
        Some((rank, message)) => {
            Err(CliError::Message(format!("rank {rank} could not save its piece of the checkpoint: {message}")))
        }
        None => Ok(()),
    }
}

/// This rank's part taken up again from its piece (of `pieces`, by rank)
/// of the checkpoint in `dir`, stamped `stamp`, and the frame rank 0 sends
/// (`Some` there); a piece that cannot be read is every rank's error, with
/// the first (by rank) that failed (collective).
fn take_up_piece<L: NamedLaw>(
    t: &'static Transport,
    dir: &Path,
    pieces: &[String],
    stamp: &Stamp,
    frame: Option<&World<L>>,
) -> Result<Part<L>, CliError> {
    let frame: World<L> = dem_core::domain::from_root::broadcast(&t, frame)?;
    let (rank, ranks, step) = (t.rank(), t.size(), frame.step_count());
    let path = dir.join(&pieces[rank]);
    let loaded = match path.is_file() {
        false => Err(run_folder::cannot_resume(format!(
            "{}: this piece of the checkpoint of step {step} on {ranks} ranks is missing",
            path.display()
        ))),
        true => run_folder::load_checkpoint::<SavedPart<L::State>>(&path, stamp),
    };
    let loaded = loaded.and_then(|piece| match piece.check(rank, ranks, step) {
        Ok(()) => Ok(piece),
        Err(e) => Err(run_folder::cannot_resume(format!("{}: {e}", path.display()))),
    });
    let (piece, failed) = match loaded {
        Ok(piece) => (Some(piece), None),
        Err(e) => (None, Some(e.to_string())),
    };
    if let Some((rank, message)) = first_found(t, failed)? {
        return Err(CliError::Message(format!("rank {rank}: {message}")));
    }
    let piece = piece.expect("every rank read its piece");
    DomainWorld::from_saved(frame, piece, t).map_err(|e| run_folder::cannot_resume(e.to_string()))
}

/// Every rank's finding of a blow-up, gathered; the first by rank.
fn health_of<L: NamedLaw>(domain: &DomainWorld<L, &'static Transport>) -> Result<Option<BlowUp>, CliError> {
    let found = domain.part().blow_up(&HealthLimits::default());
    Ok(first_found(*domain.comm(), found)?.map(|(_, blow_up)| blow_up))
}

/// The loop of every rank but 0: follows rank 0's orders until released;
/// ends with [`CliError::Released`] and the exit code rank 0 gave.
fn follow<L: NamedLaw>(part: Option<Part<L>>) -> CliError {
    let Some(t) = transport() else { return CliError::Message("no ranks to follow".into()) };
    match follow_orders::<L>(t, part) {
        Ok(code) => CliError::Released(code),
        Err(CliError::Ranks(message)) => CliError::Ranks(format!("rank {}: {message}", t.rank())),
        Err(e) => e,
    }
}

fn follow_orders<L: NamedLaw>(t: &'static Transport, part: Option<Part<L>>) -> Result<u8, CliError> {
    let mut domain = part;
    let no_part = || CliError::Ranks("an order before the world was shared out".into());
    loop {
        match receive_order(t)? {
            Order::Share => domain = Some(DomainWorld::scatter_from_root(None, t)?),
            Order::Step => {
                domain.as_mut().ok_or_else(no_part)?.advance()?;
            }
            Order::Gather => {
                domain.as_ref().ok_or_else(no_part)?.gather_into(None)?;
            }
            Order::Positions => {
                domain.as_ref().ok_or_else(no_part)?.gather_positions()?;
            }
            Order::Figures => {
                domain.as_ref().ok_or_else(no_part)?.figures()?;
            }
            Order::Sample { min, max } => {
                domain.as_ref().ok_or_else(no_part)?.sample_measures(point_of(min), point_of(max))?;
            }
            Order::Health => {
                health_of(domain.as_ref().ok_or_else(no_part)?)?;
            }
            Order::Totals => {
                domain.as_ref().ok_or_else(no_part)?.sphere_totals()?;
            }
            Order::Walls(walls) => domain.as_mut().ok_or_else(no_part)?.set_walls(walls),
            Order::FinalSpheres => {
                domain.as_ref().ok_or_else(no_part)?.gather_final_spheres()?;
            }
            Order::Pieces { dir, frame, with_contacts } => {
                domain.as_ref().ok_or_else(no_part)?.write_frame_pieces(&dir, frame, with_contacts)?;
            }
            Order::SavePiece { dir, step, stamp } => {
                save_piece(domain.as_ref().ok_or_else(no_part)?, &dir, step, &stamp)?;
            }
            // A piece refused is every rank's refusal, which rank 0 reports
            // before it releases the others: they go on following it.
            Order::Resume { dir, pieces, stamp } => domain = take_up_piece(t, &dir, &pieces, &stamp, None).ok(),
            Order::Release(code) => return Ok(code),
        }
    }
}
