//! Marching cubes (Lorensen & Cline 1987) on a [`SparseGrid`], parallel over blocks.
//!
//! A point is *inside* when its value is above the iso-level. Each cell (cube of 8 neighbouring
//! points) gets a case index from its corners, and the face-consistent [`case_table`] gives
//! its triangles in terms of the cell's crossed edges.
//!
//! * **Shared vertices.** Every grid edge is owned by its lower end point, hence by exactly one
//!   block; the owner creates the single vertex of a crossed edge, at the linear interpolation
//!   `x = x₀ + t (x₁ − x₀)`, `t = (iso − f₀)/(f₁ − f₀)`. Triangles of cells near a block's upper
//!   faces refer to vertices owned by the neighbouring blocks; they are resolved to global
//!   indices in a second pass, so the mesh has one vertex per crossed edge and is watertight.
//! * **Orientation.** Triangles are counter-clockwise seen from the outside region
//!   `{f ≤ iso}`.
//! * **Normals.** `n = −∇f/|∇f|`, the gradient by central differences at both ends of the
//!   edge, interpolated with the same `t`.
//!
//! Besides the stored blocks, the cells of the blocks just below them (in −x, −y, −z) are
//! visited too, since their upper corners may lie in stored blocks; any block further away only
//! sees background values and has no crossing.

use super::grid::{local_index, SparseGrid, BLOCK, BLOCK_POINTS};
use super::mesh::Mesh;
use super::tables::{case_table, corner_offset, EDGES};
use super::SurfaceError;
use rayon::prelude::*;
use std::collections::HashMap;

/// Padded edge: local coordinates −1 ..= BLOCK + 1.
const P: usize = BLOCK + 3;

#[inline]
fn pidx(x: usize, y: usize, z: usize) -> usize {
    // x, y, z are local coordinates + 1
    (z * P + y) * P + x
}

struct BlockSurface {
    vertices: Vec<[f64; 3]>,
    normals: Vec<[f64; 3]>,
    /// local vertex index per owned edge `local_index · 3 + axis`, `u16::MAX` if not crossed
    /// (a block owns 3 · 16³ = 12288 edges, so u16 suffices)
    map: Vec<u16>,
    /// triangle corners as `slot << 16 | key` (slot = which of the 8 upper neighbours owns it)
    refs: Vec<[u32; 3]>,
}

