//! The benchmarks of `emns bench` (the command parses and prints): micro-benchmarks of the
//! numerical core (A(p), one-step allocation for 1 and 2 agents, feasibility-margin grid
//! throughput on 1 thread and on all threads), the control tick and the whole runtime tick
//! with and without a recorder, the recording encodings, the lockstep simulator's speed and
//! the real-time loop's jitter; [`bench_rt`](super::bench_rt) compares the real-time loop
//! with a bare reference loop.
//!
//! Method: warm-up, then the median of 7 timed batches of `iters` calls, `black_box`ed
//! ([`median_ns`]); whole-run figures are the best of 3. Results are `(name, ns)` rows.

use crate::allocation::feasibility::{margin_map, MarginKind};
use crate::allocation::{AgentTask, Allocation, Allocator, SaturationPolicy, TorqueTask};
use crate::magnetics::FieldModel;
use crate::record::encode::Encoding;
use crate::record::writer::{encoding_cost, EncodingCost};
use nalgebra::Vector3;
use std::hint::black_box;
use std::time::Instant;

/// The controller every tick and simulation benchmark runs: torque control, one-step
/// allocation, saturation reported, the integrators on throughout.
fn bench_loop_config() -> crate::runtime::controller::LoopConfig {
    use crate::runtime::controller::{LoopConfig, RunParadigm};
    LoopConfig {
        paradigm: RunParadigm::Torque,
        allocation: "one_step".into(),
        saturation: SaturationPolicy::Report,
        integrator_until_s: Some(1e9),
        gravity_offset_rad: vec![],
        weights: Default::default(),
        velocity_cutoff_hz: None,
        delay: Default::default(),
    }
}

/// Lockstep simulation speed: 10 simulated seconds of the 1×3D and 2×3D OctoMag setups
/// (torque control, one-step allocation, both agents released at 0.5 s; the true field is
/// `model`), wall time per simulated second, the best of 3 runs each.
pub fn sim_speed(model: &FieldModel) -> Result<Vec<(String, f64)>, String> {
    use crate::config::setup::find_setup;
    use crate::runtime::engine::Runtime;
    use crate::runtime::safety::SafetyConfig;
    use crate::sim::rig::SimOptions;
    let cfg = bench_loop_config();
    let mut out = Vec::new();
    for (name, setup_name) in [
        ("sim_octomag_1x3d_wall_ns_per_simulated_s", "octomag-1x3d"),
        ("sim_octomag_2x3d_wall_ns_per_simulated_s", "octomag-2x3d"),
    ] {
        let setup = find_setup(setup_name).map_err(|e| e.to_string())?;
        let mut best = f64::INFINITY;
        for _ in 0..3 {
            let mut rt = Runtime::new_sim(
                &setup,
                model.clone(),
                model.clone(),
                &cfg,
                SimOptions::default(),
                SafetyConfig::default(),
            )
            .map_err(|e| e.to_string())?;
            let ticks = (10.0 / rt.period_s()) as usize;
            let t = Instant::now();
            for _ in 0..ticks {
                black_box(rt.tick());
            }
            best = best.min(t.elapsed().as_nanos() as f64 / 10.0);
        }
        out.push((name.to_string(), best));
    }
    Ok(out)
}

/// The writer's cost per tick of each encoding on the same 20 s of a 2×3D run (both agents
/// released at 0.5 s; ticks captured once): the median of 5 interleaved writes of each.
fn encoding_costs(
    setup: &crate::config::setup::Setup,
    model: &FieldModel,
    cfg: &crate::runtime::controller::LoopConfig,
) -> Result<Vec<(Encoding, EncodingCost)>, String> {
    use crate::runtime::sample::{RecordSink, RunEvent, TickSample};
    use std::sync::{Arc, Mutex};
    struct Capture(Arc<Mutex<Vec<TickSample>>>);
    impl RecordSink for Capture {
        fn tick(&mut self, s: &TickSample) {
            if let Ok(mut v) = self.0.lock() {
                v.push(*s);
            }
        }
        fn event(&mut self, _: RunEvent) {}
    }
    let fail = |e: String| format!("bench (recording encodings): {e}");
    let opts = crate::sim::rig::SimOptions {
        release_at_s: vec![0.5; setup.agents.len()],
        ..Default::default()
    };
    let mut rt = crate::runtime::engine::Runtime::new_sim(
        setup,
        model.clone(),
        model.clone(),
        cfg,
        opts,
        crate::runtime::safety::SafetyConfig::default(),
    )
    .map_err(|e| fail(e.to_string()))?;
    let captured = Arc::new(Mutex::new(Vec::new()));
    rt.set_sink(Box::new(Capture(captured.clone())));
    for _ in 0..4000 {
        let _ = rt.tick();
    }
    drop(rt.take_sink());
    let samples = captured.lock().map_err(|e| fail(e.to_string()))?.clone();
    let names: Vec<String> = setup.agents.iter().map(|a| a.name.clone()).collect();
    let file = std::env::temp_dir().join(format!("emns-bench-enc-{}.mcap", std::process::id()));
    let mut runs: Vec<Vec<EncodingCost>> = vec![Vec::new(), Vec::new()];
    let encodings = [Encoding::Json, Encoding::Protobuf];
    for _ in 0..5 {
        for (k, e) in encodings.iter().enumerate() {
            runs[k].push(encoding_cost(&file, *e, &names, &samples).map_err(fail)?);
        }
    }
    let _ = std::fs::remove_file(&file);
    Ok(encodings
        .iter()
        .zip(runs)
        .map(|(e, mut r)| {
            r.sort_by(|a, b| a.ns_per_tick.total_cmp(&b.ns_per_tick));
            (*e, r[r.len() / 2])
        })
        .collect())
}

