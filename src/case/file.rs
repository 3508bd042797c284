//! The case file as written, one struct per table, and its one validation into a [`Case`].
//!
//! Each default is written once: a key whose default is a constant gets it from its table's
//! `Default` (serde fills absent keys from it); a key whose default depends on others (the
//! radii on the reduction, the dummy layers on the radii, gravity and the origin on the
//! dimension, a probe's name on its place) is an `Option`, resolved in [`CaseFile::validate`];
//! a required key is an `Option` whose absence that reports.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{
    Axis, Case, CaseError, Collision, Domain, Gauge, Geometry, GradientForm, Method, Numerics,
    Part, PartKind, Physics, Ppe, Probe, ProbeKind, Radii, RunControl, Shape, Side, Source,
    SurfaceRule,
};
use crate::model::geometry;
use crate::model::weight::Weight;

/// A whole case file.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(super) struct CaseFile {
    pub case: Option<CaseTable>,
    pub geometry: Option<GeometryTable>,
    #[serde(default)]
    pub physics: PhysicsTable,
    pub numerics: Option<NumericsTable>,
    pub run: Option<RunTable>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub probes: Vec<ProbeTable>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub gauges: Vec<GaugeTable>,
}

/// One `[[gauges]]`.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub(super) struct GaugeTable {
    pub name: Option<String>,
    pub position: Option<Vec<f64>>,
}

/// `[case]`.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub(super) struct CaseTable {
    pub name: Option<String>,
    pub dimension: Option<i64>,
}

/// `[geometry]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub(super) struct GeometryTable {
    pub tank: Option<Vec<f64>>,
    pub fluid: Option<Vec<f64>>,
    pub fluid_origin: Option<Vec<f64>>,
    pub wall_layers: i64,
    pub dummy_layers: Option<i64>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub parts: Vec<PartTable>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub domain: Option<DomainTable>,
}

impl Default for GeometryTable {
    fn default() -> Self {
        GeometryTable {
            tank: None,
            fluid: None,
            fluid_origin: None,
            wall_layers: 2,
            dummy_layers: None,
            parts: Vec::new(),
            domain: None,
        }
    }
}

/// The shapes a part may have, as case files name them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub(super) enum ShapeName {
    Box,
    Circle,
    Cylinder,
    Polygon,
    Mesh,
}

/// One `[[geometry.parts]]`: the keys of every shape, each shape taking its own.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub(super) struct PartTable {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kind: Option<PartKind>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shape: Option<ShapeName>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub origin: Option<Vec<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub size: Option<Vec<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub centre: Option<Vec<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub axis: Option<Axis>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub length: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub vertices: Option<Vec<Vec<f64>>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scale: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub offset: Option<Vec<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub side: Option<Side>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub velocity: Option<Vec<f64>>,
}

/// `[geometry.domain]`.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub(super) struct DomainTable {
    pub min: Option<Vec<f64>>,
    pub max: Option<Vec<f64>>,
}

impl From<&Part> for PartTable {
    fn from(p: &Part) -> Self {
        let mut t = PartTable {
            name: Some(p.name.clone()),
            kind: Some(p.kind),
            ..Default::default()
        };
        match p.kind {
            PartKind::Fluid => t.velocity = Some(p.velocity.clone()),
            PartKind::Wall => t.side = Some(p.side),
        }
        match &p.shape {
            Shape::Box { origin, size } => {
                t.shape = Some(ShapeName::Box);
                t.origin = Some(origin.clone());
                t.size = Some(size.clone());
            }
            Shape::Circle { centre, radius } => {
                t.shape = Some(ShapeName::Circle);
                t.centre = Some(centre.clone());
                t.radius = Some(*radius);
            }
            Shape::Cylinder {
                centre,
                radius,
                axis,
                length,
            } => {
                t.shape = Some(ShapeName::Cylinder);
                t.centre = Some(centre.clone());
                t.radius = Some(*radius);
                t.axis = Some(*axis);
                t.length = Some(*length);
            }
            Shape::Polygon { vertices } => {
                t.shape = Some(ShapeName::Polygon);
                t.vertices = Some(vertices.iter().map(|v| v.to_vec()).collect());
            }
            Shape::Mesh {
                file,
                scale,
                offset,
                ..
            } => {
                t.shape = Some(ShapeName::Mesh);
                t.file = Some(file.to_string_lossy().into_owned());
                t.scale = Some(*scale);
                t.offset = Some(offset.clone());
            }
        }
        t
    }
}

/// `[physics]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub(super) struct PhysicsTable {
    pub density: f64,
    pub viscosity: f64,
    pub gravity: Option<Vec<f64>>,
}

impl Default for PhysicsTable {
    fn default() -> Self {
        PhysicsTable {
            density: 1000.0,
            viscosity: 1e-6,
            gravity: None,
        }
    }
}

/// `[numerics]`, with `[numerics.collision]` read straight into the resolved struct (its
/// defaults are constants); the keys whose defaults the `method` sets are options.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub(super) struct NumericsTable {
    pub l0: Option<f64>,
    pub weight: Weight,
    pub radius_reduction: bool,
    pub beta: f64,
    pub courant: f64,
    pub dt_max: f64,
    pub viscous_number: f64,
    pub neighbour_skin: f64,
    pub radius: RadiusTable,
    pub collision: Collision<Option<f64>>,
    pub ppe: PpeTable,
    pub method: Method,
    pub surface: Option<SurfaceRule>,
    pub count_beta: f64,
    pub asymmetry: f64,
    pub gradient: Option<GradientForm>,
    pub shifting: Option<f64>,
    pub shifting_time: Option<f64>,
}

/// `[numerics.ppe]`: the source's default is the method's.
pub(super) type PpeTable = Ppe<Option<Source>>;

