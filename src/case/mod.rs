//! Case files: TOML in, a validated [`Case`] out.
//!
//! A file is parsed into structs that mirror it table by table (`file::CaseFile`, unknown keys
//! refused), through a deserializer that knows each value's key (`de`); then one validation turns
//! it into the resolved [`Case`], every default filled in. Every error names the file, the key,
//! the value and what is allowed; an unknown key gets the nearest valid name. The keys are
//! documented in `cases/README.md`.

mod de;
mod file;
mod mesh;

use crate::model::geometry::{self, Counts};
use crate::model::{footprint, weight::Weight};
use clap::ValueEnum;
use file::CaseFile;
pub use file::MAX_STEPS;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What is wrong with a case.
#[derive(Debug, thiserror::Error)]
pub enum CaseError {
    /// The file could not be read.
    #[error("{file}: cannot read the case file: {source}")]
    Read {
        /// The case file.
        file: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not valid TOML.
    #[error("{file}: not valid TOML: {message}")]
    Syntax {
        /// The case file.
        file: PathBuf,
        /// The TOML parser's message (with line and column).
        message: String,
    },
    /// A key that no table of a case holds.
    #[error("{file}: unknown key `{key}`{suggestion}; {table} holds: {allowed}")]
    UnknownKey {
        /// The case file.
        file: PathBuf,
        /// The full key, e.g. `numerics.courrant`.
        key: String,
        /// ", did you mean `numerics.courant`?" or empty.
        suggestion: String,
        /// The table it sits in: `` `numerics` `` or `the top level`.
        table: String,
        /// The keys that table holds.
        allowed: String,
    },
    /// A required key is absent.
    #[error("{file}: missing key `{key}`: {allowed}")]
    Missing {
        /// The case file.
        file: PathBuf,
        /// The full key.
        key: String,
        /// What the key must hold.
        allowed: String,
    },
    /// A key holds a value of the wrong type or out of range.
    #[error("{file}: key `{key}` = {value}: {allowed}")]
    Invalid {
        /// The case file (or `command line` for an override).
        file: PathBuf,
        /// The full key.
        key: String,
        /// The value as written.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// A run of the case would not fit: too many particles, or more memory than there is.
    #[error("{file}: the case makes {size}: {limit}")]
    TooLarge {
        /// The case file.
        file: PathBuf,
        /// Its particles and memory (boxed: the other errors are small).
        size: Box<Size>,
        /// The limit it passes.
        limit: String,
    },
}

impl CaseError {
    /// The error of the file's deserialization, with the nearest valid name for an unknown key.
    fn from_de(file: &Path, e: de::DeError) -> CaseError {
        let file = file.to_path_buf();
        let key = e.key.unwrap_or_default();
        let value = e.value.unwrap_or_default();
        let invalid = |allowed| CaseError::Invalid {
            file: file.clone(),
            key: key.clone(),
            value: value.clone(),
            allowed,
        };
        match e.problem {
            de::Problem::UnknownKey {
                table,
                written,
                expected,
            } => {
                let nearest = expected
                    .iter()
                    .map(|c| (strsim::jaro_winkler(&written, c), *c))
                    .max_by(|a, b| a.0.total_cmp(&b.0));
                let suggestion = match nearest {
                    Some((score, c)) if score > 0.7 => {
                        format!(", did you mean `{}`?", de::join(&table, c))
                    }
                    _ => String::new(),
                };
                CaseError::UnknownKey {
                    suggestion,
                    table: if table.is_empty() {
                        "the top level".into()
                    } else {
                        format!("`{table}`")
                    },
                    allowed: expected.join(", "),
                    file,
                    key,
                }
            }
            de::Problem::UnknownChoice { expected } => {
                invalid(format!("one of {}", de::quoted(expected)))
            }
            de::Problem::WrongType(allowed) | de::Problem::Other(allowed) => invalid(allowed),
        }
    }
}

/// The tank and the fluid block in it (the shorthand of `[geometry]`), and the parts.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Geometry {
    /// Inner size of the tank, m: length (x), height (y) and, in 3D, width (z). Open top. Empty
    /// when the case has no tank (its walls are all parts).
    pub tank: Vec<f64>,
    /// Size of the fluid block, m, standing on the floor against the upstream wall (x = 0).
    /// Empty when the case has no block (its fluid is all parts).
    pub fluid: Vec<f64>,
    /// Lower corner of the fluid block, m (defaults to the tank's inner corner, the origin).
    pub fluid_origin: Vec<f64>,
    /// Layers of wall particles (their pressure is solved).
    pub wall_layers: usize,
    /// Layers of dummy particles outside the wall particles.
    pub dummy_layers: usize,
    /// The parts, `[[geometry.parts]]`, in the order of the file.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub parts: Vec<Part>,
    /// The box a fluid particle must stay in, if the case gives one (else the walls').
    #[serde(skip_serializing_if = "Option::is_none")]
    pub domain: Option<Domain>,
}

impl Geometry {
    /// Whether the case has the rectangular tank of the shorthand.
    pub fn has_tank(&self) -> bool {
        !self.tank.is_empty()
    }
}

/// A box in space, m.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Domain {
    /// Lower corner.
    pub min: Vec<f64>,
    /// Upper corner.
    pub max: Vec<f64>,
}

/// What a part is made of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum PartKind {
    /// Fluid particles on the lattice cells inside the shape.
    Fluid,
    /// Wall particles and their dummy layers.
    Wall,
}

display_as_choice_name!(PartKind);

/// Where the fluid is, for a wall part.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Side {
    /// Outside the shape (an obstacle): the layers are built inside it, under its surface.
    #[default]
    Outside,
    /// Inside the shape (a container): the layers are built outside it.
    Inside,
}

display_as_choice_name!(Side);

/// A coordinate axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Axis {
    /// x.
    X,
    /// y (up).
    Y,
    /// z.
    Z,
}

impl Axis {
    /// The index of the coordinate.
    pub fn index(self) -> usize {
        self as usize
    }
}

