//! The predicted centres of pressure against the plates' carried onto the model's own feet:
//! per phase of the gait, and their travel along the foot from heel to toe.

use super::evaluation::Evaluation;
use super::sampling::nearest;
use nalgebra::Vector3;
use stride_host::kinetics::Kinetics;
use stride_msk::kinematics::body_poses;
use stride_msk::model::Model;

/// The predicted centres of pressure against the plates' carried onto the model's own feet
/// ([`stride_host::kinetics::measured_carried`]): both in the IMU-driven world, so the model's place
/// on the floor does not enter. Per phase — [single support (the one loaded foot), the trailing
/// foot in double support, the leading foot] — mean and RMS of (predicted − carried) along the
/// walk (ground's X, positive: in front) and across it (positive: lateral), m, and the frames.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CopAgainstCarried {
    /// Per phase: [mean AP, RMS AP, mean lateral, RMS lateral].
    pub phases: [[f64; 4]; 3],
    pub frames: [usize; 3],
}

/// The phases of [`CopAgainstCarried`].
pub const COP_PHASES: [&str; 3] = ["single support", "trailing foot", "leading foot"];

/// [`CopAgainstCarried`] from per-frame feet (right, left) of the prediction and of the carried
/// plates, each carried frame matched with the predicted frame nearest in time. A foot counts
/// as loaded over 20 N on the plates; frames where the prediction leaves it unloaded (no
/// centre of pressure) are left out.
pub fn cop_against_carried(
    pred_t: &[f64],
    pred: &[[stride_host::kinetics::FootReaction; 2]],
    carried_t: &[f64],
    carried: &[[stride_host::kinetics::FootReaction; 2]],
) -> CopAgainstCarried {
    let mut sums = [[0.0f64; 4]; 3];
    let mut n = [0usize; 3];
    if pred_t.is_empty() {
        return CopAgainstCarried::default();
    }
    for (&t, c) in carried_t.iter().zip(carried) {
        let k = nearest(pred_t, t);
        let loaded = [c[0].force.y > 20.0, c[1].force.y > 20.0];
        let roles: Vec<(usize, usize)> = match loaded {
            [true, true] => {
                let trailing = usize::from(c[1].cop.x < c[0].cop.x);
                vec![(1, trailing), (2, 1 - trailing)]
            }
            [true, false] => vec![(0, 0)],
            [false, true] => vec![(0, 1)],
            [false, false] => Vec::new(),
        };
        for (phase, side) in roles {
            let (p, m) = (pred[k][side].cop, c[side].cop);
            if !(p.x.is_finite() && m.x.is_finite()) {
                continue;
            }
            let ap = p.x - m.x;
            // Ground's Z points right: lateral is +Z for the right foot, −Z for the left.
            let lateral = (p.z - m.z) * if side == 0 { 1.0 } else { -1.0 };
            let s = &mut sums[phase];
            s[0] += ap;
            s[1] += ap * ap;
            s[2] += lateral;
            s[3] += lateral * lateral;
            n[phase] += 1;
        }
    }
    let mut out = CopAgainstCarried {
        frames: n,
        ..Default::default()
    };
    for (o, (s, &n)) in out.phases.iter_mut().zip(sums.iter().zip(&n)) {
        if n > 0 {
            let n = n as f64;
            *o = [s[0] / n, (s[1] / n).sqrt(), s[2] / n, (s[3] / n).sqrt()];
        } else {
            *o = [f64::NAN; 4];
        }
    }
    out
}

/// Where the centre of pressure travels along each loaded foot, predicted and carried (the
/// plates' on the model's own foot), as a fraction of the foot's length from its heel (0) to
/// its toe tip (1): the 5th, 50th and 95th percentiles over the frames both load the foot
/// (20 N). A healthy walk rolls from near the heel at heel strike to the forefoot at push-off;
/// a prediction whose range is narrower than the plates' puts the ground reaction's lever arms
/// about the ankle, knee and hip short at both ends of stance.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CopAlongFoot {
    pub carried: [f64; 3],
    pub predicted: [f64; 3],
    pub frames: usize,
}

/// A foot's line for [`cop_along_foot`]: its heel point, its forward direction in the floor
/// plane, its length (m).
pub type FootLine = (Vector3<f64>, Vector3<f64>, f64);

/// The percentiles of [`CopAlongFoot`].
pub const COP_ALONG_PERCENTILES: [f64; 3] = [5.0, 50.0, 95.0];

