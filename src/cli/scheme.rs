//! `modarm scheme ...`: validate, encode, decode, show, urdf, gltf (canon and
//! enumerate are in `space.rs`).

use serde_json::json;

use crate::exit;
use crate::kinematics::pose::clean;
use crate::scheme::matrix::Matrix;

use crate::ci::{FileResult, Finding};
use crate::diag::Report;

use super::args::{Format, SchemeCommand};
use super::{Context, Failure};

pub fn run(ctx: &Context, cmd: &SchemeCommand) -> Result<u8, Failure> {
    match cmd {
        SchemeCommand::Validate { files, .. } => validate(ctx, files),
        SchemeCommand::Encode { file, .. } => {
            let source = ctx.read(file)?;
            let cell = crate::cell::Cell::load(&source, ctx.catalog()?)
                .map_err(|e| super::context::cell_failure(&source, e))?;
            let scheme = cell.scheme;
            // Never lose the base height silently: the matrix has no room for it.
            if let Some(warning) = crate::scheme::matrix_leaves_out(&source, &scheme) {
                ctx.print_report(&warning);
            }
            let m = Matrix::of(&scheme);
            if ctx.json() {
                println!(
                    "{}",
                    crate::json::record("matrix", json!({ "ok": true, "name": scheme.name, "matrix": m.rows() }))
                );
            } else {
                print!("{m}");
            }
            Ok(exit::OK)
        }
        SchemeCommand::Decode { file, name, base_height, .. } => {
            let catalog = ctx.catalog()?;
            if let Some((_, message, help)) = base_height.and_then(|h| crate::scheme::height_error(&catalog, h)) {
                return Err(Failure::Usage(format!("--base-height: {message}; {help}")));
            }
            let source = ctx.read(file)?;
            let base = crate::scheme::Base { height: *base_height };
            // Through a cell, so a decoded arm passes every rule `validate` runs.
            let cell = crate::cell::Cell::decode(&source, catalog, name, base)
                .map_err(|e| super::context::cell_failure(&source, e))?;
            let scheme = cell.scheme;
            if ctx.json() {
                println!("{}", crate::json::document("scheme", json!({ "ok": true, "scheme": &scheme })));
            } else {
                print!("{}", crate::scheme::to_ron(&scheme));
            }
            Ok(exit::OK)
        }
        SchemeCommand::Show { file, .. } => show(ctx, file),
        SchemeCommand::Canon { file, up_to, base_height, .. } => {
            super::space::canon_command(ctx, file, *up_to, *base_height)
        }
        SchemeCommand::Enumerate(a) => super::space::enumerate(ctx, a),
        SchemeCommand::Gltf { file, output, joints, .. } => {
            super::render::check_glb(output)?;
            let cell = ctx.cell(file)?;
            let q = ctx.joints(&cell.chain, joints.as_deref())?;
            let arm = crate::render::Arm { catalog: &cell.catalog, scheme: &cell.scheme, chain: &cell.chain };
            super::render::write_glb(ctx, file, output, &crate::export::gltf::export(arm, &q, None), None)?;
            Ok(exit::OK)
        }
        SchemeCommand::Urdf { file, output, .. } => {
            let (catalog, scheme, chain) = ctx.scheme(file)?;
            let text = crate::export::urdf::export(&catalog, &scheme, &chain);
            match output {
                Some(path) => crate::fsutil::write_atomic(path, text.as_bytes())
                    .map_err(|e| Failure::Usage(format!("cannot write {}: {e}", path.display())))?,
                None => print!("{text}"),
            }
            Ok(exit::OK)
        }
    }
}

