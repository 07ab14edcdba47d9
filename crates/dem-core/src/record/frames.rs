//! VTK frames of a world: particles (points with radius, velocity, angular
//! velocity, clump id, coordination number), contacts and bonds (lines
//! between centres with normal and shear force, bond state and distance),
//! and walls (surfaces). A world split over several ranks writes its
//! particles and contacts in pieces, one per rank, tied by a `.pvtp` file.

use crate::output::{
    cylinder_mesh, plane_quad, plane_square, write_lines, write_points, write_pvtp, Field, OutputError, SurfaceMesh,
};
use crate::spheres::NO_CLUMP;
use crate::wall::WallShape;
use crate::world::World;
use dem_contact::{ContactLaw, Vec3};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Which part of a world a frame file shows.
#[derive(Clone, Copy)]
pub enum Shown<'a> {
    /// All of it (the world of one rank).
    Whole,
    /// One rank's piece of a world split over several: the spheres it owns
    /// (`owned`, by index in its part), its clumps numbered as in the whole
    /// world (`clump_global`), and the pairs whose first sphere it owns.
    Piece {
        /// True for the spheres of the part that the rank owns.
        owned: &'a [bool],
        /// Index in the whole world of each clump of the part.
        clump_global: &'a [u32],
    },
}

impl Shown<'_> {
    /// True when sphere `i` is shown (if alive), and the pairs it is the first body of.
    fn sphere(&self, i: usize) -> bool {
        match self {
            Shown::Whole => true,
            Shown::Piece { owned, .. } => owned[i],
        }
    }

    /// The number shown for clump index `c` of the world (-1: no clump).
    fn clump(&self, c: u32) -> i64 {
        match (c, self) {
            (NO_CLUMP, _) => -1,
            (c, Shown::Whole) => c as i64,
            (c, Shown::Piece { clump_global, .. }) => clump_global[c as usize] as i64,
        }
    }
}

/// The parts of a frame drawn from the spheres, which a world split over
/// several ranks writes in pieces, one per rank.
const PIECEWISE_PARTS: [&str; 2] = ["particles", "contacts"];

/// The files of frame number `frame`, as (part, file relative to the output
/// folder): particles always, contacts when `with_contacts`, walls when the
/// world has any. With `pieces` > 1 (a world split over that many ranks)
/// particles and contacts are `.pvtp` files, the index of their pieces
/// ([`piece_files`]).
pub fn frame_files<L: ContactLaw>(
    frame: u64,
    world: &World<L>,
    with_contacts: bool,
    pieces: usize,
) -> Vec<(&'static str, String)> {
    let extension = if pieces > 1 { "pvtp" } else { "vtp" };
    let mut files = vec![("particles", format!("vtk/particles_{frame:06}.{extension}"))];
    if with_contacts {
        files.push(("contacts", format!("vtk/contacts_{frame:06}.{extension}")));
    }
    if !world.walls.is_empty() {
        files.push(("walls", format!("vtk/walls_{frame:06}.vtp")));
    }
    files
}

/// The piece of `part` (particles or contacts) of frame `frame` that rank
/// `rank` writes, relative to the `vtk/` folder.
fn piece_name(part: &str, frame: u64, rank: usize) -> String {
    format!("{part}_{frame:06}_p{rank}.vtp")
}

/// Every piece file of frame `frame` on `pieces` ranks, relative to the
/// output folder (none on one rank).
pub fn piece_files(frame: u64, with_contacts: bool, pieces: usize) -> Vec<String> {
    let parts = &PIECEWISE_PARTS[..if with_contacts { 2 } else { 1 }];
    match pieces {
        0 | 1 => Vec::new(),
        _ => parts
            .iter()
            .flat_map(|part| (0..pieces).map(move |r| format!("vtk/{}", piece_name(part, frame, r))))
            .collect(),
    }
}

