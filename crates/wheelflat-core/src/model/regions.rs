//! A whole wheel's contact law: each defect's own law in a zone around it, repeated once a turn,
//! and one law (Hertz's, of the wheel's radii) everywhere else.
//!
//! A whole wheel carries its defects at wheel positions `s = c_k` (m; `c_k = R theta_k` for a
//! defect at wheel angle `theta_k`), and its flat position `s` runs over several turns of the
//! circumference `P = 2 pi R`. At `s` each defect has its own flat position
//! `s_k = s - c_k - P round((s - c_k) / P)` (in `[-P/2, P/2]`); of the defects whose zone holds
//! it (`|s_k| <= zone_k`), the law asks the one the contact point is least far outside of,
//! `|s_k| - L_k / 2` smallest (`L_k` the defect's length: a point on a defect is inside it),
//! at `s_k`; where no zone holds `s`, the far law answers at `s`. A defect's law is its
//! in-loop Kalker solve on the defect's own 3-D geometry (zone: half its length plus the
//! Kalker margin, where the law would itself fall back to the round wheel) or its contact
//! table (zone: the table's positions).

use super::contact::ContactLaw;
use crate::error::{Error, Result};
use std::sync::Arc;

/// One defect: its centre on the wheel (m), its half length (m), the half width of its zone
/// (m) and its law.
struct Region {
    centre: f64,
    half: f64,
    zone: f64,
    law: Arc<dyn ContactLaw>,
}

/// The contact law of a whole wheel: the defects' laws in their zones, once a turn, and the
/// far law elsewhere (module doc).
pub struct PeriodicRegions {
    period: f64,
    regions: Vec<Region>,
    far: Arc<dyn ContactLaw>,
}

impl PeriodicRegions {
    /// `period` (m, the circumference), the defects as `(centre, half length, zone, law)` (m),
    /// and the far law. Every zone is finite and positive, and each fits in one turn (`2 zone <
    /// period`), so that a position is in at most one copy of a defect's zone; a half length
    /// is finite and `>= 0`.
    pub fn new(
        period: f64,
        regions: Vec<(f64, f64, f64, Arc<dyn ContactLaw>)>,
        far: Arc<dyn ContactLaw>,
    ) -> Result<Self> {
        if !(period.is_finite() && period > 0.0) {
            return Err(Error::invalid(
                "period",
                period,
                "a finite circumference > 0 (m)",
            ));
        }
        let mut out = Vec::with_capacity(regions.len());
        for (k, (centre, half, zone, law)) in regions.into_iter().enumerate() {
            if !centre.is_finite() {
                return Err(Error::invalid(
                    format!("regions[{k}].centre"),
                    centre,
                    "a finite wheel position (m)",
                ));
            }
            if !(zone.is_finite() && zone > 0.0 && 2.0 * zone < period) {
                return Err(Error::invalid(
                    format!("regions[{k}].zone"),
                    zone,
                    format!(
                        "a half width > 0 and below half the circumference, {}",
                        0.5 * period
                    ),
                ));
            }
            if !(half.is_finite() && half >= 0.0) {
                return Err(Error::invalid(
                    format!("regions[{k}].half_length"),
                    half,
                    "a finite half length >= 0 (m)",
                ));
            }
            out.push(Region {
                centre,
                half,
                zone,
                law,
            });
        }
        Ok(PeriodicRegions {
            period,
            regions: out,
            far,
        })
    }

    /// The defect whose zone holds `s` and whose extent the contact point is least far
    /// outside of (module doc), with the defect's own flat position; None where no zone does.
    fn locate(&self, s: f64) -> Option<(&Region, f64)> {
        if !s.is_finite() {
            return None;
        }
        let p = self.period;
        let mut best: Option<(&Region, f64, f64)> = None;
        for r in &self.regions {
            let d = s - r.centre;
            let own = d - p * (d / p).round();
            let outside = own.abs() - r.half;
            if own.abs() <= r.zone && best.is_none_or(|(_, _, b)| outside < b) {
                best = Some((r, own, outside));
            }
        }
        best.map(|(r, own, _)| (r, own))
    }

    fn with_laws(&self, laws: Vec<Arc<dyn ContactLaw>>) -> PeriodicRegions {
        PeriodicRegions {
            period: self.period,
            regions: self
                .regions
                .iter()
                .zip(laws)
                .map(|(r, law)| Region {
                    centre: r.centre,
                    half: r.half,
                    zone: r.zone,
                    law,
                })
                .collect(),
            far: self.far.clone(),
        }
    }
}

