//! Stage (4): the pressure Poisson equation (PPE), assembled in Rust as a sparse matrix and
//! solved by a [`PressureSolver`] (PETSc's KSP, with the user's options).
//!
//! The equation is Koshizuka & Oka's, ⟨∇²p⟩_i = −(ρ/Δt²)(n*_i − n0)/n0, with the Laplacian
//! model Eq. (6), ⟨∇²p⟩_i = (2d/(n0 λ)) Σ_j (p_j − p_i) w_ij. Written as
//!
//! Σ_j a_ij (p_i − p_j) + c p_i = b_i,  a_ij = 2d w_ij/(n0 λ),  c = ρα/Δt²,
//! b_i = γ_r (ρ/Δt²)(n*_i − n0)/n0,
//!
//! or b_i of another [`Source`] (Tanaka & Masunaga's mixed source, Khayyer & Gotoh's HS and
//! ECS, or the relaxed source whose pressure does not scale with 1/Δt²),
//!
//! over the particles that carry an unknown pressure (fluid and wall particles off the free
//! surface), the matrix is symmetric (w_ij = w_ji) and, once every cluster touches a Dirichlet
//! particle, positive definite: CG with ICC or BoomerAMG applies. A free-surface neighbour
//! (p_j = 0) adds a_ij to the diagonal only; dummy particles carry no pressure and do not take
//! part.
//!
//! Every fluid and wall particle has a row, so that the matrix keeps its size from step to step
//! while the free surface changes (a solver may then keep its preconditioner, see
//! [`PressureSolver`]): a particle on the free surface gets the row d p_i = 0, with d the
//! diagonal of a full interior row, and no other row refers to it (its value is eliminated
//! into the diagonals above), so the matrix stays symmetric positive definite and the other
//! rows are those of the system without it. γ_r is the relaxation coefficient, α the
//! artificial compressibility of Ikeda et al. (2001); both are off (1 and 0) in the paper's
//! case.
//!
//! With `surface_mirror`, p = 0 holds half a spacing beyond the free-surface particles, where
//! the fluid that a particle stands for ends, rather than at their centres: a surface particle
//! gets the row Σ_j a_ij (p_i − p_j) + (2d/(n0 λ)) c_i p_i = 0 of its mirrored ghosts
//! (`mirror_coefficient`) and carries an unknown like the others. Its pressure is then about
//! ρ g l0/2 under a flat surface, and the sum form of the gradient gives it the full support
//! against gravity that p = 0 halves (cases/README.md).
//!
//! Under MPI each rank assembles the rows of its owned unknowns, numbered after those of the
//! ranks before it (so each rank's rows are contiguous, as `mpiaij` wants them), and learns the
//! numbers of its halo's unknowns from their owners ([`Exchange::refresh_indices`]): every
//! column of its rows is then known, and no entry is ever sent to another rank.

use crate::case::Source;
use crate::model::neighbours::{NeighbourList, PairValues};
use crate::model::operators::{density_rate, density_rates, OUTSIDE};
use crate::model::particles::Particles;
use crate::model::particles::VecD;
use crate::model::Model;
use crate::step::exchange::Exchange;
use crate::step::solver::{PressureSolver, SolveStats};
use crate::step::sparse::{CsrMatrix, Index};
use crate::step::{StepErrorKind, StepState};
use rayon::prelude::*;

/// The assembled PPE of one step.
#[derive(Debug, Clone, Default)]
pub struct Ppe {
    /// The matrix, rows of the owned unknowns.
    pub matrix: CsrMatrix,
    /// The right-hand side b.
    pub rhs: Vec<f64>,
    /// The (local) particle of each row.
    pub particle: Vec<u32>,
    /// Per row, whether it is a Dirichlet row (p = 0: the free surface unless it is mirrored,
    /// or a cluster guarded).
    pub dirichlet: Vec<bool>,
    /// Every particle's unknown (global row), −1 for none (no pressure, or Dirichlet): owned,
    /// then halo.
    pub unknown: Vec<Index>,
    /// Particles set to p = 0 by the cluster guard this step.
    pub guarded: usize,
    /// The unknowns (rows that are not Dirichlet rows), over every rank.
    pub unknowns: usize,
}

