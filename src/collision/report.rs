//! What a check found: contacts (cheap, index-based, returned by every
//! check without allocating) and the owned report with names that the CLI
//! prints as text or JSON.

use serde::Serialize;

/// Which check found a contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Check {
    /// The paper's check: two module centres closer than the minimum.
    Centre,
    /// Two module bodies closer than the clearance.
    Shape,
    /// A body below the floor plane z = 0.
    Floor,
    /// A body closer than the clearance to an obstacle of the work cell.
    Obstacle,
}

/// One side of a contact on the arm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Member {
    /// Module number (0 = base).
    pub module: usize,
    /// Its catalogue type number.
    #[serde(rename = "type")]
    pub type_id: u8,
    /// Index into [`super::Geometry::bodies`] (shape, floor and
    /// obstacle checks) or into `Chain::centres` (centre check).
    pub item: usize,
}

/// The other side of a contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Other {
    Module(Member),
    /// Index into the scheme's obstacles.
    Obstacle(usize),
    Floor,
}

/// A pair closer than allowed. `a` is always the module nearer the base.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Contact {
    pub kind: Check,
    pub a: Member,
    pub b: Other,
    /// mm. Shapes: the gap (negative = penetration depth). Centres: the
    /// centre distance. Floor: the height of the lowest point (negative =
    /// below the floor).
    pub distance: f64,
    /// World points (mm): on `a`, on `b` (the closest points; for the
    /// floor the foot of the lowest point; for centres the two centres).
    pub points: [[f64; 3]; 2],
}

/// A named side, for people and scripts.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Side {
    /// Module number (0 = base), absent for obstacles and the floor.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub module: Option<usize>,
    #[serde(rename = "type", skip_serializing_if = "Option::is_none")]
    pub type_id: Option<u8>,
    /// Module type name, obstacle name, or "floor".
    pub name: String,
    /// Body name ("centre k" for the centre check).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub body: Option<String>,
}

impl std::fmt::Display for Side {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.module {
            Some(m) => write!(f, "module {m} ({})", self.name)?,
            None if self.name == "floor" => write!(f, "floor")?,
            None => write!(f, "obstacle \"{}\"", self.name)?,
        }
        if let Some(b) = &self.body {
            write!(f, " {b}")?;
        }
        Ok(())
    }
}

/// A contact with names.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContactRecord {
    pub check: Check,
    pub a: Side,
    pub b: Side,
    pub distance_mm: f64,
    /// The limit it was compared with (clearance, minimum centre distance,
    /// or 0 for the floor), mm.
    pub limit_mm: f64,
    /// The closest points (mm), as in [`Contact::points`].
    #[serde(rename = "points_mm")]
    pub points: [[f64; 3]; 2],
    /// Whether it is a collision (always true in a check's findings;
    /// `--all` lists clean pairs too).
    pub collides: bool,
}

/// The result of checking one pose.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PoseReport {
    /// Joint values, deg (revolute) / mm (prismatic).
    pub joints: Vec<f64>,
    pub collides: bool,
    pub clearance_mm: f64,
    pub min_centre_distance_mm: f64,
    pub contacts: Vec<ContactRecord>,
}

/// The result of a swept check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepReport {
    pub from: Vec<f64>,
    pub to: Vec<f64>,
    pub collides: bool,
    /// Poses checked.
    pub samples: usize,
    /// Fraction 0..1 of the motion at the first contact.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fraction: Option<f64>,
    /// The first colliding pose, when there is one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub first: Option<PoseReport>,
}

fn fmt_dist(x: f64) -> String {
    crate::kinematics::pose::fmt_num(x)
}

impl ContactRecord {
    /// One line: `shape  module 3 (rotation) motor - module 7 (rotation) output cube  -4.120 mm (clearance 2)`.
    pub fn line(&self) -> String {
        let what = match self.check {
            Check::Centre => "centres",
            Check::Shape => "shapes",
            Check::Floor => "floor",
            Check::Obstacle => "obstacle",
        };
        let limit = match self.check {
            Check::Centre => format!("minimum {}", fmt_dist(self.limit_mm)),
            Check::Floor => "floor at z = 0".to_string(),
            _ => format!("clearance {}", fmt_dist(self.limit_mm)),
        };
        let d = match self.check {
            Check::Floor if self.distance_mm < 0.0 => {
                format!("{} mm below", fmt_dist(-self.distance_mm))
            }
            Check::Floor => format!("{} mm above", fmt_dist(self.distance_mm)),
            _ => format!("{} mm", fmt_dist(self.distance_mm)),
        };
        if self.check == Check::Floor {
            format!("{what:<9}{}  {d} ({limit})", self.a)
        } else {
            format!("{what:<9}{} - {}  {d} ({limit})", self.a, self.b)
        }
    }
}

impl PoseReport {
    /// Human text: a verdict line, then one line per contact.
    pub fn text(&self) -> String {
        let mut s = String::new();
        let j: Vec<String> = self.joints.iter().map(|v| fmt_dist(*v)).collect();
        let hits = self.contacts.iter().filter(|c| c.collides).count();
        if self.collides {
            s.push_str(&format!("collision at joints [{}]: {hits} pair(s)\n", j.join(" ")));
        } else {
            s.push_str(&format!("clear at joints [{}]\n", j.join(" ")));
        }
        for c in &self.contacts {
            s.push_str(&format!("  {}{}\n", if c.collides { "" } else { "ok " }, c.line()));
        }
        s
    }
}

impl SweepReport {
    pub fn text(&self) -> String {
        match (&self.first, self.fraction) {
            (Some(first), Some(f)) => format!(
                "collision at {:.1}% of the motion ({} poses checked)\n{}",
                f * 100.0,
                self.samples,
                first.text()
            ),
            _ => format!("clear along the whole motion ({} poses checked)\n", self.samples),
        }
    }
}
