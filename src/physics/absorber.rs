//! The absorber branch laws of model section 2: the element that sits between the body corner and
//! the massless node whose inerter joins the wheel.

use serde::{Deserialize, Serialize};

/// Which half-car variant (model section 2): no absorber, the INES or the IDES.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AbsorberKind {
    /// Plain passive suspension, no absorber (8 states, linear).
    Original,
    /// Inerter + cubic spring + linear damper: `Fb = kb*D^3 + cb*Dv`.
    Ines,
    /// Inerter + linear spring + displacement-modulated damper: `Fb = kb*D + cb*D^2*Dv`.
    Ides,
}

impl AbsorberKind {
    pub const ALL: [AbsorberKind; 3] = [AbsorberKind::Original, AbsorberKind::Ines, AbsorberKind::Ides];
    /// Whether the variant carries absorber node states (12 states instead of 8).
    pub fn has_node(self) -> bool {
        self != AbsorberKind::Original
    }

    /// Default absorber of model section 3 for this kind (both axles alike).
    pub fn default_params(self) -> AbsorberParams {
        match self {
            AbsorberKind::Original => AbsorberParams { b: 200.0, kb: 0.0, cb: 0.0 },
            AbsorberKind::Ines => AbsorberParams { b: 200.0, kb: 1e6, cb: 1e3 },
            AbsorberKind::Ides => AbsorberParams { b: 200.0, kb: 1e3, cb: 1e6 },
        }
    }

    /// Unit of `kb` for this kind.
    pub fn kb_unit(self) -> &'static str {
        match self {
            AbsorberKind::Ines => "N/m^3",
            _ => "N/m",
        }
    }

    /// Unit of `cb` for this kind.
    pub fn cb_unit(self) -> &'static str {
        match self {
            AbsorberKind::Ides => "N s/m^3",
            _ => "N s/m",
        }
    }
}

// NAMES are in the order of `AbsorberKind::ALL`.
crate::named_choice!(AbsorberKind, "absorber", { Original => "original" | "passive", Ines => "ines", Ides => "ides" });

/// Parameters of one axle's absorber. Units of `kb`, `cb` depend on the kind
/// (see [`AbsorberKind::kb_unit`], [`AbsorberKind::cb_unit`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AbsorberParams {
    /// Inertance, kg.
    pub b: f64,
    /// Branch stiffness: N/m (IDES, linear) or N/m^3 (INES, cubic).
    pub kb: f64,
    /// Branch damping: N s/m^3 (IDES, `cb*D^2*Dv`) or N s/m (INES, linear).
    pub cb: f64,
}

impl AbsorberParams {
    /// Branch force `Fb` (model section 2) for deflection `d = zs_corner - zb` and its rate `dv`.
    #[inline(always)]
    pub fn branch_force(&self, kind: AbsorberKind, d: f64, dv: f64) -> f64 {
        match kind {
            AbsorberKind::Original => 0.0,
            AbsorberKind::Ines => self.kb * d * d * d + self.cb * dv,
            AbsorberKind::Ides => self.kb * d + (self.cb * d * d) * dv,
        }
    }

    /// Power dissipated by the branch damper, W (always >= 0).
    pub fn branch_dissipation(&self, kind: AbsorberKind, d: f64, dv: f64) -> f64 {
        match kind {
            AbsorberKind::Original => 0.0,
            AbsorberKind::Ines => self.cb * dv * dv,
            AbsorberKind::Ides => self.cb * d * d * dv * dv,
        }
    }

    /// Potential energy stored in the branch spring, J.
    pub fn branch_potential(&self, kind: AbsorberKind, d: f64) -> f64 {
        match kind {
            AbsorberKind::Original => 0.0,
            AbsorberKind::Ines => 0.25 * self.kb * d.powi(4),
            AbsorberKind::Ides => 0.5 * self.kb * d * d,
        }
    }

    /// Exact partial derivatives of [`Self::branch_force`], `(dFb/dD, dFb/dDv)`. Unlike
    /// [`Self::tangent`] (a rate bound for the sub-step rule) these keep their sign: they are
    /// the Jacobian entries the harmonic balance solver needs (model section 2 branch laws).
    #[inline]
    pub fn branch_gradient(&self, kind: AbsorberKind, d: f64, dv: f64) -> (f64, f64) {
        match kind {
            AbsorberKind::Original => (0.0, 0.0),
            AbsorberKind::Ines => (3.0 * self.kb * d * d, self.cb),
            AbsorberKind::Ides => (self.kb + 2.0 * self.cb * d * dv, self.cb * d * d),
        }
    }

    /// Local tangent stiffness and damping of the branch, `(dFb/dD, dFb/dDv)`, at a state.
    /// Used by the integrator's sub-step rule (fastest local rate of the node).
    #[inline]
    pub fn tangent(&self, kind: AbsorberKind, d: f64, dv: f64) -> (f64, f64) {
        match kind {
            AbsorberKind::Original => (0.0, 0.0),
            AbsorberKind::Ines => (3.0 * self.kb * d * d, self.cb),
            AbsorberKind::Ides => (self.kb + 2.0 * self.cb * (d * dv).abs(), self.cb * d * d),
        }
    }
}
