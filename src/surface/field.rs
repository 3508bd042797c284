//! The colour field of the fluid particles on a sparse block grid.
//!
//! With the compact, smooth kernel `w(r) = (1 − r²/R²)³` for `r < R` (zero beyond; C² at
//! `r = R`, no square root needed) the colour field is
//!
//! `c(x) = Σ_j w(|x − x_j|) / n₀`,  `n₀ = Σ_{n ∈ ℤ³} w(l₀ |n|)`,
//!
//! i.e. the kernel sum normalised by its value on the cubic lattice of spacing `l₀` (the MPS
//! initial arrangement, the self term included). So `c = 1` at every particle inside a lattice
//! block and `c ≈ ½` on a flat free surface half a spacing beyond the last particle layer,
//! where the lattice's own volume ends: iso-level ½ puts the surface where the particles'
//! volume `N l₀³` ends (see [`crate::surface::SurfaceParams::iso_level`]).
//!
//! For 2D input (all `z = 0`) the field is built in the plane with the square-lattice
//! normalisation `n₀ = Σ_{n ∈ ℤ²} w(l₀ |n|)` and extruded over a slab `|z| ≤ T/2`:
//! `f(x, y, z) = min(c(x, y), iso + (T/2 − |z|)/(4h))`, whose iso-surface is the boundary of
//! `{c > iso} × [−T/2, T/2]`, a closed solid.
//!
//! Each grid block gathers the particles of the neighbouring particle bins (bins are the
//! blocks themselves) and adds each particle's kernel to the points of the block within `R`:
//! only blocks within `R + h` of some particle exist, so memory and time follow the particles.

use super::grid::{block_of, local_index, SparseGrid, BLOCK, BLOCK_POINTS};
use super::{SurfaceError, SurfaceParams};
use rayon::prelude::*;
use std::collections::{HashMap, HashSet};

/// The kernel as a function of `q² = r²/R²`: `(1 − q²)³` for `q² < 1`, else 0.
///
/// ```
/// use mps::surface::field::kernel;
/// assert_eq!(kernel(0.0), 1.0);
/// assert_eq!(kernel(1.0), 0.0);
/// assert!((kernel(0.25) - 0.421875).abs() < 1e-15);
/// ```
#[inline]
pub fn kernel(q2: f64) -> f64 {
    if q2 < 1.0 {
        let t = 1.0 - q2;
        t * t * t
    } else {
        0.0
    }
}

/// `n₀ = Σ_n w(l₀|n|)` over the cubic (`dim = 3`) or square (`dim = 2`) lattice of spacing `l₀`.
///
/// ```
/// use mps::surface::field::lattice_sum;
/// // R = 1.5 l₀ in 2D: the centre, 4 neighbours at l₀ and 4 at √2 l₀.
/// let q = |r2: f64| (1.0 - r2 / 2.25f64).powi(3);
/// assert!((lattice_sum(1.0, 1.5, 2) - (1.0 + 4.0 * q(1.0) + 4.0 * q(2.0))).abs() < 1e-12);
/// ```
pub fn lattice_sum(l0: f64, radius: f64, dim: usize) -> f64 {
    let n = (radius / l0).ceil() as i64;
    let inv = 1.0 / (radius * radius);
    let zr = if dim == 3 { -n..=n } else { 0..=0 };
    let mut sum = 0.0;
    for k in zr {
        for j in -n..=n {
            for i in -n..=n {
                let r2 = ((i * i + j * j + k * k) as f64) * l0 * l0;
                sum += kernel(r2 * inv);
            }
        }
    }
    sum
}

/// Particles sorted into bins (one bin per grid block), positions in grid units.
struct Bins {
    /// positions in units of h, bin-sorted (stable: by particle index inside a bin)
    points: Vec<[f64; 3]>,
    ranges: HashMap<[i32; 3], (usize, usize)>,
}