/// A shape, in metres, in the case's coordinates.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "shape", rename_all = "kebab-case")]
pub enum Shape {
    /// A rectangle (2D) or a box (3D): `origin` is its lower corner.
    Box {
        /// Lower corner.
        origin: Vec<f64>,
        /// Size along each axis.
        size: Vec<f64>,
    },
    /// A disc (2D).
    Circle {
        /// Centre.
        centre: Vec<f64>,
        /// Radius.
        radius: f64,
    },
    /// A solid circular cylinder (3D).
    Cylinder {
        /// The centre of its axis.
        centre: Vec<f64>,
        /// Radius.
        radius: f64,
        /// The direction of its axis.
        axis: Axis,
        /// Its length along the axis, centred on `centre`.
        length: f64,
    },
    /// A closed polygon (2D), by its vertices; inside by the winding number (non-zero).
    Polygon {
        /// The vertices, each `[x, y]`, in order (either sense).
        vertices: Vec<[f64; 2]>,
    },
    /// A closed, outward-oriented triangle mesh (3D) read from a file.
    Mesh {
        /// The file, as resolved (relative paths are taken from the case file's folder).
        file: PathBuf,
        /// The factor applied to its coordinates (e.g. 0.001 for millimetres).
        scale: f64,
        /// Added to its coordinates after the scaling, m.
        offset: Vec<f64>,
        /// Its triangles in the case's coordinates (scaled and offset), read at validation.
        #[serde(skip)]
        triangles: std::sync::Arc<Vec<[[f64; 3]; 3]>>,
    },
}

impl Shape {
    /// The shape's name in case files.
    pub fn name(&self) -> &'static str {
        match self {
            Shape::Box { .. } => "box",
            Shape::Circle { .. } => "circle",
            Shape::Cylinder { .. } => "cylinder",
            Shape::Polygon { .. } => "polygon",
            Shape::Mesh { .. } => "mesh",
        }
    }
}

/// One `[[geometry.parts]]`, resolved.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Part {
    /// Its name (`mps check` and errors name it).
    pub name: String,
    /// Fluid or wall.
    pub kind: PartKind,
    /// Its shape.
    pub shape: Shape,
    /// A fluid part's initial velocity, m/s (zeros for a wall).
    pub velocity: Vec<f64>,
    /// A wall part's side that faces the fluid.
    pub side: Side,
}

impl Geometry {
    /// The default dummy layers: enough that a wall particle of the outer wall layer has a
    /// complete number density, and that a fluid particle touching the wall sees full support
    /// at every radius in use.
    ///
    /// ```
    /// use mps::case::{Geometry, Radii};
    /// assert_eq!(Geometry::auto_dummy_layers(&Radii::paper(true), 2), 2);
    /// assert_eq!(Geometry::auto_dummy_layers(&Radii::paper(false), 2), 4);
    /// assert_eq!(Geometry::auto_dummy_layers(&Radii::paper(true), 1), 3);
    /// ```
    pub fn auto_dummy_layers(radius: &Radii, wall_layers: usize) -> usize {
        (radius.number_density.ceil() as usize)
            .max((radius.max().ceil() as usize).saturating_sub(wall_layers))
    }
}

/// Material and body force.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Physics {
    /// ρ, kg/m³.
    pub density: f64,
    /// ν, m²/s.
    pub viscosity: f64,
    /// g, m/s², one component per dimension.
    pub gravity: Vec<f64>,
}

impl Physics {
    /// |g|, m/s².
    pub fn g(&self) -> f64 {
        self.gravity.iter().map(|x| x * x).sum::<f64>().sqrt()
    }
}

/// Influence radius of each operator, in units of l0.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Radii {
    /// The viscous Laplacian (velocity): 4.0.
    pub viscosity: f64,
    /// The number density for the PPE source and the free-surface test: 2.0 with the
    /// paper's reduction, 4.0 without.
    pub number_density: f64,
    /// The PPE Laplacian: 2.0 with the reduction, 4.0 without.
    pub laplacian: f64,
    /// The pressure gradient: 2.0 with the reduction, 4.0 without.
    pub gradient: f64,
}

impl Radii {
    /// The paper's radii: 4.0 l0 for velocity, and 2.0 l0 (with the reduction) or 4.0 l0
    /// (without) for pressure.
    pub fn paper(reduction: bool) -> Radii {
        let p = if reduction { 2.0 } else { 4.0 };
        Radii {
            viscosity: 4.0,
            number_density: p,
            laplacian: p,
            gradient: p,
        }
    }

    /// The largest radius, in units of l0.
    pub fn max(&self) -> f64 {
        self.viscosity
            .max(self.number_density)
            .max(self.laplacian)
            .max(self.gradient)
    }
}

/// Koshizuka's collision model: `[numerics.collision]`, each key defaulting to
/// [`Collision::default`].
///
/// `W` is the type of the two distances: `f64` once the case is resolved, and `Option<f64>` as
/// the case file gives them, where a missing fluid-pair distance is the method's
/// ([`MethodDefaults::collision_distance`]) and a missing fluid–wall one is
/// [`Collision::wall_default`] of the dimension.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(
    default,
    deny_unknown_fields,
    bound(deserialize = "W: Deserialize<'de>, Collision<W>: Default")
)]
pub struct Collision<W = f64> {
    /// Whether it runs.
    pub enabled: bool,
    /// Two fluid particles closer than this, in units of l0, and approaching, collide.
    pub distance: W,
    /// A fluid particle closer than this to a wall or dummy particle, in units of l0, and
    /// approaching it, collides with it.
    pub wall_distance: W,
    /// Coefficient of restitution of the approach velocity.
    pub restitution: f64,
}

impl Collision {
    /// Koshizuka's fluid-pair distance, 0.5 l0: the paper's method's.
    pub const KOSHIZUKA_DISTANCE: f64 = 0.5;

