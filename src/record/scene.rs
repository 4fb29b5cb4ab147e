//! The 3D scene of a run (ARCHITECTURE §9): what a recording's `/scene/transforms` and
//! `/scene/entities` channels and the live Foxglove server show, as Foxglove's well-known
//! messages (`foxglove.FrameTransforms`, `foxglove.SceneUpdate`, protobuf with the SDK's
//! own descriptors), so Foxglove's 3D panel draws them with no configuration.
//!
//! - **Frames** (metres, from the measured angles): `world` (the calibration frame W) →
//!   `<agent>/pivot` (translation to the pivot) → `<agent>/actuator` (the body frame of
//!   paper Fig. 3: its rotation is `Rᵀ(α, β)`, its z axis the dipole axis `m̂`) →
//!   `<agent>/joint` (`ℓ` up the actuator) → `<agent>/pendulum` (rotation `R(α, β) Rᵀ(φ, θ)`
//!   relative to the actuator, so its z axis is the pendulum rod). On the simulated rig the
//!   true state is a second tree, `true/<agent>/…`, under the same pivot.
//! - **Entities**: the workspace box; per coil a body at its glyph position (below) and an
//!   arrow of its field direction times the commanded current's sign, coloured and sized by
//!   |current| against the coil's limit (grey at 0 A, red at the limit); per agent the actuator and
//!   pendulum rods and the magnet (frame-locked: they move with the frames), the magnet's
//!   moment arrow (its sign is the polarity), and at the magnet the field (
//!   [`FIELD_ARROW_M_PER_T`]) and the force ([`FORCE_ARROW_M_PER_N`]) of the commanded
//!   currents under the controller's model, as arrows.
//! - **Coil glyphs.** An MPEM calibration holds no coil geometry (its fitted sources lie
//!   anywhere, some kilometres away), so a coil is drawn where its field points from: at
//!   `c − R b̂ⱼ(c)`, with `b̂ⱼ(c)` the direction of its field per ampere at the workspace centre
//!   `c` and `R` the median distance from `c` of the sources that lie 3 cm – 1 m from it (the
//!   physical-looking ones; 10 cm if none). For a coil whose axis passes through the centre —
//!   every OctoMag and Navion coil — that is its axis, at about its distance.
//!
//! Rates: the moving frames (actuator, pendulum) every scene period (default
//! [`DEFAULT_SCENE_HZ`]); the dynamic entities (coil colours, field and force arrows) every
//! [`ENTITIES_EVERY`]th period; the fixed frames (pivot, joint) and static entities (box,
//! coil labels, rods, magnets; lifetime 0, replaced by id) once a second, so a client that
//! joins late or a seek has them within a second. That keeps a recording's growth to a few
//! per cent (README, "The 3D scene"). Built on the writer thread, never in the tick.

use crate::config::setup::Setup;
use crate::magnetics::FieldModel;
use crate::plant::kinematics::rotation_t;
use crate::runtime::sample::TickSample;
use foxglove::messages as fm;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use std::sync::Arc;

/// Scene messages per second unless configured (`--record-scene-hz`).
pub const DEFAULT_SCENE_HZ: f64 = 30.0;
/// The static entities and fixed frames are sent again after this long (s).
pub const STATIC_EVERY_S: f64 = 1.0;
/// The dynamic entities go out every this many scene periods (5 Hz at the default rate).
pub const ENTITIES_EVERY: u64 = 6;
/// Field arrows: metres of arrow per tesla (1 mT → 1 cm; torque control works at a few mT).
pub const FIELD_ARROW_M_PER_T: f64 = 10.0;
/// Force arrows: metres of arrow per newton (20 mN → 1 cm).
pub const FORCE_ARROW_M_PER_N: f64 = 0.5;
/// The frame every absolute position is given in (the calibration frame W).
pub const WORLD: &str = "world";

/// Where a coil is drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct CoilGlyph {
    /// Coil name (the system file's).
    pub name: String,
    /// Glyph centre (m, W).
    pub position_m: Vector3<f64>,
    /// Unit field direction per +1 A at the workspace centre.
    pub axis: Vector3<f64>,
    /// The coil's current limit (A).
    pub limit_a: f64,
}