fn validate(ctx: &Context, files: &[std::path::PathBuf]) -> Result<u8, Failure> {
    let catalog = ctx.catalog()?;
    let human = ctx.format == Format::Human;
    let mut code = exit::OK;
    // The CI formats report every file at the end.
    let mut results = Vec::new();
    let mut ci = |file: &str, findings: Vec<Finding>, summary: String| {
        if ctx.format.is_ci() {
            results.push(FileResult { file: file.to_string(), findings, summary });
        }
    };
    // One `validation` record per file, printed as each file is done.
    let record = |v: serde_json::Value| {
        if ctx.json() {
            println!("{}", crate::json::record("validation", v));
        }
    };
    let invalid = |report: &Report| {
        let n = report.items.len();
        format!("invalid {} ({n} problem{})", report.source.name, if n == 1 { "" } else { "s" })
    };
    for file in files {
        let source = match ctx.read(file) {
            Ok(s) => s,
            Err(Failure::Unreadable { file: name, message: m }) => {
                if !ctx.format.is_ci() {
                    eprintln!("error: {m}");
                }
                let e =
                    crate::json::Error { file: Some(&name), ..crate::json::Error::new(crate::codes::Code::E0601, &m) };
                record(json!({ "file": name, "ok": false, "diagnostics": [e.fields()] }));
                ci(&name, vec![Finding::error(crate::codes::Code::E0601, &m, &name)], format!("error: {m}"));
                code = code.max(exit::USAGE);
                continue;
            }
            Err(Failure::Invalid(report)) => {
                // Not UTF-8: a file found wrong like any other.
                if ctx.json() {
                    record(json!({ "file": report.source.name, "ok": false, "diagnostics": report.to_json() }));
                } else if human {
                    eprint!("{}", report.render(ctx.color));
                    println!("invalid {} ({} problem)", report.source.name, report.items.len());
                }
                ci(&report.source.name, Finding::from_report(&report), invalid(&report));
                code = code.max(exit::INVALID);
                continue;
            }
            Err(other) => return Err(other),
        };
        // A cell, so the home-pose rules run as for every other command.
        match crate::cell::Cell::load(&source, catalog.clone()).map_err(|e| super::context::cell_failure(&source, e)) {
            Ok(crate::cell::Cell { scheme, catalog: cat, .. }) => {
                let ok = format!("ok {} ({}: {} modules)", source.name, scheme.name, scheme.modules.len());
                if human {
                    println!("{ok}");
                }
                // Not canonical: a note, the file stays valid.
                let note = crate::space::canon::note(&crate::space::Symmetries::of(&cat), &scheme)
                    .map(|p| crate::scheme::located(&source, vec![p]));
                let notes: Vec<serde_json::Value> = note
                    .iter()
                    .flat_map(|r| r.to_json())
                    .map(|d| json!({ "code": d.code, "severity": "note", "message": d.message, "file": d.file, "line": d.line, "col": d.col, "help": d.help }))
                    .collect();
                if let (true, Some(r)) = (human, &note) {
                    for d in &r.items {
                        eprintln!("note[{}]: {}: {}", d.code, r.location(d), d.message);
                        if let Some(h) = &d.help {
                            eprintln!("  = help: {h}");
                        }
                    }
                }
                if notes.is_empty() {
                    record(json!({ "file": source.name, "ok": true, "name": scheme.name, "diagnostics": [] }));
                } else {
                    record(
                        json!({ "file": source.name, "ok": true, "name": scheme.name, "diagnostics": [], "notes": notes }),
                    );
                }
                ci(&source.name, Vec::new(), ok);
            }
            Err(Failure::Invalid(report)) => {
                if ctx.json() {
                    record(json!({ "file": source.name, "ok": false, "diagnostics": report.to_json() }));
                } else if human {
                    eprint!("{}", report.render(ctx.color));
                    println!("{}", invalid(&report));
                }
                ci(&source.name, Finding::from_report(&report), invalid(&report));
                code = code.max(exit::INVALID);
            }
            Err(other) => return Err(other),
        }
    }
    super::check::print_ci(ctx.format, "scheme validate", &results);
    Ok(code)
}

