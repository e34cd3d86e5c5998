//! Foot–floor contact actuators that predict the ground reaction inside the muscle recruitment
//! (the seed's method, after Skals et al. 2017 and Fluit et al. 2014).
//!
//! Each foot carries `points` contact points 1 mm below its sole. Each point has five unilateral
//! actuators: one along the floor normal `n` and four along `n ± μ t₁`, `n ± μ t₂` (the edges of
//! the friction pyramid, t₁ anterior and t₂ lateral in the floor plane), so any non-negative
//! combination keeps the tangential force within μ times the normal force. A point is active when
//! it is lower than `height` above the floor and slower than `speed` (the seed's 0.03 m and
//! 1.2 m/s), on/off as in the seed or optionally with linear ramps (full strength below a
//! fraction of the thresholds, none at them), which keeps the predicted force from jumping when
//! a point crosses a threshold.
//!
//! The floor is the plane Y = 0 of ground (the lab frame: X anterior, Y up, Z right).

use nalgebra::Vector3;
use stride_msk::model::Model;

/// Parameters of the contact model; the defaults are the seed's values (Karatsidis et al.,
/// Methods: 18 points 1 mm beneath each foot, μ = 0.5, thresholds 0.03 m and 1.2 m/s, on/off),
/// with two additions that improve every figure: the floor calibrated per trial and the
/// forces' continuity across frames (each with the seed's behaviour as an option).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactParams {
    /// Friction coefficient of the pyramid.
    pub friction: f64,
    /// Activation height above the floor, m.
    pub height: f64,
    /// Activation speed, m/s.
    pub speed: f64,
    /// Depth of the points below the sole, m.
    pub depth: f64,
    /// Strength of each actuator as a fraction of body weight. Not given by the seed: with the
    /// cubic criterion it sets how contact forces weigh against muscle activity; at 0.3 BW per
    /// actuator a foot's 18 points can carry several body weights, and a point's activation in
    /// single support is comparable to the leg muscles'.
    pub strength_bw: f64,
    /// Linear ramps from full strength at `ramp_start` × threshold to none at the threshold
    /// (height and speed alike); `None` (the default): on/off as in the seed. With ramps a foot
    /// landing or lifting off loads or unloads its points gradually; on subject01 walk1 a start
    /// of 0.5 improves every ground and joint reaction figure on gait2392 and the built-in model
    /// alike (starts 0.3–0.7 all do), an option rather than the default so the model stays the
    /// seed's unless asked.
    pub ramp_start: Option<f64>,
    /// What a point's height is measured from ([`FloorLevel`]). The default, one floor level
    /// calibrated per trial from the model's own stance, keeps the seed's thresholds and on/off
    /// activation; on subject01 walk1 the IMU-driven points rest 4 mm below ground's Y = 0 and
    /// the calibration improves every ground and joint reaction figure slightly (vertical RMSD
    /// 5.0 → 4.9 %BW, AP 3.6 → 3.4, knee / hip / ankle PD ρ +0.003 / +0.001 / +0.003, sensor
    /// seeds 1–3 alike). `Ground` is the seed's plane Y = 0.
    pub floor: FloorLevel,
    /// How the strength is shared among a foot's points ([`StrengthShare`]).
    pub share: StrengthShare,
    /// The contact actuators' exponent in the criterion `Σ A (f/N)^p`; None: the muscles'
    /// (the seed: one criterion for all). 2 makes a foot's contact term the elastic energy of
    /// a sole of linear springs (`Σ f² / k`) rather than a muscle-like effort: the contacts'
    /// share of the criterion on subject01 walk1 rises 17 → 38 %, and with ramps
    /// (`ramp_start` 0.25) every ground and joint figure improves on gait2392 and the built-in
    /// model (hip PD 0.856 → 0.874, built-in 0.835 → 0.905), an option since hip PD stays
    /// under its goal.
    pub exponent: Option<u32>,
    /// Weight A of the four friction-pyramid edge actuators relative to the normal one's 1
    /// (the seed: 1). Below 1 tangential force (and normal force through the edges) is
    /// cheaper than through the normal actuator.
    pub edge_weight: f64,
    /// The floor's own velocity in ground, m/s: a treadmill belt's (X anterior). A point's
    /// speed for the activation is taken relative to it, as the seed's threshold means the
    /// foot's slip on the surface it stands on. Zero (the default) for a floor at rest, and
    /// for IMU-driven motion, whose world is the stance foot's surface by construction.
    pub floor_velocity: Vector3<f64>,
    /// Continuity of the contact forces across frames, as a time constant τ (s): each contact
    /// actuator's criterion gains `μ (a − a₀)²`, with `a₀` the force it had in the previous
    /// frame over its strength now and `μ = (τ/Δt)²` (so the term is `τ² ȧ²` whatever the frame
    /// rate). A foot's load then builds and falls over time as a sole's does, instead of
    /// jumping to each frame's cheapest split between the feet. The default,
    /// [`CONTINUITY_S`], is the time constant of the kinematics' 6 Hz low-pass filter: the
    /// filtered motion carries no change faster than that, so neither should the forces that
    /// balance it. None: the seed's per-frame criterion. On subject01 walk1 (gait2392) the
    /// default raises every ground and joint figure against None, on the IMU motion (hip PD
    /// 0.856 → 0.895, knee 0.952 → 0.976, AP 0.954 → 0.981, vertical RMSD 4.9 → 4.2 %BW) and
    /// on the optical one (hip 0.899 → 0.922), sensor seeds 2–3 and the built-in model alike
    /// (hip 0.836 → 0.871); 0.03–0.07 s do too.
    pub continuity_s: Option<f64>,
}