/// Assembles the PPE of the particles `p` at the temporary positions r* of `s`, from its n* and
/// free surface, applying the cluster guard when the case asks for it. `weights` are those of
/// the Laplacian's kernel for the pairs of `neighbours` at r*
/// ([`crate::model::operators::pair_weights`]).
///
/// Collective under MPI: `x` numbers the unknowns across the ranks, and the cluster guard
/// follows clusters across them.
pub fn assemble<const D: usize>(
    p: &Particles<D>,
    s: &StepState<D>,
    neighbours: &NeighbourList,
    weights: &PairValues<f64>,
    m: &Model<D>,
    x: &mut dyn Exchange<D>,
) -> Ppe {
    // The rows with p = 0: the free surface's, unless it is mirrored, and the guarded ones.
    let mirror = m.numerics.ppe.surface_mirror;
    let mut surface: Vec<bool> = s.surface.iter().map(|&f| f && !mirror).collect();
    let mut guarded = 0;
    loop {
        let (ppe, anchored) = assemble_once(p, s, &surface, neighbours, weights, m, x);
        if !m.numerics.ppe.cluster_guard || m.numerics.ppe.compressibility > 0.0 {
            return ppe;
        }
        let loose = unanchored_rows(&ppe, &anchored, p.n_owned, x);
        let loose_anywhere = x.sum(loose.len() as u64);
        if loose_anywhere == 0 {
            return Ppe { guarded, ..ppe };
        }
        // A cluster that touches no free-surface particle (a drop in flight whose particles all
        // have full number density, say) has only Neumann conditions: its matrix is singular.
        // Its pressure is then set to zero, the ambient pressure, as for the free surface.
        guarded += loose_anywhere as usize;
        for r in loose {
            surface[ppe.particle[r] as usize] = true;
        }
    }
}

/// Rows per assembly task.
const ROWS_PER_TASK: usize = 256;

