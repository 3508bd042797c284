//! `summary.csv` and `report.md`: the table of the variants and the paper's conclusions weighed
//! against it. The table's columns are one list ([`columns`]) that both files are made from; the
//! report's prose is the template `report.md.tmpl`, filled with the numbers gathered here.

mod conclusions;

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::{Outcome, PaperStudy, Render, Variant, FRONT_SHIFT, FRONT_Z_MAX, NOISE_WINDOW};
use crate::output::RunStatus;
use crate::study::columns::{self, Cell, Column};
use crate::study::template::{render, Table};
use crate::study::{relative, StudyError};
use conclusions::Conclusions;

/// The report's prose, filled in by [`crate::study::template::render`].
const TEMPLATE: &str = include_str!("report.md.tmpl");

/// The columns of `summary.csv` and of the report's table, in order. A new measure of the
/// variants is a field of [`Outcome`] and a line here.
fn columns() -> Vec<Column<Outcome>> {
    use Cell::{Number, Text};
    let shifted = format!("front RMS (T + {FRONT_SHIFT})");
    let column = Column::new;
    vec![
        column(Some("variant"), None, 0, |o| Text(o.variant.slug())),
        column(None, Some("variant"), 0, |o| Text(o.variant.label())),
        column(Some("weight"), None, 0, |o| Text(o.variant.weight.name())),
        column(Some("reduction"), None, 0, |o| {
            Text(o.variant.reduction.to_string())
        }),
        column(Some("status"), Some("status"), 0, |o| {
            Text(status_name(o.status).into())
        }),
        column(Some("steps"), None, 0, |o| Text(o.steps.to_string())),
        column(Some("simulated_time_s"), None, 0, |o| {
            Number(Some(o.simulated_time))
        }),
        column(Some("front_rms"), Some("front RMS (as run)"), 3, |o| {
            Number(o.front_rms)
        }),
        column(Some("front_rms_shifted"), Some(&shifted), 3, |o| {
            Number(o.front_rms_shifted)
        }),
        column(Some("noise_probe1_pa"), Some("noise probe1 (Pa)"), 0, |o| {
            Number(o.noise.first().copied())
        }),
        column(Some("noise_probe2_pa"), Some("noise probe2 (Pa)"), 0, |o| {
            Number(o.noise.get(1).copied())
        }),
        column(
            Some("peak_probe1_pa"),
            Some("smoothed peak probe1 (Pa)"),
            0,
            |o| Number(o.peak.first().copied()),
        ),
        column(Some("roughness_pa"), Some("field roughness (Pa)"), 0, |o| {
            Number(o.roughness)
        }),
        column(
            Some("p_le_0_t0.25"),
            Some("interior p ≤ 0 at 0.25 s (%)"),
            1,
            |o| Number(o.nonpositive[0].map(|x| 100.0 * x)),
        ),
        column(
            Some("p_le_0_t0.5"),
            Some("interior p ≤ 0 at 0.5 s (%)"),
            1,
            |o| Number(o.nonpositive[1].map(|x| 100.0 * x)),
        ),
        column(
            Some("nearest_min_l0"),
            Some("least mean nearest neighbour (l0)"),
            3,
            |o| Number(o.nearest_min),
        ),
        column(
            Some("still_water_median"),
            Some("still water: median frame error"),
            3,
            |o| Number(o.still_water.map(|e| e[0])),
        ),
        column(
            Some("still_water_worst"),
            Some("still water: worst frame error"),
            3,
            |o| Number(o.still_water.map(|e| e[1])),
        ),
        column(Some("ksp_mean"), Some("KSP mean"), 1, |o| {
            Number(Some(o.ksp_mean))
        }),
        column(Some("ksp_max"), Some("KSP max"), 0, |o| {
            Number(Some(o.ksp_max))
        }),
        column(Some("wall_s"), Some("wall (s)"), 0, |o| {
            Number(Some(o.wall_seconds))
        }),
    ]
}

/// The name of a run's status in the tables.
fn status_name(s: RunStatus) -> &'static str {
    match s {
        RunStatus::Running => "running",
        RunStatus::Finished => "finished",
        RunStatus::Interrupted => "interrupted",
        RunStatus::Failed => "failed",
        RunStatus::StepLimit => "step limit",
    }
}

/// What `report.md.tmpl` is filled with.
#[derive(Serialize)]
struct Report {
    case: CaseFacts,
    quick: bool,
    petsc_options: Vec<String>,
    jobs: usize,
    wall_seconds: f64,
    cores: usize,
    front_shift: f64,
    front_z_max: f64,
    noise_window_ms: f64,
    /// The table of the variants.
    variants: Table,
    unfinished: Vec<Unfinished>,
    conclusions: Conclusions,
    figures: Figures,
}