/// Extracts the iso-surface `{f = iso}` of `grid`, enclosing the region `{f > iso}`.
///
/// A field that is above `iso` only on a bounded region away from the grid's background gives
/// a closed, consistently oriented mesh. The only error is a mesh too large for 32-bit
/// indices.
///
/// ```
/// use mps::surface::{marching_cubes, SparseGrid};
/// // A ball of radius 1 as the field 1 − |x|, sampled at spacing 0.1 around it.
/// let g = SparseGrid::from_fn([-1.5; 3], 0.1, [31; 3], -1.0, |p| {
///     1.0 - (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt()
/// });
/// let m = marching_cubes(&g, 0.0).unwrap();
/// assert!(m.edge_report().is_closed_oriented());
/// assert!((m.volume() / (4.0 / 3.0 * std::f64::consts::PI) - 1.0).abs() < 0.02);
/// ```
pub fn marching_cubes(grid: &SparseGrid, iso: f64) -> Result<Mesh, SurfaceError> {
    let iso32 = iso as f32;
    // Blocks to visit: the stored blocks and the ones whose cells reach into them.
    let mut visit: Vec<[i32; 3]> = grid
        .block_coords()
        .iter()
        .flat_map(|c| (0..8).map(move |o| [0, 1, 2].map(|a| c[a] - ((o >> a) & 1))))
        .collect();
    visit.par_sort_unstable_by_key(|c| [c[2], c[1], c[0]]);
    visit.dedup();
    let visit_index: HashMap<[i32; 3], u32> = visit
        .iter()
        .enumerate()
        .map(|(i, &c)| (c, i as u32))
        .collect();

    let surfaces: Vec<Option<BlockSurface>> = visit
        .par_iter()
        .map_init(
            || (vec![0f32; P * P * P], vec![false; P * P * P]),
            |(values, inside), &c| block_surface(grid, c, iso, iso32, values, inside),
        )
        .collect();

    let mut offsets = Vec::with_capacity(surfaces.len() + 1);
    let mut total: u64 = 0;
    for s in &surfaces {
        offsets.push(total);
        total += s.as_ref().map_or(0, |s| s.vertices.len() as u64);
    }
    if total > u32::MAX as u64 {
        return Err(SurfaceError::TooManyVertices { vertices: total });
    }

    let triangles: Vec<Vec<[u32; 3]>> = surfaces
        .par_iter()
        .zip(visit.par_iter())
        .map(|(s, c)| {
            let Some(s) = s else { return Vec::new() };
            // Owners of the edges this block's cells use: itself and 7 upper neighbours.
            let owners: [Option<usize>; 8] = std::array::from_fn(|slot| {
                let n = [0, 1, 2].map(|a| c[a] + ((slot >> a) & 1) as i32);
                visit_index.get(&n).map(|&i| i as usize)
            });
            s.refs
                .iter()
                .map(|r| {
                    r.map(|packed| {
                        let (slot, key) = ((packed >> 16) as usize, (packed & 0xffff) as usize);
                        let owner = owners[slot].expect("owner block of a crossed edge is visited");
                        let os = surfaces[owner]
                            .as_ref()
                            .expect("owner block of a crossed edge has a surface");
                        let local = os.map[key];
                        debug_assert_ne!(local, u16::MAX, "owner created the edge's vertex");
                        (offsets[owner] + local as u64) as u32
                    })
                })
                .collect()
        })
        .collect();

    let mut mesh = Mesh {
        vertices: Vec::with_capacity(total as usize),
        normals: Vec::with_capacity(total as usize),
        triangles: Vec::with_capacity(triangles.iter().map(Vec::len).sum()),
    };
    for s in surfaces.into_iter().flatten() {
        mesh.vertices.extend_from_slice(&s.vertices);
        mesh.normals.extend_from_slice(&s.normals);
    }
    for t in triangles {
        mesh.triangles.extend_from_slice(&t);
    }
    Ok(mesh)
}

/// Copies block `c` and a one/two-point layer of its neighbours into `values` (local
/// coordinates −1 ..= BLOCK+1) and classifies the points.
fn fill_padded(grid: &SparseGrid, c: [i32; 3], values: &mut [f32], inside: &mut [bool], iso: f32) {
    let neighbours: [Option<&[f32]>; 27] = std::array::from_fn(|n| {
        let o = [n % 3, (n / 3) % 3, n / 9].map(|v| v as i32 - 1);
        grid.block([c[0] + o[0], c[1] + o[1], c[2] + o[2]])
    });
    let bg = grid.background();
    let split = |l: usize| -> (usize, usize) {
        // padded coordinate l (= local + 1) → (neighbour offset + 1, coordinate in neighbour)
        if l == 0 {
            (0, BLOCK - 1)
        } else if l <= BLOCK {
            (1, l - 1)
        } else {
            (2, l - 1 - BLOCK)
        }
    };
    for pz in 0..P {
        let (nz, lz) = split(pz);
        for py in 0..P {
            let (ny, ly) = split(py);
            let row = &mut values[pidx(0, py, pz)..pidx(0, py, pz) + P];
            for (nx, range) in [(0usize, 0..1usize), (1, 1..BLOCK + 1), (2, BLOCK + 1..P)] {
                match neighbours[nz * 9 + ny * 3 + nx] {
                    Some(b) => {
                        let base = local_index(0, ly, lz);
                        for px in range {
                            let lx = split(px).1;
                            row[px] = b[base + lx];
                        }
                    }
                    None => row[range].fill(bg),
                }
            }
        }
    }
    for (i, v) in inside.iter_mut().zip(values.iter()) {
        *i = *v > iso;
    }
}

