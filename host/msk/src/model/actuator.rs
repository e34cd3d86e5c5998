//! Coordinate actuators: an ideal generalised force on one coordinate (OpenSim's residual and
//! reserve actuators).

#[derive(Clone, Debug)]
pub struct CoordinateActuator {
    pub name: String,
    pub coord: usize,
    pub optimal_force: f64,
    pub min_control: f64,
    pub max_control: f64,
}