impl Default for NumericsTable {
    fn default() -> Self {
        NumericsTable {
            l0: None,
            weight: Weight::Log,
            radius_reduction: true,
            beta: 0.97,
            courant: 0.025,
            dt_max: 5e-4,
            viscous_number: 0.2,
            neighbour_skin: 0.25,
            radius: RadiusTable::default(),
            collision: Collision::<Option<f64>>::default(),
            ppe: PpeTable::default(),
            method: Method::default(),
            surface: None,
            count_beta: 0.85,
            asymmetry: 0.2,
            gradient: None,
            shifting: None,
            shifting_time: None,
        }
    }
}

/// `[numerics.radius]`: each default is the paper's for the reduction chosen.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub(super) struct RadiusTable {
    pub viscosity: Option<f64>,
    pub number_density: Option<f64>,
    pub laplacian: Option<f64>,
    pub gradient: Option<f64>,
}

/// `[run]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub(super) struct RunTable {
    pub end_time: Option<f64>,
    pub output_interval: f64,
    pub surface: bool,
}

impl Default for RunTable {
    fn default() -> Self {
        RunTable {
            end_time: None,
            output_interval: 0.01,
            surface: false,
        }
    }
}

/// One `[[probes]]`.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub(super) struct ProbeTable {
    pub name: Option<String>,
    pub position: Option<Vec<f64>>,
    pub kind: ProbeKind,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub size: Option<Vec<f64>>,
}

/// The file of a resolved case: every key written, so that it validates back to the same case.
impl From<&Case> for CaseFile {
    fn from(c: &Case) -> Self {
        let (g, p, n, r) = (&c.geometry, &c.physics, &c.numerics, &c.run);
        CaseFile {
            case: Some(CaseTable {
                name: Some(c.name.clone()),
                dimension: Some(c.dimension as i64),
            }),
            geometry: Some(GeometryTable {
                tank: g.has_tank().then(|| g.tank.clone()),
                fluid: (!g.fluid.is_empty()).then(|| g.fluid.clone()),
                fluid_origin: (!g.fluid.is_empty()).then(|| g.fluid_origin.clone()),
                wall_layers: g.wall_layers as i64,
                dummy_layers: Some(g.dummy_layers as i64),
                parts: g.parts.iter().map(PartTable::from).collect(),
                domain: g.domain.as_ref().map(|d| DomainTable {
                    min: Some(d.min.clone()),
                    max: Some(d.max.clone()),
                }),
            }),
            physics: PhysicsTable {
                density: p.density,
                viscosity: p.viscosity,
                gravity: Some(p.gravity.clone()),
            },
            numerics: Some(NumericsTable {
                l0: Some(n.l0),
                weight: n.weight,
                radius_reduction: n.radius_reduction,
                beta: n.beta,
                courant: n.courant,
                dt_max: n.dt_max,
                viscous_number: n.viscous_number,
                neighbour_skin: n.neighbour_skin,
                radius: RadiusTable {
                    viscosity: Some(n.radius.viscosity),
                    number_density: Some(n.radius.number_density),
                    laplacian: Some(n.radius.laplacian),
                    gradient: Some(n.radius.gradient),
                },
                collision: n
                    .collision
                    .with_distances(Some(n.collision.distance), Some(n.collision.wall_distance)),
                ppe: n.ppe.with_source(Some(n.ppe.source)),
                method: n.method,
                surface: Some(n.surface),
                count_beta: n.count_beta,
                asymmetry: n.asymmetry,
                gradient: Some(n.gradient),
                shifting: Some(n.shifting),
                // Written out always, 0 for none, so the method's default cannot return.
                shifting_time: Some(n.shifting_time.unwrap_or(0.0)),
            }),
            run: Some(RunTable {
                end_time: Some(r.end_time),
                output_interval: r.output_interval,
                surface: r.surface,
            }),
            probes: c
                .probes
                .iter()
                .map(|p| ProbeTable {
                    name: Some(p.name.clone()),
                    position: Some(p.position.clone()),
                    kind: p.kind,
                    size: p.size.clone(),
                })
                .collect(),
            gauges: c
                .gauges
                .iter()
                .map(|g| GaugeTable {
                    name: Some(g.name.clone()),
                    position: Some(g.position.clone()),
                })
                .collect(),
        }
    }
}

/// What a number may be: the test, and the words an error and `cases/README.md` use for it.
struct Allowed {
    text: &'static str,
    ok: fn(f64) -> bool,
}

impl Allowed {
    const fn new(text: &'static str, ok: fn(f64) -> bool) -> Self {
        Allowed { text, ok }
    }
}

