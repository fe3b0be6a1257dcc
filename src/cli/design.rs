//! `modarm design`: the search for the arms that do a task, and the merge
//! of shard outputs (the work is in `design`).

use std::io::{IsTerminal, Write};
use std::path::Path;

use crate::design::{Design, DesignError, Found, Progress, Request};
use crate::diag::{Diagnostic, Report, Source};
use crate::exit;

use super::args::DesignArgs;
use super::{Context, Failure};

/// A request error: coded ones as a located report on the command line
/// (exit 2), the others as usage errors.
pub(super) fn failure(e: DesignError) -> Failure {
    match e.code() {
        Some(code) => {
            let d = Diagnostic::error(code, e.to_string()).help(e.help());
            Failure::UnreadableAt(Box::new(Report::new(Source::new("command line", ""), vec![d])))
        }
        None => Failure::Usage(format!("{e}; {}", e.help())),
    }
}

pub fn run(ctx: &Context, a: &DesignArgs) -> Result<u8, Failure> {
    if a.top == 0 {
        return Err(Failure::Usage("--top 0: give how many arms to keep, 1 or more".into()));
    }
    if let Some(dir) = &a.output {
        std::fs::create_dir_all(dir).map_err(|e| Failure::Usage(format!("cannot create {}: {e}", dir.display())))?;
        crate::fsutil::check_writable(&dir.join(".modarm-probe"))
            .map_err(|e| Failure::Usage(format!("cannot write into {}: {e}", dir.display())))?;
    }
    if let Some(files) = &a.merge {
        let mut texts = Vec::new();
        for f in files {
            let s = ctx.read(f)?;
            texts.push((s.name.clone(), s.text.to_string()));
        }
        let (found, proved) = crate::design::merge(&texts, a.top).map_err(Failure::Usage)?;
        return finish(ctx, a, &found, proved);
    }
    if let Some(kg) = a.payload {
        crate::design::check_payload(kg).map_err(failure)?;
    }
    let path = a.targets.as_ref().expect("clap requires --targets without --merge");
    let source = ctx.read(path).map_err(|f| match f {
        // An unreadable targets file has its own code.
        Failure::Unreadable { file, message } => failure_at(&file, message),
        other => other,
    })?;
    let targets = crate::design::targets::read(&source, a.position_only).map_err(|r| Failure::Invalid(Box::new(r)))?;
    let types = a.types.as_deref().map(types).transpose()?;
    let joints = a.joints.as_deref().map(super::space::joints).transpose()?;
    let shard = a.shard.as_deref().map(super::space::shard).transpose()?.unwrap_or((1, 1));
    let limit = a.time_limit.map(time_limit).transpose()?;
    let started = std::time::Instant::now();
    // "Best so far" and the level on a terminal only: a pipe gets the result.
    let live = std::io::stderr().is_terminal();
    let req = Request {
        targets,
        position_only: a.position_only,
        payload: a.payload,
        max_modules: a.max_modules,
        types,
        joints,
        top: a.top,
        shard,
        // A head start is worth its seconds to someone watching or to a
        // search that may be stopped; otherwise only the exact result counts.
        scout: live || limit.is_some(),
        deadline: limit.map(|d| started + d),
    };
    let design = Design::new(ctx.catalog()?, req).map_err(failure)?;
    if a.payload.is_some() && !design.rated() {
        eprintln!("note: no joint of the catalogue has a rated torque: the payload is not checked");
    }
    let outcome = design.run(|p| {
        if !live {
            return;
        }
        match p {
            Progress::Scout { modules, samples } => eprintln!(
                "scouting beside the search: up to {samples} arms of {modules} modules, after {:.1} s",
                started.elapsed().as_secs_f64()
            ),
            Progress::Level { modules, subtrees } => eprintln!(
                "searching {modules} modules ({subtrees} subtrees) after {:.1} s",
                started.elapsed().as_secs_f64()
            ),
            Progress::Done(_) => {}
            Progress::Best(f) => eprintln!(
                "best so far after {:.1} s: {} ({} modules, {} joints, {}, cycle {} s)",
                started.elapsed().as_secs_f64(),
                f.name,
                f.modules(),
                f.joints,
                utilisation(f),
                f.cycle_s
            ),
        }
    });
    // The summary (with a time) on a terminal only: piped output stays the
    // same bytes every run.
    if live {
        eprintln!(
            "searched 1..{} modules: {} arms solved, {} chains cut by reach, {} by orientation, {} candidates, {:.1} s",
            outcome.modules,
            outcome.solved,
            outcome.cut,
            outcome.unturned,
            outcome.candidates,
            started.elapsed().as_secs_f64()
        );
    }
    if let Some(level) = outcome.stopped {
        eprintln!(
            "stopped by --time-limit after {:.1} s in the {level}-module level: {}",
            started.elapsed().as_secs_f64(),
            if outcome.found.is_empty() {
                "no arm found so far: give it more time"
            } else {
                "the arms below are the best seen, not proved the fewest"
            }
        );
    }
    if outcome.found.is_empty() && shard.1 > 1 {
        // A shard without arms is no failure: the merge decides.
        eprintln!("shard {}/{}: no arm in this part of the space", shard.0, shard.1);
        return Ok(exit::OK);
    }
    if outcome.found.is_empty() && !live {
        eprintln!(
            "searched 1..{} modules: {} arms solved, {} chains cut by reach, {} by orientation",
            outcome.modules, outcome.solved, outcome.cut, outcome.unturned
        );
    }
    finish(ctx, a, &outcome.found, outcome.stopped.is_none())
}