    /// The fluid–wall distance that closes a wall of particles on the square lattice, in l0.
    ///
    /// The widest gap of the wall's lattice has its centre h = l0/2 from two wall particles in
    /// 2D and h = l0/√2 ≈ 0.71 l0 from four in 3D. A particle aimed at that centre never comes
    /// nearer to any of them, so a distance of h leaves the gap open where the pressure fails
    /// to hold the fluid (a wall particle flagged free surface under a thin, fast sheet has
    /// p = 0): with Koshizuka's 0.5, the paper's 2D dam break lost particles through its
    /// downstream wall so, and the SPHERIC case through its floor. The default reaches such a
    /// particle over at least l0/4 of its path on either side of the centre,
    /// d ≥ √(h² + l0²/16): 0.6 in 2D (0.56 rounded up) and 0.75 in 3D. Neither is longer,
    /// since fluid pressed against a wall at an impact collides with it too.
    ///
    /// ```
    /// use mps::case::Collision;
    /// for dimension in [2, 3] {
    ///     let h2 = 0.25 * (dimension - 1) as f64; // the half-gap, squared
    ///     let d = Collision::wall_default(dimension);
    ///     assert!(d * d >= h2 + 1.0 / 16.0 - 1e-12 && d < 1.0, "{dimension}D: {d}");
    /// }
    /// assert_eq!(Collision::<f64>::default().wall_distance, Collision::wall_default(2));
    /// ```
    pub fn wall_default(dimension: usize) -> f64 {
        if dimension == 3 {
            0.75
        } else {
            0.6
        }
    }
}

impl<W> Collision<W> {
    /// The same model with other distances.
    pub fn with_distances<T>(self, distance: T, wall_distance: T) -> Collision<T> {
        Collision {
            enabled: self.enabled,
            distance,
            wall_distance,
            restitution: self.restitution,
        }
    }
}

impl Default for Collision {
    fn default() -> Self {
        Collision {
            enabled: true,
            distance: Collision::KOSHIZUKA_DISTANCE,
            wall_distance: Collision::wall_default(2),
            restitution: 0.2,
        }
    }
}

/// The case file's defaults: the fluid-pair distance of the method, the fluid–wall one of the
/// dimension, the rest as [`Collision::default`].
impl Default for Collision<Option<f64>> {
    fn default() -> Self {
        Collision::<f64>::default().with_distances(None, None)
    }
}

/// The source term of the pressure Poisson equation, b_i of −⟨∇²p⟩_i = b_i.
///
/// With u*_ij = u*_j − u*_i and r_ij = r_j − r_i (at r*), Khayyer & Gotoh's rate of the number
/// density is (Dn/Dt)_i = Σ_j w'(|r_ij|) (r_ij·u*_ij)/|r_ij|, with w' the derivative of the
/// number density's weight (of each of the three weights), and −(1/n0) Dn/Dt is the
/// divergence of u* that the continuity equation gives.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Source {
    /// Koshizuka & Oka (1996): b = γ_r (ρ/Δt²)(n*_i − n0)/n0 (γ_r the relaxation).
    #[default]
    Density,
    /// Tanaka & Masunaga (2010, J. Comput. Phys. 229:4279), the mixed source, with the
    /// velocity divergence written as the change of number density over the step:
    /// b = (ρ/Δt²)(n*_i − n^k_i)/n0 + γ (ρ/Δt²)(n^k_i − n0)/n0, n^k at the step's start.
    TanakaMasunaga,
    /// Khayyer & Gotoh (2009, Coast. Eng. J. 51:213), the higher-order source (HS):
    /// b = (ρ/(n0 Δt)) (Dn/Dt)_i.
    KhayyerGotohHs,
    /// Khayyer & Gotoh (2011, J. Comput. Phys. 230:3093), HS with the error-compensating
    /// terms (ECS): b = (ρ/(n0 Δt)) [(Dn/Dt)_i + |(n^k_i − n0)/n0| (Dn/Dt)^k_i
    /// + |Δt (Dn/Dt)^k_i/n0| (n^k_i − n0)/Δt], (Dn/Dt)^k from u^k at r^k.
    KhayyerGotohEcs,
    /// Ours, after the idea of Cheng, Amaro Jr & Favero (2021) that the pressure should not
    /// scale with 1/Δt²: the HS rate of the step's acceleration, that of the velocity relaxed
    /// over `divergence_time` τ_u, and the density error relaxed over
    /// `relaxation_time` τ_n:
    /// b = (ρ/n0) [Dn/Dt((ũ* − u^k)/Δt) + Dn/Dt(u^c)/max(τ_u, Δt)] + (ρ/τ_n²)(n^k_i − n0)/n0,
    /// with ũ* the explicit part's u* and u^c = u^k + (u* − ũ*) the start's velocity with the
    /// collisions' changes: an impulse is relaxed as a velocity, not taken as a force.
    /// With τ_u = Δt it is HS; for τ_u, τ_n ≥ Δt the equation does not depend on Δt. With
    /// [`Ppe::smooth_divergence`] (the default), Dn/Dt(u^c) takes w'(r) − w'(re⁻) for w'(r).
    Relaxed,
    /// Not a source: the former name of `tanaka-masunaga`, refused with a message naming it.
    #[value(skip)]
    KondoKoshizuka,
}

display_as_choice_name!(Source);

impl Source {
    /// Whether the source reads the number density at the step's start, n^k.
    pub fn reads_n_k(self) -> bool {
        matches!(
            self,
            Source::TanakaMasunaga | Source::KhayyerGotohEcs | Source::Relaxed
        )
    }
}

