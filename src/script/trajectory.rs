//! Setpoint schedules evaluated natively every tick (the runtime never calls Rhai):
//! hold, step, ramp, circle (cw/ccw, phase), Lissajous, and sequences of segments.
//! Time is relative to the moment an agent starts tracking. Output `[α, β, α̇, β̇]` (rad, rad/s).

use std::f64::consts::TAU;

/// A schedule of actuator setpoints.
#[derive(Clone, Debug, PartialEq)]
pub enum Trajectory {
    /// Constant angles.
    Hold { alpha: f64, beta: f64 },
    /// From `from` to `to` at `at_s`.
    Step {
        from: [f64; 2],
        to: [f64; 2],
        at_s: f64,
    },
    /// Linear from `from` to `to` over `duration_s`, then hold.
    Ramp {
        from: [f64; 2],
        to: [f64; 2],
        duration_s: f64,
    },
    /// `α = c_α + A cos(2πft + φ0)`, `β = c_β + s A sin(2πft + φ0)`; `s = +1` ccw, −1 cw.
    Circle {
        amplitude: f64,
        freq_hz: f64,
        phase: f64,
        direction: f64,
        center: [f64; 2],
    },
    /// `α = A_α sin(2π f_α t + φ0)`, `β = A_β sin(2π f_β t)`.
    Lissajous {
        amp: [f64; 2],
        freq_hz: [f64; 2],
        phase: f64,
    },
    /// Segments with durations; the last one continues.
    Sequence(Vec<(Trajectory, f64)>),
}

impl Trajectory {
    /// Setpoint and rate at time `t_s` since the start.
    pub fn eval(&self, t_s: f64) -> [f64; 4] {
        match self {
            Trajectory::Hold { alpha, beta } => [*alpha, *beta, 0.0, 0.0],
            Trajectory::Step { from, to, at_s } => {
                let v = if t_s < *at_s { from } else { to };
                [v[0], v[1], 0.0, 0.0]
            }
            Trajectory::Ramp {
                from,
                to,
                duration_s,
            } => {
                if t_s >= *duration_s || *duration_s <= 0.0 {
                    return [to[0], to[1], 0.0, 0.0];
                }
                let s = (t_s / duration_s).max(0.0);
                let r = [
                    (to[0] - from[0]) / duration_s,
                    (to[1] - from[1]) / duration_s,
                ];
                [
                    from[0] + s * (to[0] - from[0]),
                    from[1] + s * (to[1] - from[1]),
                    r[0],
                    r[1],
                ]
            }
            Trajectory::Circle {
                amplitude,
                freq_hz,
                phase,
                direction,
                center,
            } => {
                let w = TAU * freq_hz;
                let x = w * t_s + phase;
                [
                    center[0] + amplitude * x.cos(),
                    center[1] + direction * amplitude * x.sin(),
                    -amplitude * w * x.sin(),
                    direction * amplitude * w * x.cos(),
                ]
            }
            Trajectory::Lissajous {
                amp,
                freq_hz,
                phase,
            } => {
                let (wa, wb) = (TAU * freq_hz[0], TAU * freq_hz[1]);
                [
                    amp[0] * (wa * t_s + phase).sin(),
                    amp[1] * (wb * t_s).sin(),
                    amp[0] * wa * (wa * t_s + phase).cos(),
                    amp[1] * wb * (wb * t_s).cos(),
                ]
            }
            Trajectory::Sequence(segs) => {
                let mut t0 = 0.0;
                for (k, (seg, dur)) in segs.iter().enumerate() {
                    if t_s < t0 + dur || k + 1 == segs.len() {
                        return seg.eval(t_s - t0);
                    }
                    t0 += dur;
                }
                [0.0; 4]
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_rates_are_derivatives() {
        let c = Trajectory::Circle {
            amplitude: 0.05,
            freq_hz: 0.5,
            phase: 0.3,
            direction: -1.0,
            center: [0.01, 0.0],
        };
        let h = 1e-6;
        let (a, b) = (c.eval(1.3 - h), c.eval(1.3 + h));
        let m = c.eval(1.3);
        assert!(((b[0] - a[0]) / (2.0 * h) - m[2]).abs() < 1e-8);
        assert!(((b[1] - a[1]) / (2.0 * h) - m[3]).abs() < 1e-8);
    }

    #[test]
    fn sequence_switches_segments() {
        let s = Trajectory::Sequence(vec![
            (
                Trajectory::Hold {
                    alpha: 0.0,
                    beta: 0.0,
                },
                1.0,
            ),
            (
                Trajectory::Hold {
                    alpha: 0.1,
                    beta: -0.1,
                },
                1.0,
            ),
        ]);
        assert_eq!(s.eval(0.5)[0], 0.0);
        assert_eq!(s.eval(1.5)[0], 0.1);
        assert_eq!(s.eval(9.0)[1], -0.1);
    }
}
