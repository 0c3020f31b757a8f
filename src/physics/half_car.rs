//! The half-car equations of motion (model section 2), written once for all three variants.

use super::absorber::AbsorberKind;
use super::params::HalfCarParams;
use super::tyre::{tyre_potential, tyre_term, TyreContact};
use crate::integrate::OdeSystem;
use crate::metrics::Indicators;

/// Length of the state array. The original variant uses the first 8 entries; entries 8..12
/// (absorber nodes) then have zero derivative and stay zero.
pub const N_STATES: usize = 12;

/// State array, SI: positions then velocities of `zs, phi, zuf, zur`, then `zbf, zbr` and
/// their velocities. Laid out so that the original variant is the 8-entry prefix.
pub type HalfCarState = [f64; N_STATES];

/// Indices into [`HalfCarState`].
pub struct Ix;
impl Ix {
    pub const ZS: usize = 0;
    pub const PHI: usize = 1;
    pub const ZUF: usize = 2;
    pub const ZUR: usize = 3;
    pub const VZS: usize = 4;
    pub const VPHI: usize = 5;
    pub const VUF: usize = 6;
    pub const VUR: usize = 7;
    pub const ZBF: usize = 8;
    pub const ZBR: usize = 9;
    pub const VBF: usize = 10;
    pub const VBR: usize = 11;
    /// Wheel displacement of axle `i` (0 front, 1 rear).
    pub const fn zu(i: usize) -> usize {
        Self::ZUF + i
    }
    pub const fn vu(i: usize) -> usize {
        Self::VUF + i
    }
    pub const fn zb(i: usize) -> usize {
        Self::ZBF + i
    }
    pub const fn vb(i: usize) -> usize {
        Self::VBF + i
    }
}

/// External inputs at one instant: road height under each wheel and the actuator force per
/// axle (N, positive extends the suspension: pushes the body up and the wheel down).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HalfCarInputs {
    pub road: [f64; 2],
    pub actuator: [f64; 2],
}

/// Per-axle forces at one state (model section 2), N.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AxleForces {
    /// Suspension spring + damper (+ actuator), positive pulls the body down.
    pub fs: f64,
    /// Absorber branch force, carried by the inerter to the wheel.
    pub fb: f64,
    /// Tire force.
    pub ft: f64,
}

/// The half-car plant: parameters plus the equations. Cheap to copy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HalfCar {
    /// Private: the caches below derive from it; build a new plant to change it.
    params: HalfCarParams,
    /// The state-independent part of [`HalfCar::max_rate`] (wheel and body modes of the
    /// passive suspension), computed once.
    passive_rate: f64,
    /// Inverse mass each absorber node's branch sees: inerter, wheel and body corner in series.
    node_m_inv: [f64; 2],
    /// Reciprocal masses `[1/ms, 1/I_phi, 1/muf, 1/mur, 1/bf, 1/br]`: divisions are the
    /// slowest part of `derivatives`, which the integrator calls four times a step.
    inv: [f64; 6],
    /// Largest tyre term per axle: the static wheel load for the unilateral tyre, infinity for
    /// the linear one (`tyre::tyre_term`).
    tyre_cap: [f64; 2],
}

impl HalfCar {
    /// A plant with already validated parameters (see [`HalfCarParams::validate`]).
    pub fn new(params: HalfCarParams) -> Self {
        let v = &params.vehicle;
        let inv = [1.0 / v.ms, 1.0 / v.i_phi, 1.0 / v.front.mu, 1.0 / v.rear.mu, 1.0 / params.front.b, 1.0 / params.rear.b];
        let tyre_cap = match v.tyre {
            TyreContact::Linear => [f64::INFINITY; 2],
            TyreContact::Unilateral => v.static_wheel_loads(),
        };
        let mut plant = HalfCar { params, passive_rate: 0.0, node_m_inv: [0.0; 2], inv, tyre_cap };
        plant.passive_rate = plant.passive_rate();
        for i in 0..2 {
            plant.node_m_inv[i] = inv[4 + i] + inv[2 + i] + inv[0] + plant.arm(i).powi(2) * inv[1];
        }
        plant
    }

    pub fn params(&self) -> &HalfCarParams {
        &self.params
    }

    /// The cached constants `(passive rate, node inverse masses, reciprocal masses)`, for the
    /// lane-parallel integrator (`sim::lanes`), which must use these very values.
    pub(crate) fn cached_constants(&self) -> (f64, [f64; 2], [f64; 6]) {
        (self.passive_rate, self.node_m_inv, self.inv)
    }

