//! `meshcolors-conformance`: runs every available backend on every scene, prints a table,
//! writes PNGs, `index.html` and `results.json`, and exits non-zero on any failure.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use meshcolors::Resolution;
use meshcolors_conformance::{
    HarnessError, RunOptions, Scene, backends, bake_report, obj, output, report, required_backends,
    run, scene, selftest,
};

/// Conformance suite for mesh colors backends.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Args {
    /// Only this scene (one of the canonical scenes; with --obj, the OBJ's scene).
    #[arg(long)]
    scene: Option<String>,
    /// Only this backend (e.g. cpu, cpu-raster).
    #[arg(long)]
    backend: Option<String>,
    /// Run on this OBJ file instead of the canonical scenes.
    #[arg(long)]
    obj: Option<PathBuf>,
    /// Per-face resolution for --obj (a power of two, 1..8192; default 8). Only with --obj.
    #[arg(long, requires = "obj")]
    resolution: Option<u32>,
    /// Output folder (default: $CARGO_TARGET_DIR/conformance, else target/conformance in the
    /// workspace it was built in, else ./meshcolors-conformance for an installed binary;
    /// the self-test's default is its `self-test` subfolder).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Check that the harness fails deliberately wrong samplers, instead of the normal run.
    #[arg(long)]
    self_test: bool,
    /// List the scenes and backends (with their availability) and exit.
    #[arg(long)]
    list: bool,
    /// Calibrate every available GPU backend's hardware path per texel format (probes sampled
    /// through the device, matched against the modelled texture-unit rules), print the rule
    /// found for each, and exit; fails when one matches no rule.
    #[arg(long)]
    calibrate: bool,
    /// No progress lines on stderr.
    #[arg(long, short)]
    quiet: bool,
    /// Leave out the bake report (textured models baked and compared; it runs in the default
    /// run only, without --scene, --backend or --obj).
    #[arg(long)]
    no_bake: bool,
    /// Run only the bake report (no scenes, no backends).
    #[arg(long, conflicts_with_all = ["no_bake", "scene", "backend", "obj", "self_test"])]
    bake_only: bool,
}

/// The resolution of an OBJ scene when `--resolution` is not given.
const DEFAULT_OBJ_RESOLUTION: u32 = 8;

/// The scene name of an OBJ file: `obj-` and its file stem.
fn obj_scene_name(path: &std::path::Path) -> String {
    let stem = path
        .file_stem()
        .map_or_else(|| "obj".into(), |s| s.to_string_lossy().into_owned());
    format!("obj-{}", output::file_part(&stem))
}

/// Rejects a `--scene` or `--backend` that names nothing, and a bad `--resolution`, before
/// any scene is built or file read, listing what there is.
fn check_names(args: &Args) -> Result<(), HarnessError> {
    if let Some(name) = &args.scene {
        match &args.obj {
            Some(path) => {
                let obj = obj_scene_name(path);
                if *name != obj {
                    return Err(meshcolors::Error::Unsupported(format!(
                        "--scene {name:?} with --obj: the OBJ's scene is {obj:?}"
                    ))
                    .into());
                }
            }
            None if !scene::names().any(|n| n == name) => {
                return Err(meshcolors::Error::Unsupported(format!(
                    "no scene named {name:?}; scenes: {}",
                    scene::names().collect::<Vec<_>>().join(", ")
                ))
                .into());
            }
            None => {}
        }
    }
    if let Some(name) = &args.backend {
        let names: Vec<&str> = backends::registry().iter().map(|e| e.name()).collect();
        if !names.contains(&name.as_str()) {
            return Err(meshcolors::Error::Unsupported(format!(
                "no backend named {name:?}; backends: {}",
                names.join(", ")
            ))
            .into());
        }
    }
    if let Some(r) = args.resolution {
        Resolution::new(r)?;
    }
    Ok(())
}

