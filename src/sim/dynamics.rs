//! Nonlinear 3D rigid-body dynamics of one agent from its Lagrangian (ARCHITECTURE §6), not the
//! decoupled 2D model.
//!
//! Coordinates `q = (α, β, φ, θ)`, absolute from the upward vertical. The actuator (rod +
//! joint mass + magnet stack) turns about the fixed pivot with orientation `R_y(α) R_x(β)`
//! (a 2-DOF universal joint: axis `n_a = (sinα cosβ, −sinβ, cosα cosβ)`, angular velocity
//! `ω_a = α̇ e_y + β̇ R_y(α) e_x`). The pendulum rod hangs on a 2-DOF joint at the actuator
//! tip `ℓ n_a`, axis `n_p(φ, θ)`, same parametrisation. `T = ½ q̇ᵀ M(q) q̇` from the bodies'
//! Jacobians (rotational inertia of the actuator about the pivot, translation + rotation
//! of the pendulum rod), `U = −Σ mᵢ g·rᵢ`. Euler–Lagrange:
//! `M q̈ = Q − Σ_jk (∂M_ij/∂q_k − ½ ∂M_jk/∂q_i) q̇_j q̇_k − ∂U/∂q`, the integrator's
//! velocity terms in closed form ([`accelerations_trig`]), checked against the partial
//! derivatives taken exactly by dual numbers. Degrees of freedom can be locked (planar 2×2D mode:
//! β = θ = 0; an agent without pendulum: φ, θ locked).

use super::dual::Scalar;
use crate::plant::agent::Agent;
use nalgebra::Vector3;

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

#[inline]
fn scaled<S: Scalar>(v: &V3<S>, k: f64) -> V3<S> {
    [v[0].scale(k), v[1].scale(k), v[2].scale(k)]
}

/// Sines and cosines of the four coordinates `(α, β, φ, θ)`, evaluated once per state and
/// shared by the dynamics, the magnet pose and the generalised forces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trig {
    /// `sin q_i`.
    pub s: [f64; 4],
    /// `cos q_i`.
    pub c: [f64; 4],
}

impl Trig {
    /// Of the coordinates `q`: all four at once in SIMD lanes (`wide`'s sine and cosine,
    /// Agner Fog's polynomials with a three-part π/2 reduction; within 2 ulp of the C
    /// library's for |q| ≤ 10⁴ rad, tested), the same on every x86-64 build.
    #[inline]
    pub fn of(q: &[f64; 4]) -> Trig {
        let (s, c) = wide::f64x4::new(*q).sin_cos();
        Trig {
            s: s.to_array(),
            c: c.to_array(),
        }
    }

    /// The actuator's unit axis `n_a = (sinα cosβ, −sinβ, cosα cosβ)` (the dipole axis).
    #[inline]
    pub fn actuator_axis(&self) -> Vector3<f64> {
        Vector3::new(self.s[0] * self.c[1], -self.s[1], self.c[0] * self.c[1])
    }
}

/// The axes of both bodies and their partial derivatives (parametrisation `R_y(a) R_x(b) e_z`).
struct Axes<S> {
    /// Actuator axis `n_a`, `∂n_a/∂α`, `∂n_a/∂β`, angular-velocity column of β̇.
    na: V3<S>,
    dna: [V3<S>; 2],
    wa_b: V3<S>,
    /// Pendulum axis and the same for (φ, θ).
    np: V3<S>,
    dnp: [V3<S>; 2],
    wp_b: V3<S>,
}

/// Axis, its partial derivatives and the angular-velocity Jacobian column of `b` from
/// `(sin a, cos a, sin b, cos b)`.
#[inline]
fn axis<S: Scalar>(sa: S, ca: S, sb: S, cb: S) -> (V3<S>, [V3<S>; 2], V3<S>) {
    let z = S::c(0.0);
    let n = [sa * cb, -sb, ca * cb];
    let dn_a = [ca * cb, z, -sa * cb];
    let dn_b = [-sa * sb, -cb, -ca * sb];
    // angular-velocity Jacobian column of b: R_y(a) e_x
    let w_b = [ca, z, -sa];
    (n, [dn_a, dn_b], w_b)
}

#[inline]
fn axes<S: Scalar>(s: &[S; 4], c: &[S; 4]) -> Axes<S> {
    let (na, dna, wa_b) = axis(s[0], c[0], s[1], c[1]);
    let (np, dnp, wp_b) = axis(s[2], c[2], s[3], c[3]);
    Axes {
        na,
        dna,
        wa_b,
        np,
        dnp,
        wp_b,
    }
}

