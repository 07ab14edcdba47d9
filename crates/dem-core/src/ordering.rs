//! Orders of spheres along a space-filling curve (Morton, or Z-order), so
//! that spheres close in space are close in memory and a contact reads data
//! already in cache. Give spheres to a world in this order (the bench bed
//! does); the engine itself never reorders them.

use dem_contact::Vec3;

/// Bits per axis of the Morton code (3 × 21 = 63 bits).
const BITS: u32 = 21;

/// Spreads the low 21 bits of `v` so that bit k moves to bit 3k.
fn spread_bits(v: u64) -> u64 {
    let mut x = v & 0x1f_ffff;
    x = (x | (x << 32)) & 0x001f_0000_0000_ffff;
    x = (x | (x << 16)) & 0x001f_0000_ff00_00ff;
    x = (x | (x << 8)) & 0x100f_00f0_0f00_f00f;
    x = (x | (x << 4)) & 0x10c3_0c30_c30c_30c3;
    x = (x | (x << 2)) & 0x1249_2492_4924_9249;
    x
}

/// Morton code of the cell (i, j, k), each below 2²¹.
pub fn morton_code(i: u64, j: u64, k: u64) -> u64 {
    spread_bits(i) | (spread_bits(j) << 1) | (spread_bits(k) << 2)
}

/// The indices of `positions` sorted along the Morton curve of cells of
/// side `cell_m` (m) over their bounding box; ties keep the input order.
/// Non-finite positions go last.
pub fn morton_order(positions: &[Vec3], cell_m: f64) -> Vec<usize> {
    let finite = |x: &Vec3| x.iter().all(|c| c.is_finite());
    let mut lo = Vec3::repeat(f64::INFINITY);
    for x in positions.iter().filter(|x| finite(x)) {
        lo = lo.inf(x);
    }
    let max_cell = ((1u64 << BITS) - 1) as f64;
    let cell = |c: f64, min: f64| ((c - min) / cell_m).floor().clamp(0.0, max_cell) as u64;
    let key = |x: &Vec3| {
        if finite(x) && cell_m > 0.0 {
            morton_code(cell(x.x, lo.x), cell(x.y, lo.y), cell(x.z, lo.z))
        } else {
            u64::MAX
        }
    };
    let mut order: Vec<usize> = (0..positions.len()).collect();
    order.sort_by_key(|&i| key(&positions[i]));
    order
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_interleave_the_bits_of_the_three_axes() {
        assert_eq!(morton_code(1, 0, 0), 0b001);
        assert_eq!(morton_code(0, 1, 0), 0b010);
        assert_eq!(morton_code(0, 0, 1), 0b100);
        assert_eq!(morton_code(3, 0, 0), 0b001_001);
        assert_eq!(morton_code(0b101, 0b011, 0b110), 0b101_110_011);
        let top = (1u64 << BITS) - 1;
        assert_eq!(morton_code(top, top, top), (1u64 << 63) - 1);
    }

    #[test]
    fn the_eight_cells_of_a_cube_come_in_z_order() {
        let mut positions = Vec::new();
        for k in [1.0, 0.0] {
            for j in [1.0, 0.0] {
                for i in [1.0, 0.0] {
                    positions.push(Vec3::new(i + 0.5, j + 0.5, k + 0.5));
                }
            }
        }
        let order = morton_order(&positions, 1.0);
        let sorted: Vec<Vec3> = order.iter().map(|&i| positions[i]).collect();
        for (n, x) in sorted.iter().enumerate() {
            let expected = Vec3::new((n & 1) as f64 + 0.5, ((n >> 1) & 1) as f64 + 0.5, ((n >> 2) & 1) as f64 + 0.5);
            assert_eq!(*x, expected);
        }
    }

    #[test]
    fn is_a_permutation_with_non_finite_positions_last() {
        let positions = [Vec3::new(5.0, 0.0, 0.0), Vec3::repeat(f64::NAN), Vec3::zeros(), Vec3::new(0.0, 0.0, 0.1)];
        let order = morton_order(&positions, 1.0);
        // (0,0,0) and (0,0,0.1) share cell 0 and keep their order; (5,0,0) is in cell 5.
        assert_eq!(order, vec![2, 3, 0, 1]);
    }
}