const SPACING: Allowed = Allowed::new(
    "a spacing in metres, > 0: at least 1e-9 (a nanometre; below it a liquid is no continuum) \
     and at most 1e3",
    |x| (1e-9..=1e3).contains(&x),
);
const RADIUS: Allowed = Allowed::new(
    "a radius in units of l0, at least 1.0 and at most 8.0",
    |x| (1.0..=8.0).contains(&x),
);
const BETA: Allowed = Allowed::new("a fraction strictly between 0 and 1", |x| {
    x > 0.0 && x < 1.0
});
const COURANT: Allowed = Allowed::new("a number > 0 and ≤ 1", |x| x > 0.0 && x <= 1.0);
const DT_MAX: Allowed = Allowed::new("a time step in seconds, > 0", |x| x > 0.0);
const VISCOUS_NUMBER: Allowed = Allowed::new("a number > 0", |x| x > 0.0);
const SKIN: Allowed = Allowed::new("a distance in units of l0, ≥ 0 and ≤ 2", |x| {
    (0.0..=2.0).contains(&x)
});
const COLLISION_DISTANCE: Allowed = Allowed::new("a distance in units of l0, > 0 and < 1", |x| {
    x > 0.0 && x < 1.0
});
const FRACTION: Allowed = Allowed::new("a number from 0 to 1", |x| (0.0..=1.0).contains(&x));
const RELAXATION: Allowed = Allowed::new("a number > 0 and ≤ 1", |x| x > 0.0 && x <= 1.0);
const COMPRESSIBILITY: Allowed = Allowed::new("a compressibility in 1/Pa, ≥ 0", |x| x >= 0.0);
const LENGTH: Allowed = Allowed::new("each > 0 and at most 1e6 (metres)", |x| x > 0.0 && x <= 1e6);
const ORIGIN: Allowed = Allowed::new("each ≥ 0 and at most 1e6 (metres)", |x| {
    (0.0..=1e6).contains(&x)
});
const DENSITY: Allowed = Allowed::new(
    "a density in kg/m³, from 1 to 1e5 (water 1000, mercury 13,546)",
    |x| (1.0..=1e5).contains(&x),
);
const VISCOSITY: Allowed = Allowed::new(
    "a kinematic viscosity in m²/s, from 0 to 100 (water 1e-6, honey about 1e-2)",
    |x| (0.0..=100.0).contains(&x),
);
const ACCELERATION: Allowed = Allowed::new(
    "in m/s², each at most 1e4 in size (a thousand times the Earth's 9.81)",
    |x| x.abs() <= 1e4,
);
const POSITION: Allowed = Allowed::new("in metres", |_| true);
const PROBE_SIZE: Allowed = Allowed::new(
    "a size in metres, each > 0 and at most 1e6 (the box of an area probe)",
    |x| x > 0.0 && x <= 1e6,
);
const TIME_SCALE: Allowed = Allowed::new("a time in seconds, > 0 and at most 1e3", |x| {
    x > 0.0 && x <= 1e3
});
const SHIFTING_TIME: Allowed = Allowed::new(
    "a time in seconds, > 0 and at most 1e3, or 0 (off: every step takes `shifting`)",
    |x| (0.0..=1e3).contains(&x),
);
const SHIFTING: Allowed = Allowed::new("a coefficient ≥ 0 and at most 1", |x| {
    (0.0..=1.0).contains(&x)
});
const TIME: Allowed = Allowed::new("a time in seconds, > 0", |x| x > 0.0);

/// Checks values of one file, each error naming it.
struct Checker<'a> {
    file: &'a Path,
    /// The file as parsed, for the values as written.
    parsed: Option<&'a toml::Value>,
}

impl Checker<'_> {
    /// The value of `key` as written, else as read.
    fn written(&self, key: &str, read: impl std::fmt::Debug) -> String {
        self.parsed
            .and_then(|root| super::de::written(root, key))
            .unwrap_or_else(|| format!("{read:?}"))
    }

    fn invalid(&self, key: &str, value: String, allowed: impl Into<String>) -> CaseError {
        CaseError::Invalid {
            file: self.file.to_path_buf(),
            key: key.into(),
            value,
            allowed: allowed.into(),
        }
    }

    fn required<T>(&self, key: &str, value: Option<T>, what: &str) -> Result<T, CaseError> {
        value.ok_or_else(|| CaseError::Missing {
            file: self.file.to_path_buf(),
            key: key.into(),
            allowed: what.into(),
        })
    }

    fn number(&self, key: &str, x: f64, allowed: &Allowed) -> Result<f64, CaseError> {
        if x.is_finite() && (allowed.ok)(x) {
            Ok(x)
        } else {
            Err(self.invalid(key, self.written(key, x), allowed.text))
        }
    }

    fn integer(
        &self,
        key: &str,
        i: i64,
        range: std::ops::RangeInclusive<usize>,
    ) -> Result<usize, CaseError> {
        match usize::try_from(i) {
            Ok(u) if range.contains(&u) => Ok(u),
            _ => Err(self.invalid(
                key,
                self.written(key, i),
                format!("an integer from {} to {}", range.start(), range.end()),
            )),
        }
    }

    /// Refuses lengths that are not whole multiples of l0, naming the nearest that are.
    fn on_lattice(&self, key: &str, lengths: &[f64], l0: f64) -> Result<(), CaseError> {
        let off: Vec<String> = lengths
            .iter()
            .filter(|&&x| geometry::whole_cells(x, l0).is_none())
            .map(|&x| {
                let below = (x / l0).floor();
                format!(
                    "{} or {} for {}",
                    tidy(below * l0),
                    tidy((below + 1.0) * l0),
                    tidy(x)
                )
            })
            .collect();
        if off.is_empty() {
            return Ok(());
        }
        Err(self.invalid(
            key,
            self.written(key, lengths),
            format!(
                "whole multiples of l0 = {l0} m (to {:e} relative), as the particles sit on its \
                 lattice: the nearest are {}",
                geometry::ROUND_OFF,
                off.join("; ")
            ),
        ))
    }

    /// A name (`case.name`, `probes[k].name`) that is safe as a file name and a CSV column.
    fn name(&self, key: &str, name: String) -> Result<String, CaseError> {
        if safe_name(&name) {
            Ok(name)
        } else {
            Err(self.invalid(key, format!("{name:?}"), NAME_RULE))
        }
    }

    fn vector_allowed(d: usize, allowed: &Allowed) -> String {
        format!("an array of {d} numbers, {}", allowed.text)
    }

    fn vector(
        &self,
        key: &str,
        xs: Vec<f64>,
        d: usize,
        allowed: &Allowed,
    ) -> Result<Vec<f64>, CaseError> {
        if xs.len() == d && xs.iter().all(|&x| x.is_finite() && (allowed.ok)(x)) {
            Ok(xs)
        } else {
            let value = self.written(key, &xs);
            Err(self.invalid(key, value, Self::vector_allowed(d, allowed)))
        }
    }

    fn required_vector(
        &self,
        key: &str,
        xs: Option<Vec<f64>>,
        d: usize,
        allowed: &Allowed,
    ) -> Result<Vec<f64>, CaseError> {
        let xs = self.required(key, xs, &Self::vector_allowed(d, allowed))?;
        self.vector(key, xs, d, allowed)
    }
}

/// A number as a person writes it: without the round-off of the arithmetic that made it
/// (`0.336`, not `0.33599999999999997`).
fn tidy(x: f64) -> String {
    tidy_to(x, 12)
}