impl ContactLaw for PeriodicRegions {
    fn force(&self, delta: f64, s: f64) -> f64 {
        match self.locate(s) {
            Some((r, own)) => r.law.force(delta, own),
            None => self.far.force(delta, s),
        }
    }

    fn failure(&self) -> Option<Error> {
        self.regions
            .iter()
            .find_map(|r| r.law.failure())
            .or_else(|| self.far.failure())
    }

    fn evaluations(&self) -> (usize, usize) {
        self.regions
            .iter()
            .fold(self.far.evaluations(), |(a, b), r| {
                let (x, y) = r.law.evaluations();
                (a + x, b + y)
            })
    }

    fn accuracy(&self, s: f64) -> f64 {
        match self.locate(s) {
            Some((r, own)) => r.law.accuracy(own),
            None => self.far.accuracy(s),
        }
    }

    fn set_context(&self, context: usize) {
        for r in &self.regions {
            r.law.set_context(context);
        }
        self.far.set_context(context);
    }

    /// Laws of their own for the recorded samples when every defect's law offers one (the far
    /// law is shared: a closed form keeps no state). Otherwise None, and the samples use the
    /// laws' sample context.
    fn sampler(&self) -> Option<Arc<dyn ContactLaw>> {
        if self.far.sampler().is_some() {
            return None;
        }
        let laws: Option<Vec<_>> = self.regions.iter().map(|r| r.law.sampler()).collect();
        Some(Arc::new(self.with_laws(laws?)))
    }

    fn series_force(&self, d0: f64, s: f64, g: f64) -> Option<(f64, f64)> {
        match self.locate(s) {
            Some((r, own)) => r.law.series_force(d0, own, g),
            None => self.far.series_force(d0, s, g),
        }
    }

