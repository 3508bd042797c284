//! POV-Ray output: the mesh as a `mesh2` include, a scene that renders as it is, and a runner
//! for Debian's `povray`.
//!
//! POV-Ray is left-handed with y up. World coordinates (right-handed) are mapped by a
//! reflection `M` that puts the world's up axis on POV's y:
//! [`UpAxis::Y`]: `(x, y, z) ↦ (x, y, −z)`; [`UpAxis::Z`]: `(x, y, z) ↦ (x, z, y)`. A reflection
//! keeps the picture (not a mirror image) but flips the numeric cross product, so triangles are
//! written as `(a, c, b)`: POV's face normal `(c' − a') × (b' − a')` then equals the mapped
//! outward normal `M n`, agreeing with the `normal_vectors`.

use super::{Mesh, SurfaceError};
use crate::output::write_atomic;
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::Path;
use std::process::Command;

/// The identifier the include file declares (`#declare Fluid_Surface = mesh2 { … }`).
pub const MESH_NAME: &str = "Fluid_Surface";

/// Which world axis points up (against gravity).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UpAxis {
    /// y up (2D runs in the x–y plane).
    Y,
    /// z up (3D runs).
    Z,
}

impl UpAxis {
    /// Maps a world point or direction to POV-Ray coordinates.
    ///
    /// ```
    /// use mps::surface::UpAxis;
    /// assert_eq!(UpAxis::Y.to_pov([1.0, 2.0, 3.0]), [1.0, 2.0, -3.0]);
    /// assert_eq!(UpAxis::Z.to_pov([1.0, 2.0, 3.0]), [1.0, 3.0, 2.0]);
    /// ```
    pub fn to_pov(self, p: [f64; 3]) -> [f64; 3] {
        match self {
            UpAxis::Y => [p[0], p[1], -p[2]],
            UpAxis::Z => [p[0], p[2], p[1]],
        }
    }

    fn index(self) -> usize {
        match self {
            UpAxis::Y => 1,
            UpAxis::Z => 2,
        }
    }
}

fn vec3(s: &mut String, p: [f64; 3]) {
    let _ = write!(s, "<{},{},{}>", p[0] as f32, p[1] as f32, p[2] as f32);
}

/// Formats items in parallel chunks, `per_line` per line, separated by commas.
fn list<T: Sync>(items: &[T], f: impl Fn(&mut String, &T) + Sync) -> Vec<String> {
    items
        .par_chunks(4096)
        .enumerate()
        .map(|(ci, chunk)| {
            let mut s = String::with_capacity(chunk.len() * 40);
            for (k, it) in chunk.iter().enumerate() {
                if ci > 0 || k > 0 {
                    s.push(',');
                    if k % 4 == 0 {
                        s.push_str("\n    ");
                    }
                }
                f(&mut s, it);
            }
            s
        })
        .collect()
}

/// Writes `mesh` as a POV-Ray include declaring [`MESH_NAME`] as a `mesh2` (vertex_vectors,
/// normal_vectors, face_indices, `inside_vector` so it is a solid that can refract). An empty
/// mesh declares an empty, invisible object so the scene still renders. Written atomically.
pub fn write_povray_mesh(mesh: &Mesh, path: &Path, up: UpAxis) -> Result<(), SurfaceError> {
    let verts = list(&mesh.vertices, |s, v| vec3(s, up.to_pov(*v)));
    let norms = list(&mesh.normals, |s, v| vec3(s, up.to_pov(*v)));
    let faces = list(&mesh.triangles, |s, t| {
        let _ = write!(s, "<{},{},{}>", t[0], t[2], t[1]);
    });
    write_atomic(path, |w| {
        writeln!(
            w,
            "// Free surface of the fluid (marching cubes), written by mps."
        )?;
        writeln!(
            w,
            "// {} vertices, {} triangles; POV-Ray coordinates (left-handed, y up).",
            mesh.vertices.len(),
            mesh.triangles.len()
        )?;
        if mesh.is_empty() {
            return writeln!(
                w,
                "#declare {MESH_NAME} = sphere {{ <0,0,0>, 1e-6 no_image no_shadow no_reflection }}"
            );
        }
        writeln!(w, "#declare {MESH_NAME} = mesh2 {{")?;
        writeln!(w, "  vertex_vectors {{ {},\n    ", mesh.vertices.len())?;
        verts.iter().try_for_each(|s| w.write_all(s.as_bytes()))?;
        writeln!(
            w,
            "\n  }}\n  normal_vectors {{ {},\n    ",
            mesh.normals.len()
        )?;
        norms.iter().try_for_each(|s| w.write_all(s.as_bytes()))?;
        writeln!(
            w,
            "\n  }}\n  face_indices {{ {},\n    ",
            mesh.triangles.len()
        )?;
        faces.iter().try_for_each(|s| w.write_all(s.as_bytes()))?;
        writeln!(w, "\n  }}\n  inside_vector <0, 1, 0>\n}}")
    })
    .map_err(SurfaceError::from)
}