/// One assembly; also says, per row, whether it touches a Dirichlet particle.
fn assemble_once<const D: usize>(
    p: &Particles<D>,
    s: &StepState<D>,
    surface: &[bool],
    neighbours: &NeighbourList,
    weights: &PairValues<f64>,
    m: &Model<D>,
    x: &mut dyn Exchange<D>,
) -> (Ppe, Vec<bool>) {
    let (kind, dt) = (&p.kind, s.dt);
    let n_all = s.position.len();
    // Row numbering: owned particles with a pressure, in index order, after the ranks before
    // this one. The unknowns are those off the surface; the halo's numbers come from their
    // owners.
    let particle: Vec<u32> = (0..p.n_owned)
        .filter(|&i| kind[i].has_pressure())
        .map(|i| i as u32)
        .collect();
    let dirichlet: Vec<bool> = particle.iter().map(|&i| surface[i as usize]).collect();
    let mirror = m.numerics.ppe.surface_mirror;
    let (first_row, global_rows) = x.offset(particle.len());
    let unknowns = x.sum(dirichlet.iter().filter(|&&d| !d).count() as u64) as usize;
    let mut unknown = vec![-1 as Index; n_all];
    for (k, &i) in particle.iter().enumerate() {
        if !dirichlet[k] {
            unknown[i as usize] = (first_row + k) as Index;
        }
    }
    x.refresh_indices(&mut unknown);
    let k = &m.laplacian;
    let coef = 2.0 * D as f64 / (k.n0 * k.lambda);
    let rho_dt2 = m.density / (dt * dt);
    let diag_extra = rho_dt2 * m.numerics.ppe.compressibility;
    let source = source_terms(p, s, neighbours, m);
    // The diagonal of a full interior row (Σ_j a_ij = coef · n0 of the Laplacian's kernel):
    // Dirichlet rows of the same scale as the others.
    let dirichlet_diag = coef * k.n0;

    // Two passes over the pairs, so that the matrix is written in place, in parallel, with no
    // second copy: the row lengths (one diagonal entry and one per neighbouring unknown), then
    // the entries into each row's own slice of the arrays.
    let pairs = |i: usize| {
        let (js, ws) = neighbours.pairs(weights, i);
        js.iter()
            .zip(ws)
            .map(|(&j, &w)| (j as usize, w))
            .filter(|&(j, w)| w != OUTSIDE && kind[j].has_pressure())
    };
    let lengths: Vec<Index> = particle
        .par_iter()
        .zip(&dirichlet)
        .map(|(&i, &d)| match d {
            true => 1,
            false => 1 + pairs(i as usize).filter(|&(j, _)| unknown[j] >= 0).count() as Index,
        })
        .collect();
    let mut row_ptr = Vec::with_capacity(particle.len() + 1);
    row_ptr.push(0 as Index);
    let mut end = 0 as Index;
    for &len in &lengths {
        end += len;
        row_ptr.push(end);
    }
    drop(lengths);
    let nnz = end as usize;
    let mut col = vec![0 as Index; nnz];
    let mut val = vec![0.0; nnz];
    let mut rhs = vec![0.0; particle.len()];
    // Dirichlet rows are anchored: they are no part of a cluster.
    let mut anchored = dirichlet.clone();

    // The arrays cut into the blocks of rows of one task each.
    let mut tasks = Vec::with_capacity(particle.len().div_ceil(ROWS_PER_TASK));
    {
        let (mut col, mut val) = (&mut col[..], &mut val[..]);
        let mut rows = particle
            .chunks(ROWS_PER_TASK)
            .zip(dirichlet.chunks(ROWS_PER_TASK));
        let mut outs = rhs
            .chunks_mut(ROWS_PER_TASK)
            .zip(anchored.chunks_mut(ROWS_PER_TASK));
        let mut first = 0;
        while let (Some(rows), Some((b, a))) = (rows.next(), outs.next()) {
            let last = first + rows.0.len();
            let size = (row_ptr[last] - row_ptr[first]) as usize;
            let (c, rest_c) = std::mem::take(&mut col).split_at_mut(size);
            let (v, rest_v) = std::mem::take(&mut val).split_at_mut(size);
            (col, val) = (rest_c, rest_v);
            tasks.push((rows, first, c, v, b, a));
            first = last;
        }
    }
    tasks
        .into_par_iter()
        .for_each(|((rows, dirichlet), start, col, val, rhs, anchored)| {
            let mut row: Vec<(Index, f64)> = Vec::with_capacity(64);
            let mut at = 0;
            for (k, (&i, &d)) in rows.iter().zip(dirichlet).enumerate() {
                let i = i as usize;
                if d {
                    // d p_i = 0 (rhs and the anchoring flag are set already).
                    (col[at], val[at]) = ((first_row + start + k) as Index, dirichlet_diag);
                    at += 1;
                    continue;
                }
                row.clear();
                let mut diag = diag_extra;
                let mut touches_dirichlet = false;
                // A mirrored surface row: its ghosts beyond the surface add to the diagonal,
                // and they anchor it as a Dirichlet neighbour would.
                let mirrored = mirror && s.surface[i];
                if mirrored {
                    let n0 = m.laplacian.n0;
                    let c = mirror_coefficient(i, &s.position, neighbours, weights, n0, m.l0);
                    diag += coef * c;
                    touches_dirichlet = c > 0.0;
                }
                for (j, w) in pairs(i) {
                    let a = coef * w;
                    diag += a;
                    if unknown[j] >= 0 {
                        row.push((unknown[j], -a));
                    } else {
                        touches_dirichlet = true;
                    }
                }
                row.push((unknown[i], diag));
                // Columns are unique in a row, so the unstable sort is deterministic.
                row.sort_unstable_by_key(|e| e.0);
                for (e, (c, v)) in row.iter().zip(col[at..].iter_mut().zip(&mut val[at..])) {
                    (*c, *v) = *e;
                }
                at += row.len();
                // A surface particle's n* lacks the missing neighbours' share: no source.
                rhs[k] = if mirrored { 0.0 } else { source[i] };
                anchored[k] = touches_dirichlet || diag_extra > 0.0;
            }
            debug_assert_eq!(at, col.len());
        });
    let matrix = CsrMatrix {
        first_row,
        global_rows,
        row_ptr,
        col,
        val,
    };
    (
        Ppe {
            matrix,
            rhs,
            particle,
            dirichlet,
            unknown,
            guarded: 0,
            unknowns,
        },
        anchored,
    )
}

