//! The recording codec's round trip (issue 22): random ticks go through the real writer
//! (ring, writer thread, MCAP file) and come back through the one tick reader
//! (`record::ticks`) equal field by field, in both encodings, for every agent and coil
//! count a recording holds. The only differences allowed are the ones the reader's header
//! names: `norm_inf_a` is not recorded on ticks that did not allocate, and the safety state
//! and thermal level are recorded every `SAFETY_EVERY_TICKS` ticks.

mod common;

use emns::allocation::saturation::POLICY_NAMES;
use emns::allocation::STRATEGY_NAMES;
use emns::magnetics::mpem::MAX_COILS;
use emns::record::encode::Encoding;
use emns::record::reader::Log;
use emns::record::ticks;
use emns::record::writer::{Recording, RecordingSpec, SAFETY_EVERY_TICKS};
use emns::runtime::sample::{RecordSink, SafetyLevel, TickSample, SAMPLE_MAX_AGENTS};

/// SplitMix64: a fixed, seedable stream (the test is deterministic).
struct Rng(u64);

impl Rng {
    fn u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.u64() % n as u64) as usize
    }
    fn flag(&mut self) -> bool {
        self.u64() & 1 == 1
    }
    /// A number of any magnitude and sign, sometimes NaN, zero or a small integer (the
    /// JSON writer prints those without a fraction).
    fn num(&mut self) -> f64 {
        match self.below(12) {
            0 => f64::NAN,
            1 => 0.0,
            2 => -(self.below(1000) as f64),
            3 => f64::from_bits(self.u64() & !(0x7FFu64 << 52) | (0x3FEu64 << 52)) - 1.0,
            _ => {
                let m = (self.u64() >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                let e = self.below(40) as i32 - 20;
                m * 10f64.powi(e)
            }
        }
    }
    fn nums<const N: usize>(&mut self) -> [f64; N] {
        std::array::from_fn(|_| self.num())
    }
}

fn random_tick(r: &mut Rng, tick: u64, n_agents: usize, n_coils: usize, field: bool) -> TickSample {
    let mut s = TickSample {
        tick,
        t_s: tick as f64 * 0.005,
        n_agents,
        n_coils,
        ..TickSample::default()
    };
    for a in &mut s.agents[..n_agents] {
        a.true_rad = r.nums();
        a.meas_rad = r.nums();
        a.rate_rad_s = r.nums();
        a.magnet_m = r.nums();
        a.setpoint = r.nums();
        a.output = r.nums();
        a.integrator = r.nums();
        a.integrator_on = r.flag();
        a.released = r.flag();
        a.active = r.flag();
        a.field_t = r.nums();
        a.lever_m = r.num();
        a.moment_am2 = r.num();
        a.field_cmd_t = r.num();
    }
    for k in 0..n_coils {
        s.alloc_a[k] = r.num();
        s.cmd_a[k] = r.num();
        s.meas_a[k] = r.num();
        s.saturated[k] = r.flag();
        s.limits_a[k] = r.num();
    }
    s.controlling = r.flag();
    s.strategy = STRATEGY_NAMES[r.below(STRATEGY_NAMES.len())];
    s.policy = POLICY_NAMES[r.below(POLICY_NAMES.len())];
    s.field_paradigm = field;
    s.norm2_a = r.num();
    s.norm_inf_a = r.num();
    s.condition = r.num();
    s.infeasible = r.flag();
    s.shadow = if r.flag() {
        ""
    } else {
        STRATEGY_NAMES[r.below(STRATEGY_NAMES.len())]
    };
    s.shadow_norm2_a = r.num();
    s.safety_state = SafetyLevel::ALL[r.below(4)];
    s.thermal_max = r.num();
    s.period_s = r.num();
    s.jitter_s = r.num();
    s.overrun = r.flag();
    s.latency_s = r.num();
    s
}

/// Equal as numbers (NaN equals NaN; JSON reads `-0` as 0).
fn same(a: f64, b: f64) -> bool {
    a == b || (a.is_nan() && b.is_nan())
}

fn assert_same(what: &str, tick: u64, a: &[f64], b: &[f64]) {
    assert_eq!(a.len(), b.len(), "tick {tick}: {what}");
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            same(*x, *y),
            "tick {tick}: {what}[{k}]: wrote {x:e}, read {y:e}"
        );
    }
}

