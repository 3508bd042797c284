//! `mps study paper` and `mps study solvers` in their reduced (`--quick`) form: every file is
//! written, the tables are complete, the figures have the size asked for and show something;
//! and their bad input.

mod common;

use common::{csv, mps, text};
use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::process::Output;

const W: u32 = 640;
const H: u32 = 480;
/// The still-water error of the quick study's median frame, at most: 0.053 is measured with
/// the reduction at its 1.5 l0 (a column 8 particles wide, 16 deep, whose pressure radius
/// holds two spacings), under 0.011 without it; the paper's method gives 1.2 to 3.5 at l0, or
/// its run fails.
const STILL_MEDIAN: f64 = 0.1;

fn dir(name: &str) -> PathBuf {
    common::fresh_dir("study", name)
}

/// `mps study paper --quick` into `d` at the test's figure size, with `extra` arguments.
fn quick_paper(d: &Path, extra: &[&str]) -> Output {
    let (w, h) = (W.to_string(), H.to_string());
    let mut a = vec!["study", "paper", "--quick", "--out", d.to_str().unwrap()];
    a.extend(["--width", &w, "--height", &h]);
    a.extend(extra);
    mps(&a)
}

/// Decodes a PNG; checks its size and that it is not blank: at least 2% of its pixels differ
/// from the background (white), in at least 8 colours.
fn check_png(path: &Path) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .unwrap_or_else(|e| panic!("{} is not a PNG: {e}", path.display()));
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(
        (info.width, info.height),
        (W, H),
        "{}: size {}×{}",
        path.display(),
        info.width,
        info.height
    );
    let channels = info.color_type.samples();
    let pixels: Vec<&[u8]> = buf[..info.buffer_size()].chunks(channels).collect();
    let background = pixels.iter().filter(|p| p[..3] == [255, 255, 255]).count();
    let drawn = pixels.len() - background;
    let colours: HashSet<&[u8]> = pixels.iter().map(|p| &p[..3]).collect();
    assert!(
        drawn as f64 > 0.02 * pixels.len() as f64 && colours.len() >= 8,
        "{} looks blank: {drawn} of {} pixels drawn, {} colours",
        path.display(),
        pixels.len(),
        colours.len()
    );
}

/// The rows of the first Markdown table after `heading`.
fn md_table(md: &str, heading: &str) -> Vec<Vec<String>> {
    let at = md.find(heading).unwrap_or_else(|| panic!("no `{heading}`"));
    md[at..]
        .lines()
        .skip_while(|l| !l.starts_with('|'))
        .take_while(|l| l.starts_with('|'))
        .skip(2)
        .map(|l| {
            l.trim_matches('|')
                .split('|')
                .map(|c| c.trim().to_owned())
                .collect()
        })
        .collect()
}