/// `uᵀ I v` with `I = J⊥ (Id − n nᵀ) + J∥ n nᵀ` (a body symmetric about its axis `n`).
#[inline]
fn inertia<S: Scalar>(u: &V3<S>, v: &V3<S>, n: &V3<S>, jperp: f64, jax: f64) -> S {
    let (un, vn) = (dot(u, n), dot(v, n));
    (dot(u, v) - un * vn).scale(jperp) + (un * vn).scale(jax)
}

/// The columns of the pendulum centre's velocity Jacobian
/// (`v_cm = ℓ (∂n_a/∂q) q̇ + L/2 (∂n_p/∂q) q̇`).
#[inline]
fn cm_jacobian<S: Scalar>(p: &BodyParams, ax: &Axes<S>) -> [V3<S>; 4] {
    let h = 0.5 * p.pl;
    [
        scaled(&ax.dna[0], p.l),
        scaled(&ax.dna[1], p.l),
        scaled(&ax.dnp[0], h),
        scaled(&ax.dnp[1], h),
    ]
}

/// Potential `U = −g·(η n_a + M (ℓ n_a + L/2 n_p))` (J).
#[inline]
fn potential<S: Scalar>(p: &BodyParams, ax: &Axes<S>, g: &[f64; 3]) -> S {
    let r1 = scaled(&ax.na, p.eta + p.pm * p.l);
    let r2 = scaled(&ax.np, p.pm * 0.5 * p.pl);
    let gdot = |r: &V3<S>| r[0].scale(g[0]) + r[1].scale(g[1]) + r[2].scale(g[2]);
    -(gdot(&r1) + gdot(&r2))
}

/// Mass matrix from the axes (symmetric; the upper triangle computed, mirrored).
fn mass_matrix<S: Scalar>(p: &BodyParams, ax: &Axes<S>) -> [[S; 4]; 4] {
    let z = S::c(0.0);
    let one = S::c(1.0);
    let ey = [z, one, z];
    let icm = p.pm * p.pl * p.pl / 12.0;
    let wa = [ey, ax.wa_b];
    let wp = [ey, ax.wp_b];
    let jv = cm_jacobian(p, ax);
    let mut m = [[z; 4]; 4];
    for i in 0..4 {
        for j in i..4 {
            // pendulum translation
            let mut v = dot(&jv[i], &jv[j]).scale(p.pm);
            // actuator rotation about the pivot
            if j < 2 {
                v = v + inertia(&wa[i], &wa[j], &ax.na, p.j_perp, p.j_axial);
            }
            // pendulum rotation about its centre: I_cm (Id − n nᵀ), I_cm = M L²/12
            if i >= 2 {
                v = v + inertia(&wp[i - 2], &wp[j - 2], &ax.np, icm, 0.0);
            }
            m[i][j] = v;
            m[j][i] = v;
        }
    }
    m
}

/// Mass matrix and potential at q (gravity `g` in W, m/s²), generic over the scalar.
pub fn mass_and_potential<S: Scalar>(p: &BodyParams, q: &[S; 4], g: &[f64; 3]) -> ([[S; 4]; 4], S) {
    let s: [S; 4] = std::array::from_fn(|i| q[i].sin());
    let c: [S; 4] = std::array::from_fn(|i| q[i].cos());
    let ax = axes(&s, &c);
    (mass_matrix(p, &ax), potential(p, &ax, g))
}

/// The mass matrix for the integrator: [`mass_matrix`] with the rotational terms in closed
/// form. Both bodies turn about axes `e_y` and `w_b = R_y(a) e_x`, orthonormal and with
/// `w_b ⟂ n`, `e_y·n = −sin b`, so `uᵀ I v` gives `M₀₀ += J⊥ cos²b + J∥ sin²b`, `M₁₁ += J⊥`,
/// `M₀₁ += 0` (and the same for the pendulum with `I_cm`, no axial inertia).
fn mass_matrix_fast(p: &BodyParams, ax: &Axes<f64>, trig: &Trig) -> [[f64; 4]; 4] {
    let jv = cm_jacobian(p, ax);
    let mut m = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in i..4 {
            let v = p.pm * dot(&jv[i], &jv[j]);
            m[i][j] = v;
            m[j][i] = v;
        }
    }
    let icm = p.pm * p.pl * p.pl / 12.0;
    let (sb, cb, ct) = (trig.s[1], trig.c[1], trig.c[3]);
    m[0][0] += p.j_perp * cb * cb + p.j_axial * sb * sb;
    m[1][1] += p.j_perp;
    m[2][2] += icm * ct * ct;
    m[3][3] += icm;
    m
}

