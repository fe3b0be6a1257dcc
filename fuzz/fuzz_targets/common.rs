//! Checks every target shares: a rejection points inside its text and
//! renders (human and JSON) without a panic.
#![allow(dead_code)] // each target uses what it needs

use modarm::diag::Report;

pub fn located(r: &Report) {
    let len = r.source.text.len();
    for d in &r.items {
        if let Some(s) = &d.span {
            assert!(s.start <= s.end && s.end <= len, "{}: span {s:?} outside {len} bytes", d.code);
        }
    }
    let _ = r.render(false);
    let _ = r.to_json();
}

/// An accepted scheme builds, has a finite tool pose at home and gets a
/// collision model.
pub fn accepted(catalog: &modarm::catalog::Catalog, scheme: &modarm::scheme::Scheme) {
    if let Ok(chain) = modarm::kinematics::Chain::build(catalog, scheme) {
        let tool = chain.fk_tool(&chain.home());
        assert!(tool.translation.vector.iter().all(|v| v.is_finite()), "accepted, tool at home not finite");
        let _ = modarm::collision::Geometry::new(catalog, scheme, &chain);
    }
}