/// `x` to `digits` significant digits, in the shortest form (`1e-308`, `0.0004122`, `1000`).
fn tidy_to(x: f64, digits: usize) -> String {
    let rounded = format!("{x:.*e}", digits.saturating_sub(1));
    let y = rounded.parse::<f64>().unwrap_or(x);
    if y == y.trunc() && y.abs() < 1e16 {
        format!("{y}")
    } else {
        format!("{y:?}")
    }
}

/// What a name may be: the POSIX portable file-name characters, so that a case name is one
/// folder under `out/` and a probe name one column of `probes.csv` (no `/`, `,`, `"`, space or
/// newline), and no leading `.` (hidden, `..`) or `-` (an option).
const NAME_RULE: &str = "a name of 1 to 64 characters from A-Z, a-z, 0-9, `.`, `_` and `-`, \
                         not starting with `.` or `-`";

fn portable(c: char) -> bool {
    c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-')
}

fn safe_name(name: &str) -> bool {
    (1..=64).contains(&name.len()) && !name.starts_with(['.', '-']) && name.chars().all(portable)
}

/// The default case name: the file's stem, its characters outside [`NAME_RULE`] made `_`.
fn name_of_file(file: &Path) -> String {
    let stem = file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name: String = stem
        .chars()
        .take(64)
        .enumerate()
        .map(|(k, c)| {
            if portable(c) && !(k == 0 && matches!(c, '.' | '-')) {
                c
            } else {
                '_'
            }
        })
        .collect();
    if name.is_empty() {
        "case".into()
    } else {
        name
    }
}

/// More steps than this to the end time is a slip of units, not a run: at a millisecond a step
/// it would take eleven days.
pub const MAX_STEPS: f64 = 1e9;

/// A remainder of the run within this fraction of a step is no step (as in
/// `Simulation::dt_towards`).
const STEP_ROUND_OFF: f64 = 1e-9;

/// A limit on Δt known before the run, and the key that sets it.
struct DtLimit {
    dt: f64,
    key: &'static str,
    value: f64,
    what: String,
}

/// The smallest Δt the case allows before the run: the cap, the viscous limit and the Courant
/// limit at the speed of a fall over the tank's height, √(2|g|H), about the fastest a flow
/// driven by gravity from rest in that tank moves.
fn smallest_dt(case: &Case) -> DtLimit {
    let n = &case.numerics;
    let nu = case.physics.viscosity;
    let u = (2.0 * case.physics.g() * geometry::extent(case)[1]).sqrt();
    let mut limit = DtLimit {
        dt: n.dt_max,
        key: "numerics.dt_max",
        value: n.dt_max,
        what: "the cap numerics.dt_max".into(),
    };
    let others = [
        (nu > 0.0).then(|| DtLimit {
            dt: n.viscous_number * n.l0 * n.l0 / nu,
            key: "physics.viscosity",
            value: nu,
            what: format!(
                "the viscous limit k l0²/ν (k = numerics.viscous_number = {})",
                n.viscous_number
            ),
        }),
        (u > 0.0).then(|| DtLimit {
            dt: n.courant * n.l0 / u,
            key: "numerics.courant",
            value: n.courant,
            what: format!(
                "the Courant limit C l0/u at u = √(2|g|H) = {} m/s, the speed of a fall over \
                 the tank's height H",
                tidy_to(u, 4)
            ),
        }),
    ];
    for other in others.into_iter().flatten() {
        if other.dt < limit.dt {
            limit = other;
        }
    }
    limit
}

/// Checks an end time given on the command line (`--end-time`) for `case`.
pub(super) fn check_end_time_option(case: &Case, end_time: f64) -> Result<(), CaseError> {
    let c = Checker {
        file: &case.file,
        parsed: None,
    };
    check_end_time(
        case,
        end_time,
        (Path::new("command line"), "--end-time"),
        &c,
    )
}

/// Refuses an end time that the run would reach in no step (within a round-off of the first
/// one from t = 0), or only in more than [`MAX_STEPS`]. `end` names where the end time was
/// given (`run.end_time` of the file, or `--end-time`), `c` checks the case's file.
fn check_end_time(
    case: &Case,
    end_time: f64,
    end: (&Path, &str),
    c: &Checker,
) -> Result<(), CaseError> {
    let n = &case.numerics;
    let first = crate::step::timestep::stable_dt(
        0.0,
        n.l0,
        n.courant,
        n.dt_max,
        n.viscous_number,
        case.physics.viscosity,
    );
    let (file, key) = end;
    if !(end_time.is_finite() && end_time > STEP_ROUND_OFF * first) {
        return Err(CaseError::Invalid {
            file: file.to_path_buf(),
            key: key.into(),
            value: c.written(key, end_time),
            allowed: format!(
                "a time in seconds after the start (t = 0) by more than a round-off of the \
                 first step ({STEP_ROUND_OFF:e} Δt = {} s): the run would take no step",
                tidy_to(STEP_ROUND_OFF * first, 4)
            ),
        });
    }
    let limit = smallest_dt(case);
    let steps = end_time / limit.dt;
    if steps > MAX_STEPS {
        return Err(c.invalid(
            limit.key,
            c.written(limit.key, limit.value),
            format!(
                "a value for which the run to t = {} s ({key}) takes at most \
                 {MAX_STEPS:e} steps: {} gives Δt = {} s, {} steps",
                tidy(end_time),
                limit.what,
                tidy_to(limit.dt, 4),
                if steps.is_finite() {
                    format!("{steps:.3e}")
                } else {
                    "uncountable".into()
                }
            ),
        ));
    }
    Ok(())
}

fn default_gravity(d: usize) -> Vec<f64> {
    let mut g = vec![0.0; d];
    g[1] = -9.81;
    g
}

