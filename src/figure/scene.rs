//! A recording's 3D scene as a still (`emns plot LOG --preset scene [--to T]`): the
//! `/scene/transforms` and `/scene/entities` messages up to the window's end, decoded with the
//! Foxglove SDK's own types, the frames resolved to `world`, every primitive (lines,
//! cylinders, arrows, spheres, texts) projected isometrically and drawn far to near. It
//! draws what a Foxglove 3D panel is sent — a check of the scene channels by eye, and the
//! README's figure of what the live view shows — not a renderer: no lighting, no occlusion
//! within a primitive.

use super::draw::{err, register_font};
use super::FigureError;
use crate::record::reader::Log;
use foxglove::messages as fm;
use foxglove::Decode;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use plotters::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;

/// View azimuth and elevation (rad).
const AZIMUTH: f64 = 0.6;
const ELEVATION: f64 = 0.45;

/// The scene at the end of the window: frames (child → parent, translation, rotation) and
/// the latest entity of every id.
#[derive(Default)]
struct Scene {
    frames: BTreeMap<String, (String, Vector3<f64>, UnitQuaternion<f64>)>,
    entities: BTreeMap<String, fm::SceneEntity>,
    t_s: f64,
}

fn v3(v: &Option<fm::Vector3>) -> Vector3<f64> {
    v.as_ref()
        .map_or_else(Vector3::zeros, |v| Vector3::new(v.x, v.y, v.z))
}

fn q(v: &Option<fm::Quaternion>) -> UnitQuaternion<f64> {
    v.as_ref().map_or_else(UnitQuaternion::identity, |q| {
        UnitQuaternion::from_quaternion(Quaternion::new(q.w, q.x, q.y, q.z))
    })
}

fn read(log: &Log) -> Result<Scene, FigureError> {
    let topics = [
        "/scene/transforms".to_string(),
        "/scene/entities".to_string(),
    ];
    let ids: BTreeMap<u16, usize> = log
        .channels
        .iter()
        .filter_map(|(id, c)| topics.iter().position(|t| *t == c.topic).map(|k| (*id, k)))
        .collect();
    if ids.is_empty() {
        return Err(FigureError::input(format!(
            "{}: no scene channels (/scene/transforms, /scene/entities) — recorded with --record-scene-hz 0, or by an emns before them",
            log.name()
        )));
    }
    let mut s = Scene::default();
    let msgs = log
        .messages_of(Some(&topics))
        .map_err(|e| FigureError::input(e.to_string()))?;
    for m in msgs {
        let bad = |e: String| FigureError::input(format!("{}: a scene message: {e}", log.name()));
        match ids.get(&m.channel) {
            Some(0) => {
                let tf = fm::FrameTransforms::decode(m.data.as_slice())
                    .map_err(|e| bad(e.to_string()))?;
                for t in tf.transforms {
                    s.frames.insert(
                        t.child_frame_id,
                        (t.parent_frame_id, v3(&t.translation), q(&t.rotation)),
                    );
                }
            }
            Some(1) => {
                let up =
                    fm::SceneUpdate::decode(m.data.as_slice()).map_err(|e| bad(e.to_string()))?;
                for e in up.entities {
                    s.entities.insert(e.id.clone(), e);
                }
            }
            _ => continue,
        }
        s.t_s = m.log_time_ns as f64 * 1e-9;
    }
    Ok(s)
}

impl Scene {
    /// The pose of `frame` in `world` (an unknown frame: the identity).
    fn world(&self, frame: &str) -> (Vector3<f64>, UnitQuaternion<f64>) {
        let (mut t, mut r) = (Vector3::zeros(), UnitQuaternion::identity());
        let mut f = frame.to_string();
        for _ in 0..16 {
            let Some((parent, pt, pq)) = self.frames.get(&f) else {
                break;
            };
            // x_parent = pq x_child + pt
            t = pq * t + pt;
            r = pq * r;
            f = parent.clone();
        }
        (t, r)
    }
}

/// One thing to draw, in world coordinates.
enum Mark {
    Line(Vector3<f64>, Vector3<f64>, RGBAColor, u32),
    Dot(Vector3<f64>, RGBAColor, i32),
    Label(Vector3<f64>, String),
}

fn colour(c: &Option<fm::Color>) -> RGBAColor {
    let c = (*c).unwrap_or(fm::Color {
        r: 0.5,
        g: 0.5,
        b: 0.5,
        a: 1.0,
    });
    let u = |x: f64| (x.clamp(0.0, 1.0) * 255.0) as u8;
    RGBAColor(u(c.r), u(c.g), u(c.b), c.a.clamp(0.2, 1.0))
}

