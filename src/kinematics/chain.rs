//! A scheme compiled against a catalogue into a kinematic chain: constant
//! transforms between joints, precomputed once so FK only multiplies.

use crate::catalog::{Catalog, JointKind, ModuleType, Part};
use crate::scheme::Scheme;

use super::dynamics::{fold, MassModel};
use super::pose::{axis_frame, face_frame, quarter_turns_z, Iso};
use super::segment::Segment;

/// Why a scheme could not be compiled (validation reports these with
/// locations; this is the library's last line of defence).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BuildError {
    #[error("module {module}: unknown module type {kind}")]
    UnknownType { module: usize, kind: u8 },
    #[error("module {module}: module {parent} (type {parent_kind}) has no place {place}")]
    UnknownPlace { module: usize, parent: usize, parent_kind: u8, place: u8 },
    #[error("module {module}: orientation {orientation} is not in 1..4")]
    BadOrientation { module: usize, orientation: u8 },
    #[error("the tool place {place} does not exist on module {module}")]
    UnknownToolPlace { module: usize, place: u8 },
    #[error("the scheme has no modules")]
    Empty,
}

/// One module of the chain (index 0 is the base).
#[derive(Debug, Clone)]
pub struct ModuleLink {
    pub type_id: u8,
    /// From the parent's moving frame to this module's mounting frame M.
    pub mount: Iso,
    /// Index into [`Chain::joints`] when the module is actuated.
    pub joint: Option<usize>,
    /// From M to the joint frame (x along the axis, origin on it).
    pub axis: Iso,
    pub axis_inv: Iso,
    /// The joint frame's rotation is the identity (axis along M's x).
    pub axis_is_x: bool,
}

/// An actuated joint, in internal units (rad or mm, rad/s or mm/s).
#[derive(Debug, Clone, PartialEq)]
pub struct JointInfo {
    /// Module number (1-based from the base, as in the matrix).
    pub module: usize,
    pub kind: JointKind,
    pub min: f64,
    pub max: f64,
    pub max_speed: f64,
    pub max_accel: f64,
    /// Drive counts per internal unit (per rad or per mm).
    pub counts_per_unit: f64,
    /// TMCL bus address 1..8.
    pub address: u8,
    pub home: f64,
    /// The joint's drive and its units (the catalogue's, or the one that
    /// fits the joint).
    pub drive: crate::catalog::DriveProfile,
    /// Rated and maximum output torque (N·m) or force (N), when the
    /// catalogue gives them.
    pub rated_effort: Option<f64>,
    pub max_effort: Option<f64>,
}

impl JointInfo {
    /// Internal value from a user value (deg or mm).
    #[inline]
    pub fn from_user(&self, v: f64) -> f64 {
        match self.kind {
            JointKind::Revolute => v.to_radians(),
            JointKind::Prismatic => v,
        }
    }

    /// User value (deg or mm) from an internal value.
    #[inline]
    pub fn to_user(&self, v: f64) -> f64 {
        match self.kind {
            JointKind::Revolute => v.to_degrees(),
            JointKind::Prismatic => v,
        }
    }

    /// "deg" or "mm".
    pub fn unit(&self) -> &'static str {
        match self.kind {
            JointKind::Revolute => "deg",
            JointKind::Prismatic => "mm",
        }
    }
}

/// A centre point of a module for the paper's centre-distance check.
#[derive(Debug, Clone, Copy)]
pub struct CentrePoint {
    pub module: usize,
    pub part: Part,
    pub at: nalgebra::Point3<f64>,
}

/// The compiled chain.
#[derive(Debug, Clone)]
pub struct Chain {
    pub modules: Vec<ModuleLink>,
    pub joints: Vec<JointInfo>,
    /// From the last module's moving frame to the tool frame.
    pub tool: Iso,
    pub centres: Vec<CentrePoint>,
    /// Tool FK: segs[0] J(q0) segs[1] J(q1) ... segs[n], every joint about
    /// or along its local x.
    pub(crate) segs: Vec<Iso>,
    pub(crate) kinds: Vec<JointKind>,
    /// `segs` in the form the tool-FK pass multiplies fastest.
    pub(crate) path: Vec<Segment>,
    /// Link inertias and SI segments for the dynamics (dynamics.rs).
    pub(crate) mass: MassModel,
}