    /// Largest tyre term per axle (front, rear), N: the static wheel load with the unilateral
    /// tyre, infinity with the linear one.
    pub fn tyre_caps(&self) -> [f64; 2] {
        self.tyre_cap
    }

    pub fn kind(&self) -> AbsorberKind {
        self.params.kind
    }

    /// Number of states of the variant: 12 with absorber nodes, 8 without (model section 2).
    pub fn dof_states(&self) -> usize {
        if self.params.kind.has_node() { 12 } else { 8 }
    }

    /// Signed lever arm of axle `i` on the pitch coordinate: corner = zs + arm*phi.
    #[inline(always)]
    fn arm(&self, i: usize) -> f64 {
        if i == 0 { -self.params.vehicle.lf } else { self.params.vehicle.lr }
    }

    /// Corner displacement and velocity of axle `i` (small angle, model section 1).
    #[inline(always)]
    pub fn corner(&self, x: &HalfCarState, i: usize) -> (f64, f64) {
        let a = self.arm(i);
        (x[Ix::ZS] + a * x[Ix::PHI], x[Ix::VZS] + a * x[Ix::VPHI])
    }

    /// The forces of axle `i` (0 front, 1 rear) at a state and inputs (model section 2).
    #[inline(always)]
    pub fn axle_forces(&self, x: &HalfCarState, u: &HalfCarInputs, i: usize) -> AxleForces {
        let v = &self.params.vehicle;
        let axle = if i == 0 { &v.front } else { &v.rear };
        let (zc, vc) = self.corner(x, i);
        let (zu, vu) = (x[Ix::zu(i)], x[Ix::vu(i)]);
        let fs = axle.k * (zc - zu) + axle.c * (vc - vu) - u.actuator[i];
        let fb = if self.params.kind.has_node() {
            self.params.absorber(i).branch_force(self.params.kind, zc - x[Ix::zb(i)], vc - x[Ix::vb(i)])
        } else {
            0.0
        };
        AxleForces { fs, fb, ft: tyre_term(axle.kt * (zu - u.road[i]), self.tyre_cap[i]) }
    }

    /// Time derivative of the state (model section 2, explicit form: no mass matrix).
    #[inline]
    pub fn derivatives(&self, x: &HalfCarState, u: &HalfCarInputs) -> HalfCarState {
        let f = [self.axle_forces(x, u, 0), self.axle_forces(x, u, 1)];
        let load = [f[0].fs + f[0].fb, f[1].fs + f[1].fb];
        let mut dx = [0.0; N_STATES];
        dx[..4].copy_from_slice(&x[4..8]);
        dx[Ix::VZS] = -(load[0] + load[1]) * self.inv[0];
        dx[Ix::VPHI] = -(self.arm(0) * load[0] + self.arm(1) * load[1]) * self.inv[1];
        for i in 0..2 {
            let au = (load[i] - f[i].ft) * self.inv[2 + i];
            dx[Ix::vu(i)] = au;
            if self.params.kind.has_node() {
                dx[Ix::zb(i)] = x[Ix::vb(i)];
                dx[Ix::vb(i)] = au + f[i].fb * self.inv[4 + i];
            }
        }
        dx
    }

    /// The six indicators of model section 5 at a state, with `dx` its derivative. The dynamic
    /// tyre load is the tyre term of the wheel equation: `kt (zu - zr)`, capped at the static
    /// load by the unilateral tyre (model section 2.8).
    pub fn indicators(&self, x: &HalfCarState, dx: &HalfCarState, u: &HalfCarInputs) -> Indicators {
        let v = &self.params.vehicle;
        Indicators {
            bva: dx[Ix::VZS],
            bpa: dx[Ix::VPHI],
            sdf: self.corner(x, 0).0 - x[Ix::ZUF],
            sdr: self.corner(x, 1).0 - x[Ix::ZUR],
            dtlf: tyre_term(v.front.kt * (x[Ix::ZUF] - u.road[0]), self.tyre_cap[0]),
            dtlr: tyre_term(v.rear.kt * (x[Ix::ZUR] - u.road[1]), self.tyre_cap[1]),
        }
    }

