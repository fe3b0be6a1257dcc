//! `modarm render`: pictures of schemes. One pose (`-o pose.png`), a sheet
//! of views (`--views`), the assembly sheet (`--assembly`), or a batch of
//! schemes at home (`--out-dir DIR`, in parallel with a progress bar).

use std::collections::HashSet;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde_json::json;

use crate::exit;
use crate::render::{self, Arm, Options, RenderError, Shot, View};

use super::args::RenderArgs;
use super::{Context, Failure};

/// What the command was asked for, checked before any work starts.
struct Plan {
    opts: Options,
    assembly: bool,
}

pub fn run(ctx: &Context, a: &RenderArgs) -> Result<u8, Failure> {
    let plan = plan(a)?;
    if let Some(dir) = &a.out_dir {
        return batch(ctx, a, &plan, dir);
    }
    if a.schemes.len() > 1 {
        return Err(Failure::Usage(format!(
            "{} schemes given: render several with --out-dir DIR (one PNG per scheme), or one with -o FILE",
            a.schemes.len()
        )));
    }
    let out = a.output.as_ref().ok_or_else(|| Failure::Usage("give -o FILE or --out-dir DIR".into()))?;
    check_png(out)?;
    let (w, h) = one(ctx, &a.schemes[0], a.joints.as_deref(), &plan, out)?;
    report(ctx, &[(a.schemes[0].clone(), out.clone(), w, h)]);
    Ok(exit::OK)
}

fn plan(a: &RenderArgs) -> Result<Plan, Failure> {
    let sheet = a.views.is_some() || a.assembly;
    let (width, height) = match &a.size {
        Some(s) => parse_size(s)?,
        None if sheet => (1200, 900),
        None => (800, 600),
    };
    render::check_size(width, height).map_err(|e| Failure::Usage(format!("--size: {e}")))?;
    if let Some(d) = a.distance {
        if !(d.is_finite() && d > 0.0) {
            return Err(Failure::Usage(format!("--distance {d}: give a positive distance in mm")));
        }
    }
    let mut views = match (&a.views, &a.view) {
        (Some(list), _) => {
            let mut v = Vec::new();
            for name in list.split(',').map(str::trim).filter(|n| !n.is_empty()) {
                v.push((name.to_string(), named(name, "--views")?));
            }
            if v.is_empty() {
                return Err(Failure::Usage(format!("--views: give view names, from {}", View::NAMES.join(", "))));
            }
            v
        }
        (None, Some(text)) => vec![(text.clone(), parse_view(text)?)],
        (None, None) => vec![("iso".to_string(), View::default())],
    };
    for (_, v) in &mut views {
        v.distance = a.distance;
        v.ortho = a.ortho;
    }
    let layers = render::Layers { labels: !a.no_labels, ..render::Layers::default() };
    Ok(Plan { opts: Options { width, height, views, layers, caption: true }, assembly: a.assembly })
}

fn named(name: &str, flag: &str) -> Result<View, Failure> {
    View::named(name).ok_or_else(|| {
        Failure::Usage(format!("{flag}: unknown view `{name}`; known views: {}", View::NAMES.join(", ")))
    })
}

/// `AZ,EL` in degrees, or a view name.
fn parse_view(text: &str) -> Result<View, Failure> {
    if text.chars().next().is_some_and(char::is_alphabetic) {
        return named(text.trim(), "--view");
    }
    let v = crate::kinematics::pose::parse_numbers(text).map_err(|e| Failure::Usage(format!("--view: {e}")))?;
    match v[..] {
        [az, el] if (-90.0..=90.0).contains(&el) => Ok(View::new(az, el)),
        [_, el] => Err(Failure::Usage(format!("--view: elevation {el} deg is outside -90..90"))),
        _ => Err(Failure::Usage(format!(
            "--view `{text}`: give azimuth and elevation in degrees, e.g. `--view -50,28`, or a view name ({})",
            View::NAMES.join(", ")
        ))),
    }
}