/// Field by field, every field of the sample (the used agents and coils).
fn assert_round_trip(w: &TickSample, r: &TickSample) {
    let t = w.tick;
    let (na, nc) = (w.n_agents, w.n_coils);
    assert_eq!((r.tick, r.n_agents, r.n_coils), (t, na, nc));
    assert_same("t_s", t, &[w.t_s], &[r.t_s]);
    for (k, (a, b)) in w.agents[..na].iter().zip(&r.agents[..na]).enumerate() {
        assert_same(&format!("agent {k} true_rad"), t, &a.true_rad, &b.true_rad);
        assert_same(&format!("agent {k} meas_rad"), t, &a.meas_rad, &b.meas_rad);
        assert_same(&format!("agent {k} rate"), t, &a.rate_rad_s, &b.rate_rad_s);
        assert_same(&format!("agent {k} magnet"), t, &a.magnet_m, &b.magnet_m);
        assert_same(&format!("agent {k} setpoint"), t, &a.setpoint, &b.setpoint);
        assert_same(&format!("agent {k} output"), t, &a.output, &b.output);
        assert_same(
            &format!("agent {k} integrator"),
            t,
            &a.integrator,
            &b.integrator,
        );
        assert_same(&format!("agent {k} field_t"), t, &a.field_t, &b.field_t);
        assert_same(
            &format!("agent {k} task"),
            t,
            &[a.lever_m, a.moment_am2, a.field_cmd_t],
            &[b.lever_m, b.moment_am2, b.field_cmd_t],
        );
        assert_eq!(
            (a.integrator_on, a.released, a.active),
            (b.integrator_on, b.released, b.active),
            "tick {t}: agent {k} flags"
        );
    }
    assert_same("alloc_a", t, &w.alloc_a[..nc], &r.alloc_a[..nc]);
    assert_same("cmd_a", t, &w.cmd_a[..nc], &r.cmd_a[..nc]);
    assert_same("meas_a", t, &w.meas_a[..nc], &r.meas_a[..nc]);
    assert_same("limits_a", t, &w.limits_a[..nc], &r.limits_a[..nc]);
    assert_eq!(w.saturated[..nc], r.saturated[..nc], "tick {t}: saturated");
    assert_eq!(
        (
            w.controlling,
            w.strategy,
            w.policy,
            w.field_paradigm,
            w.infeasible,
            w.shadow
        ),
        (
            r.controlling,
            r.strategy,
            r.policy,
            r.field_paradigm,
            r.infeasible,
            r.shadow
        ),
        "tick {t}"
    );
    let norm_inf = if w.controlling {
        w.norm_inf_a
    } else {
        f64::NAN
    };
    assert_same(
        "norms",
        t,
        &[w.norm2_a, norm_inf, w.condition, w.shadow_norm2_a],
        &[r.norm2_a, r.norm_inf_a, r.condition, r.shadow_norm2_a],
    );
    assert_same(
        "loop",
        t,
        &[w.period_s, w.jitter_s, w.latency_s],
        &[r.period_s, r.jitter_s, r.latency_s],
    );
    assert_eq!(w.overrun, r.overrun, "tick {t}: overrun");
    if t.is_multiple_of(SAFETY_EVERY_TICKS) {
        assert_eq!(w.safety_state, r.safety_state, "tick {t}: safety state");
        assert_same("thermal_max", t, &[w.thermal_max], &[r.thermal_max]);
    }
}

fn round_trip(seed: u64, n_agents: usize, n_coils: usize, encoding: Encoding) {
    let mut rng = Rng(seed);
    let field = rng.flag();
    let path = common::scratch_file(
        "codec",
        &format!("{seed}-{n_agents}x{n_coils}.{}.mcap", encoding.name()),
    );
    let names: Vec<String> = (0..n_agents).map(|k| format!("agent{k}")).collect();
    let spec = RecordingSpec {
        path: path.clone(),
        agent_names: names.clone(),
        n_coils,
        metadata: vec![(
            "emns.run".into(),
            [(
                "agents".to_string(),
                serde_json::to_string(&names).expect("json"),
            )]
            .into(),
        )],
        block_when_full: true,
        encoding,
        ..RecordingSpec::default()
    };
    let (rec, mut sink) = Recording::start(spec).expect("start");
    let written: Vec<TickSample> = (0..97)
        .map(|k| random_tick(&mut rng, k, n_agents, n_coils, field))
        .collect();
    for s in &written {
        sink.tick(s);
    }
    drop(sink);
    rec.finish(Vec::new()).expect("finish");
    let log = Log::read(&path).expect("read");
    let shape = ticks::shape(&log).expect("shape");
    assert_eq!(shape.names, names);
    assert_eq!((shape.n_coils, shape.ticks), (n_coils, written.len()));
    assert_eq!(shape.field_paradigm, field);
    let mut read = Vec::new();
    ticks::for_each_tick(&log, &shape, |s| {
        read.push(*s);
        Ok(())
    })
    .expect("ticks");
    assert_eq!(read.len(), written.len());
    for (w, r) in written.iter().zip(&read) {
        assert_round_trip(w, r);
    }
    let _ = std::fs::remove_file(&path);
}

#[test]
fn random_ticks_read_back_equal_field_by_field_in_json() {
    for (seed, na, nc) in [
        (1, 1, 8),
        (2, 2, 8),
        (3, SAMPLE_MAX_AGENTS, 3),
        (4, 3, MAX_COILS),
    ] {
        round_trip(seed, na, nc, Encoding::Json);
    }
}

#[test]
fn random_ticks_read_back_equal_field_by_field_in_protobuf() {
    for (seed, na, nc) in [
        (5, 1, 8),
        (6, 2, 8),
        (7, SAMPLE_MAX_AGENTS, 3),
        (8, 3, MAX_COILS),
    ] {
        round_trip(seed, na, nc, Encoding::Protobuf);
    }
}
