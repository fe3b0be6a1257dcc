//! `modarm catalog`: print the catalogue in force.

use super::{Context, Failure};

pub fn run(ctx: &Context) -> Result<u8, Failure> {
    let catalog = ctx.catalog()?;
    if ctx.json() {
        println!("{}", crate::json::document("catalog", serde_json::json!({ "ok": true, "catalog": &catalog })));
    } else {
        let config = ron::ser::PrettyConfig::new().struct_names(true);
        println!("{}", ron::ser::to_string_pretty(&catalog, config).expect("catalogue serializes"));
    }
    Ok(crate::exit::OK)
}
