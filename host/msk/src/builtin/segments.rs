//! Segment dimensions, mass properties and the joint geometry of the built-in model.
//!
//! Lengths come from the hub's own anthropometry (`stride_core::body::anthropometry`: Winter 2009
//! Fig. 4.1 ratios of height, or the measured dimensions), masses, mass centres and radii of
//! gyration from the same module (Winter 2009 Table 4.1; de Leva 1996 Table 4). What is added here:
//! - the pelvis width (inter-ASIS distance) from the hip joint centres with Bell, Pedersen & Brand
//!   (1990, *J. Biomech.* 23:617–621): the hip centre lies 0.36 PW lateral, 0.30 PW inferior and
//!   0.19 PW posterior of the ASIS midpoint, so the hip centres are 0.72 PW apart;
//! - the knee: a planar rolling–sliding knee of the project's own (see [`knee_translation`]);
//! - the ankle (talocrural) and subtalar axes after Inman (1976, *The Joints of the Ankle*) and
//!   Isman & Inman (1969, *Bull. Prosthet. Res.* 10-11:97–129).

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use stride_core::body::anthropometry::{BodyModel, Dimensions, MeasuredDimensions};
use stride_core::body::Segment;

/// Everything the model's geometry is scaled from, m.
#[derive(Clone, Copy, Debug)]
pub struct Dims {
    pub height: f64,
    /// Between the hip joint centres.
    pub hip_width: f64,
    /// Inter-ASIS distance (Bell et al. 1990: hip_width / 0.72).
    pub pelvis_width: f64,
    /// Hip joint centre to the knee centre (femoral condyle centre).
    pub thigh: f64,
    /// Knee centre to the ankle centre.
    pub shank: f64,
    pub ankle_height: f64,
    pub foot_length: f64,
    /// Hip centres to the lumbosacral joint.
    pub pelvis_height: f64,
    /// Radius of the femoral condyles' flexion facet (see [`knee_translation`]).
    pub condyle_radius: f64,
}

/// Hip centre spacing as a fraction of the inter-ASIS width (Bell et al. 1990: 2 × 0.36).
pub const HIP_WIDTH_PER_PELVIS_WIDTH: f64 = 0.72;
/// Femoral condyle flexion-facet radius ≈ 21 mm in an adult knee (Iwaki, Pinskerova & Freeman
/// 2000, *J. Bone Joint Surg. Br.* 82:1189–1195), scaled with the thigh (21 mm / 0.441 m).
pub const CONDYLE_RADIUS_PER_THIGH: f64 = 0.048;
/// Fraction of pure rolling of the condyles on the plateau: gives about 10 mm of posterior
/// femoral roll-back over 0–120° of flexion, the average of the medial (little) and lateral
/// (about 15–20 mm) condyles reported by Iwaki et al. (2000).
pub const ROLLING_FRACTION: f64 = 0.23;

impl Dims {
    pub fn new(height: f64, measured: &MeasuredDimensions) -> Dims {
        let d = Dimensions::measured(height as f32, measured);
        Dims::from_hub(&d)
    }

    pub fn from_hub(d: &Dimensions) -> Dims {
        let hip_width = d.hip_width as f64;
        let thigh = d.thigh as f64;
        Dims {
            height: d.height as f64,
            hip_width,
            pelvis_width: hip_width / HIP_WIDTH_PER_PELVIS_WIDTH,
            thigh,
            shank: d.shank as f64,
            ankle_height: d.ankle_height as f64,
            foot_length: d.foot_length as f64,
            pelvis_height: d.pelvis_height as f64,
            condyle_radius: CONDYLE_RADIUS_PER_THIGH * thigh,
        }
    }

    /// The reference body the muscle table is written for (1.80 m, all from height).
    pub fn reference() -> Dims {
        Dims::new(1.80, &MeasuredDimensions::default())
    }

    /// Ankle centre in the tibia frame (the tibia origin is on the plateau, R below the knee
    /// centre).
    pub fn ankle_in_tibia(&self) -> Vector3<f64> {
        Vector3::new(0.0, self.condyle_radius - self.shank, 0.0)
    }