impl CaseFile {
    /// Checks every value and fills in every default: the resolved case.
    ///
    /// `parsed` is the file as parsed, if it was (the errors then show values as written).
    pub(super) fn validate(
        self,
        file: &Path,
        parsed: Option<&toml::Value>,
    ) -> Result<Case, CaseError> {
        let c = Checker { file, parsed };
        let case = c.required("case", self.case, "a table with `dimension`")?;
        let name = match case.name {
            None => name_of_file(file),
            Some(name) => c.name("case.name", name)?,
        };
        let dimension = c.required("case.dimension", case.dimension, "2 or 3")?;
        let dimension = c.integer("case.dimension", dimension, 2..=3)?;

        let numerics = c.required("numerics", self.numerics, "a table with at least `l0`")?;
        let numerics = numerics.validate(&c, dimension)?;
        let geometry = c.required("geometry", self.geometry, "a table with `tank` and `fluid`")?;
        let geometry = geometry.validate(&c, dimension, &numerics)?;
        let physics = self.physics.validate(&c, dimension)?;
        let run = c.required("run", self.run, "a table with `end_time`")?;
        let run = RunControl {
            end_time: c.number(
                "run.end_time",
                c.required("run.end_time", run.end_time, TIME.text)?,
                &TIME,
            )?,
            output_interval: c.number("run.output_interval", run.output_interval, &TIME)?,
            surface: run.surface,
        };
        let mut probes: Vec<Probe> = Vec::new();
        for (k, p) in self.probes.into_iter().enumerate() {
            let key = |name: &str| format!("probes[{k}].{name}");
            let name = c.name(
                &key("name"),
                p.name.unwrap_or_else(|| format!("probe{}", k + 1)),
            )?;
            // The first column of probes.csv is `time`, and each probe has its own.
            if name == "time" || probes.iter().any(|q| q.name == name) {
                return Err(c.invalid(
                    &key("name"),
                    format!("{name:?}"),
                    "a name no other probe has, and not `time` (the columns of probes.csv)",
                ));
            }
            probes.push(Probe {
                name,
                position: c.required_vector(&key("position"), p.position, dimension, &POSITION)?,
                kind: p.kind,
                size: match p.size {
                    None => None,
                    Some(s) => Some(c.vector(&key("size"), s, dimension, &PROBE_SIZE)?),
                },
            });
        }
        let mut gauges: Vec<Gauge> = Vec::new();
        for (k, g) in self.gauges.into_iter().enumerate() {
            let key = |name: &str| format!("gauges[{k}].{name}");
            let name = c.name(
                &key("name"),
                g.name.unwrap_or_else(|| format!("gauge{}", k + 1)),
            )?;
            // The first column of gauges.csv is `time`, and each gauge has its own.
            if name == "time" || gauges.iter().any(|q| q.name == name) {
                return Err(c.invalid(
                    &key("name"),
                    format!("{name:?}"),
                    "a name no other gauge has, and not `time` (the columns of gauges.csv)",
                ));
            }
            let position = c.required(
                &key("position"),
                g.position,
                if dimension == 2 {
                    "an array of 1 number, [x] in metres"
                } else {
                    "an array of 2 numbers, [x, z] in metres"
                },
            )?;
            let position = c.vector(&key("position"), position, dimension - 1, &POSITION)?;
            gauges.push(Gauge { name, position });
        }
        let case = Case {
            name,
            dimension,
            geometry,
            physics,
            numerics,
            run,
            probes,
            gauges,
            file: file.to_path_buf(),
        };
        // The parts are classified cell by cell: a lattice too large for that is refused first.
        let cells = geometry::lattice_cells(&case);
        if cells > geometry::MAX_LATTICE_CELLS {
            return Err(c.invalid(
                "geometry.parts",
                format!("{} parts", case.geometry.parts.len()),
                format!(
                    "parts whose lattice (their bounding box, with the wall layers, in cells of \
                     l0 = {} m) has at most {:e} cells: it has {cells:.3e}",
                    case.numerics.l0,
                    geometry::MAX_LATTICE_CELLS
                ),
            ));
        }
        // Each cell centre in a mesh's bounding box sums a solid angle over its triangles: a
        // fine mesh over a fine lattice would take hours, which is refused, not waited for.
        for (k, p) in case.geometry.parts.iter().enumerate() {
            if let Shape::Mesh { triangles, .. } = &p.shape {
                let (lo, hi) = p.shape.bounds(3);
                let cells: f64 = (0..3)
                    .map(|d| ((hi[d] - lo[d]) / case.numerics.l0).max(0.0) + 1.0)
                    .product();
                let terms = cells * triangles.len() as f64;
                if terms > MAX_WINDING_TERMS {
                    return Err(c.invalid(
                        &format!("geometry.parts[{k}].file"),
                        c.written(&format!("geometry.parts[{k}].file"), "?"),
                        format!(
                            "a mesh whose triangles times the lattice cells in its bounding box \
                             are at most {MAX_WINDING_TERMS:e} (the terms of the winding numbers \
                             that place its cells, about a minute): its {} triangles over \
                             {cells:.3e} cells make {terms:.3e}; coarsen the mesh or l0",
                            triangles.len()
                        ),
                    ));
                }
            }
        }
        check_end_time(&case, case.run.end_time, (file, "run.end_time"), &c)?;
        if !case.geometry.parts.is_empty() {
            check_parts(&case, &c)?;
        }
        // Counted, not built: a case too large to build is refused by `Case::check_size`.
        if let Some(n) = geometry::count(&case) {
            if n.fluid == 0 && !case.geometry.parts.is_empty() {
                return Err(c.invalid(
                    "geometry.parts",
                    format!("{} parts", case.geometry.parts.len()),
                    "parts of which at least one is fluid (kind = \"fluid\"), or a fluid block",
                ));
            }
            if n.fluid == 0 {
                return Err(c.invalid(
                    "geometry.fluid",
                    c.written("geometry.fluid", &case.geometry.fluid),
                    "a block that holds at least one fluid particle",
                ));
            }
            // The search grid of the first number density (cells of half its radius) must fit
            // the particles, else the search refuses it at the start.
            let width = 0.5 * case.numerics.radius.number_density * case.numerics.l0;
            let cells = geometry::grid_cells(&case, width);
            let total = usize::try_from(n.total()).unwrap_or(usize::MAX);
            if cells > crate::model::neighbours::max_grid_cells(total) {
                let key = if case.geometry.has_tank() {
                    "geometry.tank"
                } else {
                    "geometry.parts"
                };
                return Err(c.invalid(
                    key,
                    c.written(key, &case.geometry.tank),
                    format!(
                        "a tank its particles fill enough for the neighbour search: a grid \
                         over it of cells {width} m wide would have {cells:.3e} cells for \
                         {total} particles, more than 64 a particle and 1e6"
                    ),
                ));
            }
        }
        Ok(case)
    }
}

