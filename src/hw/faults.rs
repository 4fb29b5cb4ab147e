//! Fault injection of the rig emulator (`--faults SPEC`): link impairments drawn per packet
//! from a seeded generator (so a given seed drops the same packets every run), and faults
//! on a schedule, in seconds from the first command the emulator receives.
//!
//! SPEC is comma-separated `key=value`:
//! - link: `loss=P` (outgoing frames and statuses, and incoming commands), `delay_ms=D`,
//!   `jitter_ms=J` (uniform extra delay), `reorder=P` (a frame held back behind the next),
//!   `dup=P`, `corrupt=P` (a byte flipped: bad CRC), `bad_version=P`, `truncate=P`;
//! - scheduled: `freeze=T+D` (frames repeated unchanged), `dropout=T+D` (no frames),
//!   `body_lost=ID@T[+D]` (a rigid body reported invalid), `driver_fault=T`,
//!   `overtemp=T` (coil 0 over its temperature limit); the driver faults latch and zero
//!   the outputs, as a driver does; `heating=T` (coil 0's temperature reading climbs
//!   [`HEATING_C_PER_S`] from T, as with a failed cooling circuit, until the board's own
//!   latch at [`BOARD_OVERTEMP_C`]); `driver_silent=T` (no more statuses, commands still
//!   applied: a broken report path).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// How fast coil 0 heats under `heating=T` (°C/s).
pub const HEATING_C_PER_S: f64 = 20.0;
/// The emulated board's own over-temperature latch (°C).
pub const BOARD_OVERTEMP_C: f64 = 95.0;

/// A window `[from_s, from_s + for_s)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Window {
    /// Start (s from the first command).
    pub from_s: f64,
    /// Length (s).
    pub for_s: f64,
}

impl Window {
    /// `t` lies inside.
    pub fn contains(&self, t: f64) -> bool {
        t >= self.from_s && t < self.from_s + self.for_s
    }
}

/// Everything the emulator injects.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FaultSpec {
    /// Probability a packet is lost.
    pub loss: f64,
    /// Fixed extra delay of outgoing packets (s).
    pub delay_s: f64,
    /// Uniform random extra delay (s).
    pub jitter_s: f64,
    /// Probability a frame is sent after the next one.
    pub reorder: f64,
    /// Probability a packet is sent twice.
    pub dup: f64,
    /// Probability a byte is flipped.
    pub corrupt: f64,
    /// Probability the version byte is wrong (with a valid CRC).
    pub bad_version: f64,
    /// Probability the packet is cut short.
    pub truncate: f64,
    /// Frames repeated unchanged.
    pub freeze: Option<Window>,
    /// No frames.
    pub dropout: Option<Window>,
    /// A body reported invalid: (id, window).
    pub body_lost: Option<(u16, Window)>,
    /// The driver faults at this time (latched).
    pub driver_fault_s: Option<f64>,
    /// Coil 0 over temperature at this time (latched).
    pub overtemp_s: Option<f64>,
    /// Coil 0 heats from this time ([`HEATING_C_PER_S`]).
    pub heating_s: Option<f64>,
    /// From this time the driver sends no more statuses (its report path is broken; it
    /// still applies commands).
    pub driver_silent_s: Option<f64>,
}

fn prob(k: &str, v: &str) -> Result<f64, String> {
    v.parse::<f64>()
        .ok()
        .filter(|p| (0.0..=1.0).contains(p))
        .ok_or_else(|| format!("--faults {k}={v}: a probability between 0 and 1"))
}

fn secs(k: &str, v: &str) -> Result<f64, String> {
    v.parse::<f64>()
        .ok()
        .filter(|t| t.is_finite() && *t >= 0.0)
        .ok_or_else(|| format!("--faults {k}={v}: a time in s (≥ 0)"))
}

fn window(k: &str, v: &str) -> Result<Window, String> {
    let (a, b) = v
        .split_once('+')
        .ok_or_else(|| format!("--faults {k}={v}: write START+DURATION in s, e.g. {k}=5+0.1"))?;
    Ok(Window {
        from_s: secs(k, a)?,
        for_s: secs(k, b)?,
    })
}

