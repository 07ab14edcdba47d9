//! Shared helpers of the integration tests: a small deterministic RNG and a
//! PNG validity check (no extra dependencies).
#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// SplitMix64: deterministic, good enough for synthetic test data.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.uniform()
    }
    /// Standard normal (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// Where example PNGs go: $ANALYSIS_PNG_DIR or /tmp/analysis_png.
pub fn png_dir() -> PathBuf {
    let d = std::env::var_os("ANALYSIS_PNG_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| std::env::temp_dir().join("analysis_png"));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn crc32(data: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for &b in data {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 != 0 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
        }
    }
    !crc
}

/// Checks that `path` is a well-formed PNG (signature, IHDR first with the
/// given minimum size, every chunk's CRC, IDAT present, IEND last) and
/// returns (width, height).
pub fn check_png(path: &Path, min_w: u32, min_h: u32) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(bytes.len() > 1000, "{}: only {} bytes", path.display(), bytes.len());
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{}: bad signature", path.display());
    let mut pos = 8;
    let mut first = true;
    let mut dims = (0, 0);
    let mut idat = false;
    let mut last = [0u8; 4];
    while pos + 12 <= bytes.len() {
        let len = u32::from_be_bytes(bytes[pos..pos + 4].try_into().unwrap()) as usize;
        let kind: [u8; 4] = bytes[pos + 4..pos + 8].try_into().unwrap();
        assert!(pos + 12 + len <= bytes.len(), "{}: truncated chunk", path.display());
        let data = &bytes[pos + 8..pos + 8 + len];
        let crc = u32::from_be_bytes(bytes[pos + 8 + len..pos + 12 + len].try_into().unwrap());
        assert_eq!(
            crc,
            crc32(&bytes[pos + 4..pos + 8 + len]),
            "{}: bad CRC in chunk {:?}",
            path.display(),
            std::str::from_utf8(&kind)
        );
        if first {
            assert_eq!(&kind, b"IHDR", "{}: first chunk not IHDR", path.display());
            dims = (
                u32::from_be_bytes(data[0..4].try_into().unwrap()),
                u32::from_be_bytes(data[4..8].try_into().unwrap()),
            );
            first = false;
        }
        idat |= &kind == b"IDAT";
        last = kind;
        pos += 12 + len;
    }
    assert!(idat, "{}: no IDAT", path.display());
    assert_eq!(&last, b"IEND", "{}: last chunk not IEND", path.display());
    assert!(dims.0 >= min_w && dims.1 >= min_h, "{}: {}x{} too small", path.display(), dims.0, dims.1);
    dims
}

/// A synthetic quasi-2-D pile: `n` random unit spheres (radius r) in a slot of
/// thickness `thick`, kept when their top lies under
/// z = h − tan(left)·(xp − x) left of the peak xp and
/// z = h − tan(right)·(x − xp) right of it, and their bottom above z = 0.
#[allow(clippy::too_many_arguments)]
pub fn synthetic_pile(
    rng: &mut Rng,
    n: usize,
    r: f64,
    thick: f64,
    xp: f64,
    h: f64,
    left_deg: f64,
    right_deg: f64,
) -> (Vec<[f64; 3]>, Vec<f64>) {
    let (tl, tr) = (left_deg.to_radians().tan(), right_deg.to_radians().tan());
    let (x0, x1) = (xp - h / tl - 5.0 * r, xp + h / tr + 5.0 * r);
    let mut pos = Vec::new();
    while pos.len() < n {
        let x = rng.range(x0, x1);
        let surf = if x < xp { h - tl * (xp - x) } else { h - tr * (x - xp) };
        // Under the surface, or on the floor where it is lower than a grain.
        let z = if surf < 2.0 * r { r } else { rng.range(r, h) };
        if z + r <= surf.max(2.0 * r) {
            pos.push([x, rng.range(r, thick - r), z]);
        }
    }
    let radii = vec![r; pos.len()];
    (pos, radii)
}