/// Refuses a fluid part (or block) left with no particle once the walls are taken out, a wall
/// part that makes no wall particle, and, with a domain, particles outside it.
fn check_parts(case: &Case, c: &Checker) -> Result<(), CaseError> {
    let g = &case.geometry;
    let s = geometry::survey(case);
    if !g.fluid.is_empty() && s.by_source[1].fluid == 0 {
        return Err(c.invalid(
            "geometry.fluid",
            c.written("geometry.fluid", &g.fluid),
            "a block that holds at least one fluid particle where no wall part is",
        ));
    }
    for (k, p) in g.parts.iter().enumerate() {
        let n = s.by_source[2 + k];
        let empty = match p.kind {
            PartKind::Fluid => n.fluid == 0,
            PartKind::Wall => n.wall == 0,
        };
        if empty {
            return Err(c.invalid(
                &format!("geometry.parts[{k}]"),
                format!("the {} part {:?}", p.kind, p.name),
                format!(
                    "a part that makes at least one {} particle: none of the lattice's cell \
                     centres (spacing l0 = {} m) lies in it{}",
                    p.kind,
                    case.numerics.l0,
                    if p.kind == PartKind::Fluid {
                        " outside the walls (fluid is removed where a wall is)"
                    } else {
                        " next to open space"
                    }
                ),
            ));
        }
    }
    if let Some(dom) = &g.domain {
        let half = 0.5 * case.numerics.l0;
        if (0..case.dimension).any(|k| s.lo[k] - half < dom.min[k] || s.hi[k] + half > dom.max[k]) {
            let corner = |xs: &[f64], by: f64| {
                let v: Vec<String> = xs.iter().map(|x| tidy(x + by)).collect();
                format!("[{}]", v.join(", "))
            };
            return Err(c.invalid(
                "geometry.domain",
                format!("{{ min = {:?}, max = {:?} }}", dom.min, dom.max),
                format!(
                    "a box that holds every particle's cell: they fill {} to {}",
                    corner(&s.lo, -half),
                    corner(&s.hi, half)
                ),
            ));
        }
    }
    Ok(())
}

impl NumericsTable {
    fn validate(self, c: &Checker, dimension: usize) -> Result<Numerics, CaseError> {
        let paper = Radii::paper(self.radius_reduction);
        let r = &self.radius;
        let radius = |key: &str, x: Option<f64>, default: f64| {
            c.number(
                &format!("numerics.radius.{key}"),
                x.unwrap_or(default),
                &RADIUS,
            )
        };
        let radius = Radii {
            viscosity: radius("viscosity", r.viscosity, paper.viscosity)?,
            number_density: radius("number_density", r.number_density, paper.number_density)?,
            laplacian: radius("laplacian", r.laplacian, paper.laplacian)?,
            gradient: radius("gradient", r.gradient, paper.gradient)?,
        };
        let (col, ppe) = (self.collision, self.ppe);
        let defaults = self.method.defaults(dimension);
        Ok(Numerics {
            l0: c.number(
                "numerics.l0",
                c.required("numerics.l0", self.l0, SPACING.text)?,
                &SPACING,
            )?,
            weight: self.weight,
            radius_reduction: self.radius_reduction,
            radius,
            beta: c.number("numerics.beta", self.beta, &BETA)?,
            courant: c.number("numerics.courant", self.courant, &COURANT)?,
            dt_max: c.number("numerics.dt_max", self.dt_max, &DT_MAX)?,
            viscous_number: c.number(
                "numerics.viscous_number",
                self.viscous_number,
                &VISCOUS_NUMBER,
            )?,
            collision: Collision {
                enabled: col.enabled,
                distance: c.number(
                    "numerics.collision.distance",
                    col.distance.unwrap_or(defaults.collision_distance),
                    &COLLISION_DISTANCE,
                )?,
                wall_distance: c.number(
                    "numerics.collision.wall_distance",
                    col.wall_distance
                        .unwrap_or(Collision::wall_default(dimension)),
                    &COLLISION_DISTANCE,
                )?,
                restitution: c.number(
                    "numerics.collision.restitution",
                    col.restitution,
                    &FRACTION,
                )?,
            },
            ppe: Ppe {
                source: match ppe.source {
                    Some(Source::KondoKoshizuka) => {
                        return Err(c.invalid(
                            "numerics.ppe.source",
                            c.written("numerics.ppe.source", "kondo-koshizuka"),
                            "`tanaka-masunaga`: the source called `kondo-koshizuka` before \
                             is Tanaka & Masunaga's (2010) mixed source, and was renamed (its \
                             `kk_gamma` is now `gamma`)",
                        ))
                    }
                    Some(s) => s,
                    None => defaults.source,
                },
                relaxation: c.number("numerics.ppe.relaxation", ppe.relaxation, &RELAXATION)?,
                compressibility: c.number(
                    "numerics.ppe.compressibility",
                    ppe.compressibility,
                    &COMPRESSIBILITY,
                )?,
                gamma: c.number("numerics.ppe.gamma", ppe.gamma, &FRACTION)?,
                divergence_time: c.number(
                    "numerics.ppe.divergence_time",
                    ppe.divergence_time,
                    &TIME_SCALE,
                )?,
                relaxation_time: c.number(
                    "numerics.ppe.relaxation_time",
                    ppe.relaxation_time,
                    &TIME_SCALE,
                )?,
                smooth_divergence: ppe.smooth_divergence,
                clamp_negative: ppe.clamp_negative,
                cluster_guard: ppe.cluster_guard,
                surface_mirror: ppe.surface_mirror,
            },
            method: self.method,
            surface: self.surface.unwrap_or(defaults.surface),
            count_beta: c.number("numerics.count_beta", self.count_beta, &BETA)?,
            asymmetry: c.number("numerics.asymmetry", self.asymmetry, &BETA)?,
            gradient: self.gradient.unwrap_or(defaults.gradient),
            shifting: c.number(
                "numerics.shifting",
                self.shifting.unwrap_or(defaults.shifting),
                &SHIFTING,
            )?,
            // 0 turns the method's τ_s off: every step then takes `shifting`.
            shifting_time: match self.shifting_time {
                Some(t) => Some(c.number("numerics.shifting_time", t, &SHIFTING_TIME)?)
                    .filter(|&t| t > 0.0),
                None => defaults.shifting_time,
            },
            neighbour_skin: c.number("numerics.neighbour_skin", self.neighbour_skin, &SKIN)?,
        })
    }
}