fn validate(positions: &[[f64; 3]], params: &SurfaceParams) -> Result<(), SurfaceError> {
    let positive = |name: &'static str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(SurfaceError::InvalidParameter {
                name,
                value: v,
                allowed: "a finite number > 0",
            })
        }
    };
    positive("particle_spacing", params.particle_spacing)?;
    positive("spacing", params.spacing)?;
    positive("kernel_radius", params.kernel_radius)?;
    positive("iso_level", params.iso_level)?;
    if params.kernel_radius / params.spacing > 64.0 {
        return Err(SurfaceError::InvalidParameter {
            name: "kernel_radius",
            value: params.kernel_radius,
            allowed: "at most 64 grid spacings",
        });
    }
    if let Some(t) = params.slab_thickness {
        positive("slab_thickness", t)?;
        if t / params.spacing > 1e9 {
            return Err(SurfaceError::InvalidParameter {
                name: "slab_thickness",
                value: t,
                allowed: "at most 1e9 grid spacings",
            });
        }
    }
    if positions.is_empty() {
        return Err(SurfaceError::NoParticles);
    }
    for (index, p) in positions.iter().enumerate() {
        if !p.iter().all(|v| v.is_finite()) {
            return Err(SurfaceError::NonFinitePosition {
                index,
                position: *p,
            });
        }
        if p.iter().any(|v| (v / params.spacing).abs() > 1e9) {
            return Err(SurfaceError::OutOfRange {
                index,
                position: *p,
                spacing: params.spacing,
            });
        }
        if params.slab_thickness.is_some() && p[2] != 0.0 {
            return Err(SurfaceError::NotPlanar { index, z: p[2] });
        }
    }
    if params.slab_thickness.is_none() && positions.iter().all(|p| p[2] == 0.0) {
        return Err(SurfaceError::PlanarWithoutSlab {
            count: positions.len(),
        });
    }
    Ok(())
}

fn bin(positions: &[[f64; 3]], h: f64, dims: usize) -> Bins {
    let mut keyed: Vec<([i32; 3], u32)> = positions
        .par_iter()
        .enumerate()
        .map(|(i, p)| {
            let mut b = [0, 1, 2].map(|a| block_of((p[a] / h).floor() as i64) as i32);
            if dims == 2 {
                b[2] = 0;
            }
            (b, i as u32)
        })
        .collect();
    keyed.par_sort_unstable_by_key(|(b, i)| (b[2], b[1], b[0], *i));
    let points = keyed
        .par_iter()
        .map(|&(_, i)| positions[i as usize].map(|v| v / h))
        .collect();
    let mut ranges = HashMap::new();
    let mut start = 0;
    for i in 1..=keyed.len() {
        if i == keyed.len() || keyed[i].0 != keyed[start].0 {
            ranges.insert(keyed[start].0, (start, i));
            start = i;
        }
    }
    Bins { points, ranges }
}

/// Blocks within `d` blocks of a non-empty bin, sorted (z, y, x).
fn active_blocks(bins: &Bins, d: i32, dims: usize) -> Vec<[i32; 3]> {
    let dz = if dims == 3 { d } else { 0 };
    let mut set = HashSet::new();
    for b in bins.ranges.keys() {
        for z in -dz..=dz {
            for y in -d..=d {
                for x in -d..=d {
                    set.insert([b[0] + x, b[1] + y, b[2] + z]);
                }
            }
        }
    }
    let mut v: Vec<_> = set.into_iter().collect();
    v.sort_unstable_by_key(|c| [c[2], c[1], c[0]]);
    v
}

/// Reach in blocks: a particle changes points up to `R/h` away, and blocks stay empty up to one
/// more point so that every point next to a missing block is zero too.
fn reach_blocks(params: &SurfaceParams) -> i32 {
    let m = (params.kernel_radius / params.spacing).ceil() as usize + 1;
    m.div_ceil(BLOCK) as i32
}

