//! [`Frame`]: the particle state at one output time, as written to a `.vtu` file.
//!
//! A frame is an output-only copy of the solver's state: the solver fills it at each output time,
//! the VTK writer writes it, and the reader gives it back (for tests and post-processing).

use std::path::Path;

use super::OutputError;

/// Integer code of a fluid particle in [`Frame::particle_type`].
pub const FLUID: i32 = 0;
/// Integer code of a wall particle (the wall's first layer, which takes part in the pressure
/// equation).
pub const WALL: i32 = 1;
/// Integer code of a dummy particle (outer wall layers that only complete the number density).
pub const DUMMY: i32 = 2;

/// The particles at one output time. Every array has one entry per particle, in the same order.
///
/// - `positions` in metres (2D runs set z = 0),
/// - `pressure` in pascals,
/// - `velocity` in m/s (2D runs set the z component to 0),
/// - `number_density`: the particle number density n_i = Σ_j w(|r_j − r_i|) (dimensionless),
/// - `particle_type`: [`FLUID`] = 0, [`WALL`] = 1, [`DUMMY`] = 2,
/// - `free_surface`: 1 if the particle was flagged as on the free surface, else 0,
/// - `id`: a stable particle identifier (kept across output times and restarts).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Frame {
    /// Simulated time of the frame, in seconds.
    pub time: f64,
    pub positions: Vec<[f64; 3]>,
    pub pressure: Vec<f64>,
    pub velocity: Vec<[f64; 3]>,
    pub number_density: Vec<f64>,
    pub particle_type: Vec<i32>,
    pub free_surface: Vec<i32>,
    pub id: Vec<i64>,
}

impl Frame {
    /// Number of particles (the length of `positions`).
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether the frame has no particles.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Checks that every array has one entry per particle; `path` names the file in the error.
    pub fn check_lengths(&self, path: &Path) -> Result<(), OutputError> {
        let n = self.len();
        let lengths = [
            ("pressure", self.pressure.len()),
            ("velocity", self.velocity.len()),
            ("number_density", self.number_density.len()),
            ("particle_type", self.particle_type.len()),
            ("free_surface", self.free_surface.len()),
            ("id", self.id.len()),
        ];
        for (array, actual) in lengths {
            if actual != n {
                return Err(OutputError::FrameLength {
                    path: path.to_owned(),
                    array,
                    expected: n,
                    actual,
                });
            }
        }
        Ok(())
    }

    /// A copy holding only the particles whose type code satisfies `keep` (e.g. fluid only, when
    /// a case leaves wall and dummy particles out of the output).
    ///
    /// ```
    /// use mps::output::{Frame, FLUID, WALL};
    /// let f = Frame {
    ///     time: 0.5,
    ///     positions: vec![[0.0; 3], [1.0, 0.0, 0.0]],
    ///     pressure: vec![10.0, 20.0],
    ///     velocity: vec![[0.0; 3]; 2],
    ///     number_density: vec![6.0, 5.0],
    ///     particle_type: vec![FLUID, WALL],
    ///     free_surface: vec![0, 1],
    ///     id: vec![7, 8],
    /// };
    /// let fluid = f.filtered(|t| t == FLUID);
    /// assert_eq!(fluid.len(), 1);
    /// assert_eq!(fluid.id, vec![7]);
    /// assert_eq!(fluid.pressure, vec![10.0]);
    /// assert_eq!(fluid.time, 0.5);
    /// ```
    pub fn filtered(&self, keep: impl Fn(i32) -> bool) -> Frame {
        let idx: Vec<usize> = (0..self.particle_type.len())
            .filter(|&i| keep(self.particle_type[i]))
            .collect();
        fn pick<T: Copy>(v: &[T], idx: &[usize]) -> Vec<T> {
            idx.iter().filter_map(|&i| v.get(i).copied()).collect()
        }
        Frame {
            time: self.time,
            positions: pick(&self.positions, &idx),
            pressure: pick(&self.pressure, &idx),
            velocity: pick(&self.velocity, &idx),
            number_density: pick(&self.number_density, &idx),
            particle_type: pick(&self.particle_type, &idx),
            free_surface: pick(&self.free_surface, &idx),
            id: pick(&self.id, &idx),
        }
    }
}