/// Camera, lights, materials and tank of a scene. Positions are world coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneSettings {
    /// Which world axis is up.
    pub up: UpAxis,
    /// Camera position.
    pub camera_location: [f64; 3],
    /// Point the camera looks at.
    pub look_at: [f64; 3],
    /// Horizontal field of view (degrees), in (0, 180).
    pub camera_angle: f64,
    /// White point lights.
    pub lights: Vec<[f64; 3]>,
    /// Water colour (rgb in 0..1).
    pub water_colour: [f64; 3],
    /// Fraction of light the water lets through, filtered by its colour (0..1).
    pub water_filter: f64,
    /// Water index of refraction.
    pub water_ior: f64,
    /// Tank inner box, drawn as a frame on a floor.
    pub tank_min: [f64; 3],
    /// Tank inner box, upper corner.
    pub tank_max: [f64; 3],
    /// Image size (pixels) (sets the aspect ratio; pass the same to [`render_povray`]).
    pub width: u32,
    /// Image height (pixels).
    pub height: u32,
    /// Sky colour (rgb).
    pub background: [f64; 3],
}

impl SceneSettings {
    /// A view of the tank `[min, max]` from the front and a little above, framed to fit an
    /// `width × height` image, with a key light and a fill light. "Front" is +z for
    /// [`UpAxis::Y`] (a 2D run in the x–y plane, seen from its +z side) and −y for [`UpAxis::Z`].
    pub fn for_tank(min: [f64; 3], max: [f64; 3], up: UpAxis, width: u32, height: u32) -> Self {
        let c = [0, 1, 2].map(|a| 0.5 * (min[a] + max[a]));
        let s = [0, 1, 2].map(|a| (max[a] - min[a]).abs());
        let u = up.index();
        let (depth, toward) = match up {
            UpAxis::Y => (2, 1.0),
            UpAxis::Z => (1, -1.0),
        };
        let angle: f64 = 40.0;
        let aspect = width.max(1) as f64 / height.max(1) as f64;
        let fit = s[0].max(s[u] * aspect).max(s[depth]) * 1.15;
        let dist = 0.5 * fit / (0.5 * angle).to_radians().tan() + 0.5 * s[depth];
        let mut cam = c;
        cam[depth] += toward * dist;
        cam[u] += 0.35 * dist;
        cam[0] += 0.15 * dist;
        let mut key = c;
        key[u] += 3.0 * s.iter().cloned().fold(0.0, f64::max) + dist;
        key[depth] += toward * dist;
        key[0] -= 0.5 * dist;
        let mut fill = cam;
        fill[0] += 0.5 * dist;
        SceneSettings {
            up,
            camera_location: cam,
            look_at: c,
            camera_angle: angle,
            lights: vec![key, fill],
            water_colour: [0.55, 0.75, 0.95],
            water_filter: 0.7,
            water_ior: 1.33,
            tank_min: min,
            tank_max: max,
            width,
            height,
            background: [0.85, 0.9, 1.0],
        }
    }

    fn validate(&self) -> Result<(), SurfaceError> {
        let bad = |name, value: f64, allowed| {
            Err(SurfaceError::InvalidParameter {
                name,
                value,
                allowed,
            })
        };
        if self.camera_angle.is_nan() || self.camera_angle <= 0.0 || self.camera_angle >= 180.0 {
            return bad("camera_angle", self.camera_angle, "degrees in (0, 180)");
        }
        if self.width == 0 || self.height == 0 {
            return bad(
                "width/height",
                self.width.min(self.height) as f64,
                "at least 1 pixel",
            );
        }
        if !(0.0..=1.0).contains(&self.water_filter) {
            return bad("water_filter", self.water_filter, "a fraction in [0, 1]");
        }
        if self.water_ior.is_nan() || self.water_ior < 1.0 {
            return bad("water_ior", self.water_ior, "an index of refraction ≥ 1");
        }
        let d = [0, 1, 2].map(|a| self.camera_location[a] - self.look_at[a]);
        if d.iter().all(|v| *v == 0.0) {
            return bad("camera_location", 0.0, "a point different from look_at");
        }
        Ok(())
    }
}