/// [`CopAlongFoot`] from the predicted feet and each predicted frame's [`FootLine`]s
/// ([`stride_host::kinetics::contact::FootGeometry::heel_line`]), against the carried plates' feet,
/// each carried frame matched with the predicted frame nearest in time. None when no frame
/// loads a foot in both.
pub fn cop_along_foot(
    pred_t: &[f64],
    pred: &[[stride_host::kinetics::FootReaction; 2]],
    lines: &[[FootLine; 2]],
    carried_t: &[f64],
    carried: &[[stride_host::kinetics::FootReaction; 2]],
) -> Option<CopAlongFoot> {
    if pred_t.is_empty() || pred.len() != pred_t.len() || lines.len() != pred_t.len() {
        return None;
    }
    let (mut c_along, mut p_along) = (Vec::new(), Vec::new());
    for (&t, c) in carried_t.iter().zip(carried) {
        let k = nearest(pred_t, t);
        for side in 0..2 {
            let (m, p) = (&c[side], &pred[k][side]);
            let (heel, forward, length) = lines[k][side];
            if m.force.y <= 20.0 || p.force.y <= 20.0 || length <= 0.0 {
                continue;
            }
            let along = |cop: Vector3<f64>| (cop - heel).dot(&forward) / length;
            let (a, b) = (along(m.cop), along(p.cop));
            if a.is_finite() && b.is_finite() {
                c_along.push(a);
                p_along.push(b);
            }
        }
    }
    if c_along.is_empty() {
        return None;
    }
    let pct = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        COP_ALONG_PERCENTILES.map(|q| v[((v.len() - 1) as f64 * q / 100.0).round() as usize])
    };
    Some(CopAlongFoot {
        frames: c_along.len(),
        carried: pct(&mut c_along),
        predicted: pct(&mut p_along),
    })
}

/// Each of `times`' [`FootLine`]s (right, left) where `motion` has its feet at that time. None
/// when the model has no feet to place contacts on, or the motion no frames.
pub(crate) fn foot_lines(
    model: &Model,
    ankle_height: f64,
    motion: &stride_msk::analyze::Motion,
    times: &[f64],
) -> Option<Vec<[FootLine; 2]>> {
    let geometry = stride_host::kinetics::contact::foot_geometry(model, ankle_height).ok()?;
    if motion.times.is_empty() || motion.q.len() != motion.times.len() {
        return None;
    }
    let mut default = Vec::new();
    body_poses(model, &model.default_q(), &mut default);
    let mut poses = Vec::new();
    Some(
        times
            .iter()
            .map(|&t| {
                body_poses(model, &motion.q[nearest(&motion.times, t)], &mut poses);
                geometry.map(|g| {
                    let (heel, forward) = g.heel_line(&default[g.calcn], &poses[g.calcn]);
                    (heel, forward, g.length)
                })
            })
            .collect(),
    )
}