/// Writes frame number `frame` of a whole world into `dir/vtk/` (created if
/// missing) and returns its [`frame_files`].
pub fn write_frame<L: ContactLaw>(
    dir: &Path,
    frame: u64,
    world: &World<L>,
    with_contacts: bool,
) -> Result<Vec<(&'static str, String)>, OutputError> {
    std::fs::create_dir_all(dir.join("vtk")).map_err(|e| OutputError::io(dir, e))?;
    let files = frame_files(frame, world, with_contacts, 1);
    for (part, name) in &files {
        let path = dir.join(name);
        match *part {
            "particles" => write_particles(&path, world, Shown::Whole)?,
            "contacts" => write_contacts(&path, world, Shown::Whole)?,
            _ => write_walls(&path, world, SphereBounds::of(world, Shown::Whole).extent_m())?,
        }
    }
    Ok(files)
}

/// Writes rank `rank`'s pieces of frame `frame` (particles, and contacts
/// when `with_contacts`) from `part`, its part of a world split over
/// several ranks, into `dir/vtk/` (created if missing).
pub fn write_piece<L: ContactLaw>(
    dir: &Path,
    frame: u64,
    rank: usize,
    part: &World<L>,
    shown: Shown,
    with_contacts: bool,
) -> Result<(), OutputError> {
    std::fs::create_dir_all(dir.join("vtk")).map_err(|e| OutputError::io(dir, e))?;
    write_particles(&dir.join("vtk").join(piece_name("particles", frame, rank)), part, shown)?;
    if with_contacts {
        write_contacts(&dir.join("vtk").join(piece_name("contacts", frame, rank)), part, shown)?;
    }
    Ok(())
}

/// Writes the rest of frame `frame` of a world split over `pieces` ranks,
/// once every rank has written its pieces ([`write_piece`]): the `.pvtp`
/// index of each part, and the walls of `world` (drawn for spheres spanning
/// `spheres`). Returns its [`frame_files`].
pub fn write_frame_of_pieces<L: ContactLaw>(
    dir: &Path,
    frame: u64,
    world: &World<L>,
    spheres: SphereBounds,
    with_contacts: bool,
    pieces: usize,
) -> Result<Vec<(&'static str, String)>, OutputError> {
    let files = frame_files(frame, world, with_contacts, pieces);
    for (part, name) in &files {
        let path = dir.join(name);
        let sources: Vec<String> = (0..pieces).map(|r| piece_name(part, frame, r)).collect();
        match *part {
            "particles" => write_pvtp(&path, &sources, &ParticleColumns::default().fields(), &[])?,
            "contacts" => write_pvtp(&path, &sources, &[], &ContactColumns::default().fields())?,
            _ => write_walls(&path, world, spheres.extent_m())?,
        }
    }
    Ok(files)
}

/// The columns of a particles file, one value per sphere shown.
#[derive(Default)]
struct ParticleColumns {
    points: Vec<Vec3>,
    radius: Vec<f64>,
    velocity: Vec<Vec3>,
    spin: Vec<Vec3>,
    id: Vec<i64>,
    clump: Vec<i64>,
    coordination: Vec<i64>,
}

impl ParticleColumns {
    fn of<L: ContactLaw>(world: &World<L>, shown: Shown) -> Self {
        let s = &world.spheres;
        let coordination = world.coordination_numbers();
        let mut c = ParticleColumns::default();
        for i in (0..s.len()).filter(|&i| s.alive[i] && shown.sphere(i)) {
            c.points.push(s.position[i]);
            c.radius.push(s.radius[i]);
            c.velocity.push(s.velocity[i]);
            c.spin.push(s.angular_velocity[i]);
            c.id.push(s.id[i] as i64);
            c.clump.push(shown.clump(s.clump[i]));
            c.coordination.push(coordination[i] as i64);
        }
        c
    }

    fn fields(&self) -> [Field<'_>; 6] {
        [
            Field::Scalar { name: "radius", values: &self.radius },
            Field::Vector { name: "velocity", values: &self.velocity },
            Field::Vector { name: "angular_velocity", values: &self.spin },
            Field::Int { name: "id", values: &self.id },
            Field::Int { name: "clump", values: &self.clump },
            Field::Int { name: "coordination", values: &self.coordination },
        ]
    }
}

/// The spheres alive (of those shown), as points.
fn write_particles<L: ContactLaw>(path: &Path, world: &World<L>, shown: Shown) -> Result<(), OutputError> {
    let columns = ParticleColumns::of(world, shown);
    write_points(path, &columns.points, &columns.fields())
}

