//! The single-producer, single-consumer sample ring between the tick and the writer
//! thread. Slots are preallocated words (`AtomicU64`, so the ring is safe Rust); the tick
//! encodes only the part of its [`TickSample`] the run uses (its agents and coils, ≈ 0.9 KB
//! for 2 agents × 8 coils instead of the 1.6 KB fixed struct), which is what crosses
//! between cores each tick. `push` never blocks and never allocates; a full ring refuses
//! the sample (the caller counts the drop or, in lockstep, waits).
//!
//! Ordering: the producer writes a slot with relaxed stores, then publishes it with a
//! release store of `tail`; the consumer reads `tail` with acquire before reading the slot
//! and frees it with a release store of `head`.

use crate::allocation::saturation::POLICY_NAMES;
use crate::allocation::STRATEGY_NAMES;
use crate::runtime::sample::{SafetyLevel, TickSample};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

const HEADER_WORDS: usize = 16;
const AGENT_WORDS: usize = 30;
const COIL_WORDS: usize = 7;

/// Words one sample of `n_agents` × `n_coils` takes.
pub fn stride(n_agents: usize, n_coils: usize) -> usize {
    HEADER_WORDS + AGENT_WORDS * n_agents + COIL_WORDS * n_coils
}

/// The ring.
pub struct Ring {
    words: Box<[AtomicU64]>,
    stride: usize,
    slots: usize,
    n_agents: usize,
    n_coils: usize,
    head: AtomicUsize,
    tail: AtomicUsize,
}

struct Cursor<'a> {
    w: &'a [AtomicU64],
    i: usize,
}

impl Cursor<'_> {
    fn put(&mut self, v: f64) {
        self.w[self.i].store(v.to_bits(), Ordering::Relaxed);
        self.i += 1;
    }
    fn put_u(&mut self, v: u64) {
        self.w[self.i].store(v, Ordering::Relaxed);
        self.i += 1;
    }
    fn get(&mut self) -> f64 {
        let v = f64::from_bits(self.w[self.i].load(Ordering::Relaxed));
        self.i += 1;
        v
    }
    fn get_u(&mut self) -> u64 {
        let v = self.w[self.i].load(Ordering::Relaxed);
        self.i += 1;
        v
    }
    fn puts(&mut self, v: &[f64]) {
        for x in v {
            self.put(*x);
        }
    }
    fn gets(&mut self, v: &mut [f64]) {
        for x in v {
            *x = self.get();
        }
    }
}

fn name_id(names: &[&str], n: &str) -> u64 {
    names
        .iter()
        .position(|x| *x == n)
        .map(|p| p as u64)
        .unwrap_or(u64::MAX)
}