/// The case as the report describes it.
#[derive(Serialize)]
struct CaseFacts {
    file: String,
    l0: f64,
    fluid: Vec<f64>,
    tank: Vec<f64>,
    courant: f64,
    dt_max: f64,
    end_time: f64,
    output_interval: f64,
    /// The method and the PPE source, as the case file names them.
    method: String,
    source: String,
    /// γ of the Tanaka–Masunaga source.
    gamma: f64,
}

/// A run that did not finish.
#[derive(Serialize)]
struct Unfinished {
    label: String,
    status: &'static str,
    time: f64,
    error: Option<String>,
}

/// The figures the report shows, as links relative to the study folder.
#[derive(Serialize)]
struct Figures {
    /// The top of the snapshots' colour scale, Pa.
    colour_top: f64,
    /// ρgH at the foot of the initial column, Pa.
    rho_g_h: f64,
    /// Without the reduction (Fig. 6), then with it (Fig. 8).
    snapshots: Vec<SnapshotGroup>,
    pressure: Vec<String>,
    front: Vec<String>,
    renders: Vec<Link>,
}

/// The snapshots of the variants with or without the reduction: per variant that has any, its
/// snapshots.
#[derive(Serialize)]
struct SnapshotGroup {
    reduction: bool,
    variants: Vec<Vec<Link>>,
}

/// A figure at a time.
#[derive(Serialize)]
struct Link {
    /// The variant's label, for a snapshot.
    label: String,
    /// Simulated time, s.
    time: f64,
    path: String,
}

impl PaperStudy {
    /// The table of the variants as CSV (the columns of [`columns`] with a CSV name).
    pub fn summary_csv(&self) -> String {
        columns::csv(&columns(), &self.outcomes)
    }

    /// `report.md`: the set-up, the table, the conclusions and the figures (the snapshot scale
    /// `top`, the snapshots per variant, the pressure and front files, the renders), with links
    /// relative to the study folder `dir`.
    pub(super) fn report(
        &self,
        dir: &Path,
        top: f64,
        snapshots: &[(Variant, Vec<(f64, PathBuf)>)],
        pressure: &[PathBuf],
        front: &[PathBuf],
        renders: &[Render],
    ) -> Result<String, StudyError> {
        let c = &self.case;
        let n = &c.numerics;
        let outcomes: Vec<&Outcome> = self.outcomes.iter().collect();
        let pngs = |files: &[PathBuf]| -> Vec<String> {
            files
                .iter()
                .filter(|p| p.extension().is_some_and(|e| e == "png"))
                .map(|p| relative(p, dir))
                .collect()
        };
        let report = Report {
            case: CaseFacts {
                file: c.file.display().to_string(),
                l0: n.l0,
                fluid: c.geometry.fluid.clone(),
                tank: c.geometry.tank.clone(),
                courant: n.courant,
                dt_max: n.dt_max,
                end_time: c.run.end_time,
                output_interval: c.run.output_interval,
                method: n.method.to_string(),
                source: n.ppe.source.to_string(),
                gamma: n.ppe.gamma,
            },
            quick: self.quick,
            petsc_options: self.petsc_options.clone(),
            jobs: self.jobs,
            wall_seconds: self.wall_seconds,
            cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
            front_shift: FRONT_SHIFT,
            front_z_max: FRONT_Z_MAX,
            noise_window_ms: NOISE_WINDOW * 1e3,
            variants: columns::report(&columns(), &self.outcomes),
            unfinished: self
                .outcomes
                .iter()
                .filter(|o| o.status != RunStatus::Finished)
                .map(|o| Unfinished {
                    label: o.variant.label(),
                    status: status_name(o.status),
                    time: o.simulated_time,
                    error: o.error.as_ref().map(|e| e.replace('\n', " ")),
                })
                .collect(),
            conclusions: Conclusions::weigh(&outcomes, c.run.end_time, renders.len()),
            figures: Figures {
                colour_top: top,
                rho_g_h: c.physics.density * c.physics.g() * c.geometry.fluid[1],
                snapshots: [false, true]
                    .into_iter()
                    .map(|reduction| SnapshotGroup {
                        reduction,
                        variants: snapshots
                            .iter()
                            .filter(|(v, shots)| v.reduction == reduction && !shots.is_empty())
                            .map(|(v, shots)| {
                                shots
                                    .iter()
                                    .map(|(t, p)| Link {
                                        label: v.label(),
                                        time: *t,
                                        path: relative(p, dir),
                                    })
                                    .collect()
                            })
                            .collect(),
                    })
                    .collect(),
                pressure: pngs(pressure),
                front: pngs(front),
                renders: renders
                    .iter()
                    .map(|r| Link {
                        label: String::new(),
                        time: r.time,
                        path: relative(&r.png, dir),
                    })
                    .collect(),
            },
        };
        render("report.md.tmpl", TEMPLATE, report)
    }
}