/// `--time-limit SECONDS`: finite, positive, at most a day.
fn time_limit(s: f64) -> Result<std::time::Duration, Failure> {
    if s.is_finite() && s > 0.0 && s <= 86_400.0 {
        Ok(std::time::Duration::from_secs_f64(s))
    } else {
        Err(Failure::Usage(format!("--time-limit {s}: give seconds in (0, 86400]")))
    }
}

/// `--types 1,2`: type numbers (none is E0420, from the request).
fn types(text: &str) -> Result<Vec<u8>, Failure> {
    let mut out = Vec::new();
    for t in text.split(',').map(str::trim).filter(|t| !t.is_empty()) {
        let n = t
            .parse::<u8>()
            .map_err(|_| failure(DesignError::Types(format!("--types `{text}`: `{t}` is not a module type number"))))?;
        out.push(n);
    }
    Ok(out)
}

fn failure_at(file: &str, m: String) -> Failure {
    let d = Diagnostic::error(crate::codes::Code::E0423, m)
        .help("give a readable targets file: one `x y z rx ry rz` a line (mm, deg)");
    Failure::UnreadableAt(Box::new(Report::new(Source::new(file, ""), vec![d])))
}

fn utilisation(f: &Found) -> String {
    f.utilisation_pct.map_or_else(|| "no rating".into(), |u| format!("{u:.0}% of rated"))
}

/// Prints the ranked arms and writes their files; `searched` says the
/// whole space was (not stopped by a time limit; for a merge, no record
/// says otherwise).
fn finish(ctx: &Context, a: &DesignArgs, found: &[Found], searched: bool) -> Result<u8, Failure> {
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    if ctx.json() {
        for (i, f) in found.iter().enumerate() {
            let _ = writeln!(out, "{}", f.record(i + 1, searched));
        }
    } else if !found.is_empty() {
        let _ = writeln!(out, "rank modules joints  use of rated  cycle s  scheme");
        for (i, f) in found.iter().enumerate() {
            let u = f.utilisation_pct.map_or_else(|| "-".into(), |u| format!("{u:.1}%"));
            let _ =
                writeln!(out, "{:>4} {:>7} {:>6} {u:>13} {:>8.3}  {}", i + 1, f.modules(), f.joints, f.cycle_s, f.name);
        }
    }
    let _ = out.flush();
    if let Some(dir) = &a.output {
        for f in found {
            write_arm(ctx, dir, f)?;
        }
    }
    if found.is_empty() && !searched {
        // The stop's note said so: nothing is known of the rest.
        return Ok(exit::INVALID);
    }
    if found.is_empty() {
        eprintln!(
            "no arm of up to {} modules reaches, holds and clears every target; \
             try a larger --max-modules, more --types or a lighter --payload",
            a.max_modules
        );
        return Ok(exit::INVALID);
    }
    Ok(exit::OK)
}

/// The arm's scheme file and its assembly sheet in `dir`.
fn write_arm(ctx: &Context, dir: &Path, f: &Found) -> Result<(), Failure> {
    let scheme = f.scheme();
    let ron = dir.join(format!("{}.ron", f.name));
    crate::fsutil::write_atomic(&ron, crate::scheme::to_ron(&scheme).as_bytes())
        .map_err(|e| Failure::Usage(format!("cannot write {}: {e}", ron.display())))?;
    let catalog = ctx.catalog()?;
    let chain = crate::kinematics::Chain::build(&catalog, &scheme).map_err(|e| Failure::Wrong(e.to_string()))?;
    let arm = crate::render::Arm { catalog: &catalog, scheme: &scheme, chain: &chain };
    let opts = crate::render::Options { width: 1200, height: 900, ..crate::render::Options::default() };
    let sheet = dir.join(format!("{}-assembly.png", f.name));
    let pm = crate::render::render_assembly(arm, &opts).map_err(|e| Failure::Wrong(e.to_string()))?;
    crate::render::png::write(&sheet, &pm).map_err(|e| Failure::Usage(e.to_string()))?;
    if !ctx.json() {
        eprintln!("wrote {} and {}", ron.display(), sheet.display());
    }
    Ok(())
}
