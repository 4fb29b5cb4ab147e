//! The simulated rig near a calibration's singular sources (issue 26, part 4). An MPEM fit
//! places point sources where they fit the data best, some inside the workspace: the OctoMag
//! calibration's `Coil_2 Src_1` sits at (−12, 11.4, −11) mm with a tiny `b₁` (−1.6e-11), and
//! near it the fitted field grows as 1/r³ and its gradient as 1/r⁴ without bound — a fallen
//! 2×3D magnet can reach it, and the simulation then integrates forces no coil can make (a
//! run once ended with "non-finite value in the measurement").
//!
//! The guard is by strength, not by position (leaving the calibrated box is normal 2×3D
//! operation). After each control period, for every magnet, each coil's field and gradient
//! at the present current — the sum of its sources — is compared with what an eMNS coil can
//! make outside its windings, [`COIL_FIELD_BOUND_T`] and [`COIL_GRADIENT_BOUND_T_M`]; beyond
//! either, the rig reports a simulation fault naming the coil's strongest source there (its
//! own contribution), its position and the distance, freezes the mechanics (the field is
//! not physical) and the runtime ramps the coils down through the backend's fault path.
//! Why per coil and not per source: the fits also hold near-cancelling pairs (`Coil_3`'s two
//! sources of b₁ = ±0.0038, 2 cm from the centre) whose single contributions reach 0.54 T at a
//! balancing 2×3D magnet while their sum is millitesla — a single source is not a physical
//! field, a coil is. The bounds: the OctoMag's eight coils together make about 40 mT and
//! 1 T/m in the workspace at 16 A, and soft iron saturates near 2 T at the pole face itself,
//! centimetres away. Normal operation stays far below: a balancing 2×3D pair meets at most
//! 4.7 mT and 0.25 T/m from one coil (measured, `tests/safety.rs`), 200× and 80× under.
//!
//! Invariant: [`SingularGuard::check`] does not allocate unless it reports (the tick path).

use crate::magnetics::mpem::Source;
use crate::magnetics::FieldModel;
use nalgebra::Vector3;

/// A coil's field at a magnet beyond this is not physical (T; see the header).
pub const COIL_FIELD_BOUND_T: f64 = 1.0;
/// A coil's field gradient (Frobenius norm) at a magnet beyond this is not physical (T/m).
pub const COIL_GRADIENT_BOUND_T_M: f64 = 20.0;

/// The sources of the true calibration, per coil, for the strength check.
#[derive(Clone, Debug)]
pub struct SingularGuard {
    /// Per coil: its name and sources.
    coils: Vec<(String, Vec<Source>)>,
    /// The largest coil field (T) and gradient (T/m) any check has seen.
    pub peak: (f64, f64),
}

/// A coil beyond the bounds at a magnet, and its strongest source there.
#[derive(Clone, Debug, PartialEq)]
pub struct SingularSource {
    /// The coil's name as in the calibration (`Coil_2`).
    pub coil: String,
    /// The coil's field (T) and gradient (T/m) there at the present current.
    pub coil_field: (f64, f64),
    /// The source's index within the coil (0-based, file order).
    pub source: usize,
    /// Its position (m).
    pub position_m: [f64; 3],
    /// The magnet's distance from it (m).
    pub distance_m: f64,
    /// The source's own field there at the present current (T).
    pub field_t: f64,
}

impl std::fmt::Display for SingularSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let p = self.position_m;
        write!(
            f,
            "the calibration's source {} Src_{} at ({:.1}, {:.1}, {:.1}) mm, {:.2} mm from the magnet, makes {:.3} T there; its coil's field {:.3} T and gradient {:.1} T/m are beyond what a coil makes ({COIL_FIELD_BOUND_T} T, {COIL_GRADIENT_BOUND_T_M} T/m): the fit is singular there",
            self.coil,
            self.source,
            1e3 * p[0],
            1e3 * p[1],
            1e3 * p[2],
            1e3 * self.distance_m,
            self.field_t,
            self.coil_field.0,
            self.coil_field.1
        )
    }
}

impl SingularGuard {
    /// The guard of a true model's coils (the background is not per ampere: left out).
    pub fn new(model: &FieldModel) -> SingularGuard {
        SingularGuard {
            coils: model
                .coils
                .iter()
                .map(|c| (c.name.clone(), c.sources.clone()))
                .collect(),
            peak: (0.0, 0.0),
        }
    }

    /// The first coil beyond the bounds at `p` (m) under `currents_a` (or not finite), with
    /// its strongest source there.
    pub fn check(&mut self, p: &Vector3<f64>, currents_a: &[f64]) -> Option<SingularSource> {
        let x = [p.x, p.y, p.z];
        for (c, (name, sources)) in self.coils.iter().enumerate() {
            let i = currents_a.get(c).copied().unwrap_or(0.0);
            if i == 0.0 {
                continue;
            }
            let (mut b, mut g) = (Vector3::zeros(), nalgebra::Matrix3::zeros());
            let mut strongest = (0.0f64, 0usize);
            for (s, src) in sources.iter().enumerate() {
                let (bs, gs) = src.field_and_gradient(&x);
                b += bs * i;
                g += gs * i;
                let own = (bs * i).norm();
                if own.is_nan() || own > strongest.0 {
                    strongest = (own, s);
                }
            }
            let (bn, gn) = (b.norm(), g.norm());
            self.peak = (self.peak.0.max(bn), self.peak.1.max(gn));
            let beyond = bn.is_nan()
                || gn.is_nan()
                || bn > COIL_FIELD_BOUND_T
                || gn > COIL_GRADIENT_BOUND_T_M;
            if beyond {
                let src = &sources[strongest.1];
                return Some(SingularSource {
                    coil: name.clone(),
                    coil_field: (bn, gn),
                    source: strongest.1,
                    position_m: src.position_m,
                    distance_m: (Vector3::from(src.position_m) - p).norm(),
                    field_t: strongest.0,
                });
            }
        }
        None
    }
}
