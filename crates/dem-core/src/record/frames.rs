//! VTK frames of a world: particles (points with radius, velocity, angular
//! velocity, clump id, coordination number), contacts and bonds (lines
//! between centres with normal and shear force, bond state and distance),
//! and walls (surfaces).

use crate::output::{
    cylinder_mesh, plane_quad, plane_square, write_lines, write_points, Field, OutputError, SurfaceMesh,
};
use crate::spheres::NO_CLUMP;
use crate::wall::WallShape;
use crate::world::World;
use dem_contact::{ContactLaw, Vec3};
use std::path::Path;

/// The files of frame number `frame`, as (part, file relative to the output
/// folder): particles always, contacts when `with_contacts`, walls when the
/// world has any.
pub fn frame_files<L: ContactLaw>(frame: u64, world: &World<L>, with_contacts: bool) -> Vec<(&'static str, String)> {
    let mut files = vec![("particles", format!("vtk/particles_{frame:06}.vtp"))];
    if with_contacts {
        files.push(("contacts", format!("vtk/contacts_{frame:06}.vtp")));
    }
    if !world.walls.is_empty() {
        files.push(("walls", format!("vtk/walls_{frame:06}.vtp")));
    }
    files
}

/// Writes frame number `frame` into `dir/vtk/` (created if missing) and
/// returns its [`frame_files`].
pub fn write_frame<L: ContactLaw>(
    dir: &Path,
    frame: u64,
    world: &World<L>,
    with_contacts: bool,
) -> Result<Vec<(&'static str, String)>, OutputError> {
    std::fs::create_dir_all(dir.join("vtk")).map_err(|e| OutputError::io(dir, e))?;
    let files = frame_files(frame, world, with_contacts);
    for (part, name) in &files {
        let path = dir.join(name);
        match *part {
            "particles" => write_particles(&path, world)?,
            "contacts" => write_contacts(&path, world)?,
            _ => write_walls(&path, world)?,
        }
    }
    Ok(files)
}

/// The spheres alive, as points.
pub fn write_particles<L: ContactLaw>(path: &Path, world: &World<L>) -> Result<(), OutputError> {
    let s = &world.spheres;
    let alive: Vec<usize> = (0..s.len()).filter(|&i| s.alive[i]).collect();
    let coordination = world.coordination_numbers();
    let pick = |v: &[Vec3]| alive.iter().map(|&i| v[i]).collect::<Vec<_>>();
    let points = pick(&s.position);
    let velocity = pick(&s.velocity);
    let spin = pick(&s.angular_velocity);
    let radius: Vec<f64> = alive.iter().map(|&i| s.radius[i]).collect();
    let id: Vec<i64> = alive.iter().map(|&i| s.id[i] as i64).collect();
    let clump: Vec<i64> = alive.iter().map(|&i| if s.clump[i] == NO_CLUMP { -1 } else { s.clump[i] as i64 }).collect();
    let z: Vec<i64> = alive.iter().map(|&i| coordination[i] as i64).collect();
    write_points(
        path,
        &points,
        &[
            Field::Scalar { name: "radius", values: &radius },
            Field::Vector { name: "velocity", values: &velocity },
            Field::Vector { name: "angular_velocity", values: &spin },
            Field::Int { name: "id", values: &id },
            Field::Int { name: "clump", values: &clump },
            Field::Int { name: "coordination", values: &z },
        ],
    )
}

/// Sphere–sphere contacts and bonds as lines between the centres.
pub fn write_contacts<L: ContactLaw>(path: &Path, world: &World<L>) -> Result<(), OutputError> {
    let pairs = &world.sphere_pairs;
    let mut segments = Vec::new();
    let (mut normal, mut shear, mut bonded, mut distance) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for k in 0..pairs.len() {
        let (Some(state), Some(result)) = (&pairs.states[k], pairs.results.get(k)) else { continue };
        let [i, j] = pairs.pairs[k];
        segments.push([i, j]);
        normal.push(result.normal_force_n);
        shear.push(result.shear_force_n);
        bonded.push(world.law.is_bonded(state) as i64);
        distance.push((world.spheres.position[j as usize] - world.spheres.position[i as usize]).norm());
    }
    write_lines(
        path,
        &world.spheres.position,
        &segments,
        &[
            Field::Scalar { name: "normal_force", values: &normal },
            Field::Scalar { name: "shear_force", values: &shear },
            Field::Int { name: "bonded", values: &bonded },
            Field::Scalar { name: "distance", values: &distance },
        ],
    )
}

/// Active walls as surfaces; infinite planes are drawn as squares twice the
/// size of the particles' bounding box.
pub fn write_walls<L: ContactLaw>(path: &Path, world: &World<L>) -> Result<(), OutputError> {
    let s = &world.spheres;
    let extent = bounding_extent(&s.position, &s.alive).max(1e-3);
    let mut mesh = SurfaceMesh::default();
    let mut wall_index = Vec::new();
    for (k, wall) in world.walls.iter().enumerate().filter(|(_, w)| w.active) {
        let part = match wall.shape {
            WallShape::Plane { point, bounds: Some(rect), .. } => {
                plane_quad(point, rect.axis_u, rect.axis_v, rect.half_size_m[0], rect.half_size_m[1])
            }
            WallShape::Plane { point, normal, bounds: None } => plane_square(point, normal, extent),
            WallShape::Cylinder { axis_point, radius_m, z_min_m, z_max_m } => {
                cylinder_mesh([axis_point.x, axis_point.y], radius_m, z_min_m, z_max_m, 48)
            }
        };
        let range = mesh.append(&part);
        wall_index.extend(range.map(|_| k as i64));
    }
    mesh.write(path, &[Field::Int { name: "wall", values: &wall_index }])
}

fn bounding_extent(points: &[Vec3], alive: &[bool]) -> f64 {
    let mut lo = Vec3::repeat(f64::INFINITY);
    let mut hi = Vec3::repeat(f64::NEG_INFINITY);
    for (p, _) in points.iter().zip(alive).filter(|(_, a)| **a) {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    if lo.x.is_finite() {
        (hi - lo).norm()
    } else {
        0.0
    }
}
