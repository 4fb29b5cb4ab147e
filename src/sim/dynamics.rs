//! Nonlinear 3D rigid-body dynamics of one agent from its Lagrangian (DESIGN §5), not the
//! decoupled 2D model.
//!
//! Coordinates `q = (α, β, φ, θ)`, absolute from the upward vertical. The actuator (rod +
//! joint mass + magnet stack) turns about the fixed pivot with orientation `R_y(α) R_x(β)`
//! (a 2-DOF universal joint: axis `n_a = (sinα cosβ, −sinβ, cosα cosβ)`, angular velocity
//! `ω_a = α̇ e_y + β̇ R_y(α) e_x`). The pendulum rod hangs on a 2-DOF joint at the actuator
//! tip `ℓ n_a`, axis `n_p(φ, θ)`, same parametrisation. `T = ½ q̇ᵀ M(q) q̇` from the bodies'
//! Jacobians (rotational inertia of the actuator about the pivot, translation + rotation
//! of the pendulum rod), `U = −Σ mᵢ g·rᵢ`. Euler–Lagrange:
//! `M q̈ = Q − Σ_jk (∂M_ij/∂q_k − ½ ∂M_jk/∂q_i) q̇_j q̇_k − ∂U/∂q`, with the partial
//! derivatives exact by dual numbers. Degrees of freedom can be locked (planar 2×2D mode:
//! β = θ = 0; an agent without pendulum: φ, θ locked).

use super::dual::{Dual4, Scalar};
use crate::plant::agent::Agent;
use nalgebra::{Matrix4, Vector3, Vector4};

/// Mass properties the dynamics use (from an [`Agent`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyParams {
    /// Actuator inertia about the pivot, perpendicular to its axis (kg·m²).
    pub j_perp: f64,
    /// Actuator inertia about its own axis (kg·m²).
    pub j_axial: f64,
    /// Actuator first moment about the pivot η (kg·m).
    pub eta: f64,
    /// Actuator length ℓ (m).
    pub l: f64,
    /// Pendulum length L (m).
    pub pl: f64,
    /// Pendulum mass M (kg).
    pub pm: f64,
    /// Viscous damping per joint axis (N·m·s/rad).
    pub damping: f64,
}

impl BodyParams {
    /// From an agent file.
    pub fn from_agent(a: &Agent) -> BodyParams {
        BodyParams {
            j_perp: a.j_actuator_kgm2(),
            j_axial: a.magnet_inertia_axial_kgm2,
            eta: a.eta_kgm(),
            l: a.actuator_length_m,
            pl: a.pendulum_length_m,
            pm: a.pendulum_mass_kg,
            damping: a.joint_damping_nms_rad,
        }
    }
}

type V3<S> = [S; 3];

