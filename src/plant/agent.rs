//! Agent (magnetically actuated inverted pendulum) parameters: the TOML file format of
//! `calibrations/agents/*.toml` and the derived first and second moments.
//!
//! Geometry (paper Fig. 3): the actuator (rod of length ℓ, joint mass at its tip, magnet stack
//! centred ℓ_m from the pivot) turns on a 2-DOF joint at the pivot; the pendulum (rod of length
//! L) turns on a 2-DOF joint at the actuator tip. Rods are uniform: a rod pivoted at its end
//! has ⅓ m ℓ² (the notes' code uses ¼ for the actuator rod; see the agent files).
//! Invariants after loading: all masses, lengths and the moment are finite and positive
//! (lever ≥ 0), the magnet stack fits on the actuator.

use crate::magnetics::dipole::MU0;
use crate::magnetics::error::{parse_toml, read_text};
use crate::magnetics::CalibrationError;
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MagnetSpec {
    count: u32,
    outer_diameter_m: f64,
    inner_diameter_m: f64,
    height_m: f64,
    remanence_t: f64,
    density_kg_m3: f64,
    /// Overrides the moment computed from remanence and volume (A·m²).
    #[serde(default)]
    moment_am2: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AgentSpec {
    name: String,
    #[serde(default)]
    description: String,
    rod_linear_density_kg_m: f64,
    actuator_length_m: f64,
    pendulum_length_m: f64,
    joint_mass_kg: f64,
    magnet_lever_m: f64,
    magnets: MagnetSpec,
    #[serde(default)]
    joint_damping_nms_rad: f64,
    #[serde(default)]
    lqr: LqrSpec,
}

/// The agent's default LQR weights (`[lqr]` table), torque-equivalent: Q on the plane
/// state `[α, φ, α̇, φ̇]` (per rad², rad²/s²), R on a torque input (per (N·m)²). The field
/// paradigm scales R by `(|m||b|)²` (control::design).
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LqrSpec {
    /// State weights `[q_α, q_φ, q_α̇, q_φ̇]`, each ≥ 0.
    #[serde(default = "default_q")]
    pub q: [f64; 4],
    /// Input weight on the torque (per (N·m)²), > 0.
    #[serde(default = "default_r")]
    pub r: f64,
}

fn default_q() -> [f64; 4] {
    [1.0, 1.0, 0.1, 0.1]
}

fn default_r() -> f64 {
    1e4
}

impl Default for LqrSpec {
    fn default() -> Self {
        LqrSpec {
            q: default_q(),
            r: default_r(),
        }
    }
}

/// A pendulum agent with its derived mass properties (SI units).
#[derive(Clone, Debug, PartialEq)]
pub struct Agent {
    /// Name from the file.
    pub name: String,
    /// Free-text description.
    pub description: String,
    /// Actuator rod length ℓ, pivot → joint (m).
    pub actuator_length_m: f64,
    /// Pendulum rod length L (m).
    pub pendulum_length_m: f64,
    /// Actuator rod mass m (kg).
    pub actuator_rod_mass_kg: f64,
    /// Pendulum rod mass M (kg).
    pub pendulum_mass_kg: f64,
    /// Joint mass at the actuator tip m_j (kg).
    pub joint_mass_kg: f64,
    /// Magnet stack mass m_m (kg).
    pub magnet_mass_kg: f64,
    /// Pivot → magnet-stack centre ℓ_m (m).
    pub magnet_lever_m: f64,
    /// Magnitude of the stack's dipole moment |m| (A·m²).
    pub moment_am2: f64,
    /// Magnet stack inertia about its own centre, perpendicular to its axis (kg·m²).
    pub magnet_inertia_perp_kgm2: f64,
    /// Magnet stack inertia about its axis (kg·m²).
    pub magnet_inertia_axial_kgm2: f64,
    /// Viscous damping of each joint axis (N·m·s/rad), 0 = none.
    pub joint_damping_nms_rad: f64,
    /// Default LQR weights of this agent (torque-equivalent; see [`LqrSpec`]).
    pub lqr: LqrSpec,
    /// The file it came from.
    pub path: PathBuf,
}

impl Agent {
    /// First moment of the actuator about the pivot η = ½mℓ + m_jℓ + m_mℓ_m (kg·m).
    pub fn eta_kgm(&self) -> f64 {
        0.5 * self.actuator_rod_mass_kg * self.actuator_length_m
            + self.joint_mass_kg * self.actuator_length_m
            + self.magnet_mass_kg * self.magnet_lever_m
    }

    /// Second moment of the actuator about the pivot, perpendicular to its axis,
    /// J = ⅓mℓ² + m_jℓ² + m_mℓ_m² + I_stack (kg·m²).
    pub fn j_actuator_kgm2(&self) -> f64 {
        let l = self.actuator_length_m;
        self.actuator_rod_mass_kg * l * l / 3.0
            + self.joint_mass_kg * l * l
            + self.magnet_mass_kg * self.magnet_lever_m.powi(2)
            + self.magnet_inertia_perp_kgm2
    }

    /// Pendulum rod inertia about the joint, ⅓ M L² (kg·m²).
    pub fn j_pendulum_kgm2(&self) -> f64 {
        self.pendulum_mass_kg * self.pendulum_length_m.powi(2) / 3.0
    }

    /// Load an agent file.
    pub fn load(path: &Path) -> Result<Agent, CalibrationError> {
        let text = read_text(path)?;
        let spec: AgentSpec = parse_toml(&text, path)?;
        let bad = |key: &str, v: f64, what: &str| {
            CalibrationError::invalid(
                path,
                None,
                key,
                format!("{v} is not {what}"),
                "give a physical value in the unit the key names",
            )
        };
        for (key, v) in [
            ("rod_linear_density_kg_m", spec.rod_linear_density_kg_m),
            ("actuator_length_m", spec.actuator_length_m),
            ("pendulum_length_m", spec.pendulum_length_m),
            ("magnets.outer_diameter_m", spec.magnets.outer_diameter_m),
            ("magnets.height_m", spec.magnets.height_m),
            ("magnets.remanence_t", spec.magnets.remanence_t),
            ("magnets.density_kg_m3", spec.magnets.density_kg_m3),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(key, v, "a positive finite number"));
            }
        }
        for (key, v) in [
            ("joint_mass_kg", spec.joint_mass_kg),
            ("magnet_lever_m", spec.magnet_lever_m),
            ("magnets.inner_diameter_m", spec.magnets.inner_diameter_m),
            ("joint_damping_nms_rad", spec.joint_damping_nms_rad),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(
                    key,
                    v,
                    "a non-negative finite number (a negative mass or length is not physical)",
                ));
            }
        }
        let mg = &spec.magnets;
        if mg.count == 0 || mg.inner_diameter_m >= mg.outer_diameter_m {
            return Err(CalibrationError::invalid(
                path,
                None,
                "magnets",
                "need count ≥ 1 and inner_diameter_m < outer_diameter_m",
                "describe the ring magnets of the stack",
            ));
        }
        let (ro, ri) = (mg.outer_diameter_m / 2.0, mg.inner_diameter_m / 2.0);
        let v_ring = std::f64::consts::PI * mg.height_m * (ro * ro - ri * ri);
        let n = mg.count as f64;
        let mass = n * v_ring * mg.density_kg_m3;
        let moment = match mg.moment_am2 {
            Some(m) if m.is_finite() && m > 0.0 => m,
            Some(m) => return Err(bad("magnets.moment_am2", m, "a positive moment")),
            // |m| = N B_r V / μ0 (notes §4)
            None => n * mg.remanence_t * v_ring / MU0,
        };
        let h = n * mg.height_m;
        if spec.magnet_lever_m + h / 2.0 > spec.actuator_length_m {
            return Err(CalibrationError::invalid(
                path,
                None,
                "magnet_lever_m",
                "the magnet stack extends past the actuator tip",
                "shorten the lever or lengthen the actuator",
            ));
        }
        if spec.lqr.q.iter().any(|v| !(v.is_finite() && *v >= 0.0))
            || !(spec.lqr.r.is_finite() && spec.lqr.r > 0.0)
        {
            return Err(CalibrationError::invalid(
                path,
                None,
                "lqr",
                format!("weights q = {:?}, r = {} are not valid", spec.lqr.q, spec.lqr.r),
                "give four finite q ≥ 0 and a finite r > 0 (defaults q = [1, 1, 0.1, 0.1], r = 1e4)",
            ));
        }
        let rho = spec.rod_linear_density_kg_m;
        Ok(Agent {
            name: spec.name,
            description: spec.description,
            actuator_length_m: spec.actuator_length_m,
            pendulum_length_m: spec.pendulum_length_m,
            actuator_rod_mass_kg: rho * spec.actuator_length_m,
            pendulum_mass_kg: rho * spec.pendulum_length_m,
            joint_mass_kg: spec.joint_mass_kg,
            magnet_mass_kg: mass,
            magnet_lever_m: spec.magnet_lever_m,
            moment_am2: moment,
            // hollow cylinder: I_perp = m(3(ro²+ri²) + h²)/12, I_axial = m(ro²+ri²)/2
            magnet_inertia_perp_kgm2: mass * (3.0 * (ro * ro + ri * ri) + h * h) / 12.0,
            magnet_inertia_axial_kgm2: mass * (ro * ro + ri * ri) / 2.0,
            joint_damping_nms_rad: spec.joint_damping_nms_rad,
            lqr: spec.lqr,
            path: path.to_path_buf(),
        })
    }
}