/// Writes a POV-Ray 3.7 scene that includes `include_name` (a [`write_povray_mesh`] file, found
/// relative to the scene's folder) and renders as it is: camera, lights, sky, a floor, the tank
/// frame and the water. Written atomically.
pub fn write_povray_scene(
    path: &Path,
    include_name: &str,
    settings: &SceneSettings,
) -> Result<(), SurfaceError> {
    settings.validate()?;
    let up = settings.up;
    let p = |v: [f64; 3]| {
        let mut s = String::new();
        vec3(&mut s, up.to_pov(v));
        s
    };
    let rgb = |c: [f64; 3]| format!("rgb <{},{},{}>", c[0], c[1], c[2]);
    let (lo, hi) = (settings.tank_min, settings.tank_max);
    let size = (0..3)
        .map(|a| (hi[a] - lo[a]).abs())
        .fold(0.0, f64::max)
        .max(1e-9);
    let radius = 0.004 * size;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "// Free-surface scene written by mps. Render in this folder (the include is found relative to\n// the working directory): povray +I<this file> +O<out>.png +W{} +H{} -D",
        settings.width, settings.height
    );
    let _ = writeln!(s, "#version 3.7;");
    let _ = writeln!(
        s,
        "global_settings {{ assumed_gamma 1.0 max_trace_level 12 }}"
    );
    let _ = writeln!(s, "#include \"{include_name}\"");
    let _ = writeln!(s, "background {{ {} }}", rgb(settings.background));
    let _ = writeln!(
        s,
        "camera {{\n  perspective\n  location {}\n  look_at {}\n  right x*{}/{}\n  up y\n  angle {}\n}}",
        p(settings.camera_location),
        p(settings.look_at),
        settings.width,
        settings.height,
        settings.camera_angle
    );
    for (k, l) in settings.lights.iter().enumerate() {
        let i = if k == 0 { 1.0 } else { 0.45 };
        let _ = writeln!(s, "light_source {{ {} color rgb {} }}", p(*l), i);
    }
    // Floor just below the tank bottom (the up coordinate of tank_min).
    let floor = {
        let mut f = lo;
        f[up.index()] = lo[up.index()].min(hi[up.index()]);
        up.to_pov(f)[1] - radius
    };
    let _ = writeln!(
        s,
        "plane {{ y, {floor} pigment {{ checker color rgb 0.75 color rgb 0.55 scale {} }} finish {{ diffuse 0.8 ambient 0.15 }} }}",
        0.1 * size
    );
    // Tank frame: its 12 edges as thin cylinders.
    let _ = writeln!(s, "union {{");
    for axis in 0..3 {
        for k in 0..4 {
            let (b, c) = ((axis + 1) % 3, (axis + 2) % 3);
            let mut a0 = lo;
            a0[b] = if k & 1 == 0 { lo[b] } else { hi[b] };
            a0[c] = if k & 2 == 0 { lo[c] } else { hi[c] };
            let mut a1 = a0;
            a1[axis] = hi[axis];
            if a0 != a1 {
                let _ = writeln!(s, "  cylinder {{ {}, {}, {radius} }}", p(a0), p(a1));
            }
        }
    }
    let _ = writeln!(
        s,
        "  pigment {{ color rgb 0.25 }} finish {{ specular 0.4 ambient 0.1 }}\n}}"
    );
    let c = settings.water_colour;
    let _ = writeln!(
        s,
        "object {{\n  {MESH_NAME}\n  pigment {{ color rgbf <{},{},{},{}> }}\n  finish {{ ambient 0.05 diffuse 0.25 specular 0.8 roughness 0.005 reflection {{ 0.05, 0.6 fresnel on }} conserve_energy }}\n  interior {{ ior {} }}\n}}",
        c[0], c[1], c[2], settings.water_filter, settings.water_ior
    );
    Ok(write_atomic(path, |w| w.write_all(s.as_bytes()))?)
}

/// Renders `scene` to `png` (`width × height`) with Debian's `povray`, run in the scene's folder
/// (Debian's povray only writes below the working directory and /tmp); the image is rendered to
/// a temporary name there and moved to `png`.
///
/// Errors: [`SurfaceError::PovrayMissing`] when `povray` is not installed (Debian package
/// `povray`), [`SurfaceError::PovrayFailed`] with povray's messages when it fails.
pub fn render_povray(
    scene: &Path,
    png: &Path,
    width: u32,
    height: u32,
) -> Result<(), SurfaceError> {
    render_povray_using(std::ffi::OsStr::new("povray"), scene, png, width, height)
}

