//! The end-of-run tables: `final_state.csv` and `break_events.csv`.

use crate::events::{BondPartner, BreakEvent};
use crate::output::{format_f64, write_atomically, OutputError};
use crate::spheres::NO_CLUMP;
use crate::world::World;
use dem_contact::ContactLaw;
use std::io::Write;
use std::path::Path;

/// One row per sphere alive: id,x,y,z,vx,vy,vz,wx,wy,wz,r,clump (clump −1
/// for a single sphere). Members of a clump have their own world positions
/// and velocities.
pub fn write_final_state<L: ContactLaw>(path: &Path, world: &World<L>) -> Result<(), OutputError> {
    let s = &world.spheres;
    write_atomically(path, |out| {
        writeln!(out, "id,x,y,z,vx,vy,vz,wx,wy,wz,r,clump")?;
        for i in (0..s.len()).filter(|&i| s.alive[i]) {
            let (x, v, w) = (&s.position[i], &s.velocity[i], &s.angular_velocity[i]);
            let values = [x.x, x.y, x.z, v.x, v.y, v.z, w.x, w.y, w.z, s.radius[i]];
            let clump = if s.clump[i] == NO_CLUMP { -1 } else { s.clump[i] as i64 };
            write!(out, "{}", s.id[i])?;
            for value in values {
                write!(out, ",{}", format_f64(value))?;
            }
            writeln!(out, ",{clump}")?;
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
