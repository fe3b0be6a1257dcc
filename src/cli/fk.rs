//! `modarm fk`: the tool pose (and optionally every module frame) for
//! given joint values.

use serde_json::json;

use crate::kinematics::pose::{clean, fmt_num, PoseJson};
use crate::kinematics::{Frames, Pose};

use super::args::FkArgs;
use super::{Context, Failure};

pub fn run(ctx: &Context, a: &FkArgs) -> Result<u8, Failure> {
    let (catalog, _scheme, chain) = ctx.scheme(&a.scheme)?;
    let q = ctx.joints(&chain, a.joints.as_deref())?;
    let mut frames = Frames::new(&chain);
    chain.fk_all(&q, &mut frames);
    let name = |i: usize| catalog.module(chain.modules[i].type_id).map_or("?", |m| m.name.as_str()).to_string();
    let centres = |i: usize| -> Vec<[f64; 3]> {
        (0..chain.centres.len())
            .filter(|k| chain.centres[*k].module == i)
            .map(|k| {
                let p = chain.centre(&frames, k);
                [p.x, p.y, p.z]
            })
            .collect()
    };
    if ctx.json() {
        let mut doc = json!({
            "ok": true,
            "joints": chain.to_user(&q).into_iter().map(clean).collect::<Vec<_>>(),
            "tool": PoseJson::from_iso(&frames.tool),
        });
        if a.all {
            let modules: Vec<_> = (0..chain.module_count())
                .map(|i| {
                    json!({
                        "module": i,
                        "type": chain.modules[i].type_id,
                        "name": name(i),
                        "fixed": PoseJson::from_iso(&frames.fixed[i]),
                        "moving": PoseJson::from_iso(&frames.moving[i]),
                        "centres_mm": centres(i),
                    })
                })
                .collect();
            doc["modules"] = json!(modules);
        }
        println!("{}", crate::json::record("fk", doc));
        return Ok(crate::exit::OK);
    }
    if a.all {
        println!("{:<3} {:<10} {:<48} centres", "#", "type", "moving frame x y z rx ry rz");
        for i in 0..chain.module_count() {
            let c: Vec<String> =
                centres(i).iter().map(|p| format!("({} {} {})", fmt_num(p[0]), fmt_num(p[1]), fmt_num(p[2]))).collect();
            println!(
                "{:<3} {:<10} {:<48} {}",
                i,
                format!("{}:{}", chain.modules[i].type_id, name(i)),
                Pose::from_iso(&frames.moving[i]).to_string(),
                c.join(" ")
            );
        }
        print!("tool ");
    }
    println!("{}", Pose::from_iso(&frames.tool));
    Ok(crate::exit::OK)
}
