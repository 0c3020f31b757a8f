//! The physics: parameters, states and equations of motion of model sections 1-3 and 7.
//!
//! Nothing here knows of ROS, files or command lines. Every quantity is SI and every
//! displacement is measured from static equilibrium, positive up (REP 103: pitch `phi`
//! positive nose-down, so the front corner is `zs - lf*phi`).

pub mod absorber;
pub mod half_car;
pub mod params;
pub mod sdof;
pub mod tyre;

pub use absorber::{AbsorberKind, AbsorberParams};
pub use half_car::{AxleForces, HalfCar, HalfCarInputs, HalfCarState, Ix, N_STATES};
pub use params::{AxleParams, HalfCarParams, VehicleParams};
pub use tyre::TyreContact;