fn show(ctx: &Context, file: &std::path::Path) -> Result<u8, Failure> {
    let (catalog, scheme, chain) = ctx.scheme(file)?;
    let type_name = |t: u8| catalog.module(t).map_or("?", |m| m.name.as_str()).to_string();
    if ctx.json() {
        let modules: Vec<_> = scheme
            .modules
            .iter()
            .enumerate()
            .map(|(i, m)| {
                let joint = chain.modules[i + 1].joint.map(|j| {
                    let info = &chain.joints[j];
                    json!({
                        "joint": j + 1,
                        "min": clean(info.to_user(info.min)),
                        "max": clean(info.to_user(info.max)),
                        "unit": info.unit(),
                        "max_speed": clean(info.to_user(info.max_speed)),
                        "address": info.address,
                        "home": clean(info.to_user(info.home)),
                    })
                });
                json!({
                    "module": i + 1, "type": m.kind, "name": type_name(m.kind),
                    "place": m.place, "orientation": m.orientation, "joint": joint,
                })
            })
            .collect();
        let doc = json!({
            "ok": true, "name": scheme.name, "dof": chain.dof(), "modules": modules,
            "matrix": Matrix::of(&scheme).rows(),
            "io": scheme.io,
        });
        println!("{}", crate::json::record("scheme_summary", doc));
        return Ok(exit::OK);
    }
    println!("scheme {} ({} modules, {} joints)", scheme.name, scheme.modules.len(), chain.dof());
    if !scheme.description.is_empty() {
        println!("{}", scheme.description);
    }
    println!();
    println!(
        "{:>3}  {:<12} {:>5} {:>6}  {:<5} {:>18} {:>9} {:>7} {:>8}",
        "#", "type", "place", "orient", "joint", "limits", "speed", "address", "home"
    );
    for (i, m) in scheme.modules.iter().enumerate() {
        let name = format!("{} {}", m.kind, type_name(m.kind));
        match chain.modules[i + 1].joint {
            Some(j) => {
                let info = &chain.joints[j];
                println!(
                    "{:>3}  {:<12} {:>5} {:>6}  {:<5} {:>18} {:>9} {:>7} {:>8}",
                    i + 1,
                    name,
                    m.place,
                    m.orientation,
                    format!("J{}", j + 1),
                    format!("{}..{} {}", clean(info.to_user(info.min)), clean(info.to_user(info.max)), info.unit()),
                    format!("{}/s", clean(info.to_user(info.max_speed))),
                    info.address,
                    clean(info.to_user(info.home))
                );
            }
            None => println!("{:>3}  {:<12} {:>5} {:>6}  {:<5}", i + 1, name, m.place, m.orientation, "-"),
        }
    }
    println!();
    println!("matrix:");
    for line in Matrix::of(&scheme).to_string().lines() {
        println!("  {line}");
    }
    if let Some(h) = scheme.base.height {
        println!("base: height {h} mm (not in the matrix)");
    }
    println!(
        "tool: place {} offset ({} {} {}) mm",
        scheme.tool.place, scheme.tool.offset[0], scheme.tool.offset[1], scheme.tool.offset[2]
    );
    let ports = |v: &[crate::scheme::IoPort], what: &str| -> String {
        v.iter().map(|p| format!("{what} {} = drive {} port {}", p.n, p.drive, p.port)).collect::<Vec<_>>().join(", ")
    };
    if !scheme.io.outputs.is_empty() || !scheme.io.inputs.is_empty() {
        let both = [ports(&scheme.io.outputs, "OUT"), ports(&scheme.io.inputs, "IN")];
        println!("io: {}", both.into_iter().filter(|s| !s.is_empty()).collect::<Vec<_>>().join("; "));
    }
    if let Some(g) = &scheme.io.grip {
        println!("grip: OUT {} ({:?} closes)", g.output, g.close);
    }
    Ok(exit::OK)
}