    /// Subtalar joint (calcaneus origin) relative to the ankle centre, in the talus frame.
    pub fn subtalar_in_talus(&self) -> Vector3<f64> {
        Vector3::new(-0.05 * self.foot_length, -0.45 * self.ankle_height, 0.0)
    }

    /// Metatarsophalangeal joint (toes origin) relative to the ankle centre: 72 % of the foot
    /// length from the heel (the heel is 0.22 FL behind the ankle as in the hub's foot model),
    /// 0.25 AH above the sole.
    pub fn mtp_from_ankle(&self) -> Vector3<f64> {
        Vector3::new(0.50 * self.foot_length, -0.75 * self.ankle_height, 0.0)
    }
}

/// Mass, mass centre (body frame) and inertia about the mass centre.
#[derive(Clone, Copy, Debug)]
pub struct MassProps {
    pub mass: f64,
    pub com: Vector3<f64>,
    pub inertia: Matrix3<f64>,
}

fn v(v: stride_core::math::Vec3) -> Vector3<f64> {
    Vector3::new(v.x as f64, v.y as f64, v.z as f64)
}

fn seg_props(b: &BodyModel, s: Segment) -> MassProps {
    let si = b.segments[s.index()];
    MassProps {
        mass: si.mass as f64,
        com: v(si.com),
        inertia: Matrix3::from_diagonal(&v(si.inertia)),
    }
}

/// Parallel-axis sum of parts given with their COM positions in a common frame.
fn combine(parts: &[(MassProps, Vector3<f64>)]) -> MassProps {
    let mass: f64 = parts.iter().map(|(p, _)| p.mass).sum();
    let com = parts
        .iter()
        .map(|(p, origin)| (origin + p.com) * p.mass)
        .sum::<Vector3<f64>>()
        / mass.max(1e-12);
    let mut inertia = Matrix3::zeros();
    for (p, origin) in parts {
        let d = origin + p.com - com;
        inertia += p.inertia + p.mass * (Matrix3::identity() * d.dot(&d) - d * d.transpose());
    }
    MassProps { mass, com, inertia }
}

/// Mass properties of the model's bodies.
pub struct BodyMasses {
    pub pelvis: MassProps,
    pub torso: MassProps,
    pub femur: MassProps,
    pub tibia: MassProps,
    pub talus: MassProps,
    pub calcn: MassProps,
    pub toes: MassProps,
}

/// The hub's segment table (Winter 2009 / de Leva 1996) mapped onto the model's bodies. The
/// torso carries trunk, head and both arms hanging (parallel-axis theorem about the lumbar joint);
/// the hub's single foot is split into talus (8 %), calcaneus + midfoot (77 %) and toes (15 %) —
/// the project's split, with the calcaneus COM placed so the foot's total COM is the hub's.
pub fn masses(dims: &Dims, hub: &Dimensions, mass: f64) -> BodyMasses {
    let b = BodyModel::new(*hub, mass as f32);
    use Segment::*;
    let off = |s: Segment| v(hub.joint_offset(s));
    // Upper body relative to the lumbar joint (the Sternum origin), N-pose.
    let mut parts = vec![(seg_props(&b, Sternum), Vector3::zeros())];
    parts.push((seg_props(&b, Head), off(Head)));
    for (ua, fa, ha) in [
        (RightUpperArm, RightForearm, RightHand),
        (LeftUpperArm, LeftForearm, LeftHand),
    ] {
        let o_ua = off(Head) + off(ua);
        let o_fa = o_ua + off(fa);
        let o_ha = o_fa + off(ha);
        parts.push((seg_props(&b, ua), o_ua));
        parts.push((seg_props(&b, fa), o_fa));
        parts.push((seg_props(&b, ha), o_ha));
    }
    let torso = combine(&parts);
    let pelvis = seg_props(&b, Pelvis);
    let femur = seg_props(&b, RightUpperLeg);
    let mut tibia = seg_props(&b, RightLowerLeg);
    tibia.com.y += dims.condyle_radius;
    let foot = seg_props(&b, RightFoot);
    let small = |m: f64, r: f64| Matrix3::from_diagonal_element(0.4 * m * r * r);
    let talus_m = 0.08 * foot.mass;
    let toes_m = 0.15 * foot.mass;
    let calcn_m = foot.mass - talus_m - toes_m;
    let mtp = dims.mtp_from_ankle();
    let st = dims.subtalar_in_talus();
    let toes_com = Vector3::new(0.5 * (0.78 * dims.foot_length - mtp.x), 0.0, 0.0);
    // Foot COM (hub, relative to the ankle) = weighted sum of the three parts.
    let calcn_com_ankle = (foot.com * foot.mass - (mtp + toes_com) * toes_m) / calcn_m; // talus COM at the ankle
    BodyMasses {
        pelvis,
        torso,
        femur,
        tibia,
        talus: MassProps {
            mass: talus_m,
            com: Vector3::zeros(),
            inertia: small(talus_m, 0.02),
        },
        calcn: MassProps {
            mass: calcn_m,
            com: calcn_com_ankle - st,
            inertia: foot.inertia * (calcn_m / foot.mass),
        },
        toes: MassProps {
            mass: toes_m,
            com: toes_com,
            inertia: small(toes_m, 0.02),
        },
    }
}