/// The free-surface rule of stage (3).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum SurfaceRule {
    /// Koshizuka & Oka: n*_i < β n0.
    #[default]
    NumberDensity,
    /// Tanaka & Masunaga (2010): N_i < β_N N0, N the number of neighbours within the number
    /// density's radius and N0 that of the initial lattice.
    NeighbourCount,
    /// n*_i < β n0, and the neighbourhood one-sided: |F_i| ≥ α_F |F0|, with
    /// F_i = (d/n0) Σ_j (r_i − r_j) w_ij/|r_ij| (Khayyer, Gotoh & Shao 2009's auxiliary
    /// function; F0 its value at a flat surface of the lattice).
    Asymmetry,
    /// The neighbour count's test, N_i < β_N N0, and, where N_i ≥ N0/2, the neighbourhood
    /// one-sided, |F_i| ≥ α_F |F0|. The count alone flags an interior particle that a shell
    /// of its disordered neighbours has just left at the count's radius; its neighbours still
    /// surround it (|F_i| ≈ 0), which the second test sees. Under N0/2 the particle is in a
    /// sheet, a jet or a drop, whose F vanishes by symmetry: the count's verdict stands.
    CountAsymmetry,
    /// The scan region of Marrone et al. (2010): the particle is on the free surface when no
    /// neighbour lies in the region of radius h = l0 beyond it along its outward normal
    /// n_i = Σ_j r_ji/|r_ji| / |Σ_j r_ji/|r_ji||, r_ji = r_i − r_j over the neighbours within
    /// the count's radius (unit vectors: a close partner tilts it no more than any other
    /// neighbour). Beyond √2 h of r_i the region is the ball |r_j − T| < h about
    /// T = r_i + h n_i; nearer, the double cone |a| + |r_j − T − a n_i| < h, a = (r_j − T)·n_i.
    /// The particle needs a void two spacings wide beside it, which a disordered interior does
    /// not open and a crowded surface row does not fill. A particle with N_i < N0/2 neighbours
    /// within that radius is on the surface outright: it is in a sheet, a jet or a drop, whose
    /// normal the sum cannot give.
    Scan,
}

display_as_choice_name!(SurfaceRule);

impl SurfaceRule {
    /// Whether the rule counts neighbours (within the number density's radius + 0.1 l0), or
    /// sums their directions there (the scan's normal).
    pub fn counts_neighbours(self) -> bool {
        matches!(
            self,
            SurfaceRule::NeighbourCount | SurfaceRule::CountAsymmetry | SurfaceRule::Scan
        )
    }
}

/// The form of the pressure gradient of stage (5).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum GradientForm {
    /// Koshizuka & Oka, Eq. (5) with p̂_i = min(p_i, min_j p_j): every pair repulsive.
    #[default]
    Min,
    /// Khayyer & Gotoh (2008, Coast. Eng. 55:236), CMPS:
    /// (d/n0) Σ_j [(p_i + p_j) − (p̂_i + p̂_j)] r_ij w_ij/|r_ij|², antisymmetric in i and j,
    /// so momentum is conserved.
    Cmps,
    /// (d/n0) Σ_j (p_i + p_j) r_ij w_ij/|r_ij|²: antisymmetric, repulsive for p > 0.
    Sum,
    /// Eq. (5) as written, p̂_i = p_i: (d/n0) Σ_j (p_j − p_i) r_ij w_ij/|r_ij|², no repulsion
    /// at a uniform pressure (the arrangement is then kept by shifting).
    Difference,
}

display_as_choice_name!(GradientForm);

/// A named set of defaults for the options above.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// The paper's method as its text states it: the density source, n* < β n0, p̂ = min p,
    /// no shifting, Koshizuka's collisions at 0.5 l0.
    #[default]
    Paper,
    /// The recommended configuration: the relaxed source, the scan's free surface in 2D (the
    /// neighbour count in 3D), the sum form of the gradient, shifting at 300 a second and
    /// collisions at 0.6 l0 (cases/README.md says why).
    Stabilised,
}

display_as_choice_name!(Method);

/// What a [`Method`] sets, each key of the case file overriding its part.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MethodDefaults {
    /// The source.
    pub source: Source,
    /// The free-surface rule.
    pub surface: SurfaceRule,
    /// The gradient.
    pub gradient: GradientForm,
    /// The shifting coefficient.
    pub shifting: f64,
    /// The shifting's time scale τ_s, s, if any.
    pub shifting_time: Option<f64>,
    /// The collision model's fluid-pair distance, in l0.
    pub collision_distance: f64,
}

impl Method {
    /// The defaults of the method in `dimension`.
    ///
    /// The stabilised method's free surface is the scan in 2D and the neighbour count in 3D.
    /// With p = 0 on them, the sum form puts no pressure between two surface particles, and
    /// the scan, which finds the whole surface, leaves more of them to the collisions: in 3D
    /// that delays and weakens the impact against the experiment (cases/README.md has the
    /// SPHERIC figures).
    ///
    /// ```
    /// use mps::case::{Method, SurfaceRule};
    /// assert_eq!(Method::Stabilised.defaults(2).surface, SurfaceRule::Scan);
    /// assert_eq!(Method::Stabilised.defaults(3).surface, SurfaceRule::NeighbourCount);
    /// assert_eq!(Method::Paper.defaults(3).surface, SurfaceRule::NumberDensity);
    /// ```
    pub fn defaults(self, dimension: usize) -> MethodDefaults {
        match self {
            Method::Paper => MethodDefaults {
                source: Source::Density,
                surface: SurfaceRule::NumberDensity,
                gradient: GradientForm::Min,
                shifting: 0.0,
                shifting_time: None,
                collision_distance: Collision::KOSHIZUKA_DISTANCE,
            },
            Method::Stabilised => MethodDefaults {
                source: Source::Relaxed,
                surface: if dimension == 3 {
                    SurfaceRule::NeighbourCount
                } else {
                    SurfaceRule::Scan
                },
                gradient: GradientForm::Sum,
                // 300 rearrangements a second at every step, at most 0.3 in one: the same
                // arrangement, so the same pressure slope, at any Δt (cases/README.md).
                shifting: 0.3,
                shifting_time: Some(3.33e-3),
                // With p = 0 on the surface particles, the sum form puts no pressure between
                // two of them: only the collisions keep them apart (cases/README.md).
                collision_distance: 0.6,
            },
        }
    }
}