    fn approach(&self, f: f64, s: f64) -> f64 {
        match self.locate(s) {
            Some((r, own)) => r.law.approach(f, own),
            None => self.far.approach(f, s),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::contact::Hertz;
    use std::sync::Mutex;

    /// A law that records the positions it is asked at and answers `scale * delta`.
    struct Probe {
        scale: f64,
        asked: Mutex<Vec<f64>>,
    }

    impl ContactLaw for Probe {
        fn force(&self, delta: f64, s: f64) -> f64 {
            self.asked.lock().unwrap().push(s);
            self.scale * delta
        }
        fn evaluations(&self) -> (usize, usize) {
            (self.scale as usize, 1)
        }
        fn accuracy(&self, s: f64) -> f64 {
            1e-3 * self.scale + s
        }
        fn series_force(&self, d0: f64, s: f64, g: f64) -> Option<(f64, f64)> {
            Some((self.scale * s, d0 + g))
        }
        fn approach(&self, f: f64, s: f64) -> f64 {
            f / self.scale + s
        }
        fn sampler(&self) -> Option<Arc<dyn ContactLaw>> {
            (self.scale > 1.5).then(|| probe(10.0 * self.scale) as Arc<dyn ContactLaw>)
        }
    }

    #[test]
    fn every_query_goes_to_the_zones_law_at_its_own_position() {
        let far = Arc::new(Hertz::new(1e11).unwrap());
        let regions = |a: f64, b: f64| {
            PeriodicRegions::new(
                4.0,
                vec![
                    (1.0, 0.2, 0.5, probe(a) as Arc<dyn ContactLaw>),
                    (3.0, 0.2, 0.5, probe(b) as Arc<dyn ContactLaw>),
                ],
                far.clone(),
            )
            .unwrap()
        };
        let law = regions(2.0, 3.0);
        // 1.25 is 0.25 into the first zone; -0.8 is 0.2 past the second one's centre (3 - 4).
        assert_eq!(law.series_force(1e-4, 1.25, 1e-9), Some((0.5, 1e-4 + 1e-9)));
        let (f, d) = law
            .series_force(1e-4, -0.8, 1e-9)
            .expect("in the second zone");
        assert!((f - 3.0 * 0.2).abs() < 1e-12 && d == 1e-4 + 1e-9, "{f} {d}");
        assert_eq!(law.series_force(1e-4, 2.0, 1e-9), None);
        assert!((law.accuracy(1.25) - (2e-3 + 0.25)).abs() < 1e-15);
        assert_eq!(law.accuracy(2.0), 0.0);
        assert!((law.approach(10.0, 0.75) - (5.0 - 0.25)).abs() < 1e-15);
        assert_eq!(law.approach(1e5, 2.0), far.approach(1e5, 2.0));
        assert_eq!(law.evaluations(), (5, 2));
        // Samplers of their own for the samples, each at its zone, when every law has one.
        let sampler = law.sampler().expect("both laws offer samplers");
        assert_eq!(sampler.force(1.0, 1.1), 20.0);
        assert_eq!(sampler.force(1.0, 3.1), 30.0);
        assert_eq!(sampler.force(1.0, 2.0), far.force(1.0, 2.0));
        assert!(regions(1.0, 3.0).sampler().is_none());
    }

    fn probe(scale: f64) -> Arc<Probe> {
        Arc::new(Probe {
            scale,
            asked: Mutex::new(vec![]),
        })
    }

    #[test]
    fn each_zone_repeats_once_a_turn_at_the_defects_own_position() {
        let (a, b) = (probe(1.0), probe(2.0));
        let far = Arc::new(Hertz::new(1e11).unwrap());
        let p = 3.0;
        let law = PeriodicRegions::new(
            p,
            vec![
                (0.5, 0.05, 0.1, a.clone() as Arc<dyn ContactLaw>),
                (2.0, 0.1, 0.2, b.clone()),
            ],
            far.clone(),
        )
        .unwrap();
        let d = 1e-4;
        // In the first defect's zone, on this turn and two turns back.
        assert_eq!(law.force(d, 0.55), d);
        assert_eq!(law.force(d, 0.5 - 2.0 * p + 0.05), d);
        // The second one's, across the wrap: 2.0 - 3.0 = -1.0.
        assert_eq!(law.force(d, -1.15), 2.0 * d);
        // Outside every zone: Hertz.
        for s in [0.65, 0.39, 1.0, 1.79, 2.21, -0.7] {
            assert_eq!(law.force(d, s), far.force(d, s), "at {s}");
        }
        let got = a.asked.lock().unwrap().clone();
        assert_eq!(got.len(), 2);
        assert!((got[0] - 0.05).abs() < 1e-15 && (got[1] - 0.05).abs() < 1e-12);
        let got = b.asked.lock().unwrap().clone();
        assert!((got[0] + 0.15).abs() < 1e-12, "{got:?}");
    }

    #[test]
    fn overlapping_zones_take_the_defect_the_contact_is_least_outside_of() {
        let (a, b) = (probe(1.0), probe(2.0));
        let far = Arc::new(Hertz::new(1e11).unwrap());
        // Equal defects: the nearer centre.
        let equal = PeriodicRegions::new(
            10.0,
            vec![
                (1.0, 0.1, 0.5, a.clone() as Arc<dyn ContactLaw>),
                (1.6, 0.1, 0.5, b.clone()),
            ],
            far.clone(),
        )
        .unwrap();
        assert_eq!(equal.force(1.0, 1.29), 1.0);
        assert_eq!(equal.force(1.0, 1.31), 2.0);
        // A long defect at 1.0 (half length 0.4) and a short one at 1.69 (0.2): at 1.38 the
        // contact is on the long one (0.02 inside its edge), nearer the short one's centre
        // (0.31 away, 0.11 outside it).
        let law = PeriodicRegions::new(
            10.0,
            vec![
                (1.0, 0.4, 0.6, a as Arc<dyn ContactLaw>),
                (1.69, 0.2, 0.6, b),
            ],
            far,
        )
        .unwrap();
        assert_eq!(law.force(1.0, 1.38), 1.0);
        assert_eq!(law.force(1.0, 1.5), 2.0);
    }

    #[test]
    fn zones_must_fit_a_turn() {
        let far: Arc<dyn ContactLaw> = Arc::new(Hertz::new(1e11).unwrap());
        let one = |zone: f64| {
            PeriodicRegions::new(
                1.0,
                vec![(0.0, 0.0, zone, probe(1.0) as Arc<dyn ContactLaw>)],
                far.clone(),
            )
        };
        assert!(one(0.49).is_ok());
        for zone in [0.5, 0.0, -0.1, f64::NAN, f64::INFINITY] {
            assert!(one(zone).is_err(), "zone {zone}");
        }
        assert!(PeriodicRegions::new(0.0, vec![], far.clone()).is_err());
        assert!(PeriodicRegions::new(
            1.0,
            vec![(f64::NAN, 0.0, 0.1, probe(1.0) as Arc<dyn ContactLaw>)],
            far.clone()
        )
        .is_err());
        for half in [-0.1, f64::NAN, f64::INFINITY] {
            let r = vec![(0.0, half, 0.1, probe(1.0) as Arc<dyn ContactLaw>)];
            assert!(
                PeriodicRegions::new(1.0, r, far.clone()).is_err(),
                "half {half}"
            );
        }
        // No defects: the far law everywhere.
        let law = PeriodicRegions::new(1.0, vec![], far.clone()).unwrap();
        assert_eq!(law.force(1e-4, 0.3), far.force(1e-4, 0.3));
    }
}