fn marks(s: &Scene) -> Vec<Mark> {
    let mut out = Vec::new();
    for e in s.entities.values() {
        let (ft, fr) = s.world(&e.frame_id);
        let at = |p: &Option<fm::Pose>| -> (Vector3<f64>, UnitQuaternion<f64>) {
            let (pp, pq) = p
                .as_ref()
                .map_or((Vector3::zeros(), UnitQuaternion::identity()), |p| {
                    (v3(&p.position), q(&p.orientation))
                });
            (fr * pp + ft, fr * pq)
        };
        for l in &e.lines {
            let (t, r) = at(&l.pose);
            let pts: Vec<Vector3<f64>> = l
                .points
                .iter()
                .map(|p| r * Vector3::new(p.x, p.y, p.z) + t)
                .collect();
            for pair in l.indices.chunks(2) {
                if let [a, b] = pair {
                    if let (Some(a), Some(b)) = (pts.get(*a as usize), pts.get(*b as usize)) {
                        out.push(Mark::Line(*a, *b, colour(&l.color), 1));
                    }
                }
            }
        }
        for c in &e.cylinders {
            let (t, r) = at(&c.pose);
            let size = v3(&c.size);
            let half = r * Vector3::new(0.0, 0.0, size.z / 2.0);
            let w = (size.x * 600.0).clamp(2.0, 24.0) as u32;
            out.push(Mark::Line(t - half, t + half, colour(&c.color), w));
        }
        for a in &e.arrows {
            let (t, r) = at(&a.pose);
            let len = a.shaft_length + a.head_length;
            let tip = t + r * Vector3::new(len, 0.0, 0.0);
            out.push(Mark::Line(t, tip, colour(&a.color), 3));
            out.push(Mark::Dot(tip, colour(&a.color), 4));
        }
        for sp in &e.spheres {
            let (t, _) = at(&sp.pose);
            out.push(Mark::Dot(t, colour(&sp.color), 5));
        }
        for tx in &e.texts {
            let (t, _) = at(&tx.pose);
            out.push(Mark::Label(t, tx.text.clone()));
        }
    }
    out
}

/// Screen coordinates and depth of a world point.
fn project(p: &Vector3<f64>) -> (f64, f64, f64) {
    let (sa, ca) = AZIMUTH.sin_cos();
    let (se, ce) = ELEVATION.sin_cos();
    let x = -sa * p.x + ca * p.y;
    let y = -se * ca * p.x - se * sa * p.y + ce * p.z;
    let depth = ce * ca * p.x + ce * sa * p.y + se * p.z;
    (x, y, depth)
}

/// Draw the scene of `log` at the end of its window into `out`; returns the scene's time (s).
pub fn render(log: &Log, out: &Path, title: &str) -> Result<f64, FigureError> {
    register_font();
    let s = read(log)?;
    let mut ms = marks(&s);
    if ms.is_empty() {
        return Err(FigureError::input(format!(
            "{}: the scene channels hold no entities in this window",
            log.name()
        )));
    }
    let depth = |m: &Mark| match m {
        Mark::Line(a, b, _, _) => project(&((a + b) / 2.0)).2,
        Mark::Dot(p, _, _) | Mark::Label(p, _) => project(p).2,
    };
    // far first (labels last)
    ms.sort_by(|a, b| {
        let la = matches!(a, Mark::Label(..));
        let lb = matches!(b, Mark::Label(..));
        la.cmp(&lb).then(depth(a).total_cmp(&depth(b)))
    });
    let pts: Vec<(f64, f64)> = ms
        .iter()
        .flat_map(|m| match m {
            Mark::Line(a, b, _, _) => vec![project(a), project(b)],
            Mark::Dot(p, _, _) | Mark::Label(p, _) => vec![project(p)],
        })
        .map(|(x, y, _)| (x, y))
        .collect();
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, y) in &pts {
        x0 = x0.min(*x);
        x1 = x1.max(*x);
        y0 = y0.min(*y);
        y1 = y1.max(*y);
    }
    // equal scales: pad the shorter side
    let (w, h) = (1000u32, 800u32);
    let span = ((x1 - x0) / f64::from(w)).max((y1 - y0) / f64::from(h)) * 1.1;
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let (hx, hy) = (span * f64::from(w) / 2.0, span * f64::from(h) / 2.0);
    let root = BitMapBackend::new(out, (w, h + 40)).into_drawing_area();
    root.fill(&WHITE).map_err(err(out))?;
    let root = root
        .titled(&format!("{title} — t = {:.2} s", s.t_s), ("sans-serif", 20))
        .map_err(err(out))?;
    let mut chart = ChartBuilder::on(&root)
        .build_cartesian_2d((cx - hx)..(cx + hx), (cy - hy)..(cy + hy))
        .map_err(err(out))?;
    for m in &ms {
        match m {
            Mark::Line(a, b, c, wd) => {
                let (a, b) = (project(a), project(b));
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(a.0, a.1), (b.0, b.1)],
                        c.stroke_width(*wd),
                    )))
                    .map_err(err(out))?;
            }
            Mark::Dot(p, c, r) => {
                let p = project(p);
                chart
                    .draw_series(std::iter::once(Circle::new((p.0, p.1), *r, c.filled())))
                    .map_err(err(out))?;
            }
            Mark::Label(p, t) => {
                let p = project(p);
                chart
                    .draw_series(std::iter::once(Text::new(
                        t.clone(),
                        (p.0, p.1),
                        ("sans-serif", 14).into_font().color(&BLACK),
                    )))
                    .map_err(err(out))?;
            }
        }
    }
    root.present().map_err(err(out))?;
    Ok(s.t_s)
}
