//! Geometry from parts (`[[geometry.parts]]`): each shape in 2D and 3D against its area or
//! volume, no fluid inside a wall, full number density at a mesh wall, a tank from an STL box
//! (its particles, and its hydrostatic pressure) and one from a polygon against the rectangular
//! tank, the bounds, and every bad geometry.
//!
//! The meshes are written by the tests into their own folder: binary and ASCII STL, and OBJ.

mod common;

use common::{fresh_dir, mps, text};
use mps::case::{Case, Shape};
use mps::model::geometry;
use mps::model::particles::{Kind, Particles};
use mps::model::Model;
use mps::step::bounds::{Bounds, Whereabouts};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

type Tri = [[f64; 3]; 3];

/// The 12 triangles of the box from `lo` to `hi`, facing outwards.
fn box_mesh(lo: [f64; 3], hi: [f64; 3]) -> Vec<Tri> {
    let mut t = Vec::new();
    for a in 0..3 {
        let (b, c) = ((a + 1) % 3, (a + 2) % 3);
        for (side, outward) in [(lo[a], false), (hi[a], true)] {
            let corner = |u: usize, v: usize| {
                let mut p = [0.0; 3];
                p[a] = side;
                p[b] = if u == 0 { lo[b] } else { hi[b] };
                p[c] = if v == 0 { lo[c] } else { hi[c] };
                p
            };
            // (0,0) (1,0) (1,1) (0,1) turns from e_b to e_c: its normal is +e_a.
            let mut quad = [corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)];
            if !outward {
                quad.reverse();
            }
            t.push([quad[0], quad[1], quad[2]]);
            t.push([quad[0], quad[2], quad[3]]);
        }
    }
    t
}

/// A sphere of `n` × 2n facets (latitude × longitude), facing outwards, its vertices shared
/// exactly.
fn sphere_mesh(centre: [f64; 3], r: f64, n: usize) -> Vec<Tri> {
    let point = |i: usize, j: usize| {
        if i == 0 {
            return [centre[0], centre[1] + r, centre[2]];
        }
        if i == n {
            return [centre[0], centre[1] - r, centre[2]];
        }
        let (th, ph) = (
            PI * i as f64 / n as f64,
            2.0 * PI * (j % (2 * n)) as f64 / (2 * n) as f64,
        );
        [
            centre[0] + r * th.sin() * ph.cos(),
            centre[1] + r * th.cos(),
            centre[2] - r * th.sin() * ph.sin(),
        ]
    };
    let mut t = Vec::new();
    for i in 0..n {
        for j in 0..2 * n {
            let (a, b, c, d) = (
                point(i, j),
                point(i + 1, j),
                point(i + 1, j + 1),
                point(i, j + 1),
            );
            if i != 0 {
                t.push([a, b, d]);
            }
            if i != n - 1 {
                t.push([b, c, d]);
            }
        }
    }
    t
}

fn normal(t: &Tri) -> [f64; 3] {
    let (u, v) = (
        [0, 1, 2].map(|k| t[1][k] - t[0][k]),
        [0, 1, 2].map(|k| t[2][k] - t[0][k]),
    );
    let n = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    n.map(|x| x / l)
}

fn write_stl_binary(path: &Path, tris: &[Tri]) {
    let mut b = vec![0u8; 80];
    b.extend((tris.len() as u32).to_le_bytes());
    for t in tris {
        for x in normal(t).iter().chain(t.iter().flatten()) {
            b.extend((*x as f32).to_le_bytes());
        }
        b.extend([0, 0]);
    }
    std::fs::write(path, b).unwrap();
}

fn write_stl_ascii(path: &Path, tris: &[Tri]) {
    let mut s = String::from("solid test\n");
    for t in tris {
        let n = normal(t);
        s += &format!("facet normal {} {} {}\n outer loop\n", n[0], n[1], n[2]);
        for v in t {
            s += &format!("  vertex {} {} {}\n", v[0] as f32, v[1] as f32, v[2] as f32);
        }
        s += " endloop\nendfacet\n";
    }
    s += "endsolid test\n";
    std::fs::write(path, s).unwrap();
}

fn write_obj(path: &Path, tris: &[Tri]) {
    let mut index: Vec<[u64; 3]> = Vec::new();
    let (mut verts, mut faces) = (String::new(), String::new());
    for t in tris {
        let mut f = Vec::new();
        for v in t {
            let key = v.map(f64::to_bits);
            let i = index.iter().position(|k| *k == key).unwrap_or_else(|| {
                index.push(key);
                verts += &format!("v {:?} {:?} {:?}\n", v[0], v[1], v[2]);
                index.len() - 1
            });
            f.push(i + 1);
        }
        faces += &format!("f {} {} {}\n", f[0], f[1], f[2]);
    }
    std::fs::write(path, verts + &faces).unwrap();
}

