//! The pelvis translation of an orientation-driven model, from foot contacts: the hub's own
//! tracker (stride-core's [`PelvisTracker`]: a foot point on the floor stays put, strapdown of the
//! pelvis acceleration in flight, a slow pull of contact points onto the floor) run on the
//! model's geometry, so the model's own stance foot does not slide whatever its segment lengths.

use super::contact::{foot_geometry, sole_points, ContactPoint, FootGeometry, FootGeometryError};
use nalgebra::Vector3;
use stride_core::body::tracking::{PelvisTracker, TrackerParams};
use stride_core::math::Vec3;
use stride_msk::kinematics::body_poses;
use stride_msk::model::{Model, MotionType, Xform};

/// The model's sole contact points (see [`sole_points`]).
pub fn model_sole_points(model: &Model, feet: &[FootGeometry; 2], depth: f64) -> Vec<ContactPoint> {
    sole_points(model, feet, depth)
}

/// Why a model's root translation cannot be tracked.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum TranslationError {
    /// The feet the tracking stands on.
    #[error(transparent)]
    Foot(#[from] FootGeometryError),
    #[error("model {model} has no joint to ground")]
    NoGroundJoint { model: String },
    #[error(
        "model {model}: the joint to ground ({joint}) has {count} translational coordinates; the pelvis translation needs one to three"
    )]
    RootTranslations {
        model: String,
        joint: String,
        count: usize,
    },
}

/// Tracks the root translation of a model from its feet.
pub struct Translation {
    tracker: PelvisTracker,
    /// Heel and toe point per foot: (body, location).
    points: [[(usize, Vector3<f64>); 2]; 2],
    /// Root joint translational coordinates and the pelvis body.
    coords: Vec<usize>,
    pelvis: usize,
    started: bool,
    poses: Vec<Xform>,
}

fn v3(v: Vector3<f64>) -> Vec3 {
    Vec3::new(v.x as f32, v.y as f32, v.z as f32)
}

impl Translation {
    pub fn new(model: &Model, ankle_height: f64) -> Result<Self, TranslationError> {
        let feet = foot_geometry(model, ankle_height)?;
        let pts = model_sole_points(model, &feet, 0.0);
        // Heel: the centre of the first row; toe: the centre of the toes' row.
        let per_foot = |foot: usize| -> [(usize, Vector3<f64>); 2] {
            let mine: Vec<&ContactPoint> = pts.iter().filter(|p| p.foot == foot).collect();
            let heel = mine
                .get(1)
                .map_or((feet[foot].calcn, Vector3::zeros()), |p| {
                    (p.body, p.location)
                });
            let toe = mine
                .get(mine.len().saturating_sub(2))
                .map_or(heel, |p| (p.body, p.location));
            [heel, toe]
        };
        let root = model
            .joints
            .iter()
            .find(|j| j.parent_body == 0)
            .ok_or_else(|| TranslationError::NoGroundJoint {
                model: model.name.clone(),
            })?;
        let coords: Vec<usize> = root
            .coords
            .iter()
            .copied()
            .filter(|&c| model.coordinates[c].motion == MotionType::Translational)
            .collect();
        if coords.is_empty() || coords.len() > 3 {
            return Err(TranslationError::RootTranslations {
                model: model.name.clone(),
                joint: root.name.clone(),
                count: coords.len(),
            });
        }
        Ok(Self {
            tracker: PelvisTracker::new(TrackerParams::default()),
            points: [per_foot(0), per_foot(1)],
            coords,
            pelvis: root.child_body,
            started: false,
            poses: Vec::new(),
        })
    }