pub fn median_ns(iters: u64, mut f: impl FnMut()) -> f64 {
    for _ in 0..iters.min(1000) {
        f();
    }
    let mut v: Vec<f64> = (0..7)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..iters {
                f();
            }
            t.elapsed().as_nanos() as f64 / iters as f64
        })
        .collect();
    v.sort_by(|a, b| a.total_cmp(b));
    v[3]
}

/// Field model, allocation and feasibility-map micro benchmarks (median ns per iteration).
pub fn micro_benchmarks(
    model: &FieldModel,
    results: &mut Vec<(String, f64)>,
) -> Result<(), String> {
    let p = [0.002, -0.001, 0.003];
    results.push((
        "actuation_matrix_octomag_per_point".into(),
        median_ns(20_000, || {
            black_box(model.actuation_matrix(black_box(&p)));
        }),
    ));
    let task = |x: f64| {
        AgentTask::Torque(TorqueTask {
            magnet_m: Vector3::new(x, 0.001, 0.0),
            alpha: 0.02,
            beta: -0.01,
            lever_m: 0.0325,
            moment_am2: 1.8,
            torque_body_nm: [1e-3, -5e-4],
        })
    };
    let mut alloc = Allocator::by_name("one_step").map_err(|e| e.to_string())?;
    let mut out = Allocation::default();
    let lim = [16.0; 8];
    let one = [task(0.0)];
    let two = [task(-0.0325), task(0.0325)];
    results.push((
        "one_step_1_agent_incl_A".into(),
        median_ns(20_000, || {
            let _ = alloc.allocate(
                model,
                black_box(&one),
                &lim,
                SaturationPolicy::Report,
                &mut out,
            );
            black_box(&out);
        }),
    ));
    results.push((
        "one_step_2_agents_incl_A".into(),
        median_ns(20_000, || {
            let _ = alloc.allocate(
                model,
                black_box(&two),
                &lim,
                SaturationPolicy::Report,
                &mut out,
            );
            black_box(&out);
        }),
    ));
    let pts: Vec<[f64; 3]> = (0..200_000)
        .map(|k| {
            let (i, j) = ((k % 500) as f64, (k / 500) as f64);
            [-0.05 + 1e-4 * i * 2.0, -0.05 + 2.5e-4 * j, 0.0]
        })
        .collect();
    let kind = MarginKind::Torque {
        moment_am2: 1.8,
        lever_m: 0.033,
        tau_max_nm: 0.01,
    };
    let single = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .map_err(|e| format!("thread pool: {e}"))?;
    let t = Instant::now();
    single.install(|| black_box(margin_map(model, kind, &lim, None, &pts, &|_| {})));
    results.push((
        "fm_grid_1_thread_per_point".into(),
        t.elapsed().as_nanos() as f64 / pts.len() as f64,
    ));
    let t = Instant::now();
    black_box(margin_map(model, kind, &lim, None, &pts, &|_| {}));
    let threads = rayon::current_num_threads();
    results.push((
        format!("fm_grid_{threads}_threads_per_point"),
        t.elapsed().as_nanos() as f64 / pts.len() as f64,
    ));
    Ok(())
}