/// [`render_povray`] with another POV-Ray executable (a name looked up on PATH, or a path).
pub fn render_povray_using(
    program: &std::ffi::OsStr,
    scene: &Path,
    png: &Path,
    width: u32,
    height: u32,
) -> Result<(), SurfaceError> {
    if width == 0 || height == 0 {
        return Err(SurfaceError::InvalidParameter {
            name: "width/height",
            value: width.min(height) as f64,
            allowed: "at least 1 pixel",
        });
    }
    let io = |source| SurfaceError::PovrayIo {
        scene: scene.to_path_buf(),
        source,
    };
    let dir = match scene.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    let name = scene
        .file_name()
        .ok_or_else(|| io(std::io::Error::other("the scene path has no file name")))?;
    let tmp = format!(
        ".{}.render{}.png",
        name.to_string_lossy(),
        std::process::id()
    );
    let out = Command::new(program)
        .current_dir(&dir)
        .arg(format!("+I{}", name.to_string_lossy()))
        .arg(format!("+O{tmp}"))
        .arg(format!("+W{width}"))
        .arg(format!("+H{height}"))
        .args(["-D", "+FN", "+A0.3", "-GA"])
        .output();
    let out = match out {
        Ok(o) => o,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(SurfaceError::PovrayMissing)
        }
        Err(e) => return Err(io(e)),
    };
    let tmp = dir.join(tmp);
    if !out.status.success() || !tmp.exists() {
        let _ = std::fs::remove_file(&tmp);
        let stderr = String::from_utf8_lossy(&out.stderr);
        let tail: Vec<&str> = stderr.lines().rev().take(15).collect();
        return Err(SurfaceError::PovrayFailed {
            scene: scene.to_path_buf(),
            status: out.status.to_string(),
            stderr: tail.into_iter().rev().collect::<Vec<_>>().join("\n"),
        });
    }
    // POV-Ray stamps the render's date and time into the image: without them the same scene
    // gives the same bytes, so a rerun (`make demo`) leaves the tracked renders unchanged.
    if let Some(clean) = std::fs::read(&tmp)
        .ok()
        .and_then(|b| without_render_date(&b))
    {
        std::fs::write(&tmp, clean).map_err(io)?;
    }
    if std::fs::rename(&tmp, png).is_err() {
        // another file system: copy, then remove the temporary image
        let r = std::fs::copy(&tmp, png);
        let _ = std::fs::remove_file(&tmp);
        r.map_err(|source| SurfaceError::Write {
            path: png.to_path_buf(),
            source,
        })?;
    }
    Ok(())
}

/// The PNG `png` without the chunks that date it: its time of last change (`tIME`) and the
/// text that carries a render date (POV-Ray's `Comment`: "Render Date: …", platform,
/// compiler); `None` when it has neither or is not a PNG. Chunks are dropped whole, so no
/// checksum changes.
///
/// ```
/// use mps::surface::povray::without_render_date;
/// let chunk = |kind: &[u8], data: &[u8]| {
///     let mut c = (data.len() as u32).to_be_bytes().to_vec();
///     c.extend_from_slice(kind);
///     c.extend_from_slice(data);
///     c.extend_from_slice(&[0; 4]); // the CRC, not checked here
///     c
/// };
/// let signature = b"\x89PNG\r\n\x1a\n".to_vec();
/// let (head, end) = (chunk(b"IHDR", &[0; 13]), chunk(b"IEND", b""));
/// let dated = chunk(b"tEXt", b"Comment\0Render Date: 2026-12-25 13:52:57Z\n");
/// let time = chunk(b"tIME", &[7, 234, 12, 25, 13, 52, 57]);
/// let software = chunk(b"tEXt", b"Software\0POV-Ray 3.7");
/// let png = [signature.clone(), head.clone(), time, software.clone(), dated, end.clone()].concat();
/// let clean = [signature, head, software, end].concat();
/// assert_eq!(without_render_date(&png), Some(clean.clone()));
/// assert_eq!(without_render_date(&clean), None);
/// assert_eq!(without_render_date(b"not a png"), None);
/// ```
pub fn without_render_date(png: &[u8]) -> Option<Vec<u8>> {
    const SIGNATURE: &[u8] = b"\x89PNG\r\n\x1a\n";
    let body = png.strip_prefix(SIGNATURE)?;
    let mut out = SIGNATURE.to_vec();
    let (mut at, mut dropped) = (0, false);
    while at < body.len() {
        let len = u32::from_be_bytes(body.get(at..at + 4)?.try_into().ok()?) as usize;
        let end = at.checked_add(12)?.checked_add(len)?;
        let chunk = body.get(at..end)?;
        let (kind, data) = (&chunk[4..8], &chunk[8..8 + len]);
        let dated = kind == b"tIME"
            || matches!(kind, b"tEXt" | b"iTXt") && data.windows(12).any(|w| w == b"Render Date:");
        if dated {
            dropped = true;
        } else {
            out.extend_from_slice(chunk);
        }
        at = end;
    }
    dropped.then_some(out)
}
