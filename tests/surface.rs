//! Acceptance tests of the free-surface pipeline (marching cubes, colour field, writers).

use mps::surface::{
    colour_field, marching_cubes, reconstruct, render_povray, write_ply, write_povray_mesh,
    write_povray_scene, write_vtp, Mesh, SceneSettings, SparseGrid, SurfaceError, SurfaceParams,
    UpAxis,
};
use std::f64::consts::PI;
use std::path::PathBuf;

mod common;

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mps-surface-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn assert_closed(m: &Mesh, what: &str) {
    let r = m.edge_report();
    assert!(r.is_closed_oriented(), "{what}: {r:?}");
    assert!(!m.is_empty(), "{what}: empty mesh");
}

/// Sphere of radius R = 1 sampled at h = R/20, centre off the grid's symmetry planes and on a
/// block boundary (point 16 is the first of the second block).
#[test]
fn sphere_is_watertight_with_right_volume_and_area() {
    let (r, h) = (1.0, 0.05);
    let c = [0.013, -0.021, 0.007];
    let origin = [-1.6 + c[0], -1.6 + c[1], -1.6 + c[2]];
    let g = SparseGrid::from_fn(origin, h, [65; 3], -1.0, |p| {
        let d = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
        r - (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
    });
    let m = marching_cubes(&g, 0.0).unwrap();
    assert_closed(&m, "sphere");
    assert_eq!(m.euler_characteristic(), 2);
    let v = m.volume();
    let v_exact = 4.0 / 3.0 * PI * r * r * r;
    assert!(v > 0.0, "outward triangles give a positive volume, got {v}");
    assert!((v / v_exact - 1.0).abs() < 0.01, "volume {v} vs {v_exact}");
    let a_exact = 4.0 * PI * r * r;
    assert!(
        (m.area() / a_exact - 1.0).abs() < 0.02,
        "area {} vs {a_exact}",
        m.area()
    );
    // Normals: unit, and outward (radial) within a few degrees.
    for (p, n) in m.vertices.iter().zip(&m.normals) {
        let d = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let dot = (d[0] * n[0] + d[1] * n[1] + d[2] * n[2]) / len;
        assert!(dot > 0.99, "normal {n:?} at {p:?}");
        assert!(((n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt() - 1.0).abs() < 1e-9);
        assert!(
            (len - r).abs() < 0.2 * h * h,
            "vertex {p:?} off the sphere by {}",
            len - r
        );
    }
}

#[test]
fn torus_has_euler_characteristic_zero() {
    let (big, small, h) = (1.0, 0.35, 0.05);
    let g = SparseGrid::from_fn([-1.6, -1.6, -0.6], h, [65, 65, 25], -1.0, |p| {
        let q = (p[0] * p[0] + p[1] * p[1]).sqrt() - big;
        small - (q * q + p[2] * p[2]).sqrt()
    });
    let m = marching_cubes(&g, 0.0).unwrap();
    assert_closed(&m, "torus");
    assert_eq!(m.euler_characteristic(), 0);
    let v_exact = 2.0 * PI * PI * big * small * small;
    assert!(
        (m.volume() / v_exact - 1.0).abs() < 0.01,
        "torus volume {}",
        m.volume()
    );
}

/// Every cube case alone in a grid of outside padding, with uneven corner values, and placed
/// both inside a block and across the block boundary (corners at points 15 and 16).
#[test]
fn all_256_cube_cases_give_closed_oriented_surfaces() {
    for start in [1usize, 15] {
        let n = start + 3;
        for case in 0..256usize {
            let mut v = vec![0.0; n * n * n];
            for corner in 0..8 {
                let o = [corner & 1, (corner >> 1) & 1, (corner >> 2) & 1];
                let (x, y, z) = (start + o[0], start + o[1], start + o[2]);
                // inside values in (0.5, 1], outside in [0, 0.5): uneven to move the vertices
                let w = 0.05 * ((corner * 7 + case) % 9) as f64;
                v[(z * n + y) * n + x] = if case & (1 << corner) != 0 {
                    1.0 - w
                } else {
                    w
                };
            }
            let g = SparseGrid::from_dense([0.0; 3], 1.0, [n; 3], &v, 0.0);
            let m = marching_cubes(&g, 0.5).unwrap();
            if case == 0 {
                assert!(m.is_empty());
                continue;
            }
            let r = m.edge_report();
            assert!(r.is_closed_oriented(), "case {case} at {start}: {r:?}");
            assert!(
                m.volume() > 0.0,
                "case {case} at {start}: volume {}",
                m.volume()
            );
            // the inside corners are enclosed: volume between that of the corner tetrahedra and
            // that of the padded region around the cube
            assert!(m.volume() < 27.0, "case {case}");
        }
    }
}

/// White noise over 40³ points (3 blocks per axis, so every kind of block boundary is crossed):
/// thousands of ambiguous faces, yet a closed, consistently oriented surface whose Euler
/// characteristic is even (a sum of 2 − 2g over closed orientable components).
#[test]
fn random_field_gives_closed_oriented_surface() {
    let n = 40;
    let mut state = 0x2545_f491_4f6c_dd1d_u64;
    let v: Vec<f64> = (0..n * n * n)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        })
        .collect();
    let g = SparseGrid::from_dense([0.3, -0.2, 0.1], 0.1, [n; 3], &v, 0.0);
    for iso in [0.2, 0.8] {
        let m = marching_cubes(&g, iso).unwrap();
        assert_closed(&m, "noise");
        assert_eq!(m.euler_characteristic() % 2, 0, "iso {iso}");
    }
    let m = marching_cubes(&g, 0.5).unwrap();
    assert_closed(&m, "noise");
    assert_eq!(m.euler_characteristic() % 2, 0);
    assert!(m.volume() > 0.0);
    // about half the points are inside: the enclosed volume is near half the box
    let box_volume = (0.1 * (n - 1) as f64).powi(3);
    assert!(
        (m.volume() / box_volume - 0.5).abs() < 0.1,
        "{}",
        m.volume() / box_volume
    );
}