/// One agent's drawn geometry.
#[derive(Clone, Debug, PartialEq)]
pub struct AgentGlyph {
    /// Agent name (its frames' prefix).
    pub name: String,
    /// Pivot (m, W).
    pub pivot_m: Vector3<f64>,
    /// Pivot → joint (m).
    pub actuator_length_m: f64,
    /// Joint → pendulum tip (m).
    pub pendulum_length_m: f64,
    /// Pivot → magnet centre (m).
    pub lever_m: f64,
    /// Signed dipole moment (A·m², negative: mounted south pole up).
    pub moment_am2: f64,
}

/// Everything the scene needs that does not change during a run.
#[derive(Clone, Debug)]
pub struct SceneGeometry {
    /// Coils in column order.
    pub coils: Vec<CoilGlyph>,
    /// Agents in setup order.
    pub agents: Vec<AgentGlyph>,
    /// Workspace box (m, W).
    pub workspace_m: [[f64; 3]; 2],
    /// The controller's field model (field and force at the magnets).
    pub model: Arc<FieldModel>,
    /// The simulated rig: draw the true state as a second frame tree.
    pub simulated: bool,
}

impl SceneGeometry {
    /// The scene of `setup` with the controller's `model`.
    pub fn of_setup(setup: &Setup, model: Arc<FieldModel>, simulated: bool) -> SceneGeometry {
        let sys = &setup.system;
        let lo = Vector3::from(sys.workspace_min_m);
        let hi = Vector3::from(sys.workspace_max_m);
        let centre = (lo + hi) / 2.0;
        let radius = glyph_radius_m(&model, &centre);
        let coils = (0..model.n_coils())
            .map(|j| {
                let (b, _) = model.coil_field_and_gradient(j, &centre.into());
                let axis = if b.norm() > 0.0 && b.iter().all(|v| v.is_finite()) {
                    b.normalize()
                } else {
                    Vector3::z()
                };
                CoilGlyph {
                    name: sys
                        .coils
                        .get(j)
                        .map_or_else(|| format!("coil{j}"), |c| c.name.clone()),
                    position_m: centre - radius * axis,
                    axis,
                    limit_a: sys.coils.get(j).map_or(f64::INFINITY, |c| c.max_current_a),
                }
            })
            .collect();
        let agents = setup
            .agents
            .iter()
            .map(|a| AgentGlyph {
                name: a.name.clone(),
                pivot_m: a.pivot_m,
                actuator_length_m: a.agent.actuator_length_m,
                pendulum_length_m: a.agent.pendulum_length_m,
                lever_m: a.agent.magnet_lever_m,
                moment_am2: a.signed_moment(),
            })
            .collect();
        SceneGeometry {
            coils,
            agents,
            workspace_m: [sys.workspace_min_m, sys.workspace_max_m],
            model,
            simulated,
        }
    }
}

/// The median distance from `centre` of the sources 3 cm – 1 m from it (10 cm if none).
fn glyph_radius_m(model: &FieldModel, centre: &Vector3<f64>) -> f64 {
    let mut d: Vec<f64> = model
        .coils
        .iter()
        .flat_map(|c| &c.sources)
        .map(|s| (Vector3::from(s.position_m) - centre).norm())
        .filter(|r| (0.03..=1.0).contains(r))
        .collect();
    d.sort_by(f64::total_cmp);
    d.get(d.len() / 2).copied().unwrap_or(0.1)
}

/// The scene messages of one scene period.
pub struct SceneFrame {
    /// Every frame of the period.
    pub transforms: fm::FrameTransforms,
    /// The entities of the period (`None` between the dynamic entities' periods).
    pub entities: Option<fm::SceneUpdate>,
}

/// Turns ticks into scene frames at the scene rate.
pub struct SceneEncoder {
    geo: SceneGeometry,
    period_s: f64,
    next_t: Option<f64>,
    next_static_t: Option<f64>,
    frames: u64,
}

