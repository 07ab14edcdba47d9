//! A packing: sphere centres, radii and clump membership.

use crate::container::Container;
use crate::psd::SizeStats;
use dem_contact::broad_phase::{BroadPhase, CellGrid};
use dem_contact::Vec3;
use serde::{Deserialize, Serialize};

/// Spheres of a packing; index i of every array is sphere i (its id).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Packing {
    /// Centres, m.
    pub positions: Vec<Vec3>,
    /// Radii, m.
    pub radii: Vec<f64>,
    /// Clump (triad) index of each sphere, −1 for a single sphere.
    pub clump: Vec<i64>,
}

/// Overlaps between spheres of a packing, relative to the smaller radius.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct OverlapStats {
    /// Number of overlapping pairs (members of one clump excepted).
    pub pairs: usize,
    /// Mean of overlap / min(R1, R2) over the overlapping pairs (0 if none).
    pub mean_rel: f64,
    /// Largest overlap / min(R1, R2).
    pub max_rel: f64,
}

impl Packing {
    /// Number of spheres.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// True with no sphere.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Adds a sphere.
    pub fn push(&mut self, x: Vec3, r: f64, clump: i64) {
        self.positions.push(x);
        self.radii.push(r);
        self.clump.push(clump);
    }

    /// Number of clumps.
    pub fn clump_count(&self) -> usize {
        self.clump.iter().filter(|c| **c >= 0).max().map_or(0, |m| *m as usize + 1)
    }

    /// Number of spheres that belong to clumps.
    pub fn clumped_spheres(&self) -> usize {
        self.clump.iter().filter(|c| **c >= 0).count()
    }

    /// Diameters, m.
    pub fn diameters(&self) -> Vec<f64> {
        self.radii.iter().map(|r| 2.0 * r).collect()
    }

    /// Size statistics of the spheres.
    pub fn size_stats(&self) -> SizeStats {
        SizeStats::of(&self.diameters())
    }

    /// Porosity over the container (exact volumes of the spheres inside it).
    pub fn porosity(&self, container: &Container) -> f64 {
        container.porosity(&self.positions, &self.radii)
    }

    /// Overlapping pairs (a cell grid, members of one clump excepted).
    pub fn overlaps(&self) -> OverlapStats {
        let mut pairs = Vec::new();
        let active = vec![true; self.len()];
        CellGrid::new().find_pairs(&self.positions, &self.radii, &active, 0.0, &mut pairs);
        let mut stats = OverlapStats::default();
        let mut sum = 0.0;
        for p in pairs {
            let (i, j) = (p[0] as usize, p[1] as usize);
            if self.clump[i] >= 0 && self.clump[i] == self.clump[j] {
                continue;
            }
            let overlap = self.radii[i] + self.radii[j] - (self.positions[i] - self.positions[j]).norm();
            if overlap > 0.0 {
                let rel = overlap / self.radii[i].min(self.radii[j]);
                stats.pairs += 1;
                sum += rel;
                stats.max_rel = stats.max_rel.max(rel);
            }
        }
        if stats.pairs > 0 {
            stats.mean_rel = sum / stats.pairs as f64;
        }
        stats
    }

    /// Indices of the members of each clump, by clump index.
    pub fn clump_members(&self) -> Vec<Vec<usize>> {
        let mut members = vec![Vec::new(); self.clump_count()];
        for (i, &c) in self.clump.iter().enumerate() {
            if c >= 0 {
                members[c as usize].push(i);
            }
        }
        members
    }
}
