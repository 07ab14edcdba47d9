//! The end-of-run tables: `final_state.csv` and `break_events.csv`.

use crate::events::{BondPartner, BreakEvent};
use crate::output::{format_f64, write_atomically, OutputError};
use crate::spheres::NO_CLUMP;
use crate::world::World;
use dem_contact::{ContactLaw, Vec3};
use std::io::Write;
use std::path::Path;

/// What `final_state.csv` holds of one sphere, and whether it is alive.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct FinalSphere {
    /// Its id.
    pub id: u64,
    /// False once deleted (no row).
    pub alive: bool,
    /// Centre, m.
    pub position: Vec3,
    /// Velocity, m/s.
    pub velocity: Vec3,
    /// Angular velocity, rad/s.
    pub angular_velocity: Vec3,
    /// Radius, m.
    pub radius_m: f64,
    /// Its clump's index, −1 for a single sphere.
    pub clump: i64,
}

impl<L: ContactLaw> World<L> {
    /// The [`FinalSphere`] of every sphere, in order.
    pub fn final_spheres(&self) -> Vec<FinalSphere> {
        (0..self.spheres.len()).map(|i| self.final_sphere(i)).collect()
    }

    /// The [`FinalSphere`] of sphere `i`.
    pub(crate) fn final_sphere(&self, i: usize) -> FinalSphere {
        let s = &self.spheres;
        FinalSphere {
            id: s.id[i],
            alive: s.alive[i],
            position: s.position[i],
            velocity: s.velocity[i],
            angular_velocity: s.angular_velocity[i],
            radius_m: s.radius[i],
            clump: if s.clump[i] == NO_CLUMP { -1 } else { s.clump[i] as i64 },
        }
    }
}

/// One row per sphere alive of `spheres` (a world's, in its order):
/// id,x,y,z,vx,vy,vz,wx,wy,wz,r,clump (clump −1 for a single sphere).
/// Members of a clump have their own world positions and velocities.
pub fn write_final_state(path: &Path, spheres: &[FinalSphere]) -> Result<(), OutputError> {
    write_atomically(path, |out| {
        writeln!(out, "id,x,y,z,vx,vy,vz,wx,wy,wz,r,clump")?;
        for s in spheres.iter().filter(|s| s.alive) {
            let (x, v, w) = (&s.position, &s.velocity, &s.angular_velocity);
            let values = [x.x, x.y, x.z, v.x, v.y, v.z, w.x, w.y, w.z, s.radius_m];
            write!(out, "{}", s.id)?;
            for value in values {
                write!(out, ",{}", format_f64(value))?;
            }
            writeln!(out, ",{}", s.clump)?;
        }
        Ok(())
    })
}

/// One row per bond failure: time_s,id1,id2,x,y,z,nx,ny,nz,mode (s, the
/// sphere ids, the contact point in m, the unit normal from body 1 to body
/// 2, `tensile` or `shear`). For a bond between a sphere and a wall, id1 is
/// the sphere's id and id2 is `wall:K`, K the wall's index in
/// [`World::walls`] (the order of the wall columns of `series.csv`).
pub fn write_break_events(path: &Path, events: &[BreakEvent]) -> Result<(), OutputError> {
    write_atomically(path, |out| {
        writeln!(out, "time_s,id1,id2,x,y,z,nx,ny,nz,mode")?;
        for e in events {
            write!(out, "{},{},", format_f64(e.time_s), e.id)?;
            match e.partner {
                BondPartner::Sphere(id) => write!(out, "{id}")?,
                BondPartner::Wall(k) => write!(out, "wall:{k}")?,
            }
            for value in [e.position.x, e.position.y, e.position.z, e.normal.x, e.normal.y, e.normal.z] {
                write!(out, ",{}", format_f64(value))?;
            }
            writeln!(out, ",{}", e.mode.as_str())?;
        }
        Ok(())
    })
}