/// Options of the pressure Poisson equation: `[numerics.ppe]`.
///
/// `S` is the source: a [`Source`] once the case is resolved, and an `Option<Source>` as the
/// case file gives it, where a missing source is the method's ([`Method`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(
    default,
    deny_unknown_fields,
    bound(deserialize = "S: Deserialize<'de>, Ppe<S>: Default")
)]
pub struct Ppe<S = Source> {
    /// Which source term.
    pub source: S,
    /// Relaxation coefficient multiplying the density source (1 = off).
    pub relaxation: f64,
    /// Artificial compressibility α, 1/Pa: adds ρα/Δt² p_i to the equation (0 = off).
    pub compressibility: f64,
    /// γ of the Tanaka–Masunaga source.
    pub gamma: f64,
    /// τ_u of the relaxed source, s.
    pub divergence_time: f64,
    /// τ_n of the relaxed source, s.
    pub relaxation_time: f64,
    /// Whether the relaxed source's divergence part, Dn/Dt(u^c), reads the rate of a number
    /// density without the weight's kink at re: w'(r) − w'(re) in place of w'(r)
    /// ([`crate::model::operators::density_rate_smooth`]).
    pub smooth_divergence: bool,
    /// Whether negative pressures are set to zero after the solve.
    pub clamp_negative: bool,
    /// Whether clusters of particles that touch no free-surface particle get p = 0 (else the
    /// matrix is singular).
    pub cluster_guard: bool,
    /// Whether p = 0 holds half a spacing beyond the free-surface particles, by mirrored
    /// ghosts, rather than at them ([`crate::step::pressure`]).
    pub surface_mirror: bool,
}

impl<S> Ppe<S> {
    /// The same options with another source.
    pub fn with_source<T>(self, source: T) -> Ppe<T> {
        Ppe {
            source,
            relaxation: self.relaxation,
            compressibility: self.compressibility,
            gamma: self.gamma,
            divergence_time: self.divergence_time,
            relaxation_time: self.relaxation_time,
            smooth_divergence: self.smooth_divergence,
            clamp_negative: self.clamp_negative,
            cluster_guard: self.cluster_guard,
            surface_mirror: self.surface_mirror,
        }
    }
}

impl Default for Ppe {
    fn default() -> Self {
        Ppe {
            source: Source::Density,
            relaxation: 1.0,
            compressibility: 0.0,
            gamma: 0.01,
            divergence_time: 1e-3,
            relaxation_time: 0.02,
            smooth_divergence: true,
            clamp_negative: true,
            cluster_guard: true,
            surface_mirror: false,
        }
    }
}

/// The case file's defaults: no source (the method's), the rest as [`Ppe::default`].
impl Default for Ppe<Option<Source>> {
    fn default() -> Self {
        Ppe::<Source>::default().with_source(None)
    }
}

/// Numerical parameters.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Numerics {
    /// Initial particle spacing, m.
    pub l0: f64,
    /// The weight function.
    pub weight: Weight,
    /// Whether the paper's influence-radius reduction for the pressure is on (sets the default
    /// radii).
    pub radius_reduction: bool,
    /// The radii as resolved.
    pub radius: Radii,
    /// Free-surface threshold β: n* < β n0 ⇒ p = 0.
    pub beta: f64,
    /// Courant number C: u_max Δt / l0 ≤ C.
    pub courant: f64,
    /// Largest time step, s.
    pub dt_max: f64,
    /// Viscous stability coefficient: Δt ≤ k l0²/ν.
    pub viscous_number: f64,
    /// The collision model.
    pub collision: Collision,
    /// The named set of defaults the options below started from.
    pub method: Method,
    /// The pressure equation.
    pub ppe: Ppe,
    /// The free-surface rule.
    pub surface: SurfaceRule,
    /// β_N of the neighbour-count rule.
    pub count_beta: f64,
    /// α_F of the asymmetry and count-asymmetry rules.
    pub asymmetry: f64,
    /// The pressure gradient's form.
    pub gradient: GradientForm,
    /// The particle shifting coefficient A (0 = off): after the correction, a fluid particle
    /// off the free surface moves by δr_i = −A l0² ⟨∇C⟩_i, ⟨∇C⟩_i = (d/n0) Σ_j r_ij w_ij/|r_ij|²
    /// (Fick's law, Lind et al. 2012), at most 0.1 l0. With [`Numerics::shifting_time`], the
    /// most a step takes.
    pub shifting: f64,
    /// The shifting's time scale τ_s, s, or `None`: with it, a step of Δt shifts with the
    /// coefficient min(A, Δt/τ_s), so that the rearrangement per second, 1/τ_s, is the same at
    /// every step and `shifting` is the most a step may take; without it, every step takes A.
    pub shifting_time: Option<f64>,
    /// Extra reach of the neighbour search, in units of l0, so one search per step serves
    /// positions that move within the step.
    pub neighbour_skin: f64,
}

/// A probe: the pressure of the particle of a kind nearest a point, over time; or, with a
/// `size`, of an area like a pressure sensor's face: the mean pressure of the wall and fluid
/// particles in the box of that size centred at the point (NaN while it holds none).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Probe {
    /// Column name in `probes.csv`.
    pub name: String,
    /// The point, m.
    pub position: Vec<f64>,
    /// The kind of particle followed.
    pub kind: ProbeKind,
    /// The box of an area probe, m (one size per direction), or `None` for one particle.
    pub size: Option<Vec<f64>>,
}

/// A water-height gauge: the height of the water column on a vertical line, over time.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Gauge {
    /// Column name in `gauges.csv`.
    pub name: String,
    /// Where the vertical line stands, m: x in 2D, x and z in 3D.
    pub position: Vec<f64>,
}

/// The kind of particle a probe follows.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum ProbeKind {
    /// A wall particle (the paper's pressure probes sit in the wall).
    #[default]
    Wall,
    /// A fluid particle.
    Fluid,
}

display_as_choice_name!(ProbeKind);

/// Run control.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunControl {
    /// End time, s.
    pub end_time: f64,
    /// Interval of the particle output (VTK), s.
    pub output_interval: f64,
    /// Whether each particle file also gets its free-surface mesh and POV-Ray scene (in
    /// `surface/`, as `mps surface` writes them).
    pub surface: bool,
}

