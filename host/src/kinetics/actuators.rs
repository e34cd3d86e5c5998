//! The pelvis residual actuators and the reserve actuators of the recruitment, and the layout
//! that opens the reserves.

use stride_msk::model::{CoordinateActuator, Model, MotionType};
use stride_msk::recruit::Layout;

/// The pelvis residual actuators (on the root joint's coordinates).
pub(super) fn residual_actuators(
    model: &Model,
    force: f64,
    moment: f64,
    bound: f64,
) -> Vec<CoordinateActuator> {
    let Some(root) = model.joints.iter().find(|j| j.parent_body == 0) else {
        return Vec::new();
    };
    root.coords
        .iter()
        .map(|&c| {
            let k = &model.coordinates[c];
            let f = if k.motion == MotionType::Translational {
                force
            } else {
                moment
            };
            CoordinateActuator {
                name: format!("residual_{}", k.name),
                coord: c,
                optimal_force: f,
                min_control: -bound,
                max_control: bound,
            }
        })
        .collect()
}

/// Reserve actuators (OpenSim's term: coordinate actuators that make up what a model's muscles
/// cannot carry), one on every unlocked coordinate below the root that a muscle spans, of
/// [`RESERVE_NM`] each. Their bounds are zero in the recruitment and open to
/// ±[`RESERVE_BOUND`] only in the widened problem of a frame the muscles cannot balance (a model
/// without evertors, as gait2354 is, cannot hold an everting subtalar moment), so they never
/// change a frame the muscles can carry, and a frame that needs them is counted and named.
pub(super) fn reserve_actuators(model: &Model) -> Vec<CoordinateActuator> {
    let root: Vec<usize> = model
        .joints
        .iter()
        .find(|j| j.parent_body == 0)
        .map(|j| j.coords.clone())
        .unwrap_or_default();
    let mut spanned = vec![false; model.coordinates.len()];
    for m in &model.muscles {
        for &c in &m.spanned {
            spanned[c] = true;
        }
    }
    model
        .coordinates
        .iter()
        .enumerate()
        .filter(|(c, k)| spanned[*c] && !k.locked && !root.contains(c))
        .map(|(c, k)| CoordinateActuator {
            name: format!("{RESERVE_PREFIX}{}", k.name),
            coord: c,
            optimal_force: RESERVE_NM,
            min_control: 0.0,
            max_control: 0.0,
        })
        .collect()
}

/// Name prefix of the [`reserve_actuators`].
pub(super) const RESERVE_PREFIX: &str = "reserve_";
/// A reserve actuator's strength, N·m: small, so that in the widened problem the cubic
/// criterion loads the muscles (up to ten times their strength) before any reserve.
pub(super) const RESERVE_NM: f64 = 1.0;
/// A reserve's bound in the widened problem, in multiples of [`RESERVE_NM`].
pub(super) const RESERVE_BOUND: f64 = 1000.0;
/// A reserve moment below which a reserve counts as unused, N·m: the interior-point solver's
/// zero.
pub(super) const RESERVE_USED_NM: f64 = 1e-3;

/// The widened layout with the reserve actuators opened to ±[`RESERVE_BOUND`].
pub(super) fn reserve_layout(wide: &Layout) -> Layout {
    let mut layout = wide.clone();
    for a in layout.actuators.iter_mut() {
        if a.name.starts_with(RESERVE_PREFIX) {
            a.lower = -RESERVE_BOUND;
            a.upper = RESERVE_BOUND;
        }
    }
    layout
}
