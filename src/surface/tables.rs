//! Marching-cubes case tables, generated from a face-consistent rule instead of typed in.
//!
//! Corner `c` of a cell has offset `(c & 1, (c >> 1) & 1, (c >> 2) & 1)`. Edge `e = 4 a + j`
//! runs along axis `a` from the `j`-th corner whose bit `a` is 0 to that corner plus the axis
//! bit. A corner is *inside* when its value is above the iso-level.
//!
//! For each of the 256 cases the table is built face by face. Walking the four corners of a
//! face counter-clockwise about its outward normal, each sign change is a crossing, either an
//! *entry* (outside → inside) or an *exit*. Every entry is joined to the next crossing in walking
//! order (an exit), which cuts off the inside corners of the face one run at a time. On the
//! ambiguous faces (two diagonal inside corners) this *separates the inside corners*, and since
//! the rule depends only on the four corner values of the face, the two cells sharing a face
//! always draw the same segments: the surface has no cracks. The two cells walk the shared face
//! in opposite directions, so they use its segments with opposite directions: the surface is
//! consistently oriented.
//!
//! Every crossed edge is an exit on one of its two faces and an entry on the other, so the
//! segments join into closed directed loops. Each loop is triangulated without diagonals between
//! two vertices on one cube face (the neighbour might draw the same one), so every mesh edge is in
//! exactly two triangles. The loops run
//! counter-clockwise seen from outside the inside region, so the triangles' right-hand normals
//! point out of the region `{value > iso}`.

use std::sync::OnceLock;

/// Most triangles any case produces (checked when the table is built).
pub const MAX_TRIANGLES: usize = 12;

/// Offset of corner `c` along `(x, y, z)`.
#[inline]
pub const fn corner_offset(c: usize) -> [usize; 3] {
    [c & 1, (c >> 1) & 1, (c >> 2) & 1]
}

/// The 12 edges as `(start corner, axis)`; the end corner is `start | 1 << axis`.
pub const EDGES: [(usize, usize); 12] = {
    let mut e = [(0, 0); 12];
    let mut axis = 0;
    while axis < 3 {
        let mut j = 0;
        let mut c = 0;
        while c < 8 {
            if c & (1 << axis) == 0 {
                e[4 * axis + j] = (c, axis);
                j += 1;
            }
            c += 1;
        }
        axis += 1;
    }
    e
};

/// Triangles of one case: `count` triangles, each three edge numbers.
#[derive(Clone, Copy, Debug)]
pub struct CaseTriangles {
    /// Number of triangles.
    pub count: u8,
    /// Edge numbers, three per triangle.
    pub edges: [u8; 3 * MAX_TRIANGLES],
}

impl CaseTriangles {
    /// The triangles as edge-number triples.
    pub fn triangles(&self) -> impl Iterator<Item = [u8; 3]> + '_ {
        self.edges[..3 * self.count as usize]
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
    }
}

/// The table for all 256 cases (bit `c` of the case index set ⇔ corner `c` inside).
pub fn case_table() -> &'static [CaseTriangles; 256] {
    static TABLE: OnceLock<[CaseTriangles; 256]> = OnceLock::new();
    TABLE.get_or_init(|| {
        let mut t = [CaseTriangles {
            count: 0,
            edges: [0; 3 * MAX_TRIANGLES],
        }; 256];
        for (case, entry) in t.iter_mut().enumerate() {
            *entry = build_case(case);
        }
        t
    })
}

fn edge_between(a: usize, b: usize) -> usize {
    let (lo, hi) = if a < b { (a, b) } else { (b, a) };
    let axis = (hi ^ lo).trailing_zeros() as usize;
    EDGES
        .iter()
        .position(|&(c, ax)| c == lo && ax == axis)
        .expect("corners of a face edge differ in one bit")
}

/// The six faces, each as its four corners counter-clockwise about the outward normal.
fn faces() -> [[usize; 4]; 6] {
    let mut f = [[0; 4]; 6];
    for axis in 0..3 {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        for side in 0..2 {
            // (u, v) = (0,0), (1,0), (1,1), (0,1) is counter-clockwise about +axis because
            // u × v = axis for cyclic axes; the face at side 0 has normal −axis: reverse it.
            let mut ring = [(0, 0), (1, 0), (1, 1), (0, 1)]
                .map(|(a, b): (usize, usize)| (side << axis) | (a << u) | (b << v));
            if side == 0 {
                ring.reverse();
            }
            f[2 * axis + side] = ring;
        }
    }
    f
}