impl Evaluation<'_> {
    /// The prediction's centres of pressure against the plates carried by the IMU-driven
    /// motion's feet (the run `carried`).
    pub(crate) fn cop_against(&self, carried: &Kinetics) -> CopAgainstCarried {
        let predicted = &self.imc.predicted;
        cop_against_carried(
            &predicted.times,
            &predicted.feet,
            &carried.times,
            &carried.feet,
        )
    }

    /// The prediction's centre of pressure along the IMU-driven motion's feet against the
    /// carried plates' (the run `carried`).
    pub(crate) fn cop_along(&self, carried: &Kinetics) -> Option<CopAlongFoot> {
        let predicted = &self.imc.predicted;
        let lines = foot_lines(
            &self.setup.model,
            self.opts.ankle_height,
            &self.imc.kinematics.motion,
            &predicted.times,
        )?;
        cop_along_foot(
            &predicted.times,
            &predicted.feet,
            &lines,
            &carried.times,
            &carried.feet,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centres_of_pressure_are_compared_per_foot_in_its_role() {
        use stride_host::kinetics::FootReaction;
        let foot = |fy: f64, x: f64, z: f64| FootReaction {
            force: Vector3::new(0.0, fy, 0.0),
            cop: if fy > 1.0 {
                Vector3::new(x, 0.0, z)
            } else {
                Vector3::new(f64::NAN, 0.0, f64::NAN)
            },
            free_moment: 0.0,
        };
        let t = [0.0, 0.01, 0.02];
        // Frame 0: right foot alone; frames 1–2: both, the left in front.
        let carried = [
            [foot(700.0, 0.10, 0.10), foot(0.0, 0.0, 0.0)],
            [foot(400.0, 0.20, 0.10), foot(300.0, 0.60, -0.10)],
            [foot(200.0, 0.22, 0.10), foot(500.0, 0.62, -0.10)],
        ];
        // Predicted: right 2 cm ahead and 1 cm lateral in single support; in double support the
        // trailing (right) 3 cm behind, the leading (left) 1 cm lateral (−Z); the last frame's
        // leading foot unloaded, so left out.
        let pred = [
            [foot(690.0, 0.12, 0.11), foot(0.0, 0.0, 0.0)],
            [foot(450.0, 0.17, 0.10), foot(250.0, 0.60, -0.11)],
            [foot(700.0, 0.19, 0.10), foot(0.0, 0.0, 0.0)],
        ];
        // Shifted by a quarter frame: still matched to the nearest.
        let pt: Vec<f64> = t.iter().map(|x| x + 0.0025).collect();
        let c = cop_against_carried(&pt, &pred, &t, &carried);
        assert_eq!(c.frames, [1, 2, 1]);
        let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
        assert!(
            close(c.phases[0][0], 0.02) && close(c.phases[0][2], 0.01),
            "{c:?}"
        );
        assert!(
            close(c.phases[1][0], -0.03) && close(c.phases[1][1], 0.03),
            "{c:?}"
        );
        assert!(
            close(c.phases[2][0], 0.0) && close(c.phases[2][2], 0.01),
            "{c:?}"
        );
        assert!(cop_against_carried(&[], &[], &t, &carried).phases[0][0] == 0.0);
    }

    #[test]
    fn the_centre_of_pressure_is_placed_along_its_foot() {
        use stride_host::kinetics::FootReaction;
        let foot = |fy: f64, x: f64| FootReaction {
            force: Vector3::new(0.0, fy, 0.0),
            cop: Vector3::new(x, 0.0, 0.1),
            free_moment: 0.0,
        };
        // A right foot 0.25 m long with its heel at X = 0.1 walking along X; the left foot
        // turned to face −X with its heel at X = 1.0 (along its own forward: back down X).
        let lines = [
            (Vector3::new(0.1, 0.0, 0.1), Vector3::x(), 0.25),
            (Vector3::new(1.0, 0.0, -0.1), -Vector3::x(), 0.25),
        ];
        let n = 21;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
        // Carried: the right foot's COP rolls from heel to 0.8 L; predicted covers only the
        // middle (0.2 → 0.6 L); the left foot is loaded in the prediction only (left out), and
        // the last frame's prediction unloads the right foot (left out).
        let carried: Vec<[FootReaction; 2]> = (0..n)
            .map(|k| {
                [
                    foot(700.0, 0.1 + 0.25 * 0.8 * k as f64 / 20.0),
                    foot(0.0, 0.0),
                ]
            })
            .collect();
        let pred: Vec<[FootReaction; 2]> = (0..n)
            .map(|k| {
                let right = if k + 1 == n { 5.0 } else { 700.0 };
                [
                    foot(right, 0.1 + 0.25 * (0.2 + 0.4 * k as f64 / 20.0)),
                    foot(300.0, 0.9),
                ]
            })
            .collect();
        let c = cop_along_foot(&t, &pred, &vec![lines; n], &t, &carried).expect("loaded frames");
        assert_eq!(c.frames, 20);
        let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
        // 20 frames k = 0..19: percentiles at k = round(19 q): 1, 10, 18.
        assert!(
            close(c.carried[0], 0.04) && close(c.carried[1], 0.4) && close(c.carried[2], 0.72),
            "{c:?}"
        );
        assert!(
            close(c.predicted[0], 0.22)
                && close(c.predicted[1], 0.4)
                && close(c.predicted[2], 0.56),
            "{c:?}"
        );
        // The left foot's line counts from its own heel along its own forward.
        let left: Vec<[FootReaction; 2]> = (0..n)
            .map(|_| [foot(0.0, 0.0), foot(700.0, 0.95)])
            .collect();
        let c = cop_along_foot(&t, &left, &vec![lines; n], &t, &left).expect("left loaded");
        assert!(close(c.predicted[1], 0.2), "{c:?}");
        assert!(cop_along_foot(
            &t,
            &pred,
            &vec![lines; n],
            &t,
            &vec![[foot(0.0, 0.0), foot(0.0, 0.0)]; n]
        )
        .is_none());
        assert!(cop_along_foot(&[], &[], &[], &t, &carried).is_none());
    }
}