fn lattice(n: [usize; 3], l0: f64, offset: [f64; 3]) -> Vec<[f64; 3]> {
    let mut p = Vec::with_capacity(n[0] * n[1] * n[2]);
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                p.push([
                    offset[0] + i as f64 * l0,
                    offset[1] + j as f64 * l0,
                    offset[2] + k as f64 * l0,
                ]);
            }
        }
    }
    p
}

#[test]
fn particle_block_volume_matches_the_lattice() {
    let l0 = 0.01;
    let p = lattice([20, 20, 20], l0, [0.1013, -0.2031, 0.0507]);
    let m = reconstruct(&p, &SurfaceParams::for_l0(l0)).unwrap();
    assert_closed(&m, "block");
    assert_eq!(m.euler_characteristic(), 2);
    let v_exact = 8000.0 * l0 * l0 * l0;
    let v = m.volume();
    assert!(
        (v / v_exact - 1.0).abs() < 0.05,
        "block volume {v} vs {v_exact}"
    );
    // The surface lies about l0/2 outside the outer particle layer.
    let (lo, hi) = m.bounding_box().unwrap();
    for a in 0..3 {
        let (pmin, pmax) = (p[0][a], p[p.len() - 1][a]);
        assert!(
            (pmin - lo[a] - 0.5 * l0).abs() < 0.25 * l0,
            "axis {a}: {} vs {pmin}",
            lo[a]
        );
        assert!(
            (hi[a] - pmax - 0.5 * l0).abs() < 0.25 * l0,
            "axis {a}: {} vs {pmax}",
            hi[a]
        );
    }
}