impl FaultSpec {
    /// Parse a SPEC (see the module header); empty: no faults.
    pub fn parse(spec: &str) -> Result<FaultSpec, String> {
        let mut f = FaultSpec::default();
        for part in spec.split(',').filter(|p| !p.trim().is_empty()) {
            let (k, v) = part
                .split_once('=')
                .ok_or_else(|| format!("--faults `{part}`: write key=value"))?;
            let (k, v) = (k.trim(), v.trim());
            match k {
                "loss" => f.loss = prob(k, v)?,
                "delay_ms" => f.delay_s = 1e-3 * secs(k, v)?,
                "jitter_ms" => f.jitter_s = 1e-3 * secs(k, v)?,
                "reorder" => f.reorder = prob(k, v)?,
                "dup" => f.dup = prob(k, v)?,
                "corrupt" => f.corrupt = prob(k, v)?,
                "bad_version" => f.bad_version = prob(k, v)?,
                "truncate" => f.truncate = prob(k, v)?,
                "freeze" => f.freeze = Some(window(k, v)?),
                "dropout" => f.dropout = Some(window(k, v)?),
                "body_lost" => {
                    let (id, w) = v.split_once('@').ok_or_else(|| {
                        format!("--faults body_lost={v}: write ID@START[+DURATION], e.g. body_lost=2@5")
                    })?;
                    let id = id
                        .parse::<u16>()
                        .map_err(|_| format!("--faults body_lost={v}: {id} is not a body id"))?;
                    let w = if w.contains('+') {
                        window(k, w)?
                    } else {
                        Window {
                            from_s: secs(k, w)?,
                            for_s: f64::INFINITY,
                        }
                    };
                    f.body_lost = Some((id, w));
                }
                "driver_fault" => f.driver_fault_s = Some(secs(k, v)?),
                "overtemp" => f.overtemp_s = Some(secs(k, v)?),
                "heating" => f.heating_s = Some(secs(k, v)?),
                "driver_silent" => f.driver_silent_s = Some(secs(k, v)?),
                _ => {
                    return Err(format!(
                        "--faults: unknown fault `{k}` — known: loss, delay_ms, jitter_ms, reorder, dup, corrupt, bad_version, truncate, freeze, dropout, body_lost, driver_fault, overtemp, heating, driver_silent"
                    ))
                }
            }
        }
        Ok(f)
    }
}

/// What to do with one outgoing packet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fate {
    /// Dropped.
    pub lost: bool,
    /// Extra delay (s).
    pub delay_s: f64,
    /// Sent a second time.
    pub duplicate: bool,
    /// Held back behind the next frame.
    pub reorder: bool,
    /// Mangle it: 0 none, 1 flip a byte, 2 wrong version, 3 truncate.
    pub mangle: u8,
    /// Byte index or length for the mangling (reduced modulo the packet length).
    pub at: usize,
}

/// The link impairment generator.
pub struct Impairment {
    spec: FaultSpec,
    rng: ChaCha8Rng,
}

impl Impairment {
    /// A generator for `spec` seeded with `seed`.
    pub fn new(spec: FaultSpec, seed: u64) -> Impairment {
        Impairment {
            spec,
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x6661_756c_7473),
        }
    }

    /// The spec.
    pub fn spec(&self) -> &FaultSpec {
        &self.spec
    }

    /// The fate of the next outgoing packet (always the same number of draws, so one
    /// probability does not shift the others' sequence).
    pub fn draw(&mut self) -> Fate {
        let s = &self.spec;
        let d: [f64; 7] = std::array::from_fn(|_| self.rng.gen::<f64>());
        let at = self.rng.gen::<u32>() as usize;
        let mangle = if d[3] < s.corrupt {
            1
        } else if d[4] < s.bad_version {
            2
        } else if d[5] < s.truncate {
            3
        } else {
            0
        };
        Fate {
            lost: d[0] < s.loss,
            delay_s: s.delay_s + s.jitter_s * d[1],
            duplicate: d[2] < s.dup,
            reorder: d[6] < s.reorder,
            mangle,
            at,
        }
    }

    /// An incoming command is lost.
    pub fn command_lost(&mut self) -> bool {
        self.spec.loss > 0.0 && self.rng.gen::<f64>() < self.spec.loss
    }
}

/// Apply a mangling to an encoded packet in place; returns the length to send.
pub fn mangle(buf: &mut [u8], len: usize, fate: &Fate) -> usize {
    match fate.mangle {
        1 => {
            let i = fate.at % len;
            buf[i] ^= 0x5a;
            len
        }
        2 => {
            buf[4] = buf[4].wrapping_add(1);
            let crc = super::protocol::crc32c(&buf[..len - 4]).to_le_bytes();
            buf[len - 4..len].copy_from_slice(&crc);
            len
        }
        3 => fate.at % len,
        _ => len,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_parse_and_bad_ones_explain() {
        let f = FaultSpec::parse("loss=0.05,delay_ms=10,jitter_ms=5,freeze=3+0.5,body_lost=2@4")
            .expect("parses");
        assert_eq!(f.loss, 0.05);
        assert!((f.delay_s - 0.01).abs() < 1e-12 && (f.jitter_s - 0.005).abs() < 1e-12);
        assert_eq!(
            f.freeze,
            Some(Window {
                from_s: 3.0,
                for_s: 0.5
            })
        );
        assert_eq!(f.body_lost.map(|b| b.0), Some(2));
        assert!(FaultSpec::parse("loss=2")
            .unwrap_err()
            .contains("between 0 and 1"));
        assert!(FaultSpec::parse("dropout=5")
            .unwrap_err()
            .contains("START+DURATION"));
        assert!(FaultSpec::parse("los=0.1")
            .unwrap_err()
            .contains("known: loss"));
    }

    #[test]
    fn loss_rate_and_determinism() {
        let spec = FaultSpec::parse("loss=0.3").expect("parses");
        let mut a = Impairment::new(spec.clone(), 7);
        let mut b = Impairment::new(spec, 7);
        let n = 20_000;
        let mut lost = 0;
        for _ in 0..n {
            let (fa, fb) = (a.draw(), b.draw());
            assert_eq!(fa, fb);
            lost += usize::from(fa.lost);
        }
        let rate = lost as f64 / n as f64;
        assert!((rate - 0.3).abs() < 0.015, "{rate}");
    }
}