impl Chain {
    /// Compiles `scheme` against `catalog`.
    pub fn build(catalog: &Catalog, scheme: &Scheme) -> Result<Chain, BuildError> {
        if scheme.modules.is_empty() {
            return Err(BuildError::Empty);
        }
        let mut modules = vec![ModuleLink {
            type_id: catalog.base.id,
            mount: Iso::identity(),
            joint: None,
            axis: Iso::identity(),
            axis_inv: Iso::identity(),
            axis_is_x: true,
        }];
        let base = scheme.base_type(catalog);
        let mut types: Vec<&ModuleType> = vec![&base];
        let mut joints = Vec::new();
        let mut centres: Vec<CentrePoint> =
            base.centres.iter().map(|c| CentrePoint { module: 0, part: c.part, at: c.at.into() }).collect();
        for (i, m) in scheme.modules.iter().enumerate() {
            let number = i + 1;
            let ty = catalog
                .modules
                .iter()
                .find(|t| t.id == m.kind)
                .ok_or(BuildError::UnknownType { module: number, kind: m.kind })?;
            let parent = types[i];
            let place = parent.place(m.place).ok_or(BuildError::UnknownPlace {
                module: number,
                parent: i,
                parent_kind: parent.id,
                place: m.place,
            })?;
            if !(1..=4).contains(&m.orientation) {
                return Err(BuildError::BadOrientation { module: number, orientation: m.orientation });
            }
            let mount = face_frame(place.origin, place.normal, place.x) * quarter_turns_z(m.orientation - 1);
            let (axis, joint) = match &ty.joint {
                Some(j) => {
                    let index = joints.len();
                    let ov = scheme.joints.iter().find(|o| o.joint == index + 1);
                    let user_min = ov.and_then(|o| o.min).unwrap_or(j.min);
                    let user_max = ov.and_then(|o| o.max).unwrap_or(j.max);
                    let mut info = JointInfo {
                        module: number,
                        kind: j.kind,
                        min: 0.0,
                        max: 0.0,
                        max_speed: 0.0,
                        max_accel: 0.0,
                        counts_per_unit: 0.0,
                        address: ov.and_then(|o| o.address).unwrap_or((index + 1) as u8),
                        home: 0.0,
                        drive: j.drive.unwrap_or_else(|| {
                            crate::catalog::DriveProfile::fitting(
                                j.max_speed * j.counts_per_unit,
                                j.max_accel * j.counts_per_unit,
                            )
                        }),
                        rated_effort: j.rated_effort,
                        max_effort: j.max_effort,
                    };
                    info.min = info.from_user(user_min);
                    info.max = info.from_user(user_max);
                    info.max_speed = info.from_user(j.max_speed);
                    info.max_accel = info.from_user(j.max_accel);
                    // counts per internal unit = counts per user unit * user units per internal unit
                    info.counts_per_unit = j.counts_per_unit * info.to_user(1.0);
                    info.home = info.from_user(scheme.home.get(index).copied().unwrap_or(0.0));
                    joints.push(info);
                    (axis_frame(j.point, j.axis), Some(index))
                }
                None => (Iso::identity(), None),
            };
            centres.extend(ty.centres.iter().map(|c| CentrePoint { module: number, part: c.part, at: c.at.into() }));
            let axis_is_x = axis.rotation == nalgebra::Rotation3::identity();
            modules.push(ModuleLink { type_id: ty.id, mount, joint, axis, axis_inv: axis.inverse(), axis_is_x });
            types.push(ty);
        }
        let last = *types.last().expect("at least one module");
        let tool_place = last
            .place(scheme.tool.place)
            .ok_or(BuildError::UnknownToolPlace { module: scheme.modules.len(), place: scheme.tool.place })?;
        let [rx, ry, rz] = scheme.tool.rpy.map(f64::to_radians);
        let tool = face_frame(tool_place.origin, tool_place.normal, tool_place.x)
            * Iso::from_parts(
                nalgebra::Translation3::from(nalgebra::Vector3::from(scheme.tool.offset)),
                nalgebra::Rotation3::from_euler_angles(rx, ry, rz),
            );

        // Fold the constants between joints for the tool-only path.
        let mut segs = Vec::with_capacity(joints.len() + 1);
        let mut kinds = Vec::with_capacity(joints.len());
        let mut acc = Iso::identity();
        for link in &modules[1..] {
            acc *= link.mount;
            if let Some(j) = link.joint {
                acc *= link.axis;
                segs.push(acc);
                kinds.push(joints[j].kind);
                acc = link.axis_inv;
            }
        }
        segs.push(acc * tool);
        let mass = fold(&modules, &types, &segs, scheme.tool.payload);
        let path = segs.iter().map(Segment::new).collect();
        Ok(Chain { modules, joints, tool, centres, segs, kinds, path, mass })
    }

    /// Number of actuated joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Number of modules, the base included.
    pub fn module_count(&self) -> usize {
        self.modules.len()
    }

    /// Home pose, internal units.
    pub fn home(&self) -> Vec<f64> {
        self.joints.iter().map(|j| j.home).collect()
    }

    /// Mid-range of every joint, internal units.
    pub fn mid(&self) -> Vec<f64> {
        self.joints.iter().map(|j| 0.5 * (j.min + j.max)).collect()
    }

    /// Converts user values (deg / mm) to internal values.
    pub fn from_user(&self, user: &[f64]) -> Vec<f64> {
        self.joints.iter().zip(user).map(|(j, v)| j.from_user(*v)).collect()
    }

    /// Converts internal values to user values (deg / mm).
    pub fn to_user(&self, q: &[f64]) -> Vec<f64> {
        self.joints.iter().zip(q).map(|(j, v)| j.to_user(*v)).collect()
    }

    /// The same chain with its tool point moved by `extra` (a program's
    /// TOOL): FK, the Jacobian and IK then work on that point.
    pub fn with_tool(&self, extra: &Iso) -> Chain {
        let mut c = self.clone();
        c.tool *= extra;
        if let (Some(last), Some(fast)) = (c.segs.last_mut(), c.path.last_mut()) {
            *last *= extra;
            *fast = Segment::new(last);
        }
        c
    }

    /// The first joint outside its limits: (index, value), internal units.
    /// A tolerance of 1e-9 absorbs round-off at the bounds.
    pub fn out_of_limits(&self, q: &[f64]) -> Option<(usize, f64)> {
        self.joints.iter().zip(q).position(|(j, v)| !(*v >= j.min - 1e-9 && *v <= j.max + 1e-9)).map(|i| (i, q[i]))
    }
}