#[test]
fn the_quick_paper_study_writes_every_figure_and_a_complete_report() {
    let d = dir("paper");
    let o = quick_paper(&d, &[]);
    assert!(o.status.success(), "{}", text(&o));
    let variants = [
        "standard-no-reduction",
        "log-no-reduction",
        "kondo-koshizuka-no-reduction",
        "standard-reduction",
        "log-reduction",
        "kondo-koshizuka-reduction",
    ];
    let fig = d.join("figures");
    for v in variants {
        for t in ["0.25", "0.50"] {
            check_png(&fig.join(format!("snapshot_{v}_t{t}.png")));
        }
        check_png(&fig.join(format!("pressure_{v}.png")));
    }
    check_png(&fig.join("pressure_overlay.png"));
    check_png(&fig.join("front.png"));
    let povray = std::env::var_os("PATH")
        .is_some_and(|p| std::env::split_paths(&p).any(|d| d.join("povray").is_file()));
    if povray {
        for t in ["0.25", "0.50"] {
            check_png(&fig.join(format!("surface_t{t}.png")));
        }
    } else {
        common::missing_tool("povray is not installed: Fig. 11 not checked");
    }

    // The summary: one complete row per variant, every run finished, fronts measured.
    let (header, rows) = csv(&d.join("summary.csv"));
    assert_eq!(header.len(), 20);
    assert_eq!(rows.len(), 6);
    for (r, v) in rows.iter().zip(variants) {
        assert_eq!(r[0], v);
        assert_eq!(r[3], "finished", "{r:?}");
        for (h, c) in header.iter().zip(r) {
            assert!(!c.is_empty(), "{v}: `{h}` is empty");
        }
        let rms: f64 = r[6].parse().unwrap();
        let shifted: f64 = r[7].parse().unwrap();
        // Even the coarse runs follow Martin & Moyce to within half a column width, as run and
        // shifted (the stabilised runs without the reduction lag a little at this resolution,
        // so the shift need not help).
        assert!(
            rms < 0.5 && shifted < 0.5,
            "{v}: front RMS {rms}, shifted {shifted}"
        );
        let (mean, max): (f64, f64) = (r[17].parse().unwrap(), r[18].parse().unwrap());
        // The pressure field's measures: shares in percent, a distance of about l0.
        for k in [12, 13] {
            let share: f64 = r[k].parse().unwrap();
            assert!(
                (0.0..=100.0).contains(&share),
                "{v}: `{}` {share}",
                header[k]
            );
        }
        let nn: f64 = r[14].parse().unwrap();
        assert!(nn > 0.5 && nn < 1.5, "{v}: nearest neighbour {nn} l0");
        // Each variant in still water, with the case's recommended configuration: hydrostatic
        // in the median frame within STILL_MEDIAN (at the paper's resolution 0.004 to 0.029).
        let (median, worst): (f64, f64) = (r[15].parse().unwrap(), r[16].parse().unwrap());
        assert!(
            median <= STILL_MEDIAN && worst >= median,
            "{v}: still water {median} {worst}"
        );
        assert!(mean >= 1.0 && max >= mean, "{v}: KSP {mean} {max}");
    }
    // The histories on their 1 ms grid: time, then the case's three probes per variant, to the
    // end time.
    let (header, rows) = csv(&d.join("pressure_histories.csv"));
    assert_eq!(header.len(), 1 + 3 * 6);
    assert_eq!(rows.len(), 501);
    let (header, rows) = csv(&d.join("front.csv"));
    assert_eq!(header.len(), 2 + 6);
    assert!(rows.iter().skip(1).all(|r| r.iter().all(|c| !c.is_empty())));

    // The report: its table complete, every figure it links there, the conclusions weighed.
    let md = std::fs::read_to_string(d.join("report.md")).unwrap();
    let table = md_table(&md, "## The six variants");
    assert_eq!(table.len(), 6);
    for r in &table {
        assert_eq!(r.len(), 16, "{r:?}");
        assert!(r.iter().all(|c| !c.is_empty() && c != "–"), "{r:?}");
    }
    for link in md.split("](").skip(1) {
        let target = &link[..link.find(')').unwrap()];
        assert!(
            d.join(target).is_file(),
            "the report links {target}, not there"
        );
    }
    for k in 1..=5 {
        let line = md
            .lines()
            .find(|l| l.starts_with(&format!("{k}. *")))
            .unwrap_or_else(|| panic!("conclusion ({k}) is not weighed"));
        assert!(
            [
                "Supported",
                "Mostly supported",
                "Mostly not supported",
                "Not supported",
                "judgement",
                "Not assessed"
            ]
            .iter()
            .any(|v| line.contains(v)),
            "{line}"
        );
    }

    // Another study into the same folder is refused (nothing overwritten)...
    let before = std::fs::read(d.join("report.md")).unwrap();
    let o = quick_paper(&d, &[]);
    assert!(!o.status.success());
    assert!(text(&o).contains("--overwrite"), "{}", text(&o));
    assert_eq!(std::fs::read(d.join("report.md")).unwrap(), before);
    // ...and --no-run redoes the analysis from the runs there, to the same table.
    let o = quick_paper(&d, &["--no-run"]);
    assert!(o.status.success(), "{}", text(&o));
    let again = std::fs::read_to_string(d.join("report.md")).unwrap();
    assert_eq!(md_table(&again, "## The six variants"), table);
}

