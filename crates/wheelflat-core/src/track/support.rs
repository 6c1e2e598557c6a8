//! Railpads and ballast: spring-dampers with a selectable force law.
//!
//! The deformation `d` is the compression (upper point moving down relative to the lower one,
//! both displacements down positive) and `v = dd/dt`. The force is the compressive force the
//! element transmits (pushing the upper body up and the lower body down).
//!
//! - `Linear`:      `F = k d + c v` (the default of the paper's model);
//! - `Tensionless`: `F = max(0, k d + c v)` while `d > 0`, else 0 (a ballast or pad that lifts off
//!   and never pulls);
//! - `Cubic`:       `F = k d + k3 d^3 + c v` (a stiffening law for `k3 > 0`).
//!
//! Deformations are measured from the unloaded track: the self-weight of rails and sleepers is
//! left out (it only adds a constant offset to a linear track).

use crate::error::{check_non_negative, check_positive, Error, Result};

/// Force law of a support element.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SupportLaw {
    /// `F = k d + c v`.
    Linear,
    /// Compression only: `F = max(0, k d + c v)` while `d > 0`, else 0.
    Tensionless,
    /// `F = k d + k3 d^3 + c v`.
    Cubic {
        /// Cubic stiffness coefficient (N/m^3).
        k3: f64,
    },
}

/// A spring-damper support element (per rail seat).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Support {
    /// Stiffness (N/m).
    pub stiffness: f64,
    /// Viscous damping (N s/m).
    pub damping: f64,
    /// Force law.
    pub law: SupportLaw,
}

impl Support {
    /// A linear spring-damper.
    pub fn linear(stiffness: f64, damping: f64) -> Self {
        Support {
            stiffness,
            damping,
            law: SupportLaw::Linear,
        }
    }

    /// Checks the values; `name` prefixes the parameter names in errors.
    pub fn validate(&self, name: &str) -> Result<()> {
        check_positive(&format!("{name}.stiffness"), self.stiffness)?;
        check_non_negative(&format!("{name}.damping"), self.damping)?;
        if let SupportLaw::Cubic { k3 } = self.law {
            if !k3.is_finite() {
                return Err(Error::invalid(format!("{name}.k3"), k3, "a finite number"));
            }
        }
        Ok(())
    }

    /// The same element scaled by `f` (used to spread one rail seat's ballast over points).
    pub fn scaled(&self, f: f64) -> Self {
        Support {
            stiffness: self.stiffness * f,
            damping: self.damping * f,
            law: match self.law {
                SupportLaw::Cubic { k3 } => SupportLaw::Cubic { k3: k3 * f },
                l => l,
            },
        }
    }

    /// Compressive force for compression `d` and its rate `v`.
    #[inline]
    pub fn force(&self, d: f64, v: f64) -> f64 {
        match self.law {
            SupportLaw::Linear => self.stiffness * d + self.damping * v,
            SupportLaw::Tensionless => {
                if d > 0.0 {
                    (self.stiffness * d + self.damping * v).max(0.0)
                } else {
                    0.0
                }
            }
            SupportLaw::Cubic { k3 } => self.stiffness * d + k3 * d * d * d + self.damping * v,
        }
    }

    /// True for the linear law (the static solve and the receptance use it exactly).
    pub fn is_linear(&self) -> bool {
        matches!(self.law, SupportLaw::Linear)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scaled_support_carries_that_share_of_every_force() {
        // One seat's ballast spread over points: each carries f of the force at every
        // compression and rate, whatever the law.
        let base = Support::linear(180e6, 60e3);
        for law in [
            SupportLaw::Linear,
            SupportLaw::Tensionless,
            SupportLaw::Cubic { k3: 4e15 },
        ] {
            let s = Support { law, ..base };
            let part = s.scaled(0.125);
            for (d, v) in [(1e-4, 0.0), (2e-4, 0.3), (-1e-4, -0.2), (0.0, 0.5)] {
                let (whole, share) = (s.force(d, v), part.force(d, v));
                assert!(
                    (share - 0.125 * whole).abs() <= 1e-12 * whole.abs(),
                    "{law:?} {d} {v}"
                );
            }
        }
    }

    #[test]
    fn laws() {
        let s = Support::linear(2.0, 1.0);
        assert_eq!(s.force(1.0, 1.0), 3.0);
        assert_eq!(s.force(-1.0, 0.0), -2.0);
        let t = Support {
            law: SupportLaw::Tensionless,
            ..s
        };
        assert_eq!(t.force(-1.0, 5.0), 0.0);
        assert_eq!(t.force(1.0, -5.0), 0.0);
        assert_eq!(t.force(1.0, 1.0), 3.0);
        let c = Support {
            law: SupportLaw::Cubic { k3: 4.0 },
            ..s
        };
        assert_eq!(c.force(0.5, 0.0), 1.0 + 0.5);
        // Damping at a rate other than 1 in every law; a tensionless support just touching
        // carries nothing, whatever its rate.
        assert_eq!(s.force(1.0, 2.0), 4.0);
        assert_eq!(t.force(1.0, 2.0), 4.0);
        assert_eq!(c.force(0.5, 2.0), 1.0 + 0.5 + 2.0);
        assert_eq!(t.force(0.0, 1.0), 0.0);
        assert_eq!(t.force(0.5, 2.0), 1.0 + 2.0);
        assert!(Support::linear(-1.0, 0.0).validate("ballast").is_err());
    }
}