/// The control tick, the whole runtime tick (with and without a recorder), the recording
/// encodings and the simulator's speed, on the 2×3D OctoMag: (samples the recorder dropped,
/// the encodings' costs).
pub fn tick_benchmarks(
    model: &FieldModel,
    results: &mut Vec<(String, f64)>,
) -> Result<(u64, Vec<(Encoding, EncodingCost)>), String> {
    use crate::config::setup::find_setup;
    use crate::runtime::backend::Measurement;
    use crate::runtime::controller::Controller;
    use crate::runtime::safety::SafetyConfig;
    let setup = find_setup("octomag-2x3d").map_err(|e| e.to_string())?;
    let cfg = bench_loop_config();
    let err = |e: crate::runtime::controller::LoopError| e.to_string();
    let mut ctrl = Controller::new(&setup, model.clone(), &cfg).map_err(err)?;
    let mut safety =
        crate::runtime::safety::SafetyMonitor::new(&setup.system, 2, SafetyConfig::default());
    let mut meas = Measurement::new(2);
    meas.released = vec![true, true];
    meas.pivots_m = setup.agents.iter().map(|a| a.pivot_m).collect();
    let mut active = [true, true];
    let mut out = [0.0f64; 8];
    let mut k = 0u64;
    results.push((
        "tick_2x3d_octomag".into(),
        median_ns(20_000, || {
            k += 1;
            let t = k as f64 * 5e-3;
            let w = 1e-4 * ((k % 17) as f64 - 8.0);
            meas.stamp_s = t;
            meas.agent_stamp_s.fill(t);
            meas.agent_capture_s.fill(t);
            meas.angles_rad[0] = [w, -w, 0.5 * w, 0.2 * w];
            meas.angles_rad[1] = [-w, w, 0.3 * w, -0.1 * w];
            safety.check_measurement(
                t,
                meas.stamp_s,
                &meas.angles_rad,
                &meas.agent_stamp_s,
                &mut active,
            );
            let cmd = ctrl.control_step(t, black_box(&meas), &active).ok();
            safety.filter(t, cmd, &mut out);
            black_box(&out);
        }),
    ));
    // the whole runtime tick (backend read/write, safety, controller, sample push) on a
    // synthetic backend, without and with a live recorder: interleaved bursts of 300
    // ticks of each, with a pause after each pair so the writer thread drains the
    // queue (no drops); the median burst of each
    let mk = || -> Result<crate::runtime::engine::Runtime, String> {
        let ctrl = Controller::new(&setup, model.clone(), &cfg).map_err(err)?;
        // ±0.8 mrad wobble, as in the controller benchmark above
        let backend = crate::runtime::backend::SyntheticBackend::new(&setup, 8e-4);
        Ok(crate::runtime::engine::Runtime::new(
            &setup,
            Box::new(backend),
            ctrl,
            SafetyConfig::default(),
        ))
    };
    let (mut plain, mut recorded) = (mk()?, mk()?);
    let file = std::env::temp_dir().join(format!("emns-bench-{}.mcap", std::process::id()));
    let rec_err = |e: crate::record::writer::RecordError| e.to_string();
    let (rec, sink) =
        crate::record::writer::Recording::start(crate::record::writer::RecordingSpec {
            path: file.clone(),
            agent_names: setup.agents.iter().map(|a| a.name.clone()).collect(),
            n_coils: 8,
            block_when_full: false,
            ..Default::default()
        })
        .map_err(rec_err)?;
    recorded.set_sink(Box::new(sink));
    let (mut ta, mut tb) = (Vec::new(), Vec::new());
    let burst = |rt: &mut crate::runtime::engine::Runtime| {
        let t = Instant::now();
        for _ in 0..300 {
            black_box(rt.tick());
        }
        t.elapsed().as_nanos() as f64 / 300.0
    };
    for round in 0..81 {
        let (a, b) = if round % 2 == 0 {
            let a = burst(&mut plain);
            (a, burst(&mut recorded))
        } else {
            let b = burst(&mut recorded);
            (burst(&mut plain), b)
        };
        if round > 0 {
            ta.push(a);
            tb.push(b);
        }
        std::thread::sleep(std::time::Duration::from_millis(25));
    }
    ta.sort_by(|a, b| a.total_cmp(b));
    tb.sort_by(|a, b| a.total_cmp(b));
    results.push(("runtime_tick_2x3d".into(), ta[ta.len() / 2]));
    results.push(("runtime_tick_2x3d_recording".into(), tb[tb.len() / 2]));
    drop(recorded.take_sink());
    let recorder_drops = rec.finish(Vec::new()).map_err(rec_err)?.dropped;
    let _ = std::fs::remove_file(&file);
    let encodings = encoding_costs(&setup, model, &cfg)?;
    for (e, c) in &encodings {
        results.push((
            format!("recorder_write_tick_2x3d_{}", e.name()),
            c.ns_per_tick,
        ));
    }
    results.extend(sim_speed(model)?);
    Ok((recorder_drops, encodings))
}

/// Real-time loop jitter: 2 s of the 2×3D rig on the real-time clock with a script attached,
/// without and with a recording; returns the overruns of both runs.
pub fn realtime_jitter(results: &mut Vec<(String, f64)>) -> Result<u64, String> {
    use crate::script::runner::{run_script, RunOptions};
    let f = std::env::temp_dir().join(format!("emns-bench-rt-{}.rhai", std::process::id()));
    std::fs::write(&f, "// setup: octomag-2x3d\nlet l = rig().agent(\"left\");\nlet r = rig().agent(\"right\");\nl.release(); r.release();\nwait(2.0);\n").map_err(|e| format!("bench: {e}"))?;
    let mut n_over_total = 0;
    for recording in [false, true] {
        let rec = std::env::temp_dir().join(format!("emns-bench-rt-{}.mcap", std::process::id()));
        let out = run_script(
            &f,
            &RunOptions {
                realtime: true,
                record: recording.then(|| rec.clone()),
                ..RunOptions::default()
            },
        )?;
        let (p99, n_over) = out
            .session
            .local(|g| (g.timing.summary().1, g.timing.overruns))?;
        let name = if recording {
            "realtime_jitter_p99_2x3d_recording"
        } else {
            "realtime_jitter_p99_2x3d"
        };
        results.push((name.into(), p99 * 1e9));
        n_over_total += n_over;
        let _ = std::fs::remove_file(&rec);
    }
    let _ = std::fs::remove_file(&f);
    Ok(n_over_total)
}
