//! The single-degree-of-freedom study of model section 7: mass `m` on a moving base through `k1 || c1`,
//! plus one IDES network (inerter `b`, spring `k2`, nonlinear damper `c2*D^2*Dv`) in one of four
//! arrangements around a massless node.

use crate::integrate::OdeSystem;
use serde::{Deserialize, Serialize};

/// Arrangement of the IDES network between mass and base (model section 7).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum SdofType {
    /// mass -[k2 || c2]- node -[b]- base
    I,
    /// mass -[b]- node -[k2 || c2]- base
    II,
    /// mass -[b || c2]- node -[k2]- base
    III,
    /// mass -[k2]- node -[b || c2]- base
    IV,
}

impl SdofType {
    pub const ALL: [SdofType; 4] = [SdofType::I, SdofType::II, SdofType::III, SdofType::IV];

    /// Type with the same series elements swapped across the node (I<->II, III<->IV).
    pub fn series_twin(self) -> SdofType {
        match self {
            SdofType::I => SdofType::II,
            SdofType::II => SdofType::I,
            SdofType::III => SdofType::IV,
            SdofType::IV => SdofType::III,
        }
    }
}

crate::named_choice!(SdofType, "SDOF type", { I => "I" | "1", II => "II" | "2", III => "III" | "3", IV => "IV" | "4" });

/// SDOF parameters. Defaults: the study's values, with `m` and `b` assumed (model section 7).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SdofParams {
    pub m: f64,
    pub k1: f64,
    pub c1: f64,
    pub k2: f64,
    /// Nonlinear damping, N s/m^3.
    pub c2: f64,
    pub b: f64,
}

impl Default for SdofParams {
    fn default() -> Self {
        SdofParams { m: 300.0, k1: 8000.0, c1: 800.0, k2: 1000.0, c2: 1e6, b: 200.0 }
    }
}

/// Base motion at one instant: displacement, velocity, acceleration.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BaseMotion {
    pub z: f64,
    pub v: f64,
    pub a: f64,
}

impl BaseMotion {
    /// `z1 = A cos(w t)` and its derivatives.
    pub fn harmonic(amplitude: f64, omega: f64, t: f64) -> Self {
        let (s, c) = (omega * t).sin_cos();
        BaseMotion { z: amplitude * c, v: -amplitude * omega * s, a: -amplitude * omega * omega * c }
    }
}

/// State: `[z, zb, z', zb']` (mass, node).
pub type SdofState = [f64; 4];

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sdof {
    pub kind: SdofType,
    pub params: SdofParams,
}

impl Sdof {
    pub fn new(kind: SdofType, params: SdofParams) -> Self {
        Sdof { kind, params }
    }

    /// Nonlinear damper force on its own deflection (model section 7).
    #[inline]
    fn nl_damper(&self, d: f64, dv: f64) -> f64 {
        self.params.c2 * d * d * dv
    }

    /// Derivative of the state for a given base motion. Each type's node balance is written
    /// from its free-body diagram: the massless node carries equal force on both sides.
    pub fn derivatives(&self, x: &SdofState, base: &BaseMotion) -> SdofState {
        let p = &self.params;
        let [z, zb, v, vb] = *x;
        let f_main = p.k1 * (z - base.z) + p.c1 * (v - base.v);
        let (a, ab) = match self.kind {
            SdofType::I => {
                // Branch mass->node; inerter node->base carries it: b (zb'' - z1'') = F.
                let f = p.k2 * (z - zb) + self.nl_damper(z - zb, v - vb);
                ((-f_main - f) / p.m, base.a + f / p.b)
            }
            SdofType::II => {
                // Inerter mass->node carries the branch node->base: b (z'' - zb'') = F.
                let f = p.k2 * (zb - base.z) + self.nl_damper(zb - base.z, vb - base.v);
                let a = (-f_main - f) / p.m;
                (a, a - f / p.b)
            }
            SdofType::III => {
                // (b || c2) mass->node, spring node->base: b (z''-zb'') + c2(..) = k2 (zb - z1).
                let fk = p.k2 * (zb - base.z);
                let a = (-f_main - fk) / p.m;
                (a, a - (fk - self.nl_damper(z - zb, v - vb)) / p.b)
            }
            SdofType::IV => {
                // Spring mass->node, (b || c2) node->base: k2 (z - zb) = b (zb''-z1'') + c2(..).
                let fk = p.k2 * (z - zb);
                let a = (-f_main - fk) / p.m;
                (a, base.a + (fk - self.nl_damper(zb - base.z, vb - base.v)) / p.b)
            }
        };
        [v, vb, a, ab]
    }

    /// Deflection of the main suspension `z - z1`, the study's "suspension dynamic displacement".
    pub fn deflection(&self, x: &SdofState, base: &BaseMotion) -> f64 {
        x[0] - base.z
    }

    /// Fastest local rate estimate (see `HalfCar::max_rate`).
    pub fn max_rate(&self, x: &SdofState, base: &BaseMotion) -> f64 {
        let p = &self.params;
        let [z, zb, v, vb] = *x;
        let d = match self.kind {
            SdofType::I | SdofType::III => (z - zb, v - vb),
            SdofType::II | SdofType::IV => (zb - base.z, vb - base.v),
        };
        let c_nl = p.c2 * d.0 * d.0;
        let k_nl = 2.0 * p.c2 * (d.0 * d.1).abs();
        let m_inv = 1.0 / p.m + 1.0 / p.b;
        let main = (p.k1 / p.m).sqrt() + p.c1 / p.m;
        main.max(((p.k2 + k_nl) * m_inv).sqrt() + c_nl * m_inv)
    }

    /// Driven by `z1 = A cos(w t)`, as an ODE system.
    pub fn harmonic(&self, amplitude: f64, omega: f64) -> HarmonicSdof<'_> {
        HarmonicSdof { sdof: self, amplitude, omega }
    }
}

pub struct HarmonicSdof<'a> {
    pub sdof: &'a Sdof,
    pub amplitude: f64,
    pub omega: f64,
}

impl OdeSystem<4> for HarmonicSdof<'_> {
    fn derivatives(&self, t: f64, x: &SdofState) -> SdofState {
        self.sdof.derivatives(x, &BaseMotion::harmonic(self.amplitude, self.omega, t))
    }
    fn max_rate(&self, t: f64, x: &SdofState) -> f64 {
        self.sdof.max_rate(x, &BaseMotion::harmonic(self.amplitude, self.omega, t))
    }
}