impl SceneEncoder {
    /// A scene of `geo` at `hz` messages per second (≤ 0: every tick).
    pub fn new(geo: SceneGeometry, hz: f64) -> SceneEncoder {
        SceneEncoder {
            geo,
            period_s: if hz > 0.0 { 1.0 / hz } else { 0.0 },
            next_t: None,
            next_static_t: None,
            frames: 0,
        }
    }

    /// The geometry drawn.
    pub fn geometry(&self) -> &SceneGeometry {
        &self.geo
    }

    /// The scene frame of tick `s` when a scene period has passed since the last (the first
    /// tick always), else `None`.
    pub fn frame(&mut self, s: &TickSample) -> Option<SceneFrame> {
        let t = s.t_s;
        if self.next_t.is_some_and(|n| t + 1e-9 < n) {
            return None;
        }
        // the next period's time on the grid (a late tick does not shift the grid)
        let n = self.next_t.unwrap_or(t);
        self.next_t = Some(if t - n > self.period_s {
            t + self.period_s
        } else {
            n + self.period_s
        });
        let with_static = self.next_static_t.is_none_or(|n| t + 1e-9 >= n);
        if with_static {
            self.next_static_t = Some(t + STATIC_EVERY_S);
        }
        let with_entities = with_static || self.frames.is_multiple_of(ENTITIES_EVERY);
        self.frames += 1;
        Some(SceneFrame {
            transforms: self.transforms(s, with_static),
            entities: with_entities.then(|| self.entities(s, with_static)),
        })
    }

    /// The moving frames at tick `s` (and the fixed ones when `with_fixed`).
    pub fn transforms(&self, s: &TickSample, with_fixed: bool) -> fm::FrameTransforms {
        let ts = stamp(s.t_s);
        let mut out = Vec::with_capacity(10 * self.geo.agents.len());
        for (k, a) in self.geo.agents.iter().enumerate().take(s.n_agents) {
            let smp = &s.agents[k];
            if with_fixed {
                out.push(transform(
                    &ts,
                    WORLD,
                    &format!("{}/pivot", a.name),
                    Some(a.pivot_m),
                    None,
                ));
            }
            let trees: &[(&str, &[f64; 4])] = if self.geo.simulated {
                &[("", &smp.meas_rad), ("true/", &smp.true_rad)]
            } else {
                &[("", &smp.meas_rad)]
            };
            for (prefix, ang) in trees {
                let (ra, rp) = (rotation_t(ang[0], ang[1]), rotation_t(ang[2], ang[3]));
                out.push(transform(
                    &ts,
                    &format!("{}/pivot", a.name),
                    &format!("{prefix}{}/actuator", a.name),
                    None,
                    Some(quat(&ra)),
                ));
                if with_fixed {
                    out.push(transform(
                        &ts,
                        &format!("{prefix}{}/actuator", a.name),
                        &format!("{prefix}{}/joint", a.name),
                        Some(Vector3::new(0.0, 0.0, a.actuator_length_m)),
                        None,
                    ));
                }
                out.push(transform(
                    &ts,
                    &format!("{prefix}{}/joint", a.name),
                    &format!("{prefix}{}/pendulum", a.name),
                    None,
                    Some(quat(&(ra.transpose() * rp))),
                ));
            }
        }
        fm::FrameTransforms { transforms: out }
    }

    /// The entities at tick `s` (the static ones too when `with_static`).
    pub fn entities(&self, s: &TickSample, with_static: bool) -> fm::SceneUpdate {
        let ts = stamp(s.t_s);
        let mut e = Vec::new();
        if with_static {
            e.push(self.workspace_entity(&ts));
            e.push(self.coil_labels(&ts));
            for (k, a) in self.geo.agents.iter().enumerate().take(s.n_agents) {
                e.extend(agent_static(&ts, a, "", k, 1.0));
                if self.geo.simulated {
                    e.extend(agent_static(&ts, a, "true/", k, 0.35));
                }
            }
        }
        e.push(self.coils_entity(&ts, s));
        for (k, a) in self.geo.agents.iter().enumerate().take(s.n_agents) {
            e.push(self.wrench_entity(&ts, s, k, a));
        }
        fm::SceneUpdate {
            deletions: Vec::new(),
            entities: e,
        }
    }