fn block_surface(
    grid: &SparseGrid,
    c: [i32; 3],
    iso: f64,
    iso32: f32,
    values: &mut [f32],
    inside: &mut [bool],
) -> Option<BlockSurface> {
    fill_padded(grid, c, values, inside, iso32);
    // Cells and owned edges only touch local points 0 ..= BLOCK (padded 1 ..= BLOCK+1).
    let first = inside[pidx(1, 1, 1)];
    let uniform = (1..=BLOCK + 1).all(|z| {
        (1..=BLOCK + 1).all(|y| {
            inside[pidx(1, y, z)..=pidx(BLOCK + 1, y, z)]
                .iter()
                .all(|&i| i == first)
        })
    });
    if uniform {
        return None;
    }

    let h = grid.spacing();
    let origin = grid.origin();
    let base = c.map(|v| v as i64 * BLOCK as i64);
    let stride = [1, P, P * P];
    let gradient = |i: usize| -> [f64; 3] {
        [0, 1, 2].map(|a| (values[i + stride[a]] - values[i - stride[a]]) as f64 / (2.0 * h))
    };

    let mut s = BlockSurface {
        vertices: Vec::new(),
        normals: Vec::new(),
        map: vec![u16::MAX; 3 * BLOCK_POINTS],
        refs: Vec::new(),
    };
    for z in 0..BLOCK {
        for y in 0..BLOCK {
            for x in 0..BLOCK {
                let i = pidx(x + 1, y + 1, z + 1);
                for axis in 0..3 {
                    let j = i + stride[axis];
                    if inside[i] == inside[j] {
                        continue;
                    }
                    let (f0, f1) = (values[i] as f64, values[j] as f64);
                    let t = (iso - f0) / (f1 - f0);
                    let mut p =
                        [0, 1, 2].map(|a| origin[a] + h * (base[a] + [x, y, z][a] as i64) as f64);
                    p[axis] += h * t;
                    let (g0, g1) = (gradient(i), gradient(j));
                    let g = [0, 1, 2].map(|a| g0[a] + t * (g1[a] - g0[a]));
                    let len = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
                    let n = if len > 0.0 && len.is_finite() {
                        g.map(|v| -v / len)
                    } else {
                        // flat field: the normal points from the inside end to the outside end
                        let mut n = [0.0; 3];
                        n[axis] = if inside[i] { 1.0 } else { -1.0 };
                        n
                    };
                    s.map[local_index(x, y, z) * 3 + axis] = s.vertices.len() as u16;
                    s.vertices.push(p);
                    s.normals.push(n);
                }
            }
        }
    }

    let table = case_table();
    for z in 0..BLOCK {
        for y in 0..BLOCK {
            for x in 0..BLOCK {
                let mut case = 0usize;
                for corner in 0..8 {
                    let o = corner_offset(corner);
                    if inside[pidx(x + 1 + o[0], y + 1 + o[1], z + 1 + o[2])] {
                        case |= 1 << corner;
                    }
                }
                if case == 0 || case == 255 {
                    continue;
                }
                for tri in table[case].triangles() {
                    s.refs.push(tri.map(|e| {
                        let (corner, axis) = EDGES[e as usize];
                        let o = corner_offset(corner);
                        let p = [x + o[0], y + o[1], z + o[2]];
                        let slot = (0..3).fold(0, |acc, a| acc | (((p[a] >= BLOCK) as u32) << a));
                        let l = p.map(|v| v % BLOCK);
                        (slot << 16) | (local_index(l[0], l[1], l[2]) * 3 + axis) as u32
                    }));
                }
            }
        }
    }
    if s.vertices.is_empty() {
        // Crossings only on edges owned by neighbours: keep the triangles, drop the map.
        s.map = Vec::new();
    }
    Some(s)
}
