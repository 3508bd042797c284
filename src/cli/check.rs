//! `mps check CASE`: validates a case and prints what it derives, without running it.

use std::process::ExitCode;

use clap::Args;
use mps::case::{bytes_text, Case, Size};
use mps::model::Model;
use mps::petsc::Petsc;
use mps::step::timestep::stable_dt;

use super::case_args::{memory_limit, CaseArgs, LimitArgs, BAD_CASE};

/// Arguments of `mps check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    #[command(flatten)]
    case: CaseArgs,
    #[command(flatten)]
    limits: LimitArgs,
}

pub fn run(petsc: &Petsc, args: &CheckArgs) -> anyhow::Result<ExitCode> {
    // A case too large for the machine is refused from its counts: nothing is built.
    let (case, size) = match args
        .case
        .load()
        .and_then(|c| args.limits.check(&c).map(|size| (c, size)))
    {
        Ok(x) => x,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(ExitCode::from(BAD_CASE));
        }
    };
    match case.dimension {
        2 => report::<2>(petsc, &case, &size),
        _ => report::<3>(petsc, &case, &size),
    }
}

/// Nothing is built: the counts come from the geometry, the rest from the model.
fn report<const D: usize>(petsc: &Petsc, case: &Case, size: &Size) -> anyhow::Result<ExitCode> {
    let m = &Model::<D>::new(case);
    let Some(n) = size.counts else {
        anyhow::bail!("{}: the particles cannot be counted", case.file.display());
    };
    let mut out = format!(
        "case: {} ({}D), variant {}\n",
        case.name,
        case.dimension,
        case.variant()
    );
    out += &format!(
        "particles: {} fluid, {} wall, {} dummy, {} in all\n",
        n.fluid,
        n.wall,
        n.dummy,
        n.total()
    );
    let g = &case.geometry;
    if !g.parts.is_empty() {
        // Each part's own: a part that makes far fewer than its size suggests is misplaced.
        let s = mps::model::geometry::survey(case);
        let mut rows: Vec<(String, mps::model::geometry::Counts)> = Vec::new();
        if g.has_tank() {
            rows.push(("tank (walls)".into(), s.by_source[0]));
        }
        if !g.fluid.is_empty() {
            rows.push(("tank (fluid block)".into(), s.by_source[1]));
        }
        for (k, p) in g.parts.iter().enumerate() {
            let side = match (p.kind, p.side) {
                (mps::case::PartKind::Wall, mps::case::Side::Inside) => ", fluid inside",
                _ => "",
            };
            rows.push((
                format!("part {} ({} {}{side})", p.name, p.kind, p.shape.name()),
                s.by_source[2 + k],
            ));
        }
        for (name, c) in rows {
            out += &format!(
                "  {name}: {} fluid, {} wall, {} dummy\n",
                c.fluid, c.wall, c.dummy
            );
        }
    }
    out += &format!(
        "layers: {} wall, {} dummy\n",
        case.geometry.wall_layers, case.geometry.dummy_layers
    );
    out += &format!(
        "memory: about {} at the peak (estimated; {})\n",
        bytes_text(size.peak_bytes),
        match memory_limit() {
            Some((b, what)) => format!("{} {what}", bytes_text(b as f64)),
            None => "the memory available is not known".into(),
        }
    );
    out += "operator         re/l0   n0          lambda/l0^2\n";
    for k in m.kernels() {
        out += &format!(
            "{:<16} {:<7.3} {:<11.6} {:.6}\n",
            k.operator,
            k.re_over_l0,
            k.n0,
            k.lambda / (m.l0 * m.l0)
        );
    }
    out += &format!(
        "first dt: {:.3e} s (Courant {}, cap {:.1e} s)\n",
        // At rest, as the run starts.
        stable_dt(
            0.0,
            m.l0,
            m.numerics.courant,
            m.numerics.dt_max,
            m.numerics.viscous_number,
            m.viscosity
        ),
        case.numerics.courant,
        case.numerics.dt_max
    );
    let n = &case.numerics;
    out += &format!(
        "method: {}; PPE source: {}; free surface: {} (p = 0 {}); gradient: {}; shifting: {}\n",
        n.method,
        n.ppe.source,
        n.surface,
        match n.ppe.surface_mirror {
            true => "l0/2 beyond its particles, mirrored",
            false => "at its particles",
        },
        n.gradient,
        match n.shifting_time {
            Some(tau) => format!("Δt/{tau} s, at most {}", n.shifting),
            None => n.shifting.to_string(),
        }
    );
    let c = &n.collision;
    out += &if c.enabled {
        format!(
            "collision: on; fluid pairs within {} l0, fluid and wall within {} l0; \
             restitution {}\n",
            c.distance, c.wall_distance, c.restitution
        )
    } else {
        "collision: off\n".to_string()
    };
    super::print(petsc, &out)?;
    Ok(ExitCode::SUCCESS)
}