impl GeometryTable {
    fn validate(self, c: &Checker, d: usize, n: &Numerics) -> Result<Geometry, CaseError> {
        // Without parts, the tank and its block are the whole geometry, as they always were.
        let shorthand = self.parts.is_empty();
        let tank = match self.tank {
            None if !shorthand => Vec::new(),
            t => c.required_vector("geometry.tank", t, d, &LENGTH)?,
        };
        let fluid = match self.fluid {
            None if !shorthand => Vec::new(),
            Some(_) if tank.is_empty() => {
                return Err(c.invalid(
                    "geometry.fluid",
                    c.written("geometry.fluid", "?"),
                    "a block in the tank: give `geometry.tank` too, or make the fluid a part \
                     ([[geometry.parts]] with kind = \"fluid\")",
                ))
            }
            f => c.required_vector("geometry.fluid", f, d, &LENGTH)?,
        };
        let fluid_origin = match self.fluid_origin {
            Some(_) if fluid.is_empty() => {
                return Err(c.invalid(
                    "geometry.fluid_origin",
                    c.written("geometry.fluid_origin", "?"),
                    "the corner of the block `geometry.fluid`, which the case does not give",
                ))
            }
            None if fluid.is_empty() => Vec::new(),
            None => vec![0.0; d],
            Some(o) => c.vector("geometry.fluid_origin", o, d, &ORIGIN)?,
        };
        let wall_layers = c.integer("geometry.wall_layers", self.wall_layers, 1..=8)?;
        let dummy_layers = match self.dummy_layers {
            None => Geometry::auto_dummy_layers(&n.radius, wall_layers),
            Some(i) => c.integer("geometry.dummy_layers", i, 0..=16)?,
        };
        for (key, lengths) in [
            ("geometry.tank", &tank),
            ("geometry.fluid", &fluid),
            ("geometry.fluid_origin", &fluid_origin),
        ] {
            c.on_lattice(key, lengths, n.l0)?;
        }
        for k in 0..fluid.len() {
            if fluid_origin[k] + fluid[k] > tank[k] * (1.0 + 1e-12) {
                return Err(c.invalid(
                    "geometry.fluid",
                    format!("{fluid:?} at {fluid_origin:?}"),
                    format!(
                        "a block inside the tank {tank:?}: fluid_origin + fluid ≤ tank in \
                         every direction (it would overlap the walls)"
                    ),
                ));
            }
            if fluid[k] / n.l0 < 1.0 - 1e-9 {
                return Err(c.invalid(
                    "geometry.fluid",
                    format!("{fluid:?}"),
                    format!("at least one spacing l0 = {} m in every direction", n.l0),
                ));
            }
        }
        let mut parts: Vec<Part> = Vec::new();
        for (k, p) in self.parts.into_iter().enumerate() {
            let part = p.validate(c, k, d)?;
            if parts.iter().any(|q| q.name == part.name) {
                return Err(c.invalid(
                    &format!("geometry.parts[{k}].name"),
                    format!("{:?}", part.name),
                    "a name no other part has",
                ));
            }
            parts.push(part);
        }
        let domain = match self.domain {
            None => None,
            Some(t) => {
                let min = c.required_vector("geometry.domain.min", t.min, d, &POSITION)?;
                let max = c.required_vector("geometry.domain.max", t.max, d, &POSITION)?;
                if (0..d).any(|k| max[k] <= min[k]) {
                    return Err(c.invalid(
                        "geometry.domain.max",
                        c.written("geometry.domain.max", &max),
                        format!(
                            "a corner above `geometry.domain.min` = {min:?} in every direction"
                        ),
                    ));
                }
                Some(Domain { min, max })
            }
        };
        Ok(Geometry {
            tank,
            fluid,
            fluid_origin,
            wall_layers,
            dummy_layers,
            parts,
            domain,
        })
    }
}

/// The most terms (triangles times the cells in its bounding box) a mesh's generalised
/// winding numbers may take, each lattice walk.
const MAX_WINDING_TERMS: f64 = 1e9;

const VELOCITY: Allowed = Allowed::new("in m/s, each at most 1e3 in size", |x| x.abs() <= 1e3);
const SCALE: Allowed = Allowed::new("a factor > 0 and at most 1e6", |x| x > 0.0 && x <= 1e6);