    /// Total mechanical energy about equilibrium (model section 2): kinetic, spring potentials and the
    /// kinetic equivalent of the inerters `0.5*b*(zb' - zu')^2`. J. The unilateral tyre's
    /// potential includes the work of the static load while lifted (`tyre::tyre_potential`).
    pub fn energy(&self, x: &HalfCarState, u: &HalfCarInputs) -> f64 {
        let v = &self.params.vehicle;
        let mut e = 0.5 * v.ms * x[Ix::VZS].powi(2) + 0.5 * v.i_phi * x[Ix::VPHI].powi(2);
        for i in 0..2 {
            let axle = if i == 0 { &v.front } else { &v.rear };
            let (zc, _) = self.corner(x, i);
            let zu = x[Ix::zu(i)];
            e += 0.5 * axle.mu * x[Ix::vu(i)].powi(2);
            e += 0.5 * axle.k * (zc - zu).powi(2) + tyre_potential(axle.kt, zu - u.road[i], self.tyre_cap[i]);
            if self.params.kind.has_node() {
                let a = self.params.absorber(i);
                e += 0.5 * a.b * (x[Ix::vb(i)] - x[Ix::vu(i)]).powi(2);
                e += a.branch_potential(self.params.kind, zc - x[Ix::zb(i)]);
            }
        }
        e
    }

    /// Power dissipated by all dampers at a state, W.
    pub fn dissipation(&self, x: &HalfCarState) -> f64 {
        let v = &self.params.vehicle;
        let mut p = 0.0;
        for i in 0..2 {
            let axle = if i == 0 { &v.front } else { &v.rear };
            let (zc, vc) = self.corner(x, i);
            p += axle.c * (vc - x[Ix::vu(i)]).powi(2);
            if self.params.kind.has_node() {
                let d = zc - x[Ix::zb(i)];
                let dv = vc - x[Ix::vb(i)];
                p += self.params.absorber(i).branch_dissipation(self.params.kind, d, dv);
            }
        }
        p
    }

    /// Upper estimate of the fastest local rate |lambda| (1/s) of the linearised dynamics,
    /// for the integrator's sub-step rule. For each second-order subsystem of stiffness K,
    /// damping C and inverse mass m_inv, |lambda| <= sqrt(K*m_inv) + C*m_inv. The passive
    /// suspension's wheel and body modes are fixed; each absorber node adds a mode of its
    /// tangent stiffness and damping at the current state, seen through the inverse masses of
    /// inerter, wheel and body corner in series. The sum bounds the coupled system's rate
    /// (sqrt(a + b) <= sqrt(a) + sqrt(b) for the body modes that the node stiffens).
    #[inline]
    pub fn max_rate(&self, x: &HalfCarState) -> f64 {
        let mut node_rate = 0.0f64;
        if self.params.kind.has_node() {
            for i in 0..2 {
                let (zc, vc) = self.corner(x, i);
                let (kb, cb) = self.params.absorber(i).tangent(self.params.kind, zc - x[Ix::zb(i)], vc - x[Ix::vb(i)]);
                node_rate = node_rate.max(mode_rate(kb, cb, self.node_m_inv[i]));
            }
        }
        self.passive_rate + node_rate
    }

    fn passive_rate(&self) -> f64 {
        let v = &self.params.vehicle;
        let mut rate = 0.0f64;
        let (mut k_sum, mut c_sum, mut k_pitch, mut c_pitch) = (0.0, 0.0, 0.0, 0.0);
        for (i, axle) in [(0, &v.front), (1, &v.rear)] {
            let arm2 = self.arm(i).powi(2);
            let corner_inv = 1.0 / v.ms + arm2 / v.i_phi;
            rate = rate.max(mode_rate(axle.k + axle.kt, axle.c, 1.0 / axle.mu + corner_inv));
            k_sum += axle.k;
            c_sum += axle.c;
            k_pitch += axle.k * arm2;
            c_pitch += axle.c * arm2;
        }
        rate.max(mode_rate(k_sum, c_sum, 1.0 / v.ms)).max(mode_rate(k_pitch, c_pitch, 1.0 / v.i_phi))
    }

    /// This plant driven by an input function of time, as an ODE system for the integrator.
    pub fn driven_by<F: Fn(f64) -> HalfCarInputs>(&self, inputs: F) -> Driven<'_, F> {
        Driven { plant: self, inputs }
    }
}

/// Bound on |lambda| of a second-order mode: sqrt(K*m_inv) + C*m_inv.
#[inline(always)]
fn mode_rate(k: f64, c: f64, m_inv: f64) -> f64 {
    (k * m_inv).sqrt() + c * m_inv
}

/// A half-car with its inputs as a function of time.
pub struct Driven<'a, F> {
    pub plant: &'a HalfCar,
    pub inputs: F,
}

impl<F: Fn(f64) -> HalfCarInputs> OdeSystem<N_STATES> for Driven<'_, F> {
    #[inline]
    fn derivatives(&self, t: f64, x: &HalfCarState) -> HalfCarState {
        self.plant.derivatives(x, &(self.inputs)(t))
    }
    fn max_rate(&self, _t: f64, x: &HalfCarState) -> f64 {
        self.plant.max_rate(x)
    }
}