fn check_memory(blocks: u64, particles: usize, params: &SurfaceParams) -> Result<(), SurfaceError> {
    // field values (4 B/point) + worst case edge→vertex maps of marching cubes (6 B/point)
    // + the bin-sorted particles (40 B each).
    let per_block = (BLOCK_POINTS * 10 + 64) as u64;
    let needed = blocks
        .saturating_mul(per_block)
        .saturating_add(particles as u64 * 40);
    if needed > params.memory_limit {
        return Err(SurfaceError::GridTooLarge {
            needed_mib: needed.div_ceil(1 << 20),
            limit_mib: params.memory_limit >> 20,
            blocks,
            points_per_block: BLOCK_POINTS as u64,
            spacing: params.spacing,
        });
    }
    Ok(())
}

/// Adds the kernels of the particles of bins near block `c` to `out` (one plane when `dims == 2`:
/// only the first BLOCK² values are used, and `c[2]` is ignored).
///
/// Each particle updates rows of points along x, in groups of 4 (`w = max(a − dx²/R², 0)³` with the
/// row constant `a = 1 − (dy² + dz²)/R²`): fixed-length, branch-free, vectorisable.
fn splat(bins: &Bins, c: [i32; 3], d: i32, rc: f64, dims: usize, out: &mut [f32]) {
    let inv = (1.0 / (rc * rc)) as f32;
    let rc = rc as f32;
    let base = c.map(|v| (v as i64 * BLOCK as i64) as f64);
    let dz = if dims == 3 { d } else { 0 };
    let last = (BLOCK - 1) as f32;
    // Points x with |x − l| ≤ rc inside the block (0 ..= last). A plain compare rejects most
    // particles first; the rest need floor/ceil, done by truncation since baseline x86-64 has no
    // rounding instruction (a libm call each otherwise).
    let clip = |l: f32| -> Option<(usize, usize)> {
        if l < -rc || l > last + rc {
            return None;
        }
        let (a, b) = (l - rc, l + rc); // a ≥ −rc − rc > i32::MIN, fine for truncation
        let lo = {
            let t = a as i32;
            (t + ((t as f32) < a) as i32).max(0)
        };
        let hi = {
            let t = b as i32;
            (t - ((t as f32) > b) as i32).min(BLOCK as i32 - 1)
        };
        (lo <= hi).then_some((lo as usize, hi as usize))
    };
    let mut dx2 = [0f32; BLOCK];
    for bz in -dz..=dz {
        for by in -d..=d {
            for bx in -d..=d {
                let key = [c[0] + bx, c[1] + by, if dims == 3 { c[2] + bz } else { 0 }];
                let Some(&(s, e)) = bins.ranges.get(&key) else {
                    continue;
                };
                for p in &bins.points[s..e] {
                    // local coordinates: small, so f32 is exact enough
                    let l = [
                        (p[0] - base[0]) as f32,
                        (p[1] - base[1]) as f32,
                        if dims == 3 {
                            (p[2] - base[2]) as f32
                        } else {
                            0.0
                        },
                    ];
                    let zr = if dims == 3 { clip(l[2]) } else { Some((0, 0)) };
                    let (Some((x0, x1)), Some((y0, y1)), Some((z0, z1))) =
                        (clip(l[0]), clip(l[1]), zr)
                    else {
                        continue;
                    };
                    // update only the groups of 4 points (one SSE register) the support reaches
                    let (g0, g1) = (x0 / 4 * 4, x1 / 4 * 4 + 4);
                    for (x, v) in dx2.iter_mut().enumerate() {
                        let dx = x as f32 - l[0];
                        *v = dx * dx * inv;
                    }
                    for z in z0..=z1 {
                        let dzl = z as f32 - l[2];
                        let az = 1.0 - dzl * dzl * inv;
                        if az <= 0.0 {
                            continue;
                        }
                        for y in y0..=y1 {
                            let dyl = y as f32 - l[1];
                            let a = az - dyl * dyl * inv;
                            if a <= 0.0 {
                                continue;
                            }
                            let start = local_index(0, y, z);
                            let row = &mut out[start + g0..start + g1];
                            for (o4, q4) in row.chunks_exact_mut(4).zip(dx2[g0..g1].chunks_exact(4))
                            {
                                for (o, &q) in o4.iter_mut().zip(q4) {
                                    let t = a - q;
                                    let t = if t > 0.0 { t } else { 0.0 };
                                    *o += t * t * t;
                                }
                            }
                        }
                    }
                }
            }
        }
    }
}