#[test]
fn two_dimensional_slab_is_a_closed_solid() {
    let l0 = 0.01;
    let t = 0.1;
    let mut p = lattice([30, 20, 1], l0, [0.0, 0.0, 0.0]);
    p.iter_mut().for_each(|q| q[2] = 0.0);
    let m = reconstruct(&p, &SurfaceParams::for_l0(l0).with_slab(t)).unwrap();
    assert_closed(&m, "slab");
    assert_eq!(m.euler_characteristic(), 2);
    let v_exact = 600.0 * l0 * l0 * t;
    assert!(
        (m.volume() / v_exact - 1.0).abs() < 0.05,
        "slab volume {} vs {v_exact}",
        m.volume()
    );
    let (lo, hi) = m.bounding_box().unwrap();
    assert!((hi[2] - 0.5 * t).abs() < 0.01 * t && (lo[2] + 0.5 * t).abs() < 0.01 * t);
}

/// Two blobs 1000 l0 apart: only the blocks near them exist.
#[test]
fn grid_follows_particles_not_extent() {
    let l0 = 0.01;
    let mut p = lattice([6, 6, 6], l0, [0.0; 3]);
    p.extend(lattice([6, 6, 6], l0, [10.0, 10.0, 10.0]));
    let params = SurfaceParams::for_l0(l0);
    let g = colour_field(&p, &params).unwrap();
    // a 6-particle blob spans (5 + 8) l0 / h ≈ 26 points ⇒ at most 3 + 2 blocks per axis
    assert!(g.block_count() <= 2 * 64, "{} blocks", g.block_count());
    let m = marching_cubes(&g, params.iso_level).unwrap();
    assert_closed(&m, "two blobs");
    assert_eq!(m.euler_characteristic(), 4, "two spheres");
}

#[test]
fn bad_input_gives_clear_errors() {
    let params = SurfaceParams::for_l0(0.01);
    let e = reconstruct(&[], &params).unwrap_err();
    assert!(matches!(e, SurfaceError::NoParticles), "{e}");
    assert!(e.to_string().contains("no fluid particles"));

    let p = lattice([40, 40, 40], 0.01, [0.0; 3]);
    let small = SurfaceParams {
        memory_limit: 1 << 20,
        ..params.clone()
    };
    let e = reconstruct(&p, &small).unwrap_err();
    assert!(matches!(e, SurfaceError::GridTooLarge { .. }), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("memory cap of 1 MiB") && msg.contains("memory_limit"),
        "{msg}"
    );

    // a slab so thick its grid cannot fit: refused before anything is allocated
    let e = reconstruct(&[[0.0; 3]], &params.clone().with_slab(1e5)).unwrap_err();
    assert!(matches!(e, SurfaceError::GridTooLarge { .. }), "{e}");
    let e = reconstruct(&[[0.0; 3]], &params.clone().with_slab(1e300)).unwrap_err();
    assert!(e.to_string().contains("`slab_thickness` = 1e300"), "{e}");

    let e = reconstruct(&[[0.0, f64::NAN, 0.0]], &params).unwrap_err();
    assert!(
        matches!(e, SurfaceError::NonFinitePosition { index: 0, .. }),
        "{e}"
    );

    let e = reconstruct(&[[0.0; 3], [0.0, 0.0, 0.5]], &params.clone().with_slab(0.1)).unwrap_err();
    assert!(matches!(e, SurfaceError::NotPlanar { index: 1, .. }), "{e}");

    let e = reconstruct(&[[0.0; 3], [0.01, 0.0, 0.0]], &params).unwrap_err();
    assert!(
        matches!(e, SurfaceError::PlanarWithoutSlab { count: 2 }),
        "{e}"
    );
    assert!(e.to_string().contains("slab_thickness"), "{e}");

    let bad = SurfaceParams {
        spacing: -1.0,
        ..params.clone()
    };
    let e = reconstruct(&[[0.0; 3]], &bad).unwrap_err();
    assert!(e.to_string().contains("`spacing` = -1"), "{e}");
}