/// Solve `M x = b` for a symmetric positive definite 4×4 `M` (`L D Lᵀ`, no square roots,
/// one division per pivot); `None` when `M` is not positive definite.
#[inline]
fn solve_spd4(m: &[[f64; 4]; 4], b: &[f64; 4]) -> Option<[f64; 4]> {
    // unit lower-triangular L (below the diagonal), D and 1/D
    let mut l = [[0.0f64; 4]; 4];
    let mut d = [0.0f64; 4];
    let mut inv_d = [0.0f64; 4];
    for j in 0..4 {
        let mut dj = m[j][j];
        for k in 0..j {
            dj -= l[j][k] * l[j][k] * d[k];
        }
        if dj <= 0.0 || dj.is_nan() {
            return None;
        }
        d[j] = dj;
        inv_d[j] = 1.0 / dj;
        for i in j + 1..4 {
            let mut v = m[i][j];
            for k in 0..j {
                v -= l[i][k] * l[j][k] * d[k];
            }
            l[i][j] = v * inv_d[j];
        }
    }
    let mut y = [0.0; 4];
    for i in 0..4 {
        let mut v = b[i];
        for k in 0..i {
            v -= l[i][k] * y[k];
        }
        y[i] = v;
    }
    let mut x = [0.0; 4];
    for i in (0..4).rev() {
        let mut v = y[i] * inv_d[i];
        for k in i + 1..4 {
            v -= l[k][i] * x[k];
        }
        x[i] = v;
    }
    Some(x)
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
    accelerations_trig(p, &Trig::of(q), qd, forces, g, mask)
}

/// [`accelerations`] with the coordinates' sines and cosines given.
///
/// Euler–Lagrange with the velocity-product terms in closed form: the pendulum centre is a
/// point mass at `x(q) = ℓ n_a(α, β) + L/2 n_p(φ, θ)` with `v = J q̇`, so its terms are
/// `M_pend Jᵀ (J̇ q̇)`, where `J̇ q̇ = ℓ ∂²n_a[q̇_a, q̇_a] + L/2 ∂²n_p[q̇_p, q̇_p]` (the second
/// derivatives of the axes along the rates); the rotational energies depend on one angle
/// each (`½ f(β) α̇² + ½ J⊥ β̇²`, `f = J⊥ cos²β + J∥ sin²β`, the same for the pendulum with
/// `I_cm`), giving `f′ α̇ β̇` and `−½ f′ α̇²`; `∂U/∂q` from the axes' first derivatives.
/// Equal to the Christoffel form `Σ_jk (∂M_ij/∂q_k − ½ ∂M_jk/∂q_i) q̇_j q̇_k` by dual
/// numbers (tested to 1e-12).
pub fn accelerations_trig(
    p: &BodyParams,
    trig: &Trig,
    qd: &[f64; 4],
    forces: &[f64; 4],
    g: &[f64; 3],
    mask: DofMask,
) -> [f64; 4] {
    let ax = axes(&trig.s, &trig.c);
    let jv = cm_jacobian(p, &ax);
    // J̇ q̇ of the pendulum centre: ∂²n[ȧ, ȧ] for each axis, weighted by its lever
    let second = |sa: f64, ca: f64, sb: f64, cb: f64, ad: f64, bd: f64| -> [f64; 3] {
        let (aa, ab, bb) = (ad * ad, 2.0 * ad * bd, bd * bd);
        [
            -sa * cb * aa - ca * sb * ab - sa * cb * bb,
            sb * bb,
            -ca * cb * aa + sa * sb * ab - ca * cb * bb,
        ]
    };
    let (s, c) = (&trig.s, &trig.c);
    let bias_a = second(s[0], c[0], s[1], c[1], qd[0], qd[1]);
    let bias_p = second(s[2], c[2], s[3], c[3], qd[2], qd[3]);
    let h = 0.5 * p.pl;
    let bias: [f64; 3] = std::array::from_fn(|r| p.l * bias_a[r] + h * bias_p[r]);
    // rotational energies: f′(β) = 2 sinβ cosβ (J∥ − J⊥), and with I_cm, no axial term
    let icm = p.pm * p.pl * p.pl / 12.0;
    let fa = 2.0 * s[1] * c[1] * (p.j_axial - p.j_perp);
    let fp = -2.0 * s[3] * c[3] * icm;
    let rot = [
        fa * qd[0] * qd[1],
        -0.5 * fa * qd[0] * qd[0],
        fp * qd[2] * qd[3],
        -0.5 * fp * qd[2] * qd[2],
    ];
    // ∂U/∂q = −g·(k ∂n/∂q), k = η + M ℓ for the actuator, M L/2 for the pendulum
    let (ka, kp) = (p.eta + p.pm * p.l, p.pm * h);
    let du = [
        -ka * dot(g, &ax.dna[0]),
        -ka * dot(g, &ax.dna[1]),
        -kp * dot(g, &ax.dnp[0]),
        -kp * dot(g, &ax.dnp[1]),
    ];
    let mut rhs: [f64; 4] =
        std::array::from_fn(|i| forces[i] - p.pm * dot(&jv[i], &bias) - rot[i] - du[i]);
    // damping: pivot axes on α, β; tip joint on the relative rates
    let d = p.damping;
    if d > 0.0 {
        rhs[0] -= d * qd[0] - d * (qd[2] - qd[0]);
        rhs[1] -= d * qd[1] - d * (qd[3] - qd[1]);
        rhs[2] -= d * (qd[2] - qd[0]);
        rhs[3] -= d * (qd[3] - qd[1]);
    }
    // locked coordinates: replace their rows by q̈ = 0
    let mut m = mass_matrix_fast(p, &ax, trig);
    for i in 0..4 {
        if !mask.0[i] {
            for j in 0..4 {
                m[i][j] = 0.0;
                m[j][i] = 0.0;
            }
            m[i][i] = 1.0;
            rhs[i] = 0.0;
        }
    }
    solve_spd4(&m, &rhs).unwrap_or([0.0; 4])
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
    let trig = Trig::of(&[alpha, beta, 0.0, 0.0]);
    actuator_generalised_forces_trig(&trig, lever_m, tau_nm, f_n)
}