/// `WxH` in pixels.
fn parse_size(text: &str) -> Result<(u32, u32), Failure> {
    let bad = || Failure::Usage(format!("--size `{text}`: give width x height in pixels, e.g. `--size 800x600`"));
    let (w, h) = text.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    Ok((w, h))
}

fn check_png(out: &Path) -> Result<(), Failure> {
    let ok = out.extension().is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if ok {
        Ok(())
    } else {
        Err(Failure::Usage(format!("-o {}: pictures are written as PNG; name the file *.png", out.display())))
    }
}

fn render_failure(e: RenderError) -> Failure {
    match e {
        RenderError::Empty(m) => Failure::Wrong(m),
        e => Failure::Usage(e.to_string()),
    }
}

/// Renders one scheme into `out`; returns the picture size.
fn one(ctx: &Context, path: &Path, joints: Option<&str>, plan: &Plan, out: &Path) -> Result<(u32, u32), Failure> {
    let (catalog, scheme, chain) = ctx.scheme(path)?;
    let q = ctx.joints(&chain, joints)?;
    let arm = Arm { catalog: &catalog, scheme: &scheme, chain: &chain };
    let pm = if plan.assembly {
        render::render_assembly(arm, &plan.opts)
    } else {
        render::render_pose(arm, &Shot { q, ..Shot::default() }, &plan.opts)
    }
    .map_err(render_failure)?;
    render::png::write(out, &pm).map_err(render_failure)?;
    Ok((pm.width(), pm.height()))
}

fn batch(ctx: &Context, a: &RenderArgs, plan: &Plan, dir: &Path) -> Result<u8, Failure> {
    if a.joints.is_some() && a.schemes.len() > 1 {
        return Err(Failure::Usage("--joints applies to one scheme; a batch renders every scheme at home".into()));
    }
    let mut seen = HashSet::new();
    let mut outs = Vec::new();
    for s in &a.schemes {
        let stem = s.file_stem().map(|x| x.to_string_lossy().into_owned()).unwrap_or_else(|| "scheme".into());
        if !seen.insert(stem.clone()) {
            return Err(Failure::Usage(format!(
                "two schemes would both be written to {stem}.png in {}",
                dir.display()
            )));
        }
        outs.push(dir.join(format!("{stem}.png")));
    }
    std::fs::create_dir_all(dir).map_err(|e| Failure::Usage(format!("cannot create {}: {e}", dir.display())))?;
    let bar = if std::io::stderr().is_terminal() && !ctx.json() {
        ProgressBar::with_draw_target(Some(a.schemes.len() as u64), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} {msg}").unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let results: Vec<Result<(u32, u32), Failure>> = a
        .schemes
        .par_iter()
        .zip(outs.par_iter())
        .map(|(s, out)| {
            let r = one(ctx, s, a.joints.as_deref(), plan, out);
            bar.set_message(s.display().to_string());
            bar.inc(1);
            r
        })
        .collect();
    bar.finish_and_clear();
    let mut code = exit::OK;
    let mut written = Vec::new();
    for ((s, out), r) in a.schemes.iter().zip(outs).zip(results) {
        match r {
            Ok((w, h)) => written.push((s.clone(), out, w, h)),
            Err(f) => {
                let c = ctx.report_failure(f);
                code = code.max(c);
            }
        }
    }
    report(ctx, &written);
    Ok(code)
}

fn report(ctx: &Context, written: &[(PathBuf, PathBuf, u32, u32)]) {
    if ctx.json() {
        let files: Vec<_> = written
            .iter()
            .map(|(s, o, w, h)| json!({"scheme": s.display().to_string(), "output": o.display().to_string(), "width": w, "height": h}))
            .collect();
        println!("{}", serde_json::to_string_pretty(&json!({ "written": files })).expect("json"));
    } else {
        for (_, o, w, h) in written {
            eprintln!("wrote {} ({w}x{h})", o.display());
        }
    }
}