fn small_sphere() -> Mesh {
    let g = SparseGrid::from_fn([-1.5; 3], 0.25, [13; 3], -1.0, |p| {
        1.0 - (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt()
    });
    marching_cubes(&g, 0.0).unwrap()
}

fn base64_decode(s: &str) -> Vec<u8> {
    let val = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        b'/' => 63,
        _ => panic!("bad base64 {c}"),
    } as u32;
    let bytes: Vec<u8> = s.bytes().filter(|c| !c.is_ascii_whitespace()).collect();
    let mut out = Vec::new();
    for q in bytes.chunks(4) {
        let pad = q.iter().filter(|&&c| c == b'=').count();
        let n = q.iter().fold(0u32, |acc, &c| {
            (acc << 6) | if c == b'=' { 0 } else { val(c) }
        });
        out.extend_from_slice(&n.to_be_bytes()[1..4 - pad]);
    }
    out
}

#[test]
fn vtp_and_ply_round_trip() {
    let m = small_sphere();
    let dir = temp_dir("writers");
    let vtp = dir.join("s.vtp");
    write_vtp(&m, &vtp).unwrap();
    let text = std::fs::read_to_string(&vtp).unwrap();
    assert!(text.contains(&format!(
        "NumberOfPoints=\"{}\" NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"{}\"",
        m.vertices.len(),
        m.triangles.len()
    )));
    // Decode the Points array: UInt64 byte count, then Float64 triples equal to the vertices.
    let start = text.find("Name=\"Points\"").unwrap();
    let body = &text[start..];
    let body = &body[body.find('>').unwrap() + 1..body.find("</DataArray>").unwrap()];
    let raw = base64_decode(body);
    let n = u64::from_le_bytes(raw[..8].try_into().unwrap()) as usize;
    assert_eq!(n, m.vertices.len() * 24);
    let first: Vec<f64> = raw[8..32]
        .chunks(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
        .collect();
    assert_eq!(first, m.vertices[0].to_vec());

    let ply = dir.join("s.ply");
    write_ply(&m, &ply).unwrap();
    let bytes = std::fs::read(&ply).unwrap();
    let end = bytes
        .windows(11)
        .position(|w| w == b"end_header\n")
        .unwrap()
        + 11;
    let header = std::str::from_utf8(&bytes[..end]).unwrap();
    assert!(header.contains(&format!("element vertex {}", m.vertices.len())));
    assert_eq!(
        bytes.len() - end,
        m.vertices.len() * 24 + m.triangles.len() * 13
    );
    // no temporary files left behind
    let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
    assert_eq!(left.len(), 2);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// In the POV-Ray include, each face's numeric normal (left-handed coordinates) agrees with the
/// written vertex normals, and those are the world normals mapped by the reflection.
#[test]
fn povray_mesh_keeps_orientation() {
    let m = small_sphere();
    for up in [UpAxis::Y, UpAxis::Z] {
        let dir = temp_dir("pov-orient");
        let inc = dir.join("m.inc");
        write_povray_mesh(&m, &inc, up).unwrap();
        let text = std::fs::read_to_string(&inc).unwrap();
        let section = |name: &str| -> Vec<f64> {
            let s = &text[text.find(name).unwrap()..];
            let s = &s[s.find('{').unwrap() + 1..s.find('}').unwrap()];
            let s = &s[s.find(',').unwrap() + 1..];
            s.split(|c: char| c == '<' || c == '>' || c == ',' || c.is_whitespace())
                .filter(|t| !t.is_empty())
                .map(|t| t.parse().unwrap())
                .collect()
        };
        let (v, n, f) = (
            section("vertex_vectors"),
            section("normal_vectors"),
            section("face_indices"),
        );
        assert_eq!(v.len(), 3 * m.vertices.len());
        assert_eq!(f.len(), 3 * m.triangles.len());
        let pt = |i: usize| [v[3 * i], v[3 * i + 1], v[3 * i + 2]];
        for t in f.chunks(3) {
            let [a, b, c] = [t[0] as usize, t[1] as usize, t[2] as usize];
            let (pa, pb, pc) = (pt(a), pt(b), pt(c));
            let e1 = [pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]];
            let e2 = [pc[0] - pa[0], pc[1] - pa[1], pc[2] - pa[2]];
            let x = [
                e1[1] * e2[2] - e1[2] * e2[1],
                e1[2] * e2[0] - e1[0] * e2[2],
                e1[0] * e2[1] - e1[1] * e2[0],
            ];
            let na = [n[3 * a], n[3 * a + 1], n[3 * a + 2]];
            assert!(x[0] * na[0] + x[1] * na[1] + x[2] * na[2] > 0.0);
        }
        let w = up.to_pov(m.normals[0]);
        assert!(
            (n[0] - w[0]).abs() < 1e-6 && (n[1] - w[1]).abs() < 1e-6 && (n[2] - w[2]).abs() < 1e-6
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

fn povray_available() -> bool {
    std::process::Command::new("povray")
        .arg("--version")
        .output()
        .is_ok()
}

/// The initial water column of the paper's 2D dam break (0.25 m × 0.5 m in a 1 m × 0.6 m tank,
/// l0 = 0.01 m) extruded over 0.1 m, rendered by povray at 160 × 120.
#[test]
fn povray_renders_a_png_of_the_requested_size() {
    if !povray_available() {
        common::missing_tool("povray is not installed (Debian package `povray`)");
        return;
    }
    let l0 = 0.01;
    let mut p = lattice([25, 50, 1], l0, [0.5 * l0, 0.5 * l0, 0.0]);
    p.iter_mut().for_each(|q| q[2] = 0.0);
    let m = reconstruct(&p, &SurfaceParams::for_l0(l0).with_slab(0.1)).unwrap();
    let dir = temp_dir("render");
    write_povray_mesh(&m, &dir.join("frame_0000.inc"), UpAxis::Y).unwrap();
    let (w, h) = (160, 120);
    let s = SceneSettings::for_tank([0.0, 0.0, -0.05], [1.0, 0.6, 0.05], UpAxis::Y, w, h);
    let scene = dir.join("frame_0000.pov");
    write_povray_scene(&scene, "frame_0000.inc", &s).unwrap();
    let png = dir.join("out").join("frame.png");
    std::fs::create_dir_all(png.parent().unwrap()).unwrap();
    render_povray(&scene, &png, w, h).unwrap();
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    assert_eq!(&bytes[12..16], b"IHDR");
    let width = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let height = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    assert_eq!((width, height), (w, h));
    // POV-Ray's render date and time are dropped, so that a rerun writes the same bytes.
    assert!(!bytes.windows(12).any(|b| b == b"Render Date:"));
    assert!(!bytes.windows(4).any(|b| b == b"tIME"));
    assert!(
        bytes.windows(7).any(|b| b == b"POV-Ray"),
        "the Software chunk stays"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn missing_povray_names_the_debian_package() {
    let dir = temp_dir("render-missing");
    let scene = dir.join("s.pov");
    std::fs::write(&scene, "#version 3.7;\n").unwrap();
    let e = mps::surface::render_povray_using(
        std::ffi::OsStr::new("povray-not-installed-here"),
        &scene,
        &dir.join("s.png"),
        8,
        8,
    )
    .unwrap_err();
    assert!(matches!(e, SurfaceError::PovrayMissing), "{e}");
    assert!(e.to_string().contains("Debian package `povray`"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn povray_failure_is_reported() {
    if !povray_available() {
        common::missing_tool("povray is not installed (Debian package `povray`)");
        return;
    }
    let dir = temp_dir("render-bad");
    let scene = dir.join("bad.pov");
    std::fs::write(
        &scene,
        "#version 3.7;\nsphere { <0,0,0> 1 pigment { colr rgb 1 } }\n",
    )
    .unwrap();
    let e = render_povray(&scene, &dir.join("bad.png"), 8, 8).unwrap_err();
    assert!(matches!(e, SurfaceError::PovrayFailed { .. }), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