fn id_name(names: &[&'static str], id: u64) -> &'static str {
    names.get(id as usize).copied().unwrap_or("")
}

impl Ring {
    /// A ring of `slots` samples of `n_agents` × `n_coils` (capped at the sample's capacity).
    pub fn new(slots: usize, n_agents: usize, n_coils: usize) -> Ring {
        let n_agents = n_agents.min(crate::runtime::sample::SAMPLE_MAX_AGENTS);
        let n_coils = n_coils.min(crate::magnetics::mpem::MAX_COILS);
        let stride = stride(n_agents, n_coils);
        Ring {
            words: (0..slots * stride).map(|_| AtomicU64::new(0)).collect(),
            stride,
            slots,
            n_agents,
            n_coils,
            head: AtomicUsize::new(0),
            tail: AtomicUsize::new(0),
        }
    }

    fn slot(&self, idx: usize) -> &[AtomicU64] {
        let s = (idx % self.slots) * self.stride;
        &self.words[s..s + self.stride]
    }

    /// Producer: encode `s` into the next slot; false if the ring is full.
    pub fn push(&self, s: &TickSample) -> bool {
        let tail = self.tail.load(Ordering::Relaxed);
        if tail - self.head.load(Ordering::Acquire) >= self.slots {
            return false;
        }
        let mut c = Cursor {
            w: self.slot(tail),
            i: 0,
        };
        let flags = u64::from(s.controlling)
            | u64::from(s.field_paradigm) << 1
            | u64::from(s.infeasible) << 2
            | u64::from(s.overrun) << 3
            | u64::from(s.safety_state.code()) << 8;
        c.put_u(s.tick);
        c.put(s.t_s);
        c.put_u(flags);
        c.put_u(name_id(&STRATEGY_NAMES, s.strategy));
        c.put_u(name_id(&POLICY_NAMES, s.policy));
        c.put_u(name_id(&STRATEGY_NAMES, s.shadow));
        c.puts(&[
            s.norm2_a,
            s.norm_inf_a,
            s.condition,
            s.shadow_norm2_a,
            s.thermal_max,
            s.period_s,
            s.jitter_s,
            s.latency_s,
        ]);
        c.put_u(s.n_agents.min(self.n_agents) as u64);
        c.put_u(s.n_coils.min(self.n_coils) as u64);
        for a in &s.agents[..self.n_agents] {
            c.puts(&a.true_rad);
            c.puts(&a.meas_rad);
            c.puts(&a.rate_rad_s);
            c.puts(&a.magnet_m);
            c.puts(&a.setpoint);
            c.puts(&a.output);
            c.puts(&a.integrator);
            c.puts(&a.field_t);
            c.puts(&[a.lever_m, a.moment_am2, a.field_cmd_t]);
            c.put_u(
                u64::from(a.integrator_on) | u64::from(a.released) << 1 | u64::from(a.active) << 2,
            );
        }
        for k in 0..self.n_coils {
            c.puts(&[s.alloc_a[k], s.cmd_a[k], s.meas_a[k], s.limits_a[k]]);
            c.put_u(u64::from(s.saturated[k]));
            c.puts(&[s.coil_temp_c[k], s.drive_temp_c[k]]);
        }
        self.tail.store(tail + 1, Ordering::Release);
        true
    }

    /// Published samples not yet consumed, up to which index (exclusive) the consumer may
    /// read now.
    pub fn published(&self) -> usize {
        self.tail.load(Ordering::Acquire)
    }

    /// Index of the next sample to consume.
    pub fn next_index(&self) -> usize {
        self.head.load(Ordering::Relaxed)
    }

    /// Consumer: decode the next sample (if below `limit`, an index from `published`).
    pub fn pop(&self, limit: usize, out: &mut TickSample) -> bool {
        let head = self.head.load(Ordering::Relaxed);
        if head >= limit {
            return false;
        }
        let mut c = Cursor {
            w: self.slot(head),
            i: 0,
        };
        out.tick = c.get_u();
        out.t_s = c.get();
        let flags = c.get_u();
        out.controlling = flags & 1 != 0;
        out.field_paradigm = flags & 2 != 0;
        out.infeasible = flags & 4 != 0;
        out.overrun = flags & 8 != 0;
        out.safety_state = SafetyLevel::from_code((flags >> 8) as u8);
        out.strategy = id_name(&STRATEGY_NAMES, c.get_u());
        out.policy = id_name(&POLICY_NAMES, c.get_u());
        out.shadow = id_name(&STRATEGY_NAMES, c.get_u());
        out.norm2_a = c.get();
        out.norm_inf_a = c.get();
        out.condition = c.get();
        out.shadow_norm2_a = c.get();
        out.thermal_max = c.get();
        out.period_s = c.get();
        out.jitter_s = c.get();
        out.latency_s = c.get();
        out.n_agents = c.get_u() as usize;
        out.n_coils = c.get_u() as usize;
        for a in &mut out.agents[..self.n_agents] {
            c.gets(&mut a.true_rad);
            c.gets(&mut a.meas_rad);
            c.gets(&mut a.rate_rad_s);
            c.gets(&mut a.magnet_m);
            c.gets(&mut a.setpoint);
            c.gets(&mut a.output);
            c.gets(&mut a.integrator);
            c.gets(&mut a.field_t);
            a.lever_m = c.get();
            a.moment_am2 = c.get();
            a.field_cmd_t = c.get();
            let f = c.get_u();
            a.integrator_on = f & 1 != 0;
            a.released = f & 2 != 0;
            a.active = f & 4 != 0;
        }
        for k in 0..self.n_coils {
            out.alloc_a[k] = c.get();
            out.cmd_a[k] = c.get();
            out.meas_a[k] = c.get();
            out.limits_a[k] = c.get();
            out.saturated[k] = c.get_u() != 0;
            out.coil_temp_c[k] = c.get();
            out.drive_temp_c[k] = c.get();
        }
        self.head.store(head + 1, Ordering::Release);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sample_round_trips_and_a_full_ring_refuses() {
        let mut s = TickSample {
            tick: 7,
            t_s: 0.035,
            n_agents: 2,
            n_coils: 8,
            controlling: true,
            strategy: "two_step",
            policy: "box",
            shadow: "",
            norm2_a: 0.25,
            safety_state: SafetyLevel::RampDown,
            overrun: true,
            ..TickSample::default()
        };
        s.agents[1].meas_rad = [0.1, -0.2, 0.3, -0.4];
        s.agents[1].active = true;
        s.agents[0].field_t = [1e-3, f64::NAN, -2e-3];
        s.cmd_a[7] = -1.5;
        s.saturated[3] = true;
        let r = Ring::new(2, 2, 8);
        assert!(r.push(&s));
        assert!(r.push(&s));
        assert!(!r.push(&s), "full");
        let mut out = TickSample::default();
        assert!(r.pop(r.published(), &mut out));
        assert_eq!(out.tick, 7);
        assert_eq!(out.strategy, "two_step");
        assert_eq!(out.policy, "box");
        assert_eq!(out.agents[1].meas_rad, s.agents[1].meas_rad);
        assert!(out.agents[1].active && !out.agents[0].active);
        assert!(out.agents[0].field_t[1].is_nan());
        assert_eq!(out.cmd_a[7], -1.5);
        assert!(out.saturated[3] && out.overrun && out.controlling);
        assert_eq!(out.safety_state, SafetyLevel::RampDown);
        assert!(r.push(&s), "room again");
    }
}