    /// Sets `q`'s root translation for this frame (its rotations already fitted); `pelvis_acc`
    /// is the measured pelvis acceleration (world, gravity removed), `dt` the time since the
    /// previous frame.
    pub fn update(&mut self, model: &Model, q: &mut [f64], pelvis_acc: Vector3<f64>, dt: f64) {
        for &c in &self.coords {
            q[c] = 0.0;
        }
        body_poses(model, q, &mut self.poses);
        let origin = self.poses[self.pelvis].trans;
        let rel = self
            .points
            .map(|foot| foot.map(|(b, p)| v3(self.poses[b].apply(&p) - origin)));
        let track = if !self.started {
            self.started = true;
            self.tracker.reset(&rel);
            self.tracker.track()
        } else {
            self.tracker.update(&rel, v3(pelvis_acc), dt as f32)
        };
        let target = Vector3::new(
            track.position.x as f64,
            track.position.y as f64,
            track.position.z as f64,
        );
        // The root translation is affine in its coordinates: solve J Δ = target − origin in
        // the least-squares sense, so a planar root (two coordinates) follows the tracked
        // position in its plane.
        let mut jac = nalgebra::DMatrix::<f64>::zeros(3, self.coords.len());
        let h = 1e-3;
        for (k, &c) in self.coords.iter().enumerate() {
            q[c] = h;
            body_poses(model, q, &mut self.poses);
            let d = (self.poses[self.pelvis].trans - origin) / h;
            jac.set_column(k, &d);
            q[c] = 0.0;
        }
        let rhs = nalgebra::DVector::from_column_slice((target - origin).as_slice());
        let delta = jac
            .clone()
            .svd(true, true)
            .solve(&rhs, 1e-9)
            .unwrap_or_else(|_| nalgebra::DVector::zeros(self.coords.len()));
        for (k, &c) in self.coords.iter().enumerate() {
            q[c] = delta[k];
        }
    }
}

/// Complementary fusion of the contact-tracked pelvis position with the pelvis sensor's measured
/// acceleration: the position follows the tracking below `fc` and the double integral of the
/// measured acceleration above it (`x = X_a + LP(x_track − X_a)`, with `X_a` the acceleration
/// integrated from the tracked start and LP a zero-phase 3rd-order Butterworth). Differentiated
/// twice, the result's acceleration is the measured one above `fc`: the sensor's
/// accelerometer sees the body's within-step dynamics (the ground reaction's shape) far better
/// than a twice-differentiated position does.
pub fn fuse_position(dt: f64, x_track: &[f64], a_meas: &[f64], fc: f64) -> Vec<f64> {
    let n = x_track.len();
    if n < 4 || a_meas.len() != n {
        return x_track.to_vec();
    }
    let mut xa = vec![0.0; n];
    xa[0] = x_track[0];
    let mut v = (x_track[1] - x_track[0]) / dt;
    for i in 1..n {
        let a_mid = 0.5 * (a_meas[i - 1] + a_meas[i]);
        xa[i] = xa[i - 1] + v * dt + 0.5 * a_meas[i - 1] * dt * dt;
        v += a_mid * dt;
        // Keep the same second-order accuracy as the trapezoid on v.
        xa[i] += (a_meas[i] - a_meas[i - 1]) * dt * dt / 6.0;
    }
    let d: Vec<f64> = (0..n).map(|i| x_track[i] - xa[i]).collect();
    let padn = n / 2;
    let lp = stride_lab::signal::lowpass_iir(&stride_lab::signal::pad(&d, padn), dt, fc);
    (0..n).map(|i| xa[i] + lp[i + padn]).collect()
}

impl Translation {
    /// The root translational coordinate along each of ground's X, Y, Z (None along an axis a
    /// planar root does not translate on), when the root joint's translation axes are
    /// ground's, as in OpenSim's gait models; None if they are not.
    pub fn world_axes_coords(&self, model: &Model) -> Option<[Option<usize>; 3]> {
        stride_msk::model::root_translation_axes(model)
    }

    /// The pelvis body index.
    pub fn pelvis_body(&self) -> usize {
        self.pelvis
    }
}

pub use stride_msk::model::root_translation_coords;