impl PartTable {
    /// The part `geometry.parts[k]` of a case of dimension `d`.
    fn validate(self, c: &Checker, k: usize, d: usize) -> Result<Part, CaseError> {
        let key = |name: &str| format!("geometry.parts[{k}].{name}");
        let name = c.name(
            &key("name"),
            self.name
                .clone()
                .unwrap_or_else(|| format!("part{}", k + 1)),
        )?;
        let kind = c.required(&key("kind"), self.kind, "\"fluid\" or \"wall\"")?;
        let shape = c.required(
            &key("shape"),
            self.shape,
            "one of \"box\", \"circle\" (2D), \"cylinder\" (3D), \"polygon\" (2D), \
             \"mesh\" (3D)",
        )?;
        let (word, takes, dims): (&str, &[&str], usize) = match shape {
            ShapeName::Box => ("box", &["origin", "size"], d),
            ShapeName::Circle => ("circle", &["centre", "radius"], 2),
            ShapeName::Cylinder => ("cylinder", &["centre", "radius", "axis", "length"], 3),
            ShapeName::Polygon => ("polygon", &["vertices"], 2),
            ShapeName::Mesh => ("mesh", &["file", "scale", "offset"], 3),
        };
        if dims != d {
            return Err(c.invalid(
                &key("shape"),
                format!("{word:?}"),
                format!(
                    "a shape of a {d}D case: {}",
                    if d == 2 {
                        "\"box\", \"circle\" or \"polygon\""
                    } else {
                        "\"box\", \"cylinder\" or \"mesh\""
                    }
                ),
            ));
        }
        // A key of another shape, or of the other kind, is a slip: refused, not ignored.
        let present = [
            ("origin", self.origin.is_some()),
            ("size", self.size.is_some()),
            ("centre", self.centre.is_some()),
            ("radius", self.radius.is_some()),
            ("axis", self.axis.is_some()),
            ("length", self.length.is_some()),
            ("vertices", self.vertices.is_some()),
            ("file", self.file.is_some()),
            ("scale", self.scale.is_some()),
            ("offset", self.offset.is_some()),
        ];
        for (name, there) in present {
            if there && !takes.contains(&name) {
                return Err(c.invalid(
                    &key(name),
                    c.written(&key(name), "?"),
                    format!("no key of a {word}, which takes {}", takes.join(", ")),
                ));
            }
        }
        if kind == PartKind::Wall && self.velocity.is_some() {
            return Err(c.invalid(
                &key("velocity"),
                c.written(&key("velocity"), "?"),
                "a key of fluid parts only (walls stand still)",
            ));
        }
        if kind == PartKind::Fluid && self.side.is_some() {
            return Err(c.invalid(
                &key("side"),
                c.written(&key("side"), "?"),
                "a key of wall parts only",
            ));
        }
        let length = |name: &str, x: Option<f64>| {
            c.number(&key(name), c.required(&key(name), x, LENGTH.text)?, &LENGTH)
        };
        let shape = match shape {
            ShapeName::Box => Shape::Box {
                origin: c.required_vector(&key("origin"), self.origin, d, &POSITION)?,
                size: c.required_vector(&key("size"), self.size, d, &LENGTH)?,
            },
            ShapeName::Circle => Shape::Circle {
                centre: c.required_vector(&key("centre"), self.centre, d, &POSITION)?,
                radius: length("radius", self.radius)?,
            },
            ShapeName::Cylinder => Shape::Cylinder {
                centre: c.required_vector(&key("centre"), self.centre, d, &POSITION)?,
                radius: length("radius", self.radius)?,
                axis: c.required(&key("axis"), self.axis, "\"x\", \"y\" or \"z\"")?,
                length: length("length", self.length)?,
            },
            ShapeName::Polygon => {
                const RULE: &str = "an array of at least 3 vertices, each an array of 2 \
                                    numbers [x, y] in metres, enclosing an area";
                let vertices = c.required(&key("vertices"), self.vertices, RULE)?;
                let bad = || c.invalid(&key("vertices"), c.written(&key("vertices"), "?"), RULE);
                let vertices: Vec<[f64; 2]> = vertices
                    .iter()
                    .map(|v| match v[..] {
                        [x, y] if x.is_finite() && y.is_finite() => Ok([x, y]),
                        _ => Err(bad()),
                    })
                    .collect::<Result<_, _>>()?;
                let area: f64 = (0..vertices.len())
                    .map(|i| {
                        let (a, b) = (vertices[i], vertices[(i + 1) % vertices.len()]);
                        a[0] * b[1] - b[0] * a[1]
                    })
                    .sum();
                if vertices.len() < 3 || area == 0.0 || !area.is_finite() {
                    return Err(bad());
                }
                Shape::Polygon { vertices }
            }
            ShapeName::Mesh => {
                let written = c.required(
                    &key("file"),
                    self.file,
                    "the path of an STL or OBJ file (relative to the case file's folder)",
                )?;
                let scale = c.number(&key("scale"), self.scale.unwrap_or(1.0), &SCALE)?;
                let offset = match self.offset {
                    None => vec![0.0; 3],
                    Some(o) => c.vector(&key("offset"), o, 3, &POSITION)?,
                };
                // Relative to the case file, so a case and its meshes move together; kept
                // absolute, so that the resolved case (`case.toml` of a run) finds it too.
                let path = c.file.parent().unwrap_or(Path::new("")).join(&written);
                let path = std::path::absolute(&path).unwrap_or(path);
                let triangles = super::mesh::load(&path, scale, [offset[0], offset[1], offset[2]])
                    .map_err(|problem| {
                        c.invalid(
                            &key("file"),
                            format!("{written:?}"),
                            format!(
                                "a closed, outward-oriented triangle mesh, STL (binary or \
                                 ASCII) or OBJ: `{}` {problem}",
                                path.display()
                            ),
                        )
                    })?;
                Shape::Mesh {
                    file: path,
                    scale,
                    offset,
                    triangles: std::sync::Arc::new(triangles),
                }
            }
        };
        let velocity = match self.velocity {
            None => vec![0.0; d],
            Some(v) => c.vector(&key("velocity"), v, d, &VELOCITY)?,
        };
        Ok(Part {
            name,
            kind,
            shape,
            velocity,
            side: self.side.unwrap_or_default(),
        })
    }
}

impl PhysicsTable {
    fn validate(self, c: &Checker, d: usize) -> Result<Physics, CaseError> {
        Ok(Physics {
            density: c.number("physics.density", self.density, &DENSITY)?,
            viscosity: c.number("physics.viscosity", self.viscosity, &VISCOSITY)?,
            gravity: match self.gravity {
                None => default_gravity(d),
                Some(g) => c.vector("physics.gravity", g, d, &ACCELERATION)?,
            },
        })
    }
}