/// How a foot's contact strength is shared among its points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StrengthShare {
    /// Each point `strength_bw` × body weight, times its activation (the seed, after Skals et
    /// al. 2017): a foot with few active points (a heel strike, a push-off on the toes) is
    /// strong only in proportion, and with a convex criterion costs more to load.
    Point,
    /// Each foot `points × strength_bw` × body weight, shared among its points in proportion
    /// to their activations: a foot is as strong on three points as on eighteen, so the split
    /// between the feet is not biased towards the foot with more points down.
    Foot,
}

/// Each point's strength as a multiple of `strength_bw × BW`, from the points' activations.
pub fn strength_factors(share: StrengthShare, points: &[ContactPoint], act: &[f64]) -> Vec<f64> {
    match share {
        StrengthShare::Point => act.to_vec(),
        StrengthShare::Foot => {
            let mut sum = [0.0f64; 2];
            let mut count = [0usize; 2];
            for (p, a) in points.iter().zip(act) {
                sum[p.foot.min(1)] += a;
                count[p.foot.min(1)] += 1;
            }
            points
                .iter()
                .zip(act)
                .map(|(p, a)| {
                    let f = p.foot.min(1);
                    if sum[f] > 0.0 {
                        a * count[f] as f64 / sum[f]
                    } else {
                        0.0
                    }
                })
                .collect()
        }
    }
}

/// Where a contact point's height for the activation criterion is measured from.
///
/// The IMU-driven model's feet are placed on the floor by the pelvis tracking, not by the
/// plates, so in stance they need not sit at ground's Y = 0: they sink below it or stand above,
/// and a sole placed from foot proportions has not the subject's shape. A lab calibrates both
/// from the model's own stance: the heights at which the points rest when they bear load.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FloorLevel {
    /// Ground's plane Y = 0 (the seed).
    Ground,
    /// One floor for the trial: the median over all points of their resting heights.
    Trial,
    /// One per foot: the median of that foot's points' resting heights.
    Foot,
    /// Each point its own resting height (the sole's shape as the motion shows it).
    Point,
}

/// A point's resting height over a trial: the 5th percentile of its heights (each point spends
/// well over 5 % of a walk in stance, where it rests; the percentile rather than the minimum
/// keeps a heel strike's brief overshoot out). NaN for no finite heights.
pub fn resting_height(heights: &[f64]) -> f64 {
    let mut h: Vec<f64> = heights.iter().copied().filter(|v| v.is_finite()).collect();
    if h.is_empty() {
        return f64::NAN;
    }
    h.sort_by(f64::total_cmp);
    h[((h.len() - 1) as f64 * 0.05).round() as usize]
}