/// A whole case, every default filled in.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Case {
    /// Short name (defaults to the file's stem).
    pub name: String,
    /// 2 or 3.
    pub dimension: usize,
    /// Tank and fluid.
    pub geometry: Geometry,
    /// Material and gravity.
    pub physics: Physics,
    /// Numerical parameters.
    pub numerics: Numerics,
    /// Run control.
    pub run: RunControl,
    /// Probes.
    pub probes: Vec<Probe>,
    /// Water-height gauges.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub gauges: Vec<Gauge>,
    /// Where the case came from.
    #[serde(skip)]
    pub file: PathBuf,
}

impl Case {
    /// Reads and validates a case file.
    pub fn from_file(file: &Path) -> Result<Case, CaseError> {
        let text = std::fs::read_to_string(file).map_err(|source| CaseError::Read {
            file: file.to_path_buf(),
            source,
        })?;
        Case::from_toml(&text, file)
    }

    /// [`Case::from_file`] with `overrides`, (dotted key, value) pairs (the command line's
    /// `--set numerics.ppe.source=relaxed`) written over the file's values before they are
    /// checked, so that each is checked and named in errors as if the file held it.
    pub fn from_file_with(file: &Path, overrides: &[(String, String)]) -> Result<Case, CaseError> {
        let text = std::fs::read_to_string(file).map_err(|source| CaseError::Read {
            file: file.to_path_buf(),
            source,
        })?;
        Case::from_toml_with(&text, file, overrides)
    }

    /// Parses and validates the text of a case file; `file` names it in errors.
    pub fn from_toml(text: &str, file: &Path) -> Result<Case, CaseError> {
        Case::from_toml_with(text, file, &[])
    }

    /// [`Case::from_toml`] with overrides as in [`Case::from_file_with`].
    pub fn from_toml_with(
        text: &str,
        file: &Path,
        overrides: &[(String, String)],
    ) -> Result<Case, CaseError> {
        let mut table: toml::Table =
            text.parse()
                .map_err(|e: toml::de::Error| CaseError::Syntax {
                    file: file.to_path_buf(),
                    message: e.to_string().trim().replace('\n', " "),
                })?;
        for (key, value) in overrides {
            set_key(&mut table, key, value).map_err(|allowed| CaseError::Invalid {
                file: file.to_path_buf(),
                key: key.clone(),
                value: value.clone(),
                allowed,
            })?;
        }
        let root = toml::Value::Table(table);
        let raw: CaseFile = de::from_value(&root).map_err(|e| CaseError::from_de(file, e))?;
        raw.validate(file, Some(&root))
    }

    /// The case as resolved, every default filled in, as a case file that [`Case::from_toml`]
    /// reads back to the same case (a run keeps it as `case.toml` to resume from).
    pub fn to_toml(&self) -> String {
        format!(
            "# The case as resolved by mps {}, every default filled in.\n{}",
            env!("CARGO_PKG_VERSION"),
            // Numbers, strings, booleans and arrays of them: TOML holds any such values.
            toml::to_string(&CaseFile::from(self)).expect("a case is TOML")
        )
    }

    /// Switches the weight function (the command line's `--weight`).
    pub fn set_weight(&mut self, weight: Weight) {
        self.numerics.weight = weight;
    }

    /// Switches the paper's radius reduction (the command line's `--no-reduction`), resetting
    /// the pressure radii to the paper's and the dummy layers to match, unless they were set.
    pub fn set_radius_reduction(&mut self, on: bool) {
        let g = &mut self.geometry;
        let old_auto = Geometry::auto_dummy_layers(&self.numerics.radius, g.wall_layers);
        self.numerics.radius_reduction = on;
        self.numerics.radius = Radii::paper(on);
        if g.dummy_layers == old_auto {
            g.dummy_layers = Geometry::auto_dummy_layers(&self.numerics.radius, g.wall_layers);
        }
    }

    /// Switches to the defaults of `method` (the studies' configurations): the source, the
    /// free-surface rule, the gradient, the shifting and the fluid-pair collision distance
    /// become the method's, whatever the file set.
    pub fn set_method(&mut self, method: Method) {
        let (n, d) = (&mut self.numerics, method.defaults(self.dimension));
        n.method = method;
        n.ppe.source = d.source;
        n.surface = d.surface;
        n.gradient = d.gradient;
        n.shifting = d.shifting;
        n.shifting_time = d.shifting_time;
        n.collision.distance = d.collision_distance;
    }

    /// Sets the end time (the command line's `--end-time`).
    ///
    /// The rules of `run.end_time` apply: the run must take a step to it, and at most
    /// [`MAX_STEPS`].
    pub fn set_end_time(&mut self, t: f64) -> Result<(), CaseError> {
        file::check_end_time_option(self, t)?;
        self.run.end_time = t;
        Ok(())
    }

    /// Changes the particle spacing (the studies' resolutions), every other length staying in
    /// metres: the particle counts follow. The case is validated again at the new spacing
    /// (blocks must still hold at least one particle).
    pub fn set_l0(&mut self, l0: f64) -> Result<(), CaseError> {
        let mut raw = CaseFile::from(&*self);
        raw.numerics.get_or_insert_with(Default::default).l0 = Some(l0);
        *self = raw.validate(&self.file, None)?;
        Ok(())
    }

    /// The still water of this case, on which a variant's pressure can be checked against
    /// ρ g (h − y): the case's fluid block alone (its parts, probes and gauges left out) at rest
    /// in a closed tank of the block's own length and half as high again, every numerical
    /// setting kept, to `end_time`, a particle file every 0.01 s. Refused (naming the case)
    /// when the case has no fluid block of the `[geometry]` shorthand.
    pub fn still_water(&self, end_time: f64) -> Result<Case, CaseError> {
        let g = &self.geometry;
        if g.fluid.is_empty() {
            return Err(CaseError::Invalid {
                file: self.file.clone(),
                key: "geometry.fluid".into(),
                value: "none".into(),
                allowed: "a fluid block, for the case's still water".into(),
            });
        }
        let mut raw = CaseFile::from(self);
        raw.case.get_or_insert_with(Default::default).name =
            Some(format!("{}-still-water", self.name));
        let geometry = raw.geometry.get_or_insert_with(Default::default);
        let mut tank = g.fluid.clone();
        tank[1] *= 1.5;
        geometry.tank = Some(tank);
        geometry.fluid = Some(g.fluid.clone());
        geometry.fluid_origin = None;
        geometry.parts.clear();
        geometry.domain = None;
        raw.probes.clear();
        raw.gauges.clear();
        let run = raw.run.get_or_insert_with(Default::default);
        run.end_time = Some(end_time);
        run.output_interval = 0.01;
        run.surface = false;
        raw.validate(&self.file, None)
    }

