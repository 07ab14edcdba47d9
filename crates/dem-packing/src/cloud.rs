//! A random loose cloud without overlaps: grains are placed one after the
//! other (largest first) at uniformly random positions inside the
//! container, and a position is kept if the grain overlaps none placed
//! before. Overlaps are looked up in a uniform cell grid, so the time is
//! close to linear in N as long as the cloud is loose (random sequential
//! addition jams near a solid fraction of 0.38; clouds are made at 0.25 by
//! default, then densified).

use crate::container::Container;
use crate::error::{PackError, Result};
use crate::packing::Packing;
use crate::triad::{random_orientation, Body};
use dem_contact::Vec3;
use rand::RngExt;

/// Options of [`cloud`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CloudOptions {
    /// Random positions tried per grain before giving up.
    pub max_attempts: usize,
}

impl Default for CloudOptions {
    fn default() -> Self {
        CloudOptions { max_attempts: 5000 }
    }
}

/// A uniform grid of cells holding the spheres placed so far (linked lists).
pub struct PlacementGrid {
    origin: Vec3,
    cell_m: f64,
    dims: [usize; 3],
    head: Vec<u32>,
    next: Vec<u32>,
    positions: Vec<Vec3>,
    radii: Vec<f64>,
    r_max: f64,
}

const EMPTY: u32 = u32::MAX;

impl PlacementGrid {
    /// A grid over `bounds` for about `expected` spheres of radius at most `r_max`.
    pub fn new(bounds: [Vec3; 2], r_max: f64, expected: usize) -> Self {
        let size = bounds[1] - bounds[0];
        let mut cell = (2.0 * r_max).max(1e-12);
        // At most about 8 cells per sphere (and at least a few).
        let cap = (8 * expected).max(64) as f64;
        while (0..3).map(|k| (size[k] / cell).ceil().max(1.0)).product::<f64>() > cap {
            cell *= 1.25;
        }
        let dims = [0, 1, 2].map(|k| ((size[k] / cell).ceil() as usize).max(1));
        PlacementGrid {
            origin: bounds[0],
            cell_m: cell,
            dims,
            head: vec![EMPTY; dims[0] * dims[1] * dims[2]],
            next: Vec::with_capacity(expected),
            positions: Vec::with_capacity(expected),
            radii: Vec::with_capacity(expected),
            r_max,
        }
    }

    fn cell_of(&self, x: f64, k: usize) -> usize {
        (((x - self.origin[k]) / self.cell_m).floor().max(0.0) as usize).min(self.dims[k] - 1)
    }

    /// True if a sphere at `x` of radius `r` overlaps none in the grid.
    pub fn is_free(&self, x: &Vec3, r: f64) -> bool {
        let reach = r + self.r_max;
        let lo = [0, 1, 2].map(|k| self.cell_of(x[k] - reach, k));
        let hi = [0, 1, 2].map(|k| self.cell_of(x[k] + reach, k));
        for i in lo[0]..=hi[0] {
            for j in lo[1]..=hi[1] {
                for k in lo[2]..=hi[2] {
                    let mut s = self.head[(k * self.dims[1] + j) * self.dims[0] + i];
                    while s != EMPTY {
                        let s_us = s as usize;
                        let min = r + self.radii[s_us];
                        if (self.positions[s_us] - x).norm_squared() < min * min {
                            return false;
                        }
                        s = self.next[s_us];
                    }
                }
            }
        }
        true
    }

    /// Adds a sphere.
    pub fn insert(&mut self, x: Vec3, r: f64) {
        let c = (self.cell_of(x.z, 2) * self.dims[1] + self.cell_of(x.y, 1)) * self.dims[0] + self.cell_of(x.x, 0);
        let index = self.positions.len() as u32;
        self.positions.push(x);
        self.radii.push(r);
        self.next.push(self.head[c]);
        self.head[c] = index;
    }
}

/// Places `bodies` (single spheres and triads) at random in `container`
/// without overlaps. Triads get random orientations. Spheres come out in
/// placement order (largest bodies first); clump indices count the triads
/// in that order.
pub fn cloud(container: &Container, bodies: &[Body], rng: &mut impl RngExt, options: &CloudOptions) -> Result<Packing> {
    container.validate()?;
    if let Some(b) = bodies.iter().find(|b| !(b.radius_m.is_finite() && b.radius_m > 0.0)) {
        return Err(PackError::invalid("grain radius", b.radius_m, "must be a positive number"));
    }
    let mut order: Vec<usize> = (0..bodies.len()).collect();
    order.sort_by(|&a, &b| bodies[b].bounding_radius_m().total_cmp(&bodies[a].bounding_radius_m()).then(a.cmp(&b)));
    let spheres: usize = bodies.iter().map(Body::sphere_count).sum();
    let r_max = bodies.iter().map(|b| b.radius_m).fold(0.0, f64::max);
    let mut grid = PlacementGrid::new(container.bounds(), r_max, spheres);
    let mut packing = Packing::default();
    let mut clumps = 0i64;
    let too_dense = |placed: usize| {
        let solid: f64 =
            bodies.iter().map(|b| b.sphere_count() as f64 * crate::container::sphere_volume(b.radius_m)).sum();
        PackError::CloudTooDense {
            placed,
            total: bodies.len(),
            porosity: 1.0 - solid / container.volume(),
            container: container.describe(),
        }
    };
    for (placed, &b) in order.iter().enumerate() {
        let body = bodies[b];
        let r = body.radius_m;
        let mut done = false;
        for _ in 0..options.max_attempts.max(1) {
            let Some(center) = container.random_center(r, rng) else {
                break;
            };
            if !body.triad {
                if grid.is_free(&center, r) {
                    grid.insert(center, r);
                    packing.push(center, r, -1);
                    done = true;
                    break;
                }
                continue;
            }
            let q = random_orientation(rng);
            let members: Vec<Vec3> = body.member_offsets(&q).iter().map(|o| center + o).collect();
            if members.iter().all(|m| container.contains_sphere(m, r) && grid.is_free(m, r)) {
                for m in members {
                    grid.insert(m, r);
                    packing.push(m, r, clumps);
                }
                clumps += 1;
                done = true;
                break;
            }
        }
        if !done {
            return Err(too_dense(placed));
        }
    }
    Ok(packing)
}