    fn workspace_entity(&self, ts: &fm::Timestamp) -> fm::SceneEntity {
        let [lo, hi] = self.geo.workspace_m;
        let corner = |i: usize| {
            let p = |bit: usize, axis: usize| if i & bit != 0 { hi[axis] } else { lo[axis] };
            fm::Point3 {
                x: p(1, 0),
                y: p(2, 1),
                z: p(4, 2),
            }
        };
        // the 12 edges: corners differing in one bit
        let mut indices = Vec::with_capacity(24);
        for i in 0..8u32 {
            for bit in [1u32, 2, 4] {
                if i & bit == 0 {
                    indices.extend([i, i | bit]);
                }
            }
        }
        fm::SceneEntity {
            timestamp: Some(*ts),
            frame_id: WORLD.into(),
            id: "workspace".into(),
            frame_locked: true,
            metadata: vec![kv("what", "the system's workspace box (m)")],
            lines: vec![fm::LinePrimitive {
                r#type: fm::line_primitive::Type::LineList as i32,
                pose: Some(pose(Vector3::zeros(), UnitQuaternion::identity())),
                thickness: 1.5,
                scale_invariant: true,
                points: (0..8).map(corner).collect(),
                color: Some(rgba(0.6, 0.6, 0.7, 0.8)),
                colors: Vec::new(),
                indices,
            }],
            ..Default::default()
        }
    }

    fn coils_entity(&self, ts: &fm::Timestamp, s: &TickSample) -> fm::SceneEntity {
        let mut arrows = Vec::with_capacity(self.geo.coils.len());
        for (j, c) in self.geo.coils.iter().enumerate().take(s.n_coils) {
            let i_a = s.cmd_a[j];
            let level = if c.limit_a > 0.0 {
                (i_a.abs() / c.limit_a).clamp(0.0, 1.0)
            } else {
                0.0
            };
            if i_a != 0.0 && i_a.is_finite() {
                // the coil's field direction for this current's sign, its length the level
                let dir = c.axis * i_a.signum();
                arrows.push(arrow(
                    c.position_m + 0.02 * dir,
                    &dir,
                    0.01 + 0.04 * level,
                    heat(level),
                ));
            }
        }
        fm::SceneEntity {
            timestamp: Some(*ts),
            frame_id: WORLD.into(),
            id: "coils".into(),
            frame_locked: true,
            arrows,
            ..Default::default()
        }
    }

    /// The coils' bodies and names (static; the current is the dynamic arrow).
    fn coil_labels(&self, ts: &fm::Timestamp) -> fm::SceneEntity {
        let cylinders = self
            .geo
            .coils
            .iter()
            .map(|c| fm::CylinderPrimitive {
                pose: Some(pose(c.position_m, z_to(&c.axis))),
                size: Some(vec3(Vector3::new(0.03, 0.03, 0.04))),
                bottom_scale: 1.0,
                top_scale: 1.0,
                color: Some(rgba(0.45, 0.45, 0.5, 0.6)),
            })
            .collect();
        let texts = self
            .geo
            .coils
            .iter()
            .map(|c| fm::TextPrimitive {
                pose: Some(pose(
                    c.position_m - 0.03 * c.axis,
                    UnitQuaternion::identity(),
                )),
                billboard: true,
                font_size: 12.0,
                scale_invariant: true,
                color: Some(rgba(0.9, 0.9, 0.9, 1.0)),
                text: c.name.clone(),
            })
            .collect();
        fm::SceneEntity {
            timestamp: Some(*ts),
            frame_id: WORLD.into(),
            id: "coil_labels".into(),
            frame_locked: true,
            metadata: vec![
                kv(
                    "coils",
                    "arrow: field direction × sign of the commanded current; colour and \
                     length: |current| / limit (grey 0 A, red at the limit)",
                ),
                kv("field_arrow_m_per_T", &FIELD_ARROW_M_PER_T.to_string()),
                kv("force_arrow_m_per_N", &FORCE_ARROW_M_PER_N.to_string()),
            ],
            cylinders,
            texts,
            ..Default::default()
        }
    }

