//! Triangle meshes: the output of marching cubes, with the measures the tests check.

use rayon::prelude::*;

/// An indexed triangle mesh with per-vertex normals.
///
/// Triangles are counter-clockwise seen from outside (right-hand normal outward), so the
/// signed volume of a closed mesh is positive.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub vertices: Vec<[f64; 3]>,
    /// Unit outward normals, one per vertex.
    pub normals: Vec<[f64; 3]>,
    /// Vertex indices, three per triangle.
    pub triangles: Vec<[u32; 3]>,
}

/// Edge statistics of a mesh (see [`Mesh::edge_report`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EdgeReport {
    /// Distinct undirected edges.
    pub edges: usize,
    /// Undirected edges used by one triangle only (holes).
    pub boundary_edges: usize,
    /// Undirected edges used by more than two triangles.
    pub nonmanifold_edges: usize,
    /// Directed edges used more than once (two neighbours with opposite orientation).
    pub misoriented_edges: usize,
}

impl EdgeReport {
    /// Closed, edge-manifold and consistently oriented: each undirected edge in exactly two
    /// triangles, each directed edge in exactly one.
    pub fn is_closed_oriented(&self) -> bool {
        self.boundary_edges == 0 && self.nonmanifold_edges == 0 && self.misoriented_edges == 0
    }
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

impl Mesh {
    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// Whether the mesh has no triangles.
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    fn corners(&self, t: &[u32; 3]) -> [[f64; 3]; 3] {
        t.map(|i| self.vertices[i as usize])
    }

    /// Signed enclosed volume `V = Σ_t a·(b×c)/6` (divergence theorem); positive for a closed
    /// mesh with outward triangles.
    ///
    /// ```
    /// use mps::surface::Mesh;
    /// // A tetrahedron with outward (counter-clockwise from outside) faces.
    /// let m = Mesh {
    ///     vertices: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
    ///     normals: vec![[0.0; 3]; 4],
    ///     triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
    /// };
    /// assert!((m.volume() - 1.0 / 6.0).abs() < 1e-15);
    /// assert_eq!(m.euler_characteristic(), 2);
    /// assert!(m.edge_report().is_closed_oriented());
    /// ```
    pub fn volume(&self) -> f64 {
        self.triangles
            .par_iter()
            .map(|t| {
                let [a, b, c] = self.corners(t);
                let n = cross(b, c);
                (a[0] * n[0] + a[1] * n[1] + a[2] * n[2]) / 6.0
            })
            .sum()
    }

    /// Total area `Σ_t |(b−a)×(c−a)|/2`.
    pub fn area(&self) -> f64 {
        self.triangles
            .par_iter()
            .map(|t| {
                let [a, b, c] = self.corners(t);
                let n = cross(sub(b, a), sub(c, a));
                0.5 * (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt()
            })
            .sum()
    }

    /// Counts of edge uses (holes, non-manifold edges, orientation defects).
    pub fn edge_report(&self) -> EdgeReport {
        let mut directed: Vec<u64> = self
            .triangles
            .par_iter()
            .flat_map_iter(|t| (0..3).map(move |k| ((t[k] as u64) << 32) | t[(k + 1) % 3] as u64))
            .collect();
        directed.par_sort_unstable();
        let misoriented_edges = directed.par_windows(2).filter(|w| w[0] == w[1]).count();
        let mut undirected: Vec<u64> = directed
            .par_iter()
            .map(|&d| {
                let (a, b) = (d >> 32, d & 0xffff_ffff);
                (a.min(b) << 32) | a.max(b)
            })
            .collect();
        undirected.par_sort_unstable();
        let (mut edges, mut boundary_edges, mut nonmanifold_edges) = (0, 0, 0);
        let mut i = 0;
        while i < undirected.len() {
            let mut j = i + 1;
            while j < undirected.len() && undirected[j] == undirected[i] {
                j += 1;
            }
            edges += 1;
            match j - i {
                1 => boundary_edges += 1,
                2 => {}
                _ => nonmanifold_edges += 1,
            }
            i = j;
        }
        EdgeReport {
            edges,
            boundary_edges,
            nonmanifold_edges,
            misoriented_edges,
        }
    }

    /// Euler characteristic `χ = V − E + F` (2 for a sphere, 0 for a torus); `V` counts the
    /// vertices used by triangles.
    pub fn euler_characteristic(&self) -> i64 {
        let mut used = vec![false; self.vertices.len()];
        for t in &self.triangles {
            for &i in t {
                used[i as usize] = true;
            }
        }
        let v = used.iter().filter(|&&u| u).count() as i64;
        v - self.edge_report().edges as i64 + self.triangles.len() as i64
    }

    /// Axis-aligned bounding box `(min, max)` of the vertices, `None` when empty.
    pub fn bounding_box(&self) -> Option<([f64; 3], [f64; 3])> {
        let first = *self.vertices.first()?;
        Some(self.vertices.iter().fold((first, first), |(lo, hi), v| {
            (
                [lo[0].min(v[0]), lo[1].min(v[1]), lo[2].min(v[2])],
                [hi[0].max(v[0]), hi[1].max(v[1]), hi[2].max(v[2])],
            )
        }))
    }
}