/// The two faces (indices into [`faces`]) that contain each edge.
fn edge_faces() -> [[usize; 2]; 12] {
    let f = faces();
    std::array::from_fn(|e| {
        let (c, axis) = EDGES[e];
        let d = c | (1 << axis);
        let mut out = [usize::MAX; 2];
        let mut k = 0;
        for (fi, ring) in f.iter().enumerate() {
            if ring.contains(&c) && ring.contains(&d) {
                out[k] = fi;
                k += 1;
            }
        }
        out
    })
}

/// Triangulates the loop polygon `i ..= j` (loop order) into `tris`, using as diagonals only
/// vertex pairs `allowed` (crossed edges that share no cube face). A diagonal between two
/// vertices on one face would lie in that face, where the neighbouring cell may draw the same
/// diagonal: that edge would then belong to four triangles. Returns false if impossible.
fn triangulate(
    i: usize,
    j: usize,
    allowed: &impl Fn(usize, usize) -> bool,
    tris: &mut Vec<[usize; 3]>,
) -> bool {
    if j < i + 2 {
        return true;
    }
    for k in i + 1..j {
        let ok = (k == i + 1 || allowed(i, k)) && (k + 1 == j || allowed(k, j));
        if !ok {
            continue;
        }
        let mark = tris.len();
        tris.push([i, k, j]);
        if triangulate(i, k, allowed, tris) && triangulate(k, j, allowed, tris) {
            return true;
        }
        tris.truncate(mark);
    }
    false
}

fn build_case(case: usize) -> CaseTriangles {
    let inside = |c: usize| case & (1 << c) != 0;
    // next[e] = edge that the directed segment starting at crossing e goes to.
    let mut next = [usize::MAX; 12];
    for ring in faces() {
        let mut crossings: Vec<(usize, bool)> = Vec::with_capacity(4); // (edge, is_entry)
        for k in 0..4 {
            let (a, b) = (ring[k], ring[(k + 1) % 4]);
            if inside(a) != inside(b) {
                crossings.push((edge_between(a, b), inside(b)));
            }
        }
        let n = crossings.len();
        for k in 0..n {
            let (e, entry) = crossings[k];
            if entry {
                let (x, is_entry) = crossings[(k + 1) % n];
                debug_assert!(!is_entry, "crossings alternate along a face");
                debug_assert_eq!(next[e], usize::MAX, "edge is an entry on one face only");
                next[e] = x;
            }
        }
    }
    let mut out = CaseTriangles {
        count: 0,
        edges: [0; 3 * MAX_TRIANGLES],
    };
    let mut used = [false; 12];
    for start in 0..12 {
        if next[start] == usize::MAX || used[start] {
            continue;
        }
        let mut lp = Vec::with_capacity(12);
        let mut e = start;
        while !used[e] {
            used[e] = true;
            lp.push(e);
            e = next[e];
        }
        debug_assert_eq!(e, start, "segments form closed loops");
        let mut tris = Vec::new();
        let faces_of = edge_faces();
        let allowed =
            |a: usize, b: usize| faces_of[lp[a]].iter().all(|f| !faces_of[lp[b]].contains(f));
        assert!(
            triangulate(0, lp.len() - 1, &allowed, &mut tris),
            "case {case}: no triangulation without face diagonals"
        );
        for [a, b, c] in tris {
            let k = 3 * out.count as usize;
            out.edges[k] = lp[a] as u8;
            out.edges[k + 1] = lp[b] as u8;
            out.edges[k + 2] = lp[c] as u8;
            out.count += 1;
            assert!(
                (out.count as usize) <= MAX_TRIANGLES,
                "case {case}: too many triangles"
            );
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faces_are_counter_clockwise_about_outward_normal() {
        for (fi, ring) in faces().iter().enumerate() {
            let axis = fi / 2;
            let sign = if fi % 2 == 1 { 1.0 } else { -1.0 };
            let p = |c: usize| corner_offset(c).map(|x| x as f64 - 0.5);
            let (a, b) = (p(ring[0]), p(ring[1]));
            let cross = [
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ];
            assert!(cross[axis] * sign > 0.0, "face {fi}");
        }
    }

    #[test]
    fn single_corner_cases_are_one_triangle() {
        for c in 0..8 {
            assert_eq!(case_table()[1 << c].count, 1);
            assert_eq!(case_table()[255 ^ (1 << c)].count, 1);
        }
        assert_eq!(case_table()[0].count, 0);
        assert_eq!(case_table()[255].count, 0);
    }
}