/// c_i of a mirrored free-surface row, Σ_j a_ij (p_i − p_j) + (2d/(n0 λ)) c_i p_i = 0: the
/// ghosts beyond the surface, mirrored about the plane l0/2 out along the normal, carry
/// p_g = −p of their mirror, the linear continuation of a field that vanishes there, so that
/// Σ_g w_g (p_g − p_i) = −(2 p_i/l0) Σ_g w_g (r_ig·n). The ghosts are the lattice's missing
/// neighbours, whose Σ w r is −Σ_j w_ij r_ij over every kind present, hence
/// c_i = (2/l0)|Σ_j w_ij r_ij|, at least 2(n0 − n_i) (every missing neighbour one spacing out:
/// a drop).
fn mirror_coefficient<const D: usize>(
    i: usize,
    x: &[VecD<D>],
    neighbours: &NeighbourList,
    weights: &PairValues<f64>,
    n0: f64,
    l0: f64,
) -> f64 {
    let (js, ws) = neighbours.pairs(weights, i);
    let (mut n, mut moment) = (0.0, VecD::<D>::zeros());
    for (&j, &w) in js.iter().zip(ws) {
        if w == OUTSIDE {
            continue;
        }
        n += w;
        moment += (x[j as usize] - x[i]) * w;
    }
    (2.0 / l0 * moment.norm()).max(2.0 * (n0 - n))
}

/// b_i of the case's [`Source`] for every owned particle (0 where no row reads it).
fn source_terms<const D: usize>(
    p: &Particles<D>,
    s: &StepState<D>,
    neighbours: &NeighbourList,
    m: &Model<D>,
) -> Vec<f64> {
    let ppe = &m.numerics.ppe;
    let k = &m.number_density;
    let (rho, dt, n0) = (m.density, s.dt, k.n0);
    let rho_dt2 = rho / (dt * dt);
    let n_k = |i: usize| s.n_k.as_ref().map_or(s.n_star[i], |n| n[i]);
    let has_row = |i: usize| p.kind[i].has_pressure();
    let rate = |i: usize, x: &[VecD<D>], u: &[VecD<D>]| density_rate(i, x, u, neighbours.of(i), k);
    // The velocity whose rate the relaxed source takes: (ũ* − u^k)/Δt + u^c/max(τ_u, Δt),
    // or, with the smooth divergence, the first alone, and u^c/max(τ_u, Δt) apart: the
    // acceleration's rate keeps w', which gives the hydrostatic pressure (the wall pairs).
    // ũ* is u* of the explicit part and u^c = u^k + (u* − ũ*): a collision's change of
    // velocity is an impulse, not an acceleration, and taken over Δt it gave pressure spikes
    // many times the flow's (a pair colliding near a wall raised a whole column).
    let tau_u = ppe.divergence_time.max(dt);
    let smooth = ppe.source == Source::Relaxed && ppe.smooth_divergence;
    let predicted = match s.predicted.is_empty() {
        true => &s.velocity,
        false => &s.predicted,
    };
    let collided = |i: usize| p.velocity[i] + (s.velocity[i] - predicted[i]);
    let relaxed: Vec<VecD<D>> = match ppe.source {
        Source::Relaxed => (0..s.velocity.len())
            .map(|i| {
                let accel = (predicted[i] - p.velocity[i]) / dt;
                match smooth {
                    true => accel,
                    false => accel + collided(i) / tau_u,
                }
            })
            .collect(),
        _ => Vec::new(),
    };
    let slow: Vec<VecD<D>> = match smooth {
        true => (0..s.velocity.len()).map(|i| collided(i) / tau_u).collect(),
        false => Vec::new(),
    };
    (0..p.n_owned)
        .into_par_iter()
        .map(|i| {
            if !has_row(i) {
                return 0.0;
            }
            let (ns, nk) = (s.n_star[i], n_k(i));
            match ppe.source {
                Source::Density | Source::KondoKoshizuka => {
                    ppe.relaxation * rho_dt2 * (ns - n0) / n0
                }
                Source::TanakaMasunaga => rho_dt2 * ((ns - nk) / n0 + ppe.gamma * (nk - n0) / n0),
                Source::KhayyerGotohHs => rho / (n0 * dt) * rate(i, &s.position, &s.velocity),
                Source::KhayyerGotohEcs => {
                    let rate_k = rate(i, &p.position, &p.velocity);
                    rho / (n0 * dt)
                        * (rate(i, &s.position, &s.velocity)
                            + ((nk - n0) / n0).abs() * rate_k
                            + (dt * rate_k / n0).abs() * (nk - n0) / dt)
                }
                Source::Relaxed => {
                    let tau = ppe.relaxation_time;
                    let rate = if smooth {
                        let (a, b) =
                            density_rates(i, &s.position, &relaxed, &slow, neighbours.of(i), k);
                        a + b
                    } else {
                        rate(i, &s.position, &relaxed)
                    };
                    rho / n0 * rate + rho / (tau * tau) * (nk - n0) / n0
                }
            }
        })
        .collect()
}