/// The colour field of `positions` on a sparse grid with origin 0 and spacing
/// `params.spacing` (3D, or the extruded slab when `params.slab_thickness` is set).
///
/// Errors: no particles, a non-finite or far-away position, a non-planar particle with a
/// slab, planar input (all z = 0) without a slab, invalid parameters, or a grid above
/// `params.memory_limit` (checked before the field is allocated).
pub fn colour_field(
    positions: &[[f64; 3]],
    params: &SurfaceParams,
) -> Result<SparseGrid, SurfaceError> {
    validate(positions, params)?;
    let h = params.spacing;
    let rc = params.kernel_radius / h;
    let d = reach_blocks(params);
    match params.slab_thickness {
        None => {
            let bins = bin(positions, h, 3);
            let blocks = active_blocks(&bins, d, 3);
            check_memory(blocks.len() as u64, positions.len(), params)?;
            let scale =
                (1.0 / lattice_sum(params.particle_spacing, params.kernel_radius, 3)) as f32;
            let data = blocks
                .into_par_iter()
                .map(|c| {
                    let mut v = vec![0f32; BLOCK_POINTS];
                    splat(&bins, c, d, rc, 3, &mut v);
                    v.iter_mut().for_each(|x| *x *= scale);
                    (c, v)
                })
                .collect();
            Ok(SparseGrid::from_blocks([0.0; 3], h, 0.0, data))
        }
        Some(thickness) => {
            let bins = bin(positions, h, 2);
            let columns = active_blocks(&bins, d, 2);
            let half = 0.5 * thickness / h; // in grid units
            let (k0, k1) = ((-half).floor() as i64 - 3, half.ceil() as i64 + 3);
            let nz = (block_of(k1) - block_of(k0) + 1) as u64;
            check_memory(
                (columns.len() as u64).saturating_mul(nz),
                positions.len(),
                params,
            )?;
            let zblocks: Vec<i32> = (block_of(k0)..=block_of(k1)).map(|b| b as i32).collect();
            let scale =
                (1.0 / lattice_sum(params.particle_spacing, params.kernel_radius, 2)) as f32;
            let iso = params.iso_level;
            let data = columns
                .into_par_iter()
                .flat_map_iter(|c| {
                    let mut plane = vec![0f32; BLOCK * BLOCK];
                    splat(&bins, c, d, rc, 2, &mut plane);
                    plane.iter_mut().for_each(|x| *x *= scale);
                    let zblocks = zblocks.clone();
                    zblocks.into_iter().map(move |bz| {
                        let mut v = vec![0f32; BLOCK_POINTS];
                        for z in 0..BLOCK {
                            let k = (bz as i64 * BLOCK as i64 + z as i64) as f64;
                            let g = (iso + 0.25 * (half - k.abs())) as f32;
                            let layer =
                                &mut v[local_index(0, 0, z)..local_index(0, 0, z) + BLOCK * BLOCK];
                            for (o, &cxy) in layer.iter_mut().zip(&plane) {
                                *o = cxy.min(g);
                            }
                        }
                        ([c[0], c[1], bz], v)
                    })
                })
                .collect();
            Ok(SparseGrid::from_blocks([0.0; 3], h, 0.0, data))
        }
    }
}