    /// The field and force of the commanded currents at agent `k`'s magnet.
    fn wrench_entity(
        &self,
        ts: &fm::Timestamp,
        s: &TickSample,
        k: usize,
        a: &AgentGlyph,
    ) -> fm::SceneEntity {
        let smp = &s.agents[k];
        let p = Vector3::from(smp.magnet_m);
        let mut arrows = Vec::with_capacity(2);
        if p.iter().all(|v| v.is_finite()) {
            let n = s.n_coils.min(self.geo.model.n_coils());
            let (b, g) = self.geo.model.field_at(&smp.magnet_m, &s.cmd_a[..n]);
            let m = a.moment_am2
                * crate::plant::kinematics::dipole_axis(smp.meas_rad[0], smp.meas_rad[1]);
            let f = force_n(&g, &m);
            if b.iter().all(|v| v.is_finite()) && b.norm() > 0.0 {
                arrows.push(arrow(
                    p,
                    &b,
                    FIELD_ARROW_M_PER_T * b.norm(),
                    rgba(0.2, 0.6, 1.0, 0.9),
                ));
            }
            if f.iter().all(|v| v.is_finite()) && f.norm() > 0.0 {
                arrows.push(arrow(
                    p,
                    &f,
                    FORCE_ARROW_M_PER_N * f.norm(),
                    rgba(1.0, 0.85, 0.1, 0.9),
                ));
            }
        }
        fm::SceneEntity {
            timestamp: Some(*ts),
            frame_id: WORLD.into(),
            id: format!("{}/wrench", a.name),
            frame_locked: true,
            arrows,
            ..Default::default()
        }
    }
}

/// The force `∇(m·b)` on a dipole `m` in a field with gradient `G_ik = ∂b_i/∂x_k`: `Gᵀ m`.
pub fn force_n(g: &Matrix3<f64>, m: &Vector3<f64>) -> Vector3<f64> {
    g.transpose() * m
}

/// The frame-locked geometry of agent `k` (`prefix` "" measured, "true/" the true state,
/// drawn fainter with `alpha`).
fn agent_static(
    ts: &fm::Timestamp,
    a: &AgentGlyph,
    prefix: &str,
    k: usize,
    alpha: f64,
) -> Vec<fm::SceneEntity> {
    let rod = |len: f64, d: f64, c: fm::Color| fm::CylinderPrimitive {
        pose: Some(pose(
            Vector3::new(0.0, 0.0, len / 2.0),
            UnitQuaternion::identity(),
        )),
        size: Some(vec3(Vector3::new(d, d, len))),
        bottom_scale: 1.0,
        top_scale: 1.0,
        color: Some(c),
    };
    let hue = [0.3, 0.9, 0.5, 0.7][k % 4];
    let actuator = fm::SceneEntity {
        timestamp: Some(*ts),
        frame_id: format!("{prefix}{}/actuator", a.name),
        id: format!("{prefix}{}/actuator", a.name),
        frame_locked: true,
        metadata: vec![kv("moment_am2", &format!("{}", a.moment_am2))],
        cylinders: vec![
            rod(a.actuator_length_m, 0.004, rgba(0.25, 0.25, 0.25, alpha)),
            // the magnet: a disc on the rod at the lever
            fm::CylinderPrimitive {
                pose: Some(pose(
                    Vector3::new(0.0, 0.0, a.lever_m),
                    UnitQuaternion::identity(),
                )),
                size: Some(vec3(Vector3::new(0.012, 0.012, 0.008))),
                bottom_scale: 1.0,
                top_scale: 1.0,
                color: Some(rgba(0.75, 0.75, 0.8, alpha)),
            },
        ],
        // the moment: along +z (north up) or −z (mounted south pole up)
        arrows: vec![arrow(
            Vector3::new(0.0, 0.0, a.lever_m),
            &Vector3::new(0.0, 0.0, a.moment_am2.signum()),
            0.025,
            rgba(0.9, 0.15, 0.15, alpha),
        )],
        texts: if prefix.is_empty() {
            vec![fm::TextPrimitive {
                pose: Some(pose(
                    Vector3::new(0.0, 0.0, a.actuator_length_m + 0.01),
                    UnitQuaternion::identity(),
                )),
                billboard: true,
                font_size: 14.0,
                scale_invariant: true,
                color: Some(rgba(1.0, 1.0, 1.0, 1.0)),
                text: a.name.clone(),
            }]
        } else {
            Vec::new()
        },
        ..Default::default()
    };
    let pendulum = fm::SceneEntity {
        timestamp: Some(*ts),
        frame_id: format!("{prefix}{}/pendulum", a.name),
        id: format!("{prefix}{}/pendulum", a.name),
        frame_locked: true,
        cylinders: vec![rod(
            a.pendulum_length_m,
            0.003,
            rgba(hue, 0.5, 1.0 - hue, alpha),
        )],
        spheres: vec![fm::SpherePrimitive {
            pose: Some(pose(Vector3::zeros(), UnitQuaternion::identity())),
            size: Some(vec3(Vector3::new(0.008, 0.008, 0.008))),
            color: Some(rgba(0.4, 0.4, 0.4, alpha)),
        }],
        ..Default::default()
    };
    vec![actuator, pendulum]
}

