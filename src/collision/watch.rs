//! The live collision watch: measured joint values checked against the
//! shared geometry at every poll of the drives (`modarm run`, the pendant
//! on the bus). One type for both, so both stop on the same findings.

use std::sync::Arc;

use super::model::{Checker, Geometry};
use super::report::ContactRecord;

/// A checker that names the first collision at a measured pose.
#[derive(Debug, Clone)]
pub struct Watch {
    checker: Checker,
}

impl Watch {
    pub fn new(geometry: Arc<Geometry>) -> Watch {
        Watch { checker: Checker::new(geometry) }
    }

    /// The first collision at joint values `q` (rad / mm), named; None
    /// when the pose is clean. One check, no allocation when clean.
    pub fn collision(&mut self, q: &[f64]) -> Option<ContactRecord> {
        let c = *self.checker.check(q).first()?;
        Some(self.checker.record(&c))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalog::default_catalog;
    use crate::kinematics::testing::example_schemes;

    #[test]
    fn the_watch_reports_what_the_full_check_finds() {
        let catalog = default_catalog();
        let scheme = example_schemes().into_iter().find(|s| s.name == "folding").expect("folding example");
        let geometry = Arc::new(Geometry::build(&catalog, &scheme).expect("compiles"));
        let mut watch = Watch::new(geometry.clone());
        let mut checker = geometry.checker();
        let home = geometry.chain.home();
        assert_eq!(watch.collision(&home), None);
        let folded = geometry.chain.from_user(&[0.0, 170.0, 170.0, 0.0]);
        let first = checker.check(&folded)[0];
        let got = watch.collision(&folded).expect("folded collides");
        assert!(got.collides);
        assert_eq!(got, checker.record(&first));
    }
}