fn scenes(args: &Args) -> Result<Vec<Scene>, HarnessError> {
    if let Some(path) = &args.obj {
        let mesh = obj::load_obj(path)?;
        if mesh.dropped_degenerate > 0 {
            eprintln!(
                "{}: dropped {} degenerate triangles",
                path.display(),
                mesh.dropped_degenerate
            );
        }
        let r = Resolution::new(args.resolution.unwrap_or(DEFAULT_OBJ_RESOLUTION))?;
        return Ok(vec![obj::obj_scene(&obj_scene_name(path), mesh, r)?]);
    }
    match &args.scene {
        Some(name) => Ok(vec![scene::canonical(name)?]),
        None => Ok(scene::all()?),
    }
}

fn list() -> Result<(), HarnessError> {
    println!("scenes:");
    for name in scene::names() {
        let sc = scene::canonical(name)?;
        println!("  {name}: {}", sc.description);
    }
    println!("backends:");
    for e in backends::registry() {
        match e.probe() {
            Ok(()) => println!("  {}: available", e.name()),
            Err(reason) => println!("  {}: unavailable: {reason}", e.name()),
        }
    }
    Ok(())
}

/// `--calibrate`: one line per GPU backend and format; `false` when a rule is missing.
fn calibrate() -> bool {
    let mut all = true;
    for e in backends::registry() {
        let backends::Entry::Sampler(b) = &e else {
            continue;
        };
        if let Err(reason) = b.probe() {
            println!("{}: unavailable: {reason}", b.name());
            continue;
        }
        for c in b.configs() {
            let Some(m) = b.model_reference(&c) else {
                continue;
            };
            let format = c.info.format.map_or("-", |f| f.name());
            let found = match &m.calibration {
                Ok(cal) => {
                    all &= cal.matched;
                    cal.describe()
                }
                Err(e) => {
                    all = false;
                    format!("calibration failed: {e}")
                }
            };
            println!("{} {format} ({}): {found}", b.name(), c.info.detail);
        }
    }
    all
}

fn main_inner(args: &Args) -> Result<bool, HarnessError> {
    if args.list {
        list()?;
        return Ok(true);
    }
    if args.calibrate {
        return Ok(calibrate());
    }
    // The self-test writes its own report beside, not over, the last real run's.
    let out_dir = args.out.clone().unwrap_or_else(|| {
        let d = output::default_out_dir();
        if args.self_test {
            d.join("self-test")
        } else {
            d
        }
    });
    check_names(args)?;
    let scenes = scenes(args)?;
    let opts = RunOptions {
        backend: args.backend.clone(),
        out_dir: Some(out_dir.clone()),
        progress: !args.quiet,
        ..RunOptions::default()
    };
    if args.self_test {
        let st = selftest::self_test(&scenes, &opts)?;
        print!("{}", report::table(&st.report));
        report::write(&st.report, &out_dir)?;
        for (name, failed, total) in &st.detected {
            println!(
                "self-test: {name}: {failed} of {total} runs failed{}",
                if *failed > 0 {
                    " (caught)"
                } else {
                    " (NOT CAUGHT)"
                }
            );
        }
        println!(
            "self-test {}; report in {}",
            if st.passed { "passed" } else { "FAILED" },
            out_dir.join("index.html").display()
        );
        return Ok(st.passed);
    }
    let mut rep = if args.bake_only {
        run(&[], &mut [], &opts)?
    } else {
        run(&scenes, &mut backends::registry(), &opts)?
    };
    if !args.no_bake && args.scene.is_none() && args.backend.is_none() && args.obj.is_none() {
        rep.bake = bake_report::run(&bake_report::BakeReportOptions {
            out_dir: Some(out_dir.clone()),
            progress: !args.quiet,
        })?;
    }
    print!("{}", report::table(&rep));
    report::write(&rep, &out_dir)?;
    println!("report: {}", out_dir.join("index.html").display());
    let required = required_backends();
    for u in rep
        .unavailable
        .iter()
        .filter(|u| required.requires(&u.backend))
    {
        println!(
            "FAILED: MESHCOLORS_REQUIRE_GPU requires {} but it is unavailable: {}",
            u.backend, u.reason
        );
    }
    Ok(rep.passed_requiring(&required))
}

fn main() -> ExitCode {
    let args = Args::parse();
    match main_inner(&args) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