/// A transform (`None`: zero translation, identity rotation).
fn transform(
    ts: &fm::Timestamp,
    parent: &str,
    child: &str,
    t: Option<Vector3<f64>>,
    q: Option<UnitQuaternion<f64>>,
) -> fm::FrameTransform {
    fm::FrameTransform {
        timestamp: Some(*ts),
        parent_frame_id: parent.into(),
        child_frame_id: child.into(),
        // always present (proto3 leaves the zero components out: an identity costs a byte or
        // two), so no reader has to guess a default
        translation: Some(vec3(t.unwrap_or_else(Vector3::zeros))),
        rotation: Some(fq(q.unwrap_or_else(UnitQuaternion::identity))),
    }
}

/// Run time as a Foxglove timestamp (the recording's log time: seconds since the run's start).
pub fn stamp(t_s: f64) -> fm::Timestamp {
    let ns = (t_s.max(0.0) * 1e9).round() as u64;
    fm::Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32)
}

fn quat(r: &Matrix3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r))
}

/// The rotation taking +z to `dir` (cylinders and arrows are drawn along their own z / x).
fn z_to(dir: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&Vector3::z(), dir).unwrap_or_else(|| {
        // antiparallel: half a turn about x
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    })
}

/// An arrow from `at` along `dir` (Foxglove draws arrows along their pose's +x).
fn arrow(at: Vector3<f64>, dir: &Vector3<f64>, length_m: f64, c: fm::Color) -> fm::ArrowPrimitive {
    let q = UnitQuaternion::rotation_between(&Vector3::x(), dir).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
    });
    let head = (0.3 * length_m).min(0.008);
    fm::ArrowPrimitive {
        pose: Some(pose(at, q)),
        shaft_length: grid((length_m - head).max(0.0)),
        shaft_diameter: 0.0015,
        head_length: grid(head),
        head_diameter: 0.004,
        color: Some(c),
    }
}

fn pose(p: Vector3<f64>, q: UnitQuaternion<f64>) -> fm::Pose {
    fm::Pose {
        position: Some(vec3(p)),
        orientation: Some(fq(q)),
    }
}

/// `x` on a grid of 2⁻²⁰ (≈ 1 µm, 1 µrad): far below what motion capture resolves, and a
/// double on it ends in 32 zero bits, which the recording's zstd chunks compress away (the
/// scene costs half as much on disk).
pub fn grid(x: f64) -> f64 {
    const G: f64 = (1u64 << 20) as f64;
    (x * G).round() / G
}

fn vec3(v: Vector3<f64>) -> fm::Vector3 {
    fm::Vector3 {
        x: grid(v.x),
        y: grid(v.y),
        z: grid(v.z),
    }
}