/// Least-squares polynomial of `degree` through `(x, y)`, highest power first (OpenSim's
/// PolynomialFunction order).
pub fn polyfit(x: &[f64], y: &[f64], degree: usize) -> Vec<f64> {
    let n = x.len();
    let a = DMatrix::from_fn(n, degree + 1, |i, j| x[i].powi((degree - j) as i32));
    let b = DVector::from_column_slice(y);
    let svd = a.svd(true, true);
    match svd.solve(&b, 1e-14) {
        Ok(c) => c.iter().copied().collect(),
        Err(_) => vec![0.0; degree + 1],
    }
}

/// Knee range the fits cover: OpenSim's usual −120°…+10° (extension positive).
pub const KNEE_RANGE: [f64; 2] = [-2.0943951, 0.17453293];

/// Roll-back of the femoral condyle centre on the plateau, posterior positive, at knee angle q
/// (flexion negative).
fn rollback(dims: &Dims, q: f64) -> f64 {
    -ROLLING_FRACTION * dims.condyle_radius * q
}

/// The project's planar knee. The femoral condyles are a circle of radius R (centre C, the knee
/// centre, fixed in the femur) rolling and sliding on a flat tibial plateau: at knee angle q
/// (rotation of the tibia about Z, flexion negative) C sits R above the plateau and `s(q)`
/// behind the tibia origin, s = −ρ R q. The tibia origin, seen from the knee joint's femoral
/// frame at C, is then `t(q) = −R_z(q) (−s, R, 0)`: returned as (x, y).
pub fn knee_translation(dims: &Dims, q: f64) -> (f64, f64) {
    let s = rollback(dims, q);
    let r = dims.condyle_radius;
    (s * q.cos() + r * q.sin(), s * q.sin() - r * q.cos())
}

/// Knee centre (femoral condyle centre) in the tibia frame at knee angle q.
pub fn condyle_centre_in_tibia(dims: &Dims, q: f64) -> Vector3<f64> {
    Vector3::new(-rollback(dims, q), dims.condyle_radius, 0.0)
}

/// Patellar geometry (reference body, m): tibial tuberosity in the tibia frame; the quadriceps
/// tendon's attachment on the patellar base kept `PATELLA_RADIUS` from the knee centre (trochlear
/// radius ≈ 22 mm plus the patella's thickness ≈ 23 mm) and `PATELLAR_LIGAMENT` from the
/// tuberosity (patellar tendon ≈ 45 mm, an Insall–Salvati ratio near 1, plus the patella's
/// length ≈ 45 mm). Scaled with the shank.
pub const TUBEROSITY: [f64; 3] = [0.033, -0.055, 0.0];
pub const PATELLA_RADIUS: f64 = 0.045;
pub const PATELLAR_LIGAMENT: f64 = 0.090;

/// The quadriceps' patellar point in the tibia frame (x, y) at knee angle q: the anterior intersection of the
/// circle about the condyle centre and the circle about the tuberosity.
pub fn patella_in_tibia(dims: &Dims, q: f64) -> (f64, f64) {
    let k = dims.shank / Dims::reference().shank;
    let c = condyle_centre_in_tibia(dims, q);
    let t = Vector3::new(TUBEROSITY[0] * k, TUBEROSITY[1] * k, 0.0);
    let (r1, r2) = (PATELLA_RADIUS * k, PATELLAR_LIGAMENT * k);
    let d = t - c;
    let dist = d.norm();
    let cos_phi = ((r1 * r1 + dist * dist - r2 * r2) / (2.0 * r1 * dist)).clamp(-1.0, 1.0);
    let phi = cos_phi.acos();
    let base = d.y.atan2(d.x);
    // The anterior solution: rotate from C→T towards anterior-superior.
    let ang = base + phi;
    (c.x + r1 * ang.cos(), c.y + r1 * ang.sin())
}