fn dir(name: &str) -> PathBuf {
    let d = fresh_dir("geometry", name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A case of `dimension` at l0 with `geometry` (the body of `[geometry]` and its parts), read
/// as the file `case.toml` of `dir` (mesh paths are taken from there).
fn case_in(dir: &Path, dimension: usize, l0: f64, geometry: &str) -> Result<Case, String> {
    let text = format!(
        "[case]\ndimension = {dimension}\n[numerics]\nl0 = {l0}\n[run]\nend_time = 0.1\n\
         [geometry]\n{geometry}\n"
    );
    let file = dir.join("case.toml");
    std::fs::write(&file, &text).unwrap();
    Case::from_file(&file).map_err(|e| e.to_string())
}

fn build(case: &Case) -> (Vec<Vec<f64>>, Vec<Kind>) {
    fn all<const D: usize>(p: Particles<D>) -> (Vec<Vec<f64>>, Vec<Kind>) {
        (
            p.position.iter().map(|x| x.as_slice().to_vec()).collect(),
            p.kind,
        )
    }
    match case.dimension {
        2 => all(geometry::build::<2>(case)),
        _ => all(geometry::build::<3>(case)),
    }
}

fn fluid_count(case: &Case) -> f64 {
    let (_, kind) = build(case);
    kind.iter().filter(|&&k| k == Kind::Fluid).count() as f64
}

/// `n` particles against a shape of `measure` (area or volume) and `boundary` (perimeter or
/// surface): within one layer of cells.
#[track_caller]
fn within_a_layer(n: f64, measure: f64, boundary: f64, l0: f64, d: i32, what: &str) {
    let ideal = measure / l0.powi(d);
    let layer = boundary / l0.powi(d - 1);
    println!("{what}: {n} particles, {ideal:.1} by its size, one layer {layer:.1}");
    assert!(
        (n - ideal).abs() <= layer,
        "{what}: {n} vs {ideal} ± {layer}"
    );
}

#[test]
fn each_fluid_shape_in_2d_fills_its_area_within_a_layer() {
    let d = dir("fill-2d");
    let l0 = 0.01;
    let part = |shape: &str| format!("[[geometry.parts]]\nkind = \"fluid\"\n{shape}\n");
    let c = case_in(
        &d,
        2,
        l0,
        &part("shape = \"box\"\norigin = [0.013, 0.0]\nsize = [0.2, 0.117]"),
    )
    .unwrap();
    within_a_layer(
        fluid_count(&c),
        0.2 * 0.117,
        2.0 * 0.317,
        l0,
        2,
        "rectangle",
    );
    let r = 0.093;
    let c = case_in(
        &d,
        2,
        l0,
        &part("shape = \"circle\"\ncentre = [0.3, 0.2]\nradius = 0.093"),
    )
    .unwrap();
    within_a_layer(fluid_count(&c), PI * r * r, 2.0 * PI * r, l0, 2, "circle");
    // A triangle, clockwise (the winding number's sign does not matter), and an L.
    let c = case_in(
        &d,
        2,
        l0,
        &part("shape = \"polygon\"\nvertices = [[0.0, 0.0], [0.1, 0.2], [0.3, 0.0]]"),
    )
    .unwrap();
    let perimeter = 0.3 + (0.01f64 + 0.04).sqrt() + (0.04f64 + 0.04).sqrt();
    within_a_layer(
        fluid_count(&c),
        0.5 * 0.3 * 0.2,
        perimeter,
        l0,
        2,
        "triangle",
    );
    let c = case_in(
        &d,
        2,
        l0,
        &part(
            "shape = \"polygon\"\nvertices = [[0, 0], [0.3, 0], [0.3, 0.1], [0.1, 0.1], \
             [0.1, 0.3], [0, 0.3]]",
        ),
    )
    .unwrap();
    within_a_layer(fluid_count(&c), 0.05, 1.2, l0, 2, "L-shaped polygon");
}

#[test]
fn each_fluid_shape_in_3d_fills_its_volume_within_a_layer() {
    let d = dir("fill-3d");
    let l0 = 0.01;
    let part = |shape: &str| format!("[[geometry.parts]]\nkind = \"fluid\"\n{shape}\n");
    let c = case_in(
        &d,
        3,
        l0,
        &part("shape = \"box\"\norigin = [0.0, 0.005, 0.0]\nsize = [0.1, 0.07, 0.05]"),
    )
    .unwrap();
    let s = 2.0 * (0.1 * 0.07 + 0.07 * 0.05 + 0.1 * 0.05);
    within_a_layer(fluid_count(&c), 0.1 * 0.07 * 0.05, s, l0, 3, "box");
    for axis in ["x", "y", "z"] {
        let (r, h) = (0.043, 0.08);
        let c = case_in(
            &d,
            3,
            l0,
            &part(&format!(
                "shape = \"cylinder\"\ncentre = [0.1, 0.1, 0.1]\nradius = {r}\naxis = \
                 \"{axis}\"\nlength = {h}"
            )),
        )
        .unwrap();
        let (v, s) = (PI * r * r * h, 2.0 * PI * r * (r + h));
        within_a_layer(
            fluid_count(&c),
            v,
            s,
            l0,
            3,
            &format!("cylinder along {axis}"),
        );
    }
    // The sphere's facets cut inside it: its volume is that of the polyhedron.
    let (r, n) = (0.061, 24);
    let sphere = sphere_mesh([0.1, 0.1, 0.1], r, n);
    let volume: f64 = sphere
        .iter()
        .map(|[a, b, c]| {
            (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                + a[2] * (b[0] * c[1] - b[1] * c[0]))
                / 6.0
        })
        .sum();
    let boxes = box_mesh([0.003, 0.0, 0.01], [0.103, 0.07, 0.06]);
    for (file, tris, v, s) in [
        ("sphere.obj", &sphere, volume, 4.0 * PI * r * r),
        ("sphere.stl", &sphere, volume, 4.0 * PI * r * r),
        (
            "box.stl",
            &boxes,
            0.1 * 0.07 * 0.05,
            2.0 * (0.007 + 0.0035 + 0.005),
        ),
        (
            "box-ascii.stl",
            &boxes,
            0.1 * 0.07 * 0.05,
            2.0 * (0.007 + 0.0035 + 0.005),
        ),
    ] {
        let path = d.join(file);
        match file {
            "sphere.obj" => write_obj(&path, tris),
            "box-ascii.stl" => write_stl_ascii(&path, tris),
            _ => write_stl_binary(&path, tris),
        }
        let c = case_in(
            &d,
            3,
            l0,
            &part(&format!("shape = \"mesh\"\nfile = \"{file}\"")),
        )
        .unwrap();
        within_a_layer(fluid_count(&c), v, s, l0, 3, file);
    }
    // Scale and offset: the box in millimetres.
    let mm: Vec<Tri> = boxes
        .iter()
        .map(|t| t.map(|v| v.map(|x| x * 1000.0)))
        .collect();
    write_stl_binary(&d.join("box-mm.stl"), &mm);
    let c = case_in(
        &d,
        3,
        l0,
        &part("shape = \"mesh\"\nfile = \"box-mm.stl\"\nscale = 0.001\noffset = [0.2, 0.0, 0.0]"),
    )
    .unwrap();
    let (x, _) = build(&c);
    assert_eq!(x.len() as f64, fluid_count(&c));
    assert!(
        x.iter().all(|p| p[0] > 0.2 && p[0] < 0.31),
        "moved by the offset"
    );
}

/// The particles of each kind that lie in `shape`.
fn inside(case: &Case, shape: &Shape) -> [usize; 3] {
    let (x, kind) = build(case);
    let mut n = [0; 3];
    for (p, k) in x.iter().zip(&kind) {
        if shape.contains(p) {
            n[*k as usize] += 1;
        }
    }
    n
}

#[test]
fn no_fluid_particle_is_inside_a_wall_and_walls_face_the_fluid() {
    let d = dir("overlap");
    let l0 = 0.01;
    write_stl_binary(
        &d.join("ball.stl"),
        &sphere_mesh([0.1, 0.05, 0.05], 0.031, 16),
    );
    write_obj(
        &d.join("block.obj"),
        &box_mesh([0.15, 0.0, 0.0], [0.19, 0.04, 0.1]),
    );
    for (dim, tank, fluid, walls) in [
        (
            2,
            "[0.3, 0.2]",
            "[0.3, 0.1]",
            vec![
                "shape = \"circle\"\ncentre = [0.1, 0.05]\nradius = 0.031",
                "shape = \"box\"\norigin = [0.15, 0.0]\nsize = [0.04, 0.04]",
                "shape = \"polygon\"\nvertices = [[0.22, 0.0], [0.28, 0.0], [0.25, 0.07]]",
            ],
        ),
        (
            3,
            "[0.3, 0.2, 0.1]",
            "[0.3, 0.1, 0.1]",
            vec![
                "shape = \"mesh\"\nfile = \"ball.stl\"",
                "shape = \"mesh\"\nfile = \"block.obj\"",
                "shape = \"cylinder\"\ncentre = [0.25, 0.05, 0.05]\nradius = 0.021\naxis = \
                 \"y\"\nlength = 0.1",
            ],
        ),
    ] {
        let mut g = format!("tank = {tank}\nfluid = {fluid}\n");
        for w in &walls {
            g += &format!("[[geometry.parts]]\nkind = \"wall\"\n{w}\n");
        }
        let c = case_in(&d, dim, l0, &g).unwrap();
        let (x, kind) = build(&c);
        for (k, p) in c.geometry.parts.iter().enumerate() {
            let [fluid, wall, dummy] = inside(&c, &p.shape);
            println!(
                "{dim}D {}: {fluid} fluid, {wall} wall, {dummy} dummy inside",
                walls[k]
            );
            assert_eq!(fluid, 0, "{dim}D: fluid inside {}", walls[k]);
            assert!(wall > 0, "{dim}D: no wall particle in {}", walls[k]);
        }
        // Every fluid particle's cell is outside every wall, and fluid still fills the rest.
        let n_fluid = kind.iter().filter(|&&k| k == Kind::Fluid).count();
        let block: f64 = c.geometry.fluid.iter().map(|f| f / l0).product();
        assert!(n_fluid as f64 > 0.7 * block && (n_fluid as f64) < block);
        // A wall particle has an open neighbour cell within its layers: none floats deep
        // inside a wall part (cores are empty).
        let layers = (c.geometry.wall_layers + c.geometry.dummy_layers) as f64;
        let fluid_x: Vec<&Vec<f64>> = x
            .iter()
            .zip(&kind)
            .filter(|(_, &k)| k == Kind::Fluid)
            .map(|(p, _)| p)
            .collect();
        for (p, _) in x.iter().zip(&kind).filter(|(_, &k)| k == Kind::Wall) {
            if !c.geometry.parts.iter().any(|q| q.shape.contains(p)) {
                continue; // the tank's, above the water
            }
            let near = fluid_x.iter().any(|q| {
                p.iter()
                    .zip(q.iter())
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max)
                    <= (layers + 0.5) * l0
            });
            assert!(near, "{dim}D: a wall particle at {p:?} far from the fluid");
        }
    }
}

#[test]
fn the_first_fluid_layer_at_a_mesh_wall_has_the_full_number_density() {
    let d = dir("density");
    let l0 = 0.01;
    // A ball obstacle (not aligned with the lattice) in a block of fluid in a closed STL box.
    write_stl_binary(
        &d.join("ball.stl"),
        &sphere_mesh([0.1, 0.1, 0.1], 0.045, 20),
    );
    write_stl_binary(&d.join("tank.stl"), &box_mesh([0.0; 3], [0.2, 0.2, 0.2]));
    let c = case_in(
        &d,
        3,
        l0,
        "[[geometry.parts]]\nname = \"tank\"\nkind = \"wall\"\nshape = \"mesh\"\nfile = \
         \"tank.stl\"\nside = \"inside\"\n\
         [[geometry.parts]]\nname = \"ball\"\nkind = \"wall\"\nshape = \"mesh\"\nfile = \
         \"ball.stl\"\n\
         [[geometry.parts]]\nname = \"water\"\nkind = \"fluid\"\nshape = \"box\"\norigin = \
         [0, 0, 0]\nsize = [0.2, 0.2, 0.2]\n",
    )
    .unwrap();
    let (x, kind) = build(&c);
    let m = Model::<3>::new(&c);
    let k = m
        .kernels()
        .into_iter()
        .find(|k| k.operator == "number_density")
        .unwrap();
    let re = k.re_over_l0 * l0;
    let ball = &c.geometry.parts[1].shape;
    let number_density = |i: usize| -> f64 {
        x.iter()
            .enumerate()
            .filter(|&(j, _)| j != i)
            .map(|(_, q)| {
                let r = x[i]
                    .iter()
                    .zip(q)
                    .map(|(a, b)| (a - b) * (a - b))
                    .sum::<f64>()
                    .sqrt();
                c.numerics.weight.eval(r, re)
            })
            .sum()
    };
    // The fluid particles with a wall particle of the ball within one spacing and a half.
    let walls: Vec<&Vec<f64>> = x
        .iter()
        .zip(&kind)
        .filter(|(p, &k)| k == Kind::Wall && ball.contains(p))
        .map(|(p, _)| p)
        .collect();
    let mut worst: f64 = 0.0;
    let mut first = 0;
    for i in (0..x.len()).filter(|&i| kind[i] == Kind::Fluid) {
        let touching = walls.iter().any(|w| {
            w.iter()
                .zip(&x[i])
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                < (1.5 * l0).powi(2)
        });
        if touching {
            first += 1;
            worst = worst.max((number_density(i) / k.n0 - 1.0).abs());
        }
    }
    println!("{first} fluid particles at the ball: largest |n/n0 - 1| = {worst:.2e}");
    assert!(first > 100, "{first}");
    assert!(worst <= 0.02, "{worst}");
}

/// Positions of each kind, below height `top`, sorted.
fn below(case: &Case, top: f64) -> Vec<(u8, Vec<u64>)> {
    let (x, kind) = build(case);
    let mut v: Vec<(u8, Vec<u64>)> = x
        .iter()
        .zip(&kind)
        .filter(|(p, _)| p[1] < top)
        .map(|(p, k)| {
            (
                *k as u8,
                p.iter().map(|c| (c * 1e6).round() as i64 as u64).collect(),
            )
        })
        .collect();
    v.sort();
    v
}

#[test]
fn a_tank_from_an_stl_box_is_the_rectangular_tank_below_its_lid() {
    let d = dir("stl-tank");
    let l0 = 0.02;
    let tank = [0.4, 0.3, 0.2];
    write_stl_binary(&d.join("tank.stl"), &box_mesh([0.0; 3], tank));
    let rect = case_in(&d, 3, l0, "tank = [0.4, 0.3, 0.2]\nfluid = [0.2, 0.2, 0.2]").unwrap();
    let mesh = case_in(
        &d,
        3,
        l0,
        "[[geometry.parts]]\nkind = \"wall\"\nshape = \"mesh\"\nfile = \"tank.stl\"\nside = \
         \"inside\"\n[[geometry.parts]]\nkind = \"fluid\"\nshape = \"box\"\norigin = [0, 0, 0]\n\
         size = [0.2, 0.2, 0.2]\n",
    )
    .unwrap();
    let (a, b) = (below(&rect, tank[1]), below(&mesh, tank[1]));
    assert_eq!(a.len(), b.len());
    assert!(a == b, "the same particles below the lid");
    // The lid is all the mesh adds.
    let (n_rect, n_mesh) = (build(&rect).0.len(), build(&mesh).0.len());
    assert!(n_mesh > n_rect);
}

/// Runs the case `file` into `out/` beside it (the default solver, CG with ICC), and returns
/// that folder; a failed run fails the test with its output.
#[track_caller]
fn run_beside(file: &Path) -> PathBuf {
    let out = file.parent().unwrap().join("out");
    let o = mps(&[
        "run",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    out
}

#[test]
fn a_tank_from_a_polygon_reaches_the_hydrostatic_pressure_of_the_rectangular_one() {
    // cases/hydrostatic_2d.toml with its tank a polygon: a U of wall, open at the top.
    let d = dir("polygon-tank");
    let case = std::fs::read_to_string("cases/hydrostatic_2d.toml").unwrap();
    let case = common::with(
        &case,
        "tank = [0.24, 0.36]          # inner length (x) and height (y), m\n\
         fluid = [0.24, 0.24]         # the water fills the tank's length, 20 spacings deep\n",
        "[[geometry.parts]]\nkind = \"wall\"\nshape = \"polygon\"\nside = \"inside\"\n\
         vertices = [[0, 0], [0.24, 0], [0.24, 0.36], [0, 0.36]]\n\
         [[geometry.parts]]\nkind = \"fluid\"\nshape = \"box\"\norigin = [0, 0]\n\
         size = [0.24, 0.24]\n",
    );
    let file = d.join("hydrostatic_polygon.toml");
    std::fs::write(&file, case).unwrap();
    let out = run_beside(&file);
    let (ratio, _) = common::hydrostatic_ratio(&out, 0.24, 0.5);
    println!("polygon tank: mean pressure / ρg(h − y), last 0.5 s, lower half: {ratio:.4}");
    assert!((ratio - 1.0).abs() < 0.05, "ratio {ratio}");
}

#[test]
fn a_fluid_part_starts_with_its_velocity() {
    let d = dir("velocity");
    let c = case_in(
        &d,
        2,
        0.01,
        "tank = [0.3, 0.2]\nfluid = [0.05, 0.05]\n[[geometry.parts]]\nkind = \"fluid\"\nshape = \
         \"box\"\norigin = [0.2, 0.0]\nsize = [0.05, 0.05]\nvelocity = [-1.5, 0.25]\n",
    )
    .unwrap();
    let p = geometry::build::<2>(&c);
    let moving = (0..p.len()).filter(|&i| p.velocity[i].x == -1.5 && p.velocity[i].y == 0.25);
    assert_eq!(moving.count(), 25);
    let still = (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid && p.velocity[i].x == 0.0);
    assert_eq!(still.count(), 25);
}

#[test]
fn the_bounds_are_the_domain_or_the_walls_of_the_parts() {
    let d = dir("bounds");
    write_stl_binary(&d.join("tank.stl"), &box_mesh([0.0; 3], [0.2, 0.1, 0.1]));
    let g = "[[geometry.parts]]\nkind = \"wall\"\nshape = \"mesh\"\nfile = \"tank.stl\"\nside = \
             \"inside\"\n[[geometry.parts]]\nkind = \"fluid\"\nshape = \"box\"\norigin = [0, 0, \
             0]\nsize = [0.1, 0.05, 0.1]\n";
    let c = case_in(&d, 3, 0.01, g).unwrap();
    let b = Bounds::<3>::of_case(&c);
    let at = |x: f64, y: f64, z: f64| b.locate(&nalgebra::Vector3::new(x, y, z));
    assert_eq!(at(0.05, 0.05, 0.05), Whereabouts::Inside);
    // Through the walls of the mesh (2 layers of 0.01 m): escaped.
    assert_eq!(at(-0.03, 0.05, 0.05), Whereabouts::Escaped);
    assert_eq!(at(0.05, -0.03, 0.05), Whereabouts::Escaped);
    assert_eq!(at(0.05, 0.05, 0.13), Whereabouts::Escaped);
    // An open tank (2 wall layers of 0.01 m, walls 0.2 m high, their top row's centres at
    // 0.195 m): beside it above that row is over the wall, below it through the wall.
    let c = case_in(&d, 2, 0.01, "tank = [0.3, 0.2]\nfluid = [0.05, 0.05]\n").unwrap();
    let b = Bounds::<2>::of_case(&c);
    let at = |x: f64, y: f64| b.locate(&nalgebra::Vector2::new(x, y));
    assert_eq!(at(0.321, 0.196), Whereabouts::Spilled);
    assert_eq!(at(0.321, 0.194), Whereabouts::Escaped);
    assert_eq!(at(-0.021, 0.196), Whereabouts::Spilled);
    assert_eq!(at(0.25, 0.196), Whereabouts::Inside);
    // A domain: out of it is out.
    let c = case_in(
        &d,
        3,
        0.01,
        &format!("{g}[geometry.domain]\nmin = [-0.1, -0.1, -0.1]\nmax = [0.5, 0.5, 0.5]\n"),
    )
    .unwrap();
    let b = Bounds::<3>::of_case(&c);
    let at = |x: f64, y: f64, z: f64| b.locate(&nalgebra::Vector3::new(x, y, z));
    assert_eq!(at(-0.05, 0.05, 0.05), Whereabouts::Inside);
    assert_eq!(at(0.6, 0.05, 0.05), Whereabouts::Escaped);
    assert_eq!(at(0.05, 0.6, 0.05), Whereabouts::Escaped);
    // A domain that cuts the particles off is refused.
    let e = case_in(
        &d,
        3,
        0.01,
        &format!("{g}[geometry.domain]\nmin = [0, 0, 0]\nmax = [0.5, 0.5, 0.5]\n"),
    )
    .unwrap_err();
    assert!(
        e.contains("geometry.domain") && e.contains("every particle"),
        "{e}"
    );
}

#[test]
fn mps_check_prints_each_parts_particles() {
    let o = mps(&["check", "cases/dam_break_obstacle_2d.toml"]);
    let out = text(&o);
    assert!(o.status.success(), "{out}");
    assert!(
        out.contains("part obstacle (wall box): 0 fluid, 36 wall, 0 dummy"),
        "{out}"
    );
    assert!(out.contains("tank (fluid block): 1458 fluid"), "{out}");
}

/// `mps check` on the case `geometry` (in `dir`): refused with status 2; the message.
fn refused(dir: &Path, dimension: usize, geometry: &str) -> String {
    let text_ = format!(
        "[case]\ndimension = {dimension}\n[numerics]\nl0 = 0.01\n[run]\nend_time = 0.1\n\
         [geometry]\n{geometry}\n"
    );
    let file = dir.join("bad.toml");
    std::fs::write(&file, text_).unwrap();
    let o = mps(&["check", file.to_str().unwrap()]);
    let out = text(&o);
    assert_eq!(o.status.code(), Some(2), "{out}");
    assert!(!out.contains("panicked"), "{out}");
    out
}

#[test]
fn every_bad_geometry_is_a_case_error_naming_the_key() {
    let d = dir("errors");
    let mesh = |file: &str| {
        format!(
            "tank = [0.3, 0.2, 0.1]\nfluid = [0.1, 0.1, 0.1]\n[[geometry.parts]]\nkind = \
             \"wall\"\nshape = \"mesh\"\nfile = \"{file}\"\n"
        )
    };
    let cube = box_mesh([0.15, 0.0, 0.0], [0.2, 0.05, 0.05]);
    let mut open = cube.clone();
    open.pop();
    let mut twisted = cube.clone();
    twisted[3].swap(1, 2);
    let inward: Vec<Tri> = cube
        .iter()
        .map(|t| {
            let mut t = *t;
            t.swap(1, 2);
            t
        })
        .collect();
    write_stl_binary(&d.join("open.stl"), &open);
    write_obj(&d.join("twisted.obj"), &twisted);
    write_stl_ascii(&d.join("inward.stl"), &inward);
    std::fs::write(d.join("garbage.stl"), b"solid x\nfacet normal oops\n").unwrap();
    std::fs::write(d.join("empty.obj"), b"# nothing\n").unwrap();
    std::fs::write(d.join("cube.ply"), b"ply\n").unwrap();
    // A mesh too fine for its lattice: 2,400 triangles over 1.03e6 cells.
    write_stl_binary(&d.join("fine.stl"), &sphere_mesh([0.5, 0.5, 0.5], 0.5, 25));
    let e = refused(
        &d,
        3,
        "[[geometry.parts]]\nkind = \"fluid\"\nshape = \"mesh\"\nfile = \"fine.stl\"",
    );
    assert!(
        e.contains("geometry.parts[0].file") && e.contains("coarsen the mesh"),
        "{e}"
    );
    for (file, says) in [
        ("missing.stl", "cannot be opened"),
        ("garbage.stl", "not a readable STL file"),
        ("empty.obj", "holds no triangles"),
        ("cube.ply", "neither the extension .stl"),
        ("open.stl", "is not closed"),
        ("twisted.obj", "not consistently oriented"),
        ("inward.stl", "wrongly oriented"),
    ] {
        let e = refused(&d, 3, &mesh(file));
        println!("{file}: {e}");
        assert!(e.contains("geometry.parts[0].file"), "{file}: {e}");
        assert!(
            e.contains(&*d.join(file).to_string_lossy()),
            "{file}: names the mesh: {e}"
        );
        assert!(e.contains(says), "{file}: {e}");
    }
    let part = |body: &str| format!("tank = [0.3, 0.2]\n[[geometry.parts]]\n{body}\n");
    for (dim, g, key, says) in [
        (2, part("shape = \"box\"\norigin = [0, 0]\nsize = [0.1, 0.1]"), "geometry.parts[0].kind", "missing"),
        (2, part("kind = \"fluid\"\norigin = [0, 0]"), "geometry.parts[0].shape", "missing"),
        (2, part("kind = \"fluid\"\nshape = \"sphere\""), "geometry.parts[0].shape", "\"polygon\""),
        (2, part("kind = \"fluid\"\nshape = \"box\"\norigin = [0, 0]\nsize = [0.1, 0.1]\nradius = 1"), "geometry.parts[0].radius", "no key of a box"),
        (2, part("kind = \"wall\"\nshape = \"box\"\norigin = [0, 0]\nsize = [0.1, 0.1]\nvelocity = [1, 0]"), "geometry.parts[0].velocity", "fluid parts only"),
        (2, part("kind = \"fluid\"\nshape = \"box\"\norigin = [0, 0]\nsize = [0.1, 0.1]\nside = \"inside\""), "geometry.parts[0].side", "wall parts only"),
        (2, part("kind = \"fluid\"\nshape = \"box\"\norigin = [0, 0]\nsize = [0.1, -0.1]"), "geometry.parts[0].size", "each > 0"),
        (2, part("kind = \"fluid\"\nshape = \"cylinder\""), "geometry.parts[0].shape", "a shape of a 2D case"),
        (2, part("kind = \"fluid\"\nshape = \"mesh\"\nfile = \"a.stl\""), "geometry.parts[0].shape", "a shape of a 2D case"),
        (2, part("kind = \"fluid\"\nshape = \"circle\"\ncentre = [0.1, 0.1]"), "geometry.parts[0].radius", "missing"),
        (2, part("kind = \"fluid\"\nshape = \"polygon\"\nvertices = [[0, 0], [0.1, 0]]"), "geometry.parts[0].vertices", "at least 3 vertices"),
        (2, part("kind = \"fluid\"\nshape = \"polygon\"\nvertices = [[0, 0], [0.1, 0], [0.2, 0]]"), "geometry.parts[0].vertices", "enclosing an area"),
        (2, part("kind = \"fluid\"\nshape = \"polygon\"\nvertices = [[0, 0], [0.1], [0.2, 0.1]]"), "geometry.parts[0].vertices", "2 numbers"),
        // Fluid only where a wall is: none left.
        (2, part("kind = \"fluid\"\nshape = \"box\"\norigin = [0.1, -0.02]\nsize = [0.1, 0.02]"), "geometry.parts[0]", "at least one fluid particle"),
        // Too small to hold a cell centre.
        (2, part("kind = \"fluid\"\nshape = \"circle\"\ncentre = [0.1, 0.1]\nradius = 0.001"), "geometry.parts[0]", "none of the lattice's cell centres"),
        (2, part("name = \"a\"\nkind = \"fluid\"\nshape = \"circle\"\ncentre = [0.1, 0.1]\nradius = 0.05\n[[geometry.parts]]\nname = \"a\"\nkind = \"fluid\"\nshape = \"circle\"\ncentre = [0.2, 0.1]\nradius = 0.05"), "geometry.parts[1].name", "no other part"),
        (3, "[[geometry.parts]]\nkind = \"fluid\"\nshape = \"cylinder\"\ncentre = [0, 0, 0]\nradius = 0.1\naxis = \"w\"\nlength = 0.1".into(), "geometry.parts[0].axis", "\"x\", \"y\", \"z\""),
        (3, "[[geometry.parts]]\nkind = \"fluid\"\nshape = \"circle\"".into(), "geometry.parts[0].shape", "a shape of a 3D case"),
        (2, "fluid = [0.1, 0.1]\n[[geometry.parts]]\nkind = \"fluid\"\nshape = \"circle\"\ncentre = [0.1, 0.1]\nradius = 0.05".into(), "geometry.fluid", "give `geometry.tank` too"),
        (2, "[[geometry.parts]]\nkind = \"wall\"\nshape = \"circle\"\ncentre = [0.1, 0.1]\nradius = 0.05".into(), "geometry.parts", "at least one is fluid"),
        (2, part("kind = \"fluid\"\nshape = \"circle\"\ncentre = [0.1, 0.1]\nradius = 0.05\n[geometry.domain]\nmin = [0, 0]\nmax = [0, 1]"), "geometry.domain.max", "above"),
        (2, part("kind = \"fluid\"\nshape = \"circle\"\ncentre = [0.1, 0.1]\nradius = 1e5"), "geometry.parts", "at most 4e8 cells"),
    ] {
        let e = refused(&d, dim, &g);
        println!("{key}: {e}");
        assert!(e.contains(&format!("`{key}`")), "{key}: {e}");
        assert!(e.contains(says), "{key}: {says}: {e}");
        assert!(e.contains("bad.toml"), "{key}: names the case file: {e}");
    }
}

#[test]
fn a_gauge_reads_the_height_of_the_water_on_its_line() {
    let d = dir("gauges");
    let file = d.join("case.toml");
    std::fs::write(
        &file,
        "[case]\ndimension = 2\n[numerics]\nl0 = 0.01\n[run]\nend_time = 0.1\n[geometry]\n\
         tank = [0.3, 0.3]\nfluid = [0.1, 0.2]\n[[geometry.parts]]\nkind = \"fluid\"\nshape = \
         \"box\"\norigin = [0.1, 0.0]\nsize = [0.1, 0.05]\n[[geometry.parts]]\nname = \"splash\"\n\
         kind = \"fluid\"\nshape = \"box\"\norigin = [0.0, 0.25]\nsize = [0.1, 0.02]\n\
         [[geometry.parts]]\nname = \"jet\"\nkind = \"fluid\"\nshape = \"box\"\n\
         origin = [0.2, 0.15]\nsize = [0.1, 0.02]\n[[gauges]]\nname = \"column\"\n\
         position = [0.05]\n[[gauges]]\nposition = [0.15]\n[[gauges]]\nposition = [0.25]\n",
    )
    .unwrap();
    let case = Case::from_file(&file).unwrap();
    assert_eq!(case.gauges[1].name, "gauge2");
    let mut sim = mps::step::Simulation::<2>::new(&case);
    let h = mps::run::gauges::Gauges::of_case(&case).heights(&mut sim);
    assert_eq!(h.len(), 3);
    assert!(
        (h[0] - 0.2).abs() < 1e-12 && (h[1] - 0.05).abs() < 1e-12,
        "{h:?}"
    );
    assert_eq!(h[2], 0.0, "only water in the air on the third line");
    // Every other key is refused as for probes.
    let e = case_in(
        &d,
        2,
        0.01,
        "tank = [0.3, 0.3]\nfluid = [0.1, 0.2]\n[[gauges]]\nposition = [0.1, 0.2]",
    )
    .unwrap_err();
    assert!(
        e.contains("gauges[0].position") && e.contains("1 number"),
        "{e}"
    );
}

#[test]
fn a_case_of_parts_reads_back_from_its_resolved_file() {
    // `case.toml` of a run, which `--resume` reads: every part, the mesh by its absolute path.
    let d = dir("resolved");
    write_obj(
        &d.join("ball.obj"),
        &sphere_mesh([0.1, 0.05, 0.05], 0.03, 12),
    );
    let c = case_in(
        &d,
        3,
        0.01,
        "tank = [0.3, 0.2, 0.1]\nfluid = [0.1, 0.1, 0.1]\n[[geometry.parts]]\nkind = \"wall\"\n\
         shape = \"mesh\"\nfile = \"ball.obj\"\nscale = 1.0\n[[geometry.parts]]\nkind = \"fluid\"\n\
         shape = \"cylinder\"\ncentre = [0.25, 0.05, 0.05]\nradius = 0.02\naxis = \"z\"\nlength = \
         0.1\nvelocity = [0, -1, 0]\n[geometry.domain]\nmin = [-1, -1, -1]\nmax = [1, 1, 1]\n\
         [[gauges]]\nposition = [0.2, 0.05]\n",
    )
    .unwrap();
    let elsewhere = fresh_dir("geometry", "resolved-elsewhere").join("case.toml");
    let back = Case::from_toml(&c.to_toml(), &elsewhere).unwrap();
    assert_eq!(back.geometry, c.geometry);
    assert_eq!(back.gauges, c.gauges);
    for file in [
        "cases/spheric_test2_3d.toml",
        "cases/dam_break_obstacle_2d.toml",
    ] {
        let c = Case::from_file(file.as_ref()).unwrap();
        let back = Case::from_toml(&c.to_toml(), &elsewhere).unwrap();
        assert_eq!(back.geometry, c.geometry, "{file}");
    }
}

#[test]
fn a_resumed_run_continues_its_gauges_without_a_seam() {
    let d = dir("gauges-resume");
    let case = d.join("gauged.toml");
    std::fs::write(
        &case,
        // A small dam break of its own (the PPE at its defaults): 10 x 20 particles.
        "[case]\ndimension = 2\n[geometry]\ntank = [0.8, 0.6]\nfluid = [0.2, 0.4]\n[numerics]\n\
         l0 = 0.02\n[run]\nend_time = 0.2\noutput_interval = 0.02\n[[gauges]]\nname = \
         \"column\"\nposition = [0.1]\n[[gauges]]\nposition = [0.5]\n",
    )
    .unwrap();
    let run = |out: &Path, end: &str, resume: bool| {
        let o = if resume {
            mps(&[
                "run",
                "--resume",
                out.to_str().unwrap(),
                "--end-time",
                end,
                "-q",
            ])
        } else {
            let case = case.to_str().unwrap();
            mps(&[
                "run",
                case,
                "--out",
                out.to_str().unwrap(),
                "--end-time",
                end,
                "-q",
            ])
        };
        assert!(o.status.success(), "{}", text(&o));
    };
    let (whole, parts) = (d.join("whole"), d.join("parts"));
    run(&whole, "0.1", false);
    run(&parts, "0.05", false);
    run(&parts, "0.1", true);
    let a = std::fs::read_to_string(whole.join("gauges.csv")).unwrap();
    let b = std::fs::read_to_string(parts.join("gauges.csv")).unwrap();
    assert!(a.starts_with("time,column,gauge2\n"), "{a}");
    assert_eq!(a, b, "the resumed gauges.csv is the unbroken one's");
    // At the first step the column stands 0.4 m high, and x = 0.5 m is dry.
    let first: Vec<f64> = a
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    assert!(
        (first[1] - 0.4).abs() < 0.02 && first[2] == 0.0,
        "{first:?}"
    );
}

#[test]
fn a_tank_from_an_stl_box_reaches_the_hydrostatic_pressure_bound() {
    // A closed STL box holding still water 10 spacings deep, run to rest: the bound of the
    // rectangular tank (hydrostatic_pressure_is_reached in tests/dam_break.rs). Below its lid
    // the STL tank is the rectangular 3D tank particle for particle (the test above), so this
    // run is that tank's too.
    let d = dir("stl-hydrostatic");
    let (h, l0) = (0.2, 0.02);
    write_stl_binary(&d.join("tank.stl"), &box_mesh([0.0; 3], [0.2, 0.3, 0.2]));
    let file = d.join("case.toml");
    std::fs::write(
        &file,
        format!(
            "[case]\nname = \"stl_hydrostatic\"\ndimension = 3\n\
         [[geometry.parts]]\nkind = \"wall\"\nshape = \"mesh\"\nfile = \"tank.stl\"\n\
         side = \"inside\"\n\
         [[geometry.parts]]\nkind = \"fluid\"\nshape = \"box\"\norigin = [0, 0, 0]\n\
         size = [0.2, 0.2, 0.2]\n\
         [physics]\ngravity = [0.0, -9.81, 0.0]\n\
         [numerics]\nmethod = \"stabilised\"\nl0 = {l0}\ncourant = 0.1\ndt_max = 5.0e-4\n\
         [run]\nend_time = 1.0\noutput_interval = 0.01\n"
        ),
    )
    .unwrap();
    let out = run_beside(&file);
    let (ratio, frames) = common::hydrostatic_ratio(&out, h, 0.5);
    assert!(frames >= 40, "{frames} frames");
    println!("STL tank: mean pressure / ρg(h − y), last 0.5 s, lower half: {ratio:.4}");
    // The rectangular tank's tolerance, from this tank's own depth: where MPS puts the free
    // surface is uncertain by half a spacing, which moves this ratio by (2/3) l0/h (3.3% there,
    // 20 spacings deep; 6.7% here, 10 deep), and 2.5% for the scatter. With the scan's surface
    // the whole top layer is at p = 0 (11% of the fluid), and the ratio is 0.924.
    assert!(
        (ratio - 1.0).abs() < common::surface_offset_share(l0, h) + 0.025,
        "ratio {ratio}"
    );
}
