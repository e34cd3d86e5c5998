//! The host pipeline's options ([`KineticsOptions`]) and their defaults.

use super::contact::{self, ContactParams};
use super::hinge;
use super::orientation_ik::IkSettings;
use stride_msk::recruit::ConeForm;

/// Options of the host pipeline.
#[derive(Clone, Debug)]
pub struct KineticsOptions {
    /// Zero-phase 3rd-order Butterworth cut-off for the coordinates before differentiation, Hz.
    pub lowpass_hz: Option<f64>,
    pub contact: ContactParams,
    /// Ankle centre above the sole, as a fraction of the foot's length.
    pub ankle_height: f64,
    /// Pelvis residual actuators' limits (the seed: 10 N and 10 N·m).
    pub residual_force: f64,
    pub residual_moment: f64,
    /// The residuals' weight A in the criterion, relative to the muscles' and contacts' 1 (the
    /// seed's criterion: 1, residuals recruited like any actuator of their strength).
    pub residual_weight: f64,
    pub exponent: u32,
    pub cone: ConeForm,
    pub ik: IkSettings,
    /// Seconds of calibrated frames, from the first, averaged for the registration.
    pub calibration_s: f64,
    /// Cross-over of the pelvis translation's fusion (contact tracking below, the pelvis
    /// sensor's acceleration above), Hz; None: tracking alone.
    pub fusion_hz: Option<f64>,
    /// Set the pelvis' translational acceleration so that the model's whole-body linear momentum
    /// changes as the hub's Newton–Euler total force says (the hub's own body model over all 17
    /// sensors). Off by default: with `sensor_accelerations` the model's own bodies already move
    /// as their sensors say, and the hub's force, applied at the model's mass centre, shifts the
    /// split between the feet in double support (on gait2392's walk: ML ρ 0.900 → 0.875,
    /// vertical RMSD 4.7 → 5.3 %BW).
    pub hub_total_force: bool,
    /// Fit the generalised accelerations to the sensors' measured linear and angular
    /// accelerations (see [`super::acceleration`]) instead of differentiating the coordinates twice.
    pub sensor_accelerations: bool,
    /// Body height, m, for the sensors' nominal places on the segments; None: from the model's
    /// leg length.
    pub height_m: Option<f64>,
    /// Register the pelvis and torso bodies to stride's anatomical segment definitions on the
    /// model's own markers ([`super::mapping::Mapping::register_to_landmarks`]) instead of taking the
    /// model's default pose for the N-pose (a model without those markers keeps its default
    /// pose). The default: on gait2392's walk it moves the model's mass centre forward as the
    /// plates say (the IMU-driven body with the plates' loads then needs a mean single-support
    /// pitch residual of −3 N·m instead of −21, the reference's own being −13), improving AP,
    /// ML, sagittal moment and hip JRF. With the subtalar fitted its double-support split loads
    /// the leading foot too early (vertical ρ 0.988); with the subtalar held
    /// ([`IkSettings::hold_subtalar`]) it does not (0.992).
    pub landmark_registration: bool,
    /// Put each model knee's flexion axis on the functional axis the thigh and shank gyros show
    /// ([`hinge::align_knees`], Seel et al. 2014), turning their registrations; None: the
    /// N-pose registration as it is. Off by default: on gait2392's walk the orientation-based
    /// axes raise the hip PD reached with the measured forces (0.924 → 0.943) but lower the
    /// predicted one (0.855 → 0.813: the turned shank turns the ankle axis under the foot); the
    /// gyro criterion raises the predicted one (0.871) but puts the ML RMSD over 2 %BW. Turning
    /// the feet with their shanks ([`hinge::AnkleAlignment::FollowShank`]) recovers part of it
    /// (0.829).
    pub knee_axes: Option<hinge::KneeAxes>,
}

impl Default for KineticsOptions {
    fn default() -> Self {
        Self {
            lowpass_hz: Some(6.0),
            contact: ContactParams::default(),
            ankle_height: contact::ANKLE_HEIGHT,
            residual_force: 10.0,
            residual_moment: 10.0,
            residual_weight: 1.0,
            exponent: 3,
            // The contact actuators make one block of pelvis and both legs whose interior-point
            // solve stalls in the power-cone form on some frames; the SOC form does not.
            cone: ConeForm::Soc,
            ik: IkSettings::default(),
            calibration_s: 0.25,
            fusion_hz: Some(0.5),
            hub_total_force: false,
            sensor_accelerations: true,
            height_m: None,
            landmark_registration: true,
            knee_axes: None,
        }
    }
}