#[test]
fn the_quick_solver_study_tabulates_every_solver_and_reports_a_failure() {
    let d = dir("solvers");
    let mut args = vec![
        "study",
        "solvers",
        "cases/dam_break_paper.toml",
        "--quick",
        "--out",
        d.to_str().unwrap(),
        "--width",
        "640",
        "--height",
        "480",
    ];
    let solvers = [
        "-ksp_type cg -pc_type icc",
        "-ksp_type cg -pc_type hypre",
        "-ksp_type cg -pc_type gamg",
        "-ksp_type cg -pc_type jacobi",
        "-ksp_type gmres -pc_type ilu",
        // Two iterations are not enough: this one must fail, with PETSc's reason.
        "-ksp_type cg -pc_type jacobi -ksp_max_it 2",
    ];
    for s in &solvers {
        args.extend(["--solver", s]);
    }
    let o = mps(&args);
    assert!(o.status.success(), "{}", text(&o));
    for f in ["iterations.png", "time_per_step.png", "wall_per_step.png"] {
        check_png(&d.join("figures").join(f));
    }
    let (header, rows) = csv(&d.join("results.csv"));
    assert_eq!(header.len(), 14);
    // Two resolutions (1.5 l0 and l0), every solver at each.
    assert_eq!(rows.len(), 2 * solvers.len());
    let unknowns = |r: &Vec<String>| r[3].parse::<f64>().unwrap();
    for r in &rows {
        let failing = r[1].contains("-ksp_max_it 2");
        if failing {
            assert_eq!(r[12], "failed", "{r:?}");
            assert!(r[13].contains("DIVERGED_ITS"), "{r:?}");
        } else {
            assert_eq!(r[12], "ok", "{r:?}");
            assert_eq!(r[4], "10", "{r:?}: steps");
            for (h, c) in header.iter().zip(r).take(12) {
                assert!(!c.is_empty(), "{r:?}: `{h}` is empty");
            }
        }
    }
    // The finer resolution has about (1.5)² as many unknowns, and every preconditioner but
    // AMG needs more iterations there.
    let coarse = &rows[..solvers.len()];
    let fine = &rows[solvers.len()..];
    let ratio = unknowns(&fine[0]) / unknowns(&coarse[0]);
    assert!((1.8..2.6).contains(&ratio), "unknowns ratio {ratio}");
    let its = |r: &Vec<String>| r[5].parse::<f64>().unwrap();
    for k in [0, 3, 4] {
        assert!(
            its(&fine[k]) > its(&coarse[k]),
            "{:?} {:?}",
            fine[k],
            coarse[k]
        );
    }
    // BoomerAMG needs the fewest iterations, plain Jacobi the most (of those that converge).
    for r in [coarse, fine] {
        let ok: Vec<f64> = r[..5].iter().map(its).collect();
        assert!(
            ok[1] < ok.iter().copied().fold(f64::MAX, f64::min) + 1e-9,
            "{ok:?}"
        );
        assert!(
            ok[3] >= ok.iter().copied().fold(0.0, f64::max) - 1e-9,
            "{ok:?}"
        );
    }
    let md = std::fs::read_to_string(d.join("results.md")).unwrap();
    for heading in ["## l0 = 0.018 m", "## l0 = 0.012 m"] {
        let t = md_table(&md, heading);
        assert_eq!(t.len(), solvers.len(), "{heading}");
        assert!(t
            .iter()
            .all(|r| r.len() == 11 && r.iter().all(|c| !c.is_empty())));
        assert!(t[5][10].starts_with("failed") && t[5][10].contains("DIVERGED_ITS"));
    }
}

#[test]
fn bad_study_options_are_refused_before_anything_runs() {
    let d = dir("bad");
    for (args, needle) in [
        (
            vec!["--solver", "cg icc"],
            "--solver `cg icc`: PETSc options, each starting with `-`",
        ),
        (vec!["--resolutions", "l0,l0/0"], "--resolutions `l0/0`"),
        (vec!["--resolutions", "fine"], "--resolutions `fine`"),
        (vec!["--start-time=-1"], "--start-time `-1`"),
    ] {
        let mut a = vec![
            "study",
            "solvers",
            "cases/dam_break_paper.toml",
            "--out",
            d.to_str().unwrap(),
        ];
        a.extend(args.iter().copied());
        let o = mps(&a);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
        assert!(text(&o).contains(needle), "{args:?}: {}", text(&o));
        assert!(!d.exists(), "{args:?}: the study folder was made");
    }
    let o = mps(&[
        "study",
        "paper",
        "--case",
        "cases/nonexistent.toml",
        "--out",
        d.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("cases/nonexistent.toml"), "{}", text(&o));
    let o = mps(&[
        "study",
        "paper",
        "--case",
        "cases/dam_break_3d.toml",
        "--out",
        d.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(!d.exists());
}