    /// The variant's label, e.g. `log+reduction`.
    pub fn variant(&self) -> String {
        format!(
            "{}{}",
            self.numerics.weight,
            if self.numerics.radius_reduction {
                "+reduction"
            } else {
                ""
            }
        )
    }
}

/// How large a run of a case is, from its geometry alone (nothing is built).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Size {
    /// Its particles, `None` if more than a `u128` counts.
    pub counts: Option<Counts>,
    /// The memory a run needs at its peak, estimated ([`footprint::peak_bytes`]), bytes.
    pub peak_bytes: f64,
}

impl std::fmt::Display for Size {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let count = |n: u128| {
            if n < 1_000_000_000 {
                n.to_string()
            } else {
                format!("{:.3e}", n as f64)
            }
        };
        match self.counts {
            None => f.write_str("more particles than can be counted (over 3.4e38)"),
            Some(n) => write!(
                f,
                "{} particles ({} fluid, {} wall, {} dummy), about {} of memory at the peak \
                 (estimated)",
                count(n.total()),
                count(n.fluid),
                count(n.wall),
                count(n.dummy),
                bytes_text(self.peak_bytes)
            ),
        }
    }
}

/// Bytes as MB, GB or TB.
pub fn bytes_text(bytes: f64) -> String {
    match bytes {
        b if b < 1e9 => format!("{:.1} MB", b / 1e6),
        b if b < 1e12 => format!("{:.1} GB", b / 1e9),
        b if b < 1e15 => format!("{:.1} TB", b / 1e12),
        b => format!("{b:.3e} bytes"),
    }
}

impl Case {
    /// How large a run of the case is: its particles counted from the geometry, and the memory
    /// that needs.
    pub fn size(&self) -> Size {
        let counts = geometry::count(self);
        Size {
            counts,
            peak_bytes: counts.map_or(f64::INFINITY, |n| footprint::peak_bytes(self, &n)),
        }
    }

    /// Refuses a case of more than `max_particles` particles, or whose run needs more memory
    /// than `limit` (bytes, and what sets them, if known), before anything is built: the check
    /// is arithmetic.
    ///
    /// ```
    /// use mps::case::Case;
    /// let mut case = Case::from_file("cases/dam_break_paper.toml".as_ref()).unwrap();
    /// assert!(case.check_size(20_000_000, None).is_ok());
    /// case.geometry.tank = vec![1.2e3, 1.2e3]; // 1e5 cells of 0.012 m along each wall
    /// let e = case.check_size(1_000_000, None).unwrap_err().to_string();
    /// assert!(e.contains("1201490 particles") && e.contains("--max-particles"), "{e}");
    /// let e = case.check_size(20_000_000, Some((1 << 30, "this machine has"))).unwrap_err();
    /// assert!(e.to_string().contains("1.1 GB of memory this machine has"), "{e}");
    /// ```
    pub fn check_size(
        &self,
        max_particles: u64,
        limit: Option<(u64, &str)>,
    ) -> Result<Size, CaseError> {
        let size = self.size();
        let too_large = |limit: String| CaseError::TooLarge {
            file: self.file.clone(),
            size: Box::new(size),
            limit,
        };
        match size.counts {
            Some(n) if n.total() <= u128::from(max_particles) => {}
            _ => {
                return Err(too_large(format!(
                    "more than --max-particles {max_particles} (give a larger one to run it \
                     anyway, if the machine has the memory)"
                )))
            }
        }
        match limit {
            Some((bytes, what)) if size.peak_bytes > bytes as f64 => Err(too_large(format!(
                "more than the {} of memory {what}",
                bytes_text(bytes as f64)
            ))),
            _ => Ok(size),
        }
    }
}

/// Writes `value` (TOML, or else a bare string) at the dotted `key` of `table`, making the
/// tables on the way; the error says what is allowed.
fn set_key(table: &mut toml::Table, key: &str, value: &str) -> Result<(), String> {
    let parsed = format!("v = {value}")
        .parse::<toml::Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(value.to_string()));
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().filter(|k| !k.is_empty());
    let Some(last) = last else {
        return Err("a dotted key of the case file, e.g. numerics.ppe.source".into());
    };
    let mut t = table;
    for part in parts {
        let entry = t
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(Default::default()));
        t = entry
            .as_table_mut()
            .ok_or_else(|| format!("a key inside a table: `{part}` is not a table"))?;
    }
    t.insert(last.to_string(), parsed);
    Ok(())
}

/// The name of a choice (a weight, a PPE source, a probe kind) in case files and on the command
/// line: clap's kebab case of the variant, which serde's `rename_all = "kebab-case"` spells the
/// same way (each enum's test checks that).
///
/// ```
/// use mps::case::{choice_name, Source};
/// assert_eq!(choice_name(&Source::TanakaMasunaga), "tanaka-masunaga");
/// ```
pub fn choice_name<T: ValueEnum>(choice: &T) -> String {
    choice
        .to_possible_value()
        .map(|v| v.get_name().to_string())
        .unwrap_or_default()
}

/// `Display` for enums of choices: their [`choice_name`].
macro_rules! display_as_choice_name {
    ($t:ty) => {
        impl std::fmt::Display for $t {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(&$crate::case::choice_name(self))
            }
        }
    };
}
pub(crate) use display_as_choice_name;