/// Samples of a function of the knee angle over [`KNEE_RANGE`] for fitting.
pub fn knee_samples(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| KNEE_RANGE[0] + (KNEE_RANGE[1] - KNEE_RANGE[0]) * i as f64 / (n - 1) as f64)
        .collect()
}

/// Unit talocrural axis of the right ankle in the tibia frame (dorsiflexion positive): 82.7°
/// from the tibial long axis, lateral end low (Inman 1976), and about 6° externally rotated
/// in the transverse plane, lateral end posterior.
pub fn ankle_axis_right() -> Vector3<f64> {
    let tilt = (90.0f64 - 82.7).to_radians();
    let ext = 6.0f64.to_radians();
    Vector3::new(-ext.sin() * tilt.cos(), -tilt.sin(), ext.cos() * tilt.cos()).normalize()
}

/// Unit subtalar axis of the right foot in the talus frame (inversion positive): 42° up from
/// the horizontal and 23° medial of the foot's long axis (Isman & Inman 1969: 41° ± 9°,
/// 23° ± 11°), pointing anterior, superior, medial.
pub fn subtalar_axis_right() -> Vector3<f64> {
    let (inc, dev) = (42.0f64.to_radians(), 23.0f64.to_radians());
    Vector3::new(inc.cos() * dev.cos(), inc.sin(), -inc.cos() * dev.sin()).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::function::Function;

    #[test]
    fn knee_fits_follow_the_rolling_knee_and_the_patella_keeps_its_ligament() {
        let d = Dims::reference();
        let qs = knee_samples(60);
        let t: Vec<(f64, f64)> = qs.iter().map(|&q| knee_translation(&d, q)).collect();
        let fx = Function::Polynomial(polyfit(&qs, &t.iter().map(|p| p.0).collect::<Vec<_>>(), 6));
        let fy = Function::Polynomial(polyfit(&qs, &t.iter().map(|p| p.1).collect::<Vec<_>>(), 6));
        for i in 0..=200 {
            let q = KNEE_RANGE[0] + (KNEE_RANGE[1] - KNEE_RANGE[0]) * i as f64 / 200.0;
            let (x, y) = knee_translation(&d, q);
            assert!(
                (fx.value(q) - x).abs() < 5e-5 && (fy.value(q) - y).abs() < 5e-5,
                "q={q}"
            );
            // The condyle centre stays R above the plateau.
            let c = condyle_centre_in_tibia(&d, q);
            assert!((c.y - d.condyle_radius).abs() < 1e-15);
            let (px, py) = patella_in_tibia(&d, q);
            let p = Vector3::new(px, py, 0.0);
            assert!(((p - c).norm() - PATELLA_RADIUS).abs() < 1e-12);
            let tub = Vector3::from(TUBEROSITY);
            assert!(((p - tub).norm() - PATELLAR_LIGAMENT).abs() < 1e-12);
            assert!(px > c.x, "patella in front of the condyles");
        }
        // Flexion rolls the femur back on the plateau: the tibia moves forward under it.
        assert!(knee_translation(&d, -1.5).0 < knee_translation(&d, 0.0).0);
        assert!(condyle_centre_in_tibia(&d, -1.5).x < 0.0);
    }

    #[test]
    fn joint_axes_point_the_documented_ways() {
        let a = ankle_axis_right();
        assert!((a.norm() - 1.0).abs() < 1e-12 && a.z > 0.95 && a.y < 0.0 && a.x < 0.0);
        let s = subtalar_axis_right();
        assert!((s.norm() - 1.0).abs() < 1e-12 && s.x > 0.0 && s.y > 0.0 && s.z < 0.0);
        assert!((s.y.asin().to_degrees() - 42.0).abs() < 1e-9);
    }
}