#[inline]
fn dot<S: Scalar>(a: &V3<S>, b: &V3<S>) -> S {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Axis and its partial derivatives for the parametrisation `R_y(a) R_x(b) e_z`.
#[inline]
fn axis<S: Scalar>(a: S, b: S) -> (V3<S>, V3<S>, V3<S>, V3<S>) {
    let (sa, ca, sb, cb) = (a.sin(), a.cos(), b.sin(), b.cos());
    let z = S::c(0.0);
    let n = [sa * cb, -sb, ca * cb];
    let dn_a = [ca * cb, z, -sa * cb];
    let dn_b = [-sa * sb, -cb, -ca * sb];
    // angular-velocity Jacobian column of b: R_y(a) e_x
    let w_b = [ca, z, -sa];
    (n, dn_a, dn_b, w_b)
}

/// Mass matrix and potential at q (gravity `g` in W, m/s²), generic over the scalar.
pub fn mass_and_potential<S: Scalar>(p: &BodyParams, q: &[S; 4], g: &[f64; 3]) -> ([[S; 4]; 4], S) {
    let z = S::c(0.0);
    let one = S::c(1.0);
    let (na, dna_a, dna_b, wa_b) = axis(q[0], q[1]);
    let (np, dnp_a, dnp_b, wp_b) = axis(q[2], q[3]);
    let ey = [z, one, z];
    // actuator rotation: uᵀ I v with I = J⊥ (Id − n nᵀ) + J∥ n nᵀ
    let jp = S::c(p.j_perp);
    let jx = S::c(p.j_axial);
    let inertia = |u: &V3<S>, v: &V3<S>, n: &V3<S>, jperp: S, jax: S| {
        let (un, vn) = (dot(u, n), dot(v, n));
        jperp * (dot(u, v) - un * vn) + jax * un * vn
    };
    let mut m = [[z; 4]; 4];
    let wa = [ey, wa_b];
    for i in 0..2 {
        for j in 0..2 {
            m[i][j] = inertia(&wa[i], &wa[j], &na, jp, jx);
        }
    }
    // pendulum translation: v_cm = ℓ (∂n_a/∂q) q̇ + L/2 (∂n_p/∂q) q̇
    let l = S::c(p.l);
    let h = S::c(0.5 * p.pl);
    let sc = |s: S, v: &V3<S>| [s * v[0], s * v[1], s * v[2]];
    let jv = [sc(l, &dna_a), sc(l, &dna_b), sc(h, &dnp_a), sc(h, &dnp_b)];
    let pm = S::c(p.pm);
    for i in 0..4 {
        for j in 0..4 {
            m[i][j] = m[i][j] + pm * dot(&jv[i], &jv[j]);
        }
    }
    // pendulum rotation about its centre: I_cm (Id − n nᵀ), I_cm = M L²/12
    let icm = S::c(p.pm * p.pl * p.pl / 12.0);
    let wp = [ey, wp_b];
    for i in 0..2 {
        for j in 0..2 {
            m[2 + i][2 + j] = m[2 + i][2 + j] + inertia(&wp[i], &wp[j], &np, icm, z);
        }
    }
    // potential U = −g·(η n_a + M (ℓ n_a + L/2 n_p))
    let gv = [S::c(g[0]), S::c(g[1]), S::c(g[2])];
    let eta = S::c(p.eta);
    let r1 = sc(eta + pm * l, &na);
    let r2 = sc(pm * h, &np);
    let u = -(dot(&gv, &r1) + dot(&gv, &r2));
    (m, u)
}

/// Which coordinates move.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DofMask(pub [bool; 4]);

impl DofMask {
    /// All four.
    pub const FULL: DofMask = DofMask([true; 4]);
    /// Planar (α, φ) only.
    pub const PLANAR: DofMask = DofMask([true, false, true, false]);
    /// Actuator only (α, β).
    pub const ACTUATOR: DofMask = DofMask([true, true, false, false]);
}

/// Accelerations `q̈` for state (q, q̇) and generalised forces `Q` (N·m per coordinate).
pub fn accelerations(
    p: &BodyParams,
    q: &[f64; 4],
    qd: &[f64; 4],
    forces: &[f64; 4],
    g: &[f64; 3],
    mask: DofMask,
) -> [f64; 4] {
    // M, ∂M/∂q_k and ∂U/∂q_k in one pass of four-lane dual numbers
    let qd4: [Dual4; 4] = std::array::from_fn(|i| Dual4::var(q[i], i));
    let (m4, u4) = mass_and_potential::<Dual4>(p, &qd4, g);
    let mut dm = [[[0.0; 4]; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            for k in 0..4 {
                dm[k][i][j] = m4[i][j].d[k];
            }
        }
    }
    let du = u4.d;
    let mut rhs = Vector4::zeros();
    for i in 0..4 {
        let mut c = 0.0;
        for j in 0..4 {
            for k in 0..4 {
                c += (dm[k][i][j] - 0.5 * dm[i][j][k]) * qd[j] * qd[k];
            }
        }
        rhs[i] = forces[i] - c - du[i];
    }
    // damping: pivot axes on α, β; tip joint on the relative rates
    let d = p.damping;
    if d > 0.0 {
        rhs[0] -= d * qd[0] - d * (qd[2] - qd[0]);
        rhs[1] -= d * qd[1] - d * (qd[3] - qd[1]);
        rhs[2] -= d * (qd[2] - qd[0]);
        rhs[3] -= d * (qd[3] - qd[1]);
    }
    // locked coordinates: replace their rows by q̈ = 0
    let mut m = Matrix4::from_fn(|i, j| m4[i][j].v);
    for i in 0..4 {
        if !mask.0[i] {
            for j in 0..4 {
                m[(i, j)] = 0.0;
                m[(j, i)] = 0.0;
            }
            m[(i, i)] = 1.0;
            rhs[i] = 0.0;
        }
    }
    let sol = m.lu().solve(&rhs).unwrap_or_else(Vector4::zeros);
    [sol[0], sol[1], sol[2], sol[3]]
}

/// Total mechanical energy `T + U` (J).
pub fn energy(p: &BodyParams, q: &[f64; 4], qd: &[f64; 4], g: &[f64; 3]) -> f64 {
    let (m, u) = mass_and_potential::<f64>(p, q, g);
    let mut t = 0.0;
    for i in 0..4 {
        for j in 0..4 {
            t += 0.5 * qd[i] * m[i][j] * qd[j];
        }
    }
    t + u
}

/// Generalised forces on `(α, β)` of a wrench on the actuator: torque `tau_nm` (W frame) and
/// force `f_n` applied at `lever_m` along the actuator axis. `Q_i = τ·∂ω/∂q̇_i + f·∂p/∂q_i`.
pub fn actuator_generalised_forces(
    alpha: f64,
    beta: f64,
    lever_m: f64,
    tau_nm: &Vector3<f64>,
    f_n: &Vector3<f64>,
) -> [f64; 2] {
    let (_, dn_a, dn_b, w_b) = axis(alpha, beta);
    let qa = tau_nm[1] + lever_m * (f_n[0] * dn_a[0] + f_n[1] * dn_a[1] + f_n[2] * dn_a[2]);
    let qb = tau_nm[0] * w_b[0]
        + tau_nm[1] * w_b[1]
        + tau_nm[2] * w_b[2]
        + lever_m * (f_n[0] * dn_b[0] + f_n[1] * dn_b[1] + f_n[2] * dn_b[2]);
    [qa, qb]
}

/// One classical Runge–Kutta step of `ẏ = f(y)` for the 8-vector `y = [q; q̇]`.
pub fn rk4(y: &[f64; 8], h: f64, mut f: impl FnMut(&[f64; 8]) -> [f64; 8]) -> [f64; 8] {
    let add = |a: &[f64; 8], b: &[f64; 8], s: f64| -> [f64; 8] {
        std::array::from_fn(|i| a[i] + s * b[i])
    };
    let k1 = f(y);
    let k2 = f(&add(y, &k1, 0.5 * h));
    let k3 = f(&add(y, &k2, 0.5 * h));
    let k4 = f(&add(y, &k3, h));
    std::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

/// `ẏ` of the unforced agent plus generalised forces `forces`.
pub fn derivative(
    p: &BodyParams,
    y: &[f64; 8],
    forces: &[f64; 4],
    g: &[f64; 3],
    mask: DofMask,
) -> [f64; 8] {
    let q = [y[0], y[1], y[2], y[3]];
    let qd = [y[4], y[5], y[6], y[7]];
    let a = accelerations(p, &q, &qd, forces, g, mask);
    let mut out = [0.0; 8];
    for i in 0..4 {
        out[i] = if mask.0[i] { qd[i] } else { 0.0 };
        out[4 + i] = a[i];
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::agent::find_agent;
    use crate::plant::linear::{plane_model, ModelInput};

    fn params(damping: bool) -> BodyParams {
        let a = find_agent("octomag_pendulum").expect("ships");
        let mut p = BodyParams::from_agent(&a);
        if !damping {
            p.damping = 0.0;
        }
        p
    }

    #[test]
    fn energy_is_conserved_without_inputs_and_damping() {
        let p = params(false);
        let g = [0.0, 0.0, -9.81];
        // a large 3D motion around the hanging configuration, away from the β = ±90° gimbal lock
        let mut y = [2.6, 0.3, -2.7, -0.2, 1.0, -0.5, 0.8, 0.6];
        let e0 = energy(&p, &[y[0], y[1], y[2], y[3]], &[y[4], y[5], y[6], y[7]], &g);
        let h = 1e-3;
        let mut scale: f64 = 0.0;
        for _ in 0..10_000 {
            y = rk4(&y, h, |s| derivative(&p, s, &[0.0; 4], &g, DofMask::FULL));
            let t = energy(&p, &[y[0], y[1], y[2], y[3]], &[0.0; 4], &g);
            scale = scale.max(t.abs());
        }
        let e1 = energy(&p, &[y[0], y[1], y[2], y[3]], &[y[4], y[5], y[6], y[7]], &g);
        let drift = (e1 - e0).abs() / e0.abs().max(scale);
        assert!(drift < 1e-6, "energy drift {drift:e} over 10 s");
    }

    #[test]
    fn jacobian_at_upright_matches_the_decoupled_linear_model() {
        let agent = find_agent("octomag_pendulum").expect("ships");
        let mut p = BodyParams::from_agent(&agent);
        p.damping = 0.0;
        let g = [0.0, 0.0, -9.81];
        let lin = plane_model(&agent, ModelInput::Torque, 9.81);
        let h = 1e-6;
        // α-plane: q = (α, β, φ, θ); columns α (0) and φ (2) map to linear states 0, 1
        for (plane, (ia, ip)) in [(0usize, 2usize), (1, 3)]
            .iter()
            .enumerate()
            .map(|(k, v)| (k, *v))
        {
            for (col, qi) in [ia, ip].iter().enumerate() {
                let mut qp = [0.0; 4];
                let mut qm = [0.0; 4];
                qp[*qi] = h;
                qm[*qi] = -h;
                let ap = accelerations(&p, &qp, &[0.0; 4], &[0.0; 4], &g, DofMask::FULL);
                let am = accelerations(&p, &qm, &[0.0; 4], &[0.0; 4], &g, DofMask::FULL);
                for (row, ri) in [ia, ip].iter().enumerate() {
                    let num = (ap[*ri] - am[*ri]) / (2.0 * h);
                    // the β plane has the sign of the parametrisation: β tilts towards −y, the same way
                    let want = lin.a[(2 + row, col)];
                    assert!(
                        (num - want).abs() <= 0.03 * want.abs().max(1.0),
                        "plane {plane}: ∂q̈{ri}/∂q{qi} = {num} vs linear {want}"
                    );
                }
            }
            // input: a unit generalised force on the actuator coordinate
            let mut f = [0.0; 4];
            f[ia] = 1e-3;
            let a = accelerations(&p, &[0.0; 4], &[0.0; 4], &f, &g, DofMask::FULL);
            for (row, ri) in [ia, ip].iter().enumerate() {
                let num = a[*ri] / 1e-3;
                let want = lin.b[2 + row];
                assert!(
                    (num - want).abs() <= 0.03 * want.abs(),
                    "plane {plane}: B row {row}: {num} vs {want}"
                );
            }
        }
    }

    #[test]
    fn torque_about_y_drives_alpha_and_about_x_drives_beta() {
        let q = actuator_generalised_forces(
            0.0,
            0.0,
            0.03,
            &Vector3::new(0.0, 1.0, 0.0),
            &Vector3::zeros(),
        );
        assert!((q[0] - 1.0).abs() < 1e-15 && q[1].abs() < 1e-15);
        let q = actuator_generalised_forces(
            0.0,
            0.0,
            0.03,
            &Vector3::new(1.0, 0.0, 0.0),
            &Vector3::zeros(),
        );
        assert!(q[0].abs() < 1e-15 && (q[1] - 1.0).abs() < 1e-15);
        // a force +x at the magnet above the pivot tilts towards +x: positive α
        let q = actuator_generalised_forces(
            0.0,
            0.0,
            0.03,
            &Vector3::zeros(),
            &Vector3::new(1.0, 0.0, 0.0),
        );
        assert!((q[0] - 0.03).abs() < 1e-15);
    }
}