/// The columns of a contacts file, one value per contact or bond shown.
#[derive(Default)]
struct ContactColumns {
    segments: Vec<[u32; 2]>,
    normal: Vec<f64>,
    shear: Vec<f64>,
    bonded: Vec<i64>,
    distance: Vec<f64>,
}

impl ContactColumns {
    fn of<L: ContactLaw>(world: &World<L>, shown: Shown) -> Self {
        let pairs = &world.sphere_pairs;
        let mut c = ContactColumns::default();
        for k in 0..pairs.len() {
            let (Some(state), Some(result)) = (&pairs.states[k], pairs.results.get(k)) else { continue };
            let [i, j] = pairs.pairs[k];
            if !shown.sphere(i as usize) {
                continue;
            }
            c.segments.push([i, j]);
            c.normal.push(result.normal_force_n);
            c.shear.push(result.shear_force_n);
            c.bonded.push(world.law.is_bonded(state) as i64);
            c.distance.push((world.spheres.position[j as usize] - world.spheres.position[i as usize]).norm());
        }
        c
    }

    fn fields(&self) -> [Field<'_>; 4] {
        [
            Field::Scalar { name: "normal_force", values: &self.normal },
            Field::Scalar { name: "shear_force", values: &self.shear },
            Field::Int { name: "bonded", values: &self.bonded },
            Field::Scalar { name: "distance", values: &self.distance },
        ]
    }
}

/// Sphere–sphere contacts and bonds (of the spheres shown) as lines between
/// the centres.
fn write_contacts<L: ContactLaw>(path: &Path, world: &World<L>, shown: Shown) -> Result<(), OutputError> {
    let columns = ContactColumns::of(world, shown);
    write_lines(path, &world.spheres.position, &columns.segments, &columns.fields())
}

/// The box of the centres of a world's live spheres (of those shown), m.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct SphereBounds {
    lo: Vec3,
    hi: Vec3,
}

impl SphereBounds {
    /// The box of the live spheres of `world` that `shown` shows.
    pub fn of<L: ContactLaw>(world: &World<L>, shown: Shown) -> Self {
        let s = &world.spheres;
        let mut bounds = SphereBounds { lo: Vec3::repeat(f64::INFINITY), hi: Vec3::repeat(f64::NEG_INFINITY) };
        for i in (0..s.len()).filter(|&i| s.alive[i] && shown.sphere(i)) {
            bounds.lo = bounds.lo.inf(&s.position[i]);
            bounds.hi = bounds.hi.sup(&s.position[i]);
        }
        bounds
    }

    /// The box of both (the same whatever the order).
    pub fn merged(self, other: SphereBounds) -> Self {
        SphereBounds { lo: self.lo.inf(&other.lo), hi: self.hi.sup(&other.hi) }
    }

    /// The length of the box's diagonal, m, at least 1 mm (how far the
    /// squares that draw infinite planes reach).
    fn extent_m(&self) -> f64 {
        let diagonal = if self.lo.x.is_finite() { (self.hi - self.lo).norm() } else { 0.0 };
        diagonal.max(1e-3)
    }
}

/// Active walls as surfaces; infinite planes are drawn as squares reaching
/// `extent_m` from their point on each axis (the diagonal of the spheres'
/// box, [`SphereBounds`]).
pub fn write_walls<L: ContactLaw>(path: &Path, world: &World<L>, extent_m: f64) -> Result<(), OutputError> {
    let mut mesh = SurfaceMesh::default();
    let mut wall_index = Vec::new();
    for (k, wall) in world.walls.iter().enumerate().filter(|(_, w)| w.active) {
        let part = match wall.shape {
            WallShape::Plane { point, bounds: Some(rect), .. } => {
                plane_quad(point, rect.axis_u, rect.axis_v, rect.half_size_m[0], rect.half_size_m[1])
            }
            WallShape::Plane { point, normal, bounds: None } => plane_square(point, normal, extent_m),
            WallShape::Cylinder { axis_point, radius_m, z_min_m, z_max_m } => {
                cylinder_mesh([axis_point.x, axis_point.y], radius_m, z_min_m, z_max_m, 48)
            }
        };
        let range = mesh.append(&part);
        wall_index.extend(range.map(|_| k as i64));
    }
    mesh.write(path, &[Field::Int { name: "wall", values: &wall_index }])
}