fn fq(q: UnitQuaternion<f64>) -> fm::Quaternion {
    let c = q.quaternion().coords;
    fm::Quaternion {
        x: grid(c.x),
        y: grid(c.y),
        z: grid(c.z),
        w: grid(c.w),
    }
}

fn rgba(r: f64, g: f64, b: f64, a: f64) -> fm::Color {
    fm::Color { r, g, b, a }
}

/// Grey at 0, through orange, to red at 1.
fn heat(level: f64) -> fm::Color {
    // 1 % steps
    let l = (level.clamp(0.0, 1.0) * 100.0).round() / 100.0;
    rgba(
        0.5 + 0.5 * l,
        0.5 * (1.0 - l) + 0.25 * l * (1.0 - l),
        0.5 * (1.0 - l),
        0.9,
    )
}

fn kv(key: &str, value: &str) -> fm::KeyValuePair {
    fm::KeyValuePair {
        key: key.into(),
        value: value.into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::runtime::sample::TickSample;
    use foxglove::{Decode, Encode};

    fn geometry(setup: &str, simulated: bool) -> SceneGeometry {
        let s = crate::config::setup::find_setup(setup).expect("shipped setup");
        let model = Arc::new(s.system.field.clone());
        SceneGeometry::of_setup(&s, model, simulated)
    }

    fn tick(n_agents: usize, n_coils: usize, t_s: f64) -> TickSample {
        let mut s = TickSample {
            t_s,
            n_agents,
            n_coils,
            ..TickSample::default()
        };
        for a in &mut s.agents[..n_agents] {
            a.meas_rad = [0.1, -0.05, 0.02, 0.03];
            a.true_rad = [0.11, -0.04, 0.01, 0.02];
            a.magnet_m = [0.0, 0.0, 0.02];
        }
        for (j, c) in s.cmd_a[..n_coils].iter_mut().enumerate() {
            *c = j as f64 - 3.0;
        }
        s
    }

    #[test]
    fn the_actuator_frame_maps_its_z_axis_to_the_dipole_axis() {
        let g = geometry("octomag-1x3d", false);
        let e = SceneEncoder::new(g, 30.0);
        let s = tick(1, 8, 0.0);
        let tf = e.transforms(&s, true);
        let act = tf
            .transforms
            .iter()
            .find(|t| t.child_frame_id.ends_with("/actuator"))
            .expect("actuator frame");
        let q = act.rotation.expect("rotation");
        let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z));
        let z = q * Vector3::z();
        let m = crate::plant::kinematics::dipole_axis(0.1, -0.05);
        // on the 2⁻²⁰ grid of the scene's numbers
        assert!((z - m).norm() < 1e-5, "{z} vs {m}");
        // the pendulum's z axis in world is m̂(φ, θ)
        let pend = tf
            .transforms
            .iter()
            .find(|t| t.child_frame_id.ends_with("/pendulum"))
            .expect("pendulum frame");
        let qp = pend.rotation.expect("rotation");
        let qp = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(qp.w, qp.x, qp.y, qp.z));
        let zp = q * qp * Vector3::z();
        let mp = crate::plant::kinematics::dipole_axis(0.02, 0.03);
        assert!((zp - mp).norm() < 1e-5);
        // only measured frames on hardware; the true tree on the simulated rig; the fixed
        // frames (pivot, joint) only with the static part
        assert_eq!(tf.transforms.len(), 4);
        assert_eq!(e.transforms(&s, false).transforms.len(), 2);
        let sim = SceneEncoder::new(geometry("octomag-1x3d", true), 30.0);
        let tf = sim.transforms(&s, true);
        assert_eq!(tf.transforms.len(), 7);
        assert!(tf
            .transforms
            .iter()
            .any(|t| t.child_frame_id.starts_with("true/")
                && t.child_frame_id.ends_with("/pendulum")));
    }

    #[test]
    fn the_force_is_the_gradient_of_the_dipole_energy() {
        // a numerical gradient of m·b(x) under the shipped OctoMag calibration
        let g = geometry("octomag-1x3d", false);
        let cur = [1.0, -2.0, 0.5, 3.0, -1.0, 0.0, 2.0, -0.5];
        let p = [0.004, -0.003, 0.01];
        let m = Vector3::new(0.02, -0.01, 0.05);
        let (_, grad) = g.model.field_at(&p, &cur);
        let f = force_n(&grad, &m);
        let h = 1e-6;
        for k in 0..3 {
            let mut a = p;
            let mut b = p;
            a[k] += h;
            b[k] -= h;
            let ea = m.dot(&g.model.field_at(&a, &cur).0);
            let eb = m.dot(&g.model.field_at(&b, &cur).0);
            let num = (ea - eb) / (2.0 * h);
            assert!(
                (num - f[k]).abs() < 1e-6 * f.norm().max(1e-9),
                "{k}: {num} vs {}",
                f[k]
            );
        }
    }

    #[test]
    fn coil_glyphs_sit_on_their_field_axis_at_a_physical_distance() {
        for (setup, lo, hi) in [("octomag-1x3d", 0.05, 0.2), ("navion-1x3d", 0.2, 0.6)] {
            let g = geometry(setup, false);
            let c = (Vector3::from(g.workspace_m[0]) + Vector3::from(g.workspace_m[1])) / 2.0;
            for coil in &g.coils {
                let r = coil.position_m - c;
                assert!(
                    (lo..hi).contains(&r.norm()),
                    "{setup} {}: {}",
                    coil.name,
                    r.norm()
                );
                // the glyph lies behind the centre along −b̂: r = −R b̂
                assert!((r.normalize() + coil.axis).norm() < 1e-9);
                assert!((coil.axis.norm() - 1.0).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn frames_come_at_the_scene_rate_and_static_entities_once_a_second() {
        let mut e = SceneEncoder::new(geometry("octomag-2x3d", true), 30.0);
        let (mut frames, mut statics, mut dynamic) = (0, 0, 0);
        for k in 0..400 {
            let s = tick(2, 8, k as f64 * 0.005);
            if let Some(f) = e.frame(&s) {
                frames += 1;
                if let Some(ent) = &f.entities {
                    dynamic += 1;
                    if ent.entities.iter().any(|x| x.id == "workspace") {
                        statics += 1;
                    }
                }
            }
        }
        // 2 s at 200 Hz: 30 Hz on the 5 ms grid is 60 frames (± the grid), statics at 0 and
        // 1 s, the dynamic entities every sixth frame (and with the statics)
        assert!((58..=62).contains(&frames), "{frames}");
        assert_eq!(statics, 2);
        assert!((10..=12).contains(&dynamic), "{dynamic}");
    }

    #[test]
    fn messages_round_trip_through_the_sdk_encoding() {
        let mut e = SceneEncoder::new(geometry("octomag-2x3d", true), 30.0);
        let f = e.frame(&tick(2, 8, 1.25)).expect("first tick is a frame");
        let ent = f.entities.expect("the first frame has every entity");
        let mut buf = Vec::new();
        ent.encode(&mut buf).expect("encode");
        let back = fm::SceneUpdate::decode(buf.as_slice()).expect("decode");
        assert_eq!(back, ent);
        let coils = back
            .entities
            .iter()
            .find(|x| x.id == "coils")
            .expect("coils");
        // coil 3 carries 0 A: no arrow for it
        assert_eq!(coils.arrows.len(), 7);
        let labels = back
            .entities
            .iter()
            .find(|x| x.id == "coil_labels")
            .expect("labels");
        assert_eq!(labels.texts[0].text, "coil0");
        assert_eq!(labels.cylinders.len(), 8);
        let ts = coils.timestamp.expect("stamp");
        assert_eq!((ts.sec(), ts.nsec()), (1, 250_000_000));
        let schema = fm::SceneUpdate::get_schema().expect("schema");
        assert_eq!(schema.name, "foxglove.SceneUpdate");
        assert_eq!(schema.encoding, "protobuf");
    }
}