/// [`actuator_generalised_forces`] with the coordinates' sines and cosines given.
#[inline]
pub fn actuator_generalised_forces_trig(
    trig: &Trig,
    lever_m: f64,
    tau_nm: &Vector3<f64>,
    f_n: &Vector3<f64>,
) -> [f64; 2] {
    let (_, [dn_a, dn_b], w_b) = axis(trig.s[0], trig.c[0], trig.s[1], trig.c[1]);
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
    derivative_trig(p, &Trig::of(&[y[0], y[1], y[2], y[3]]), y, forces, g, mask)
}

/// [`derivative`] with the sines and cosines of `y[0..4]` given.
pub fn derivative_trig(
    p: &BodyParams,
    trig: &Trig,
    y: &[f64; 8],
    forces: &[f64; 4],
    g: &[f64; 3],
    mask: DofMask,
) -> [f64; 8] {
    let qd = [y[4], y[5], y[6], y[7]];
    let a = accelerations_trig(p, trig, &qd, forces, g, mask);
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
    use crate::config::discovery::find_agent;
    use crate::plant::linear::{plane_model, ModelInput};
    use crate::sim::dual::Dual4;
    use nalgebra::{Matrix4, Vector4};

    fn params(damping: bool) -> BodyParams {
        let a = find_agent("octomag_pendulum").expect("ships");
        let mut p = BodyParams::from_agent(&a);
        if !damping {
            p.damping = 0.0;
        }
        p
    }

    /// The Christoffel form the simulator used before the momentum form: `M`, all sixteen
    /// `∂M/∂q_k` and `∂U/∂q_k` by four-lane duals, `c_i = Σ_jk (∂_k M_ij − ½ ∂_i M_jk) q̇_j q̇_k`.
    fn accelerations_christoffel(
        p: &BodyParams,
        q: &[f64; 4],
        qd: &[f64; 4],
        forces: &[f64; 4],
        g: &[f64; 3],
    ) -> [f64; 4] {
        let qd4: [Dual4; 4] = std::array::from_fn(|i| Dual4::var(q[i], i));
        let (m4, u4) = mass_and_potential::<Dual4>(p, &qd4, g);
        let mut rhs = Vector4::zeros();
        for i in 0..4 {
            let mut c = 0.0;
            for j in 0..4 {
                for k in 0..4 {
                    c += (m4[i][j].d[k] - 0.5 * m4[j][k].d[i]) * qd[j] * qd[k];
                }
            }
            rhs[i] = forces[i] - c - u4.d[i];
        }
        let m = Matrix4::from_fn(|i, j| m4[i][j].v);
        let sol = m.lu().solve(&rhs).expect("regular");
        [sol[0], sol[1], sol[2], sol[3]]
    }

    #[test]
    fn closed_form_mass_matrix_equals_the_body_sum() {
        let p = params(true);
        for q in [[0.0; 4], [0.3, -0.2, 0.5, 0.9], [-1.2, 1.1, 2.0, -0.7]] {
            let trig = Trig::of(&q);
            let fast = mass_matrix_fast(&p, &axes(&trig.s, &trig.c), &trig);
            let (full, _) = mass_and_potential::<f64>(&p, &q, &[0.0, 0.0, -9.81]);
            for i in 0..4 {
                for j in 0..4 {
                    // rounding only (the SIMD sines differ from the C library's by ≤ 2 ulp)
                    assert!((fast[i][j] - full[i][j]).abs() <= 1e-14 * full[0][0].abs());
                }
            }
        }
    }

    #[test]
    fn simd_sines_and_cosines_are_within_two_ulp_of_the_c_library() {
        // 2 ulp relative, or 2 ulp of 1 absolute near the zeros of sin and cos
        let close = |a: f64, b: f64| {
            (a - b).abs() <= 2.0 * f64::EPSILON * a.abs().max(b.abs()).max(1.0e-300)
                || (a - b).abs() <= 2.0 * f64::EPSILON
        };
        let mut rnd = crate::testing::uniform_pm1(7);
        for n in 0..20_000 {
            // small angles (the pendulum near upright), multiples of π/2, and far turns
            let scale = [1e-6, 0.5, 3.2, 40.0, 1e4][n % 5];
            let q: [f64; 4] = std::array::from_fn(|_| scale * rnd());
            let t = Trig::of(&q);
            for i in 0..4 {
                let (s, c) = q[i].sin_cos();
                assert!(close(t.s[i], s), "sin {}: {} vs {s}", q[i], t.s[i]);
                assert!(close(t.c[i], c), "cos {}: {} vs {c}", q[i], t.c[i]);
            }
        }
        let t = Trig::of(&[0.0, std::f64::consts::FRAC_PI_2, -0.0, 1e-300]);
        assert_eq!((t.s[0], t.c[0]), (0.0, 1.0));
        assert!((t.s[1] - 1.0).abs() <= f64::EPSILON && t.c[1].abs() <= 1e-16);
        assert_eq!(t.s[3], 1e-300);
    }

    #[test]
    fn ldlt_solve_matches_lu() {
        let p = params(true);
        let (m, _) = mass_and_potential::<f64>(&p, &[0.4, -0.3, 0.2, 0.6], &[0.0, 0.0, -9.81]);
        let b = [1e-3, -2e-3, 5e-4, 3e-4];
        let matches_lu = |m: &[[f64; 4]; 4]| {
            let x = solve_spd4(m, &b).expect("positive definite");
            let want = Matrix4::from_fn(|i, j| m[i][j])
                .lu()
                .solve(&Vector4::from(b))
                .expect("regular");
            for i in 0..4 {
                assert!((x[i] - want[i]).abs() <= 1e-12 * want.amax());
            }
        };
        matches_lu(&m);
        // the planar mode's locked rows (identity rows and columns) solve too
        let mut locked = m;
        for j in 0..4 {
            locked[1][j] = 0.0;
            locked[j][1] = 0.0;
        }
        locked[1][1] = 1.0;
        matches_lu(&locked);
        assert!(solve_spd4(&[[0.0; 4]; 4], &b).is_none());
        let indefinite = [
            [1.0, 2.0, 0.0, 0.0],
            [2.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ];
        assert!(solve_spd4(&indefinite, &b).is_none());
    }

    #[test]
    fn closed_form_equals_the_christoffel_form() {
        let p = params(false);
        // gravity tilted as a moving pivot's effective gravity is
        let g = [0.7, -0.4, -9.81];
        let mut rnd = crate::testing::uniform_pm1(12345);
        for _ in 0..500 {
            let q: [f64; 4] = std::array::from_fn(|_| 1.3 * rnd());
            let qd: [f64; 4] = std::array::from_fn(|_| 8.0 * rnd());
            let f: [f64; 4] = std::array::from_fn(|_| 1e-3 * rnd());
            let want = accelerations_christoffel(&p, &q, &qd, &f, &g);
            let got = accelerations(&p, &q, &qd, &f, &g, DofMask::FULL);
            let scale = want.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            for i in 0..4 {
                assert!(
                    (got[i] - want[i]).abs() <= 1e-12 * scale,
                    "q {q:?} q̇ {qd:?}: q̈{i} {} vs {}",
                    got[i],
                    want[i]
                );
            }
        }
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