/// Checks that serde writes each of `choices` under its [`choice_name`].
#[cfg(test)]
pub(crate) fn assert_serde_names_agree<T: ValueEnum + Serialize>(
    choices: impl IntoIterator<Item = T>,
) {
    for c in choices {
        let name = choice_name(&c);
        assert!(!name.is_empty());
        assert_eq!(serde_json::to_value(&c).ok(), Some(name.into()));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = "[case]\nname = \"small\"\ndimension = 2\n[geometry]\ntank = [0.4, 0.3]\n\
        fluid = [0.1, 0.2]\n[numerics]\nl0 = 0.01\n[run]\nend_time = 0.1\n";

    #[test]
    fn still_water_is_the_fluid_block_at_rest_in_a_tank_of_its_length() {
        let text = format!("{SMALL}[[probes]]\nposition = [0.4, 0.0]\n");
        let mut case = Case::from_toml(&text, Path::new("small.toml")).unwrap();
        case.set_method(Method::Stabilised);
        let still = case.still_water(1.5).unwrap();
        assert_eq!(still.name, "small-still-water");
        assert_eq!(still.geometry.tank, [0.1, 0.30000000000000004]);
        assert_eq!(still.geometry.fluid, case.geometry.fluid);
        assert!(still.probes.is_empty());
        assert_eq!((still.run.end_time, still.run.output_interval), (1.5, 0.01));
        // Every numerical setting kept.
        assert_eq!(still.numerics, case.numerics);
        assert_eq!(still.physics, case.physics);

        // A case with parts besides the block: the block alone.
        let parts = "[[geometry.parts]]\nkind = \"fluid\"\nshape = \"box\"\n\
                     origin = [0.2, 0.0]\nsize = [0.1, 0.05]\n";
        let case = Case::from_toml(&format!("{SMALL}{parts}"), Path::new("parts.toml")).unwrap();
        let still = case.still_water(1.5).unwrap();
        assert!(still.geometry.parts.is_empty());
        assert_eq!(still.geometry.fluid, case.geometry.fluid);

        // A case whose fluid is all parts has no block to stand still.
        let no_block = SMALL.replace("fluid = [0.1, 0.2]\n", "");
        let case = Case::from_toml(&format!("{no_block}{parts}"), Path::new("parts.toml")).unwrap();
        let e = case.still_water(1.5).unwrap_err().to_string();
        assert!(e.contains("geometry.fluid"), "{e}");
    }

    #[test]
    fn set_l0_validates_the_case_again_at_the_new_spacing() {
        let case = Case::from_toml(SMALL, Path::new("small.toml")).unwrap();
        let mut coarse = case.clone();
        coarse.set_l0(0.02).unwrap();
        assert_eq!(coarse.numerics.l0, 0.02);
        coarse.numerics.l0 = case.numerics.l0;
        assert_eq!(coarse, case, "only l0 changes");
        let mut too_coarse = case.clone();
        let e = too_coarse.set_l0(0.15).unwrap_err().to_string();
        assert!(
            e.contains("small.toml") && e.contains("geometry.tank"),
            "{e}"
        );
        assert_eq!(
            too_coarse, case,
            "a refused spacing leaves the case as it was"
        );
    }

    #[test]
    fn the_collision_distance_is_the_methods_unless_the_file_gives_one() {
        let distance = |text: &str, method: Option<Method>| {
            let mut case = Case::from_toml(text, Path::new("small.toml")).unwrap();
            if let Some(m) = method {
                case.set_method(m);
            }
            case.numerics.collision.distance
        };
        let stabilised = SMALL.replace("l0 = 0.01\n", "l0 = 0.01\nmethod = \"stabilised\"\n");
        assert_eq!(distance(SMALL, None), Collision::KOSHIZUKA_DISTANCE);
        assert_eq!(distance(&stabilised, None), 0.6);
        assert_eq!(distance(SMALL, Some(Method::Stabilised)), 0.6);
        assert_eq!(
            distance(&stabilised, Some(Method::Paper)),
            Collision::KOSHIZUKA_DISTANCE
        );
        let given = format!("{stabilised}[numerics.collision]\ndistance = 0.55\n");
        assert_eq!(distance(&given, None), 0.55);
        // Written back as the case file a run leaves, and read again: the same distance.
        let case = Case::from_toml(&given, Path::new("small.toml")).unwrap();
        let again = Case::from_toml(&case.to_toml(), Path::new("case.toml")).unwrap();
        assert_eq!(again.numerics.collision, case.numerics.collision);
    }

    #[test]
    fn the_shifting_time_is_the_methods_unless_the_file_gives_one_or_turns_it_off() {
        let tau = |text: &str| {
            let case = Case::from_toml(text, Path::new("small.toml")).unwrap();
            // Written back as the case file a run leaves, and read again: the same τ_s.
            let again = Case::from_toml(&case.to_toml(), Path::new("case.toml")).unwrap();
            assert_eq!(again.numerics.shifting_time, case.numerics.shifting_time);
            case.numerics.shifting_time
        };
        let stabilised = SMALL.replace("l0 = 0.01\n", "l0 = 0.01\nmethod = \"stabilised\"\n");
        assert_eq!(tau(SMALL), None);
        assert_eq!(tau(&stabilised), Some(3.33e-3));
        let with = |t: &str| {
            stabilised.replace("l0 = 0.01\n", &format!("l0 = 0.01\nshifting_time = {t}\n"))
        };
        assert_eq!(tau(&with("0.01")), Some(0.01));
        assert_eq!(tau(&with("0")), None);
        let mut case = Case::from_toml(SMALL, Path::new("small.toml")).unwrap();
        case.set_method(Method::Stabilised);
        assert_eq!(case.numerics.shifting_time, Some(3.33e-3));
        case.set_method(Method::Paper);
        assert_eq!(case.numerics.shifting_time, None);
    }

    #[test]
    fn choice_names_are_serde_names() {
        assert_serde_names_agree(Source::value_variants().iter().copied());
        assert_serde_names_agree(ProbeKind::value_variants().iter().copied());
        assert_serde_names_agree(SurfaceRule::value_variants().iter().copied());
        assert_serde_names_agree(GradientForm::value_variants().iter().copied());
        assert_serde_names_agree(Method::value_variants().iter().copied());
    }
}