/// Rows of the connected components (through the matrix's off-diagonal entries) that hold no
/// anchored row, on every rank.
///
/// Each rank joins its rows and the halo unknowns they reach into local components
/// (union-find); a component is anchored when a row of it is, or a halo unknown whose owner
/// found it anchored. The owners' flags reach the halo by [`Exchange::refresh_flags`], and the
/// rounds repeat until no rank's flags change: a cluster spread over k ranks in a row takes
/// about k rounds. On one process there is no halo, and the second round finds nothing new.
fn unanchored_rows<const D: usize>(
    ppe: &Ppe,
    anchored: &[bool],
    n_owned: usize,
    x: &mut dyn Exchange<D>,
) -> Vec<usize> {
    let a = &ppe.matrix;
    let n = a.n_rows();
    let first = a.first_row as Index;
    // Nodes: the rows, then the halo's particles (those that are unknowns take part).
    let halo = ppe.unknown.len() - n_owned;
    let halo_node: std::collections::HashMap<Index, usize> = ppe.unknown[n_owned..]
        .iter()
        .enumerate()
        .filter(|(_, &u)| u >= 0)
        .map(|(k, &u)| (u, n + k))
        .collect();
    let node = |c: Index| -> usize {
        if c >= first && ((c - first) as usize) < n {
            (c - first) as usize
        } else {
            halo_node[&c]
        }
    };
    let mut parent: Vec<usize> = (0..n + halo).collect();
    fn find(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    for r in 0..n {
        for &c in &a.col[a.row_ptr[r] as usize..a.row_ptr[r + 1] as usize] {
            // The rows' pattern is symmetric (w_ij = w_ji): a pair of rows is joined once, from
            // the lower; the diagonal joins nothing. A halo unknown appears in these rows only.
            let v = node(c);
            if v <= r {
                continue;
            }
            let (x, y) = (find(&mut parent, r), find(&mut parent, v));
            if x != y {
                parent[x.max(y)] = x.min(y);
            }
        }
    }
    let root: Vec<usize> = (0..n + halo).map(|v| find(&mut parent, v)).collect();
    // Per particle, owned then halo: whether its row is known to be anchored.
    let mut flag = vec![false; ppe.unknown.len()];
    for (r, &i) in ppe.particle.iter().enumerate() {
        flag[i as usize] = anchored[r];
    }
    loop {
        x.refresh_flags(&mut flag);
        let mut root_anchored = vec![false; n + halo];
        for (r, &i) in ppe.particle.iter().enumerate() {
            root_anchored[root[r]] |= flag[i as usize];
        }
        for k in 0..halo {
            root_anchored[root[n + k]] |= flag[n_owned + k] && ppe.unknown[n_owned + k] >= 0;
        }
        let mut changed = false;
        for (r, &i) in ppe.particle.iter().enumerate() {
            let now = root_anchored[root[r]];
            changed |= now != flag[i as usize];
            flag[i as usize] = now;
        }
        if !x.any(changed) {
            break;
        }
    }
    (0..n)
        .filter(|&r| !flag[ppe.particle[r] as usize])
        .collect()
}

/// Solves the PPE warm-started from the pressure `previous` of every particle, into the
/// pressure of every particle given (p = 0 off the unknowns), with negative pressure clamped to
/// zero when the case asks for it. The matrix is handed to the solver, which may work on it in
/// place.
pub fn solve(
    mut ppe: Ppe,
    previous: &[f64],
    solver: &mut dyn PressureSolver,
    clamp_negative: bool,
) -> Result<(Vec<f64>, SolveStats), StepErrorKind> {
    if ppe.unknowns == 0 {
        // Every particle is on the free surface (a splash, say): nothing to solve.
        let stats = SolveStats {
            converged: true,
            reason: "EMPTY".into(),
            ..SolveStats::default()
        };
        return Ok((vec![0.0; previous.len()], stats));
    }
    // Dirichlet rows start at their solution, 0, so that they stay there.
    let mut x: Vec<f64> = (ppe.particle.iter().zip(&ppe.dirichlet))
        .map(|(&i, &d)| if d { 0.0 } else { previous[i as usize] })
        .collect();
    let stats = solver
        .solve_owned(std::mem::take(&mut ppe.matrix), &ppe.rhs, &mut x)
        .map_err(StepErrorKind::Solver)?;
    if !stats.converged {
        return Err(StepErrorKind::Diverged {
            reason: stats.reason,
            iterations: stats.iterations,
            residual: stats.residual,
        });
    }
    let mut p = vec![0.0; previous.len()];
    for ((&i, &v), &d) in ppe.particle.iter().zip(&x).zip(&ppe.dirichlet) {
        p[i as usize] = if d {
            0.0
        } else if clamp_negative {
            v.max(0.0)
        } else {
            v
        };
    }
    Ok((p, stats))
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::case::Case;
    use crate::model::particles::Kind;
    use crate::step::exchange::Serial;
    use std::path::Path;

    /// The relaxed source of a block of 7 × 7 fluid particles of the still-water case, at rest
    /// at the step's start, after a step of `dt` under gravity in which the middle particle's
    /// collisions changed its velocity by `du`; `predicted` says whether the step keeps u*
    /// from before the collisions, as the step does for this source.
    fn relaxed_source(dt: f64, du: VecD<2>, predicted: bool) -> Vec<f64> {
        let case = Case::from_file(Path::new("cases/hydrostatic_2d.toml")).unwrap();
        let m = Model::<2>::new(&case);
        let mut p = Particles::<2>::new();
        for i in 0..7 {
            for j in 0..7 {
                p.push(VecD::<2>::new(i as f64, j as f64) * m.l0, Kind::Fluid);
            }
        }
        p.n_owned = p.len();
        let mut list = NeighbourList::default();
        let r = m.pressure_search_radius;
        list.rebuild(&p.position, p.len(), r, |_| r).unwrap();
        let u_star = vec![m.gravity * dt; p.len()];
        let mut s = StepState::<2> {
            dt,
            position: p.position.clone(),
            velocity: u_star.clone(),
            n_k: Some(vec![m.number_density.n0; p.len()]),
            n_star: vec![m.number_density.n0; p.len()],
            ..Default::default()
        };
        s.velocity[24] += du;
        if predicted {
            s.predicted = u_star;
        }
        source_terms(&p, &s, &list, &m)
    }

    #[test]
    fn a_collision_enters_the_relaxed_source_as_a_velocity_not_a_force() {
        // The middle particle (24) is pushed towards its right neighbour (31) by a collision.
        let du = VecD::<2>::new(0.05, 0.0);
        let change = |dt: f64, predicted: bool| {
            let (with, without) = (
                relaxed_source(dt, du, predicted),
                relaxed_source(dt, VecD::zeros(), predicted),
            );
            with[31] - without[31]
        };
        // Relaxed over τ_u = 1 ms, the impulse's share is the same at any Δt below τ_u, and it
        // compresses the pair (b > 0).
        let (slow, fast) = (change(1e-4, true), change(1e-5, true));
        assert!(slow > 0.0, "{slow}");
        assert!((fast - slow).abs() < 1e-9 * slow, "{fast} against {slow}");
        // Taken over Δt as a force (u* alone), it grew ten times with a step ten times shorter.
        let (slow, fast) = (change(1e-4, false), change(1e-5, false));
        assert!((fast / slow - 10.0).abs() < 0.5, "{fast} against {slow}");
    }

    #[test]
    fn the_mirror_coefficient_is_the_missing_ghosts_sum() {
        // A flat surface: the lattice's rows y ≤ 0, particle 0 in the top row's middle. Its
        // ghosts are the lattice's sites above, at heights y = l0, 2 l0, …: c = (2/l0) Σ w y.
        for reduction in [true, false] {
            let mut case = Case::from_file(Path::new("cases/hydrostatic_2d.toml")).unwrap();
            case.set_radius_reduction(reduction);
            let m = Model::<2>::new(&case);
            let k = &m.laplacian;
            let mut p = Particles::<2>::new();
            p.push(VecD::<2>::zeros(), Kind::Fluid);
            let mut ghosts = 0.0;
            for i in -6..=6 {
                for j in -6..=6 {
                    let r = VecD::<2>::new(i as f64, j as f64) * m.l0;
                    if (i, j) == (0, 0) {
                        continue;
                    }
                    if j <= 0 {
                        p.push(r, Kind::Fluid);
                    } else if let Some((w, _)) = k.weight_at(&r) {
                        ghosts += w * r[1];
                    }
                }
            }
            p.n_owned = p.len();
            let mut list = NeighbourList::default();
            let re = m.pressure_search_radius;
            list.rebuild(&p.position, 1, re, |_| re).unwrap();
            let mut w = PairValues::default();
            crate::model::operators::pair_weights(k, &p.position, &list, &mut w);
            let c = mirror_coefficient(0, &p.position, &list, &w, k.n0, m.l0);
            let expected = 2.0 / m.l0 * ghosts;
            assert!(
                (c - expected).abs() < 1e-12 * expected,
                "{c} against {expected}"
            );
            // Every missing neighbour lies at least one spacing out: c ≥ 2(n0 − n).
            let n = crate::model::operators::number_density(0, &p.position, list.of(0), k);
            assert!(
                c >= 2.0 * (k.n0 - n) - 1e-12,
                "{c} against {}",
                2.0 * (k.n0 - n)
            );
        }
    }

    #[test]
    fn an_isolated_pair_is_unanchored_and_a_touching_pair_is_not() {
        // Rows 0-1 linked, row 2 alone; only row 1 touches a Dirichlet particle.
        let ppe = Ppe {
            matrix: CsrMatrix {
                first_row: 0,
                global_rows: 3,
                row_ptr: vec![0, 2, 4, 5],
                col: vec![0, 1, 0, 1, 2],
                val: vec![1.0, -1.0, -1.0, 2.0, 1.0],
            },
            particle: vec![0, 1, 2],
            unknown: vec![0, 1, 2],
            ..Ppe::default()
        };
        let loose = |anchored: &[bool]| unanchored_rows::<2>(&ppe, anchored, 3, &mut Serial);
        assert_eq!(loose(&[false, true, false]), vec![2]);
        assert_eq!(loose(&[false, false, false]), vec![0, 1, 2]);
    }
}