fn median(mut v: Vec<f64>) -> f64 {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Each point's floor height for [`activation`] under `level`, from the points' heights over the
/// trial (`heights[k]`: point k's series).
pub fn floor_levels(level: FloorLevel, points: &[ContactPoint], heights: &[Vec<f64>]) -> Vec<f64> {
    let resting: Vec<f64> = heights.iter().map(|h| resting_height(h)).collect();
    match level {
        FloorLevel::Ground => vec![0.0; points.len()],
        FloorLevel::Trial => vec![median(resting.clone()); points.len()],
        FloorLevel::Foot => {
            let per_foot = [0, 1].map(|f| {
                median(
                    points
                        .iter()
                        .zip(&resting)
                        .filter(|(p, _)| p.foot == f)
                        .map(|(_, r)| *r)
                        .collect(),
                )
            });
            points.iter().map(|p| per_foot[p.foot.min(1)]).collect()
        }
        FloorLevel::Point => resting
            .iter()
            .map(|r| if r.is_finite() { *r } else { 0.0 })
            .collect(),
    }
}

impl Default for ContactParams {
    fn default() -> Self {
        Self {
            friction: 0.5,
            height: 0.03,
            speed: 1.2,
            depth: 0.001,
            strength_bw: 0.3,
            ramp_start: None,
            floor: FloorLevel::Trial,
            share: StrengthShare::Point,
            exponent: None,
            edge_weight: 1.0,
            floor_velocity: Vector3::zeros(),
            continuity_s: Some(CONTINUITY_S),
        }
    }
}

/// The default continuity time constant: `1 / (2π · 6 Hz)`, the kinematics' default low-pass
/// filter's ([`ContactParams::continuity_s`]).
pub const CONTINUITY_S: f64 = 1.0 / (2.0 * std::f64::consts::PI * 6.0);

/// One contact point on a body.
#[derive(Clone, Copy, Debug)]
pub struct ContactPoint {
    pub body: usize,
    /// In the body frame, m.
    pub location: Vector3<f64>,
    /// 0: right foot, 1: left foot.
    pub foot: usize,
}

/// The five actuator directions in ground (unnormalised: the normal component is one).
pub fn directions(mu: f64) -> [Vector3<f64>; 5] {
    let n = Vector3::y();
    [
        n,
        n + Vector3::x() * mu,
        n - Vector3::x() * mu,
        n + Vector3::z() * mu,
        n - Vector3::z() * mu,
    ]
}

/// Per-foot sole geometry, from the model in its default (standing) pose: the ankle joint
/// centre, the foot's forward direction, and its length.
#[derive(Clone, Copy, Debug)]
pub struct FootGeometry {
    pub calcn: usize,
    pub toes: Option<usize>,
    /// Ankle joint centre in ground at the default pose.
    pub ankle: Vector3<f64>,
    /// Forward along the foot (the calcaneus X axis, levelled) in ground at the default pose.
    pub forward: Vector3<f64>,
    /// Foot length (heel to toe tip), m.
    pub length: f64,
    /// Sole plane height in ground at the default pose.
    pub sole_y: f64,
}

impl FootGeometry {
    /// The foot's heel point (on the sole, at the back) and its forward direction in the
    /// floor plane, with the calcaneus at `calcn` (its pose now) given its pose in the default
    /// pose `calcn_default`: the line along which a centre of pressure progresses from heel
    /// (0) to toe tip (1, at `length`).
    pub fn heel_line(
        &self,
        calcn_default: &stride_msk::model::Xform,
        calcn: &stride_msk::model::Xform,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let mut heel = self.ankle - self.forward * (ANKLE_FROM_HEEL * self.length);
        heel.y = self.sole_y;
        let heel = calcn.apply(&calcn_default.inverse().apply(&heel));
        let mut forward = calcn.rot * (calcn_default.rot.transpose() * self.forward);
        forward.y = 0.0;
        (heel, forward.try_normalize(1e-9).unwrap_or(self.forward))
    }
}

/// Foot proportions relative to its length L (adult anthropometry, Winter 2009 Table 4.1 /
/// Drillis & Contini: foot length 0.152 H, ankle height 0.039 H): the ankle centre 0.257 L above
/// the sole and 0.23 L in front of the heel, the ball of the foot 0.73 L from the heel.
pub const ANKLE_HEIGHT: f64 = 0.039 / 0.152;
pub const ANKLE_FROM_HEEL: f64 = 0.23;
pub const BALL_FROM_HEEL: f64 = 0.73;

/// Why a model's feet could not be found.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum FootGeometryError {
    /// No calcaneus body on this side (`side`: "r" or "l").
    #[error("model {model} has no body calcn_{side} for the foot contact points")]
    NoCalcaneus { model: String, side: &'static str },
    /// The calcaneus' X axis (forward) is vertical in the default pose.
    #[error("model {model}: calcn_{side}'s X axis is vertical")]
    VerticalFoot { model: String, side: &'static str },
}

/// Finds each foot's bodies by the names OpenSim's gait models (and stride's built-in model)
/// use: `calcn_r`/`toes_r` and the ankle joint `ankle_r` (its child frame is the ankle centre).
/// The foot's length follows from the ankle-to-ball distance (the MTP joint, the calcaneus'
/// child), `ankle_height` (× L) sets the sole plane below the ankle centre.
pub fn foot_geometry(
    model: &Model,
    ankle_height: f64,
) -> Result<[FootGeometry; 2], FootGeometryError> {
    let mut poses = Vec::new();
    stride_msk::kinematics::body_poses(model, &model.default_q(), &mut poses);
    let one = |side: &'static str| -> Result<FootGeometry, FootGeometryError> {
        let calcn = model.body_index(&format!("calcn_{side}")).ok_or_else(|| {
            FootGeometryError::NoCalcaneus {
                model: model.name.clone(),
                side,
            }
        })?;
        let toes = model.body_index(&format!("toes_{side}"));
        let x_calcn = poses[calcn];
        let ankle = model
            .joints
            .iter()
            .find(|j| j.name == format!("ankle_{side}"))
            .map(|j| poses[j.child_body].compose(&j.child_offset).trans)
            .unwrap_or(x_calcn.trans);
        let mut forward = x_calcn.rot * Vector3::x();
        forward.y = 0.0;
        let forward =
            forward
                .try_normalize(1e-9)
                .ok_or_else(|| FootGeometryError::VerticalFoot {
                    model: model.name.clone(),
                    side,
                })?;
        let ball = model
            .joints
            .iter()
            .find(|j| j.parent_body == calcn)
            .map(|j| x_calcn.apply(&j.parent_offset.trans));
        let to_ball = ball.map_or(0.0, |b| (b - ankle).dot(&forward));
        let length = if to_ball > 0.03 {
            to_ball / (BALL_FROM_HEEL - ANKLE_FROM_HEEL)
        } else {
            0.26
        };
        Ok(FootGeometry {
            calcn,
            toes,
            ankle,
            forward,
            length,
            sole_y: ankle.y - ankle_height * length,
        })
    };
    Ok([one("r")?, one("l")?])
}

/// 18 points per foot, in ground at the default pose: five rows of three across the sole from
/// heel to ball (on the calcaneus) and a row of three under the toes. Breadths follow an adult
/// foot's proportions: about a quarter of its length at the heel and two fifths at the ball.
/// Each point is then carried by the body under it.
pub fn sole_points(model: &Model, feet: &[FootGeometry; 2], depth: f64) -> Vec<ContactPoint> {
    let mut poses = Vec::new();
    stride_msk::kinematics::body_poses(model, &model.default_q(), &mut poses);
    let mut out = Vec::new();
    for (foot, g) in feet.iter().enumerate() {
        let l = g.length;
        let lateral = g.forward.cross(&Vector3::y()) * -1.0; // ground Z for a forward X
        let heel = g.ankle - g.forward * (ANKLE_FROM_HEEL * l);
        let (heel_w, ball_w) = (0.25 * l, 0.40 * l);
        let mut place = |along: f64, across: f64, body: usize| {
            let mut p = heel + g.forward * (along * l) + lateral * across;
            p.y = g.sole_y - depth;
            out.push(ContactPoint {
                body,
                location: poses[body].inverse().apply(&p),
                foot,
            });
        };
        for &f in &[0.04, 0.21, 0.38, 0.56, BALL_FROM_HEEL] {
            let w = heel_w + (ball_w - heel_w) * (f / BALL_FROM_HEEL);
            for &s in &[-0.4, 0.0, 0.4] {
                place(f, s * w, g.calcn);
            }
        }
        for &s in &[-0.3, 0.0, 0.3] {
            place(0.9, s * 0.8 * ball_w, g.toes.unwrap_or(g.calcn));
        }
    }
    out
}

/// A point's activation: 1 below both thresholds, 0 above either, ramps between if asked.
pub fn activation(p: &ContactParams, height: f64, speed: f64) -> f64 {
    match p.ramp_start {
        None => {
            if height < p.height && speed < p.speed {
                1.0
            } else {
                0.0
            }
        }
        Some(r) => {
            let ramp = |x: f64, lim: f64| {
                let lo = r * lim;
                if x <= lo {
                    1.0
                } else if x >= lim {
                    0.0
                } else {
                    (lim - x) / (lim - lo)
                }
            };
            ramp(height.max(0.0), p.height) * ramp(speed, p.speed)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_heel_line_moves_with_the_calcaneus() {
        use stride_msk::model::Xform;
        let g = FootGeometry {
            calcn: 0,
            toes: None,
            ankle: Vector3::new(0.0, 0.07, 0.1),
            forward: Vector3::x(),
            length: 0.26,
            sole_y: 0.003,
        };
        let default = Xform {
            rot: nalgebra::Matrix3::identity(),
            trans: Vector3::new(0.0, 0.05, 0.1),
        };
        let (heel, forward) = g.heel_line(&default, &default);
        assert!((heel - Vector3::new(-ANKLE_FROM_HEEL * 0.26, 0.003, 0.1)).norm() < 1e-12);
        assert!((forward - Vector3::x()).norm() < 1e-12);
        // Turned 90° to the left (about +Y: X → −Z) and carried 1 m forward, the toes raised
        // 20° (about the foot's own Z): the line turns with the foot and stays level.
        let turn =
            nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_2)
                * nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), 20f64.to_radians());
        let now = Xform {
            rot: *turn.matrix(),
            trans: Vector3::new(1.0, 0.05, 0.1),
        };
        let (heel, forward) = g.heel_line(&default, &now);
        assert!(
            (forward - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-9,
            "{forward}"
        );
        let expected = now.apply(&default.inverse().apply(&Vector3::new(
            -ANKLE_FROM_HEEL * 0.26,
            0.003,
            0.1,
        )));
        assert!((heel - expected).norm() < 1e-12);
        assert!((heel.x - 1.0).abs() < 1e-9 && heel.z > 0.1, "{heel}");
    }

    fn point(foot: usize) -> ContactPoint {
        ContactPoint {
            body: 0,
            location: Vector3::zeros(),
            foot,
        }
    }

    /// A point's heights over a walk: resting at `rest` for 60 % of the samples (one sample
    /// 5 mm lower: a heel strike's overshoot), swinging up to 12 cm the rest.
    fn walk(rest: f64) -> Vec<f64> {
        (0..200)
            .map(|k| match k {
                7 => rest - 0.005,
                k if k % 100 < 60 => rest + 0.0002 * (k % 3) as f64,
                k => rest + 0.12 * ((k % 100 - 60) as f64 / 40.0 * std::f64::consts::PI).sin(),
            })
            .collect()
    }

    #[test]
    fn the_floor_is_where_the_points_rest() {
        assert!((resting_height(&walk(-0.004)) + 0.004).abs() < 5e-4);
        assert!(resting_height(&[f64::NAN]).is_nan());
        let points = [point(0), point(0), point(1), point(1)];
        let heights = [walk(-0.002), walk(-0.004), walk(-0.006), walk(-0.012)];
        let floor = |level| floor_levels(level, &points, &heights);
        assert_eq!(floor(FloorLevel::Ground), vec![0.0; 4]);
        let trial = floor(FloorLevel::Trial);
        assert!(trial.iter().all(|f| (f + 0.005).abs() < 5e-4), "{trial:?}");
        let foot = floor(FloorLevel::Foot);
        assert!(
            (foot[0] + 0.003).abs() < 5e-4 && (foot[3] + 0.009).abs() < 5e-4,
            "{foot:?}"
        );
        let each = floor(FloorLevel::Point);
        for (f, want) in each.iter().zip([-0.002, -0.004, -0.006, -0.012]) {
            assert!((f - want).abs() < 5e-4, "{each:?}");
        }
        // 2.8 cm above ground's plane is 3.3 cm above a floor 5 mm down: off at the seed's 3 cm.
        let p = ContactParams::default();
        assert_eq!(activation(&p, 0.028 - trial[0], 0.1), 0.0);
        assert_eq!(activation(&p, 0.028, 0.1), 1.0);
    }

    #[test]
    fn a_foot_shares_its_strength_among_its_active_points() {
        let points = [point(0), point(0), point(0), point(1), point(1), point(1)];
        let act = [1.0, 0.0, 0.0, 1.0, 1.0, 0.5];
        assert_eq!(strength_factors(StrengthShare::Point, &points, &act), act);
        let f = strength_factors(StrengthShare::Foot, &points, &act);
        // Right foot on one point: that point carries the whole foot's three shares.
        assert!(
            (f[0] - 3.0).abs() < 1e-12 && f[1] == 0.0 && f[2] == 0.0,
            "{f:?}"
        );
        // Left foot: 2.5 activations share three points' strength in proportion.
        for (got, want) in f[3..].iter().zip([1.2, 1.2, 0.6]) {
            assert!((got - want).abs() < 1e-12, "{f:?}");
        }
        let per_foot = |foot| -> f64 {
            (0..6)
                .filter(|&k| points[k].foot == foot)
                .map(|k| f[k])
                .sum()
        };
        assert!((per_foot(0) - 3.0).abs() < 1e-12 && (per_foot(1) - 3.0).abs() < 1e-12);
        // A foot in the air stays off.
        assert!(strength_factors(StrengthShare::Foot, &points, &[0.0; 6])
            .iter()
            .all(|v| *v == 0.0));
    }

    #[test]
    fn contact_points_switch_at_the_seeds_thresholds_or_ramp() {
        let on_off = ContactParams {
            ramp_start: None,
            ..ContactParams::default()
        };
        assert_eq!(activation(&on_off, 0.029, 1.19), 1.0);
        assert_eq!(activation(&on_off, 0.031, 0.1), 0.0);
        assert_eq!(activation(&on_off, 0.0, 1.21), 0.0);
        let ramp = ContactParams {
            ramp_start: Some(0.5),
            ..ContactParams::default()
        };
        assert_eq!(activation(&ramp, 0.01, 0.5), 1.0);
        assert!((activation(&ramp, 0.0225, 0.5) - 0.5).abs() < 1e-12);
        assert!((activation(&ramp, 0.0, 0.9) - 0.5).abs() < 1e-12);
        assert_eq!(activation(&ramp, 0.03, 0.0), 0.0);
    }

    #[test]
    fn the_friction_pyramid_keeps_tangential_force_within_mu_times_normal() {
        let d = directions(0.5);
        assert_eq!(d[0], Vector3::y());
        for v in &d[1..] {
            assert!((v.y - 1.0).abs() < 1e-12);
            assert!(((v.x * v.x + v.z * v.z).sqrt() - 0.5).abs() < 1e-12);
        }
    }
}
