//! The allocation runs without heap allocation after construction (counting allocator).

use emns::allocation::feasibility::{MarginEvaluator, MarginKind};
use emns::allocation::{AgentTask, Allocation, Allocator, FieldTask, SaturationPolicy, TorqueTask};
use emns::config::discovery::find_system;
use nalgebra::Vector3;
use std::alloc::{GlobalAlloc, Layout, System};

struct Counting;

thread_local! {
    // per thread, so that tests running in parallel do not count each other
    static ALLOCS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

fn allocs() -> usize {
    ALLOCS.with(|c| c.get())
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn allocation_every_strategy_and_policy_is_heap_free() {
    let model = find_system("octomag").expect("ships").field;
    let torque = |x: f64, tau: f64| {
        AgentTask::Torque(TorqueTask {
            magnet_m: Vector3::new(x, 0.0, 0.0),
            alpha: 0.05,
            beta: -0.03,
            lever_m: 0.0325,
            moment_am2: 1.8,
            torque_body_nm: [tau, -tau],
        })
    };
    let field = |x: f64| {
        AgentTask::Field(FieldTask {
            magnet_m: Vector3::new(x, 0.0, 0.0),
            field_t: 0.065,
            u_alpha: 0.02,
            u_beta: 0.01,
        })
    };
    let lim = [16.0; 8];
    let mut out = Allocation::default();
    let mut allocators: Vec<Allocator> = emns::allocation::STRATEGY_NAMES
        .iter()
        .map(|n| Allocator::by_name(n).expect("strategy"))
        .collect();
    let mut ev = MarginEvaluator::new(
        &model,
        MarginKind::Torque {
            moment_am2: 1.8,
            lever_m: 0.033,
            tau_max_nm: 0.01,
        },
        &lim,
        Some([0.0325, 0.0, 0.0]),
    );
    let before = allocs();
    for k in 0..50 {
        let tau = 1e-3 * (1.0 + k as f64); // up to saturation
        for alloc in allocators.iter_mut() {
            let tasks = if alloc.strategy().name() == "field_alignment" {
                [field(-0.0325), field(0.0325)]
            } else {
                [torque(-0.0325, tau), torque(0.0325, -tau)]
            };
            for policy in [
                SaturationPolicy::Report,
                SaturationPolicy::Clip,
                SaturationPolicy::Scale,
                SaturationPolicy::Box,
            ] {
                alloc
                    .allocate(&model, &tasks, &lim, policy, &mut out)
                    .expect("allocates");
                alloc
                    .allocate(&model, &tasks[..1], &lim, policy, &mut out)
                    .expect("allocates");
            }
        }
        std::hint::black_box(ev.margin(&model, &[-0.02 + 1e-3 * k as f64, 0.0, 0.0]));
    }
    let after = allocs();
    assert_eq!(after - before, 0, "heap allocations on the allocation path");
}

#[test]
fn the_closed_loop_tick_is_heap_free() {
    use emns::config::setup::find_setup;
    use emns::runtime::controller::{LoopConfig, RunParadigm};
    use emns::runtime::engine::Runtime;
    use emns::runtime::safety::SafetyConfig;
    use emns::sim::rig::SimOptions;
    let setup = find_setup("octomag-2x3d").expect("ships");
    let cfg = LoopConfig {
        paradigm: RunParadigm::Torque,
        allocation: "one_step".into(),
        saturation: SaturationPolicy::Box,
        integrator_until_s: Some(2.0),
        gravity_offset_rad: vec![],
        weights: Default::default(),
        velocity_cutoff_hz: Some(30.0),
        // the setup's delay compensation: with 22 ms of delay below, predicting
        delay: None,
    };
    let opts = SimOptions {
        mocap_latency_s: 0.0123,
        driver_delay_periods: 2,
        pushes: vec![emns::sim::rig::Push {
            agent: 0,
            t_s: 1.0,
            torque_body_nm: [1e-3, 0.0],
            duration_s: 0.1,
        }],
        ..SimOptions::default()
    };
    let mut lp = Runtime::new_sim(
        &setup,
        setup.system.field.clone(),
        setup.system.field.clone(),
        &cfg,
        opts,
        SafetyConfig::default(),
    )
    .expect("builds");
    for _ in 0..20 {
        assert_eq!(lp.tick(), emns::runtime::engine::TickStatus::Running);
    }
    let before = allocs();
    for _ in 0..600 {
        assert_eq!(lp.tick(), emns::runtime::engine::TickStatus::Running);
    }
    let after = allocs();
    assert_eq!(
        after - before,
        0,
        "heap allocations in the control tick + rig"
    );
}

#[test]
fn the_predictor_with_a_jittering_horizon_is_heap_free() {
    use emns::control::predictor::Predictor;
    use emns::plant::linear::{plane_model, ModelInput};
    let setup = emns::config::setup::find_setup("octomag-2x3d").expect("ships");
    let model = plane_model(&setup.agents[0].agent, ModelInput::Torque, 9.81);
    let mut p = Predictor::new(&model, 0.005, 26.4);
    let mut sum = 0.0;
    let before = allocs();
    for k in 0..2000 {
        p.push(1e-4 * f64::from(k % 7));
        // a hardware frame's age: a new fractional part (a new exponential) every tick
        let horizon = 0.0231 + 1e-5 * f64::from(k % 13);
        sum += p.predict([0.01, 0.0, 0.0, 0.1], horizon)[0];
    }
    assert_eq!(allocs() - before, 0, "heap allocations in the predictor");
    assert!(sum.is_finite());
}

#[test]
fn a_scripted_session_ticks_without_heap_allocation() {
    use emns::script::runner::{new_session, RunOptions};
    use emns::script::trajectory::Trajectory;
    let s = new_session(
        "// setup: octomag-2x3d\n",
        std::path::Path::new("no_alloc.rhai"),
        &RunOptions::default(),
    )
    .expect("session");
    s.local(|g| {
        g.rt.backend().release(0);
        g.rt.backend().release(1);
        g.track(
            0,
            Trajectory::Circle {
                amplitude: 0.01,
                freq_hz: 0.3,
                phase: 0.0,
                direction: 1.0,
                center: [0.0, 0.0],
            },
        );
        g.run_for(0.5).expect("runs");
        let before = allocs();
        g.run_for(2.0).expect("runs");
        assert_eq!(
            allocs() - before,
            0,
            "heap allocations while the script's session ticks"
        );
    })
    .expect("local session");
}

#[test]
fn the_tick_with_a_live_recorder_does_not_allocate() {
    use emns::config::setup::find_setup;
    use emns::record::writer::{Recording, RecordingSpec};
    use emns::runtime::controller::{LoopConfig, RunParadigm};
    use emns::runtime::engine::Runtime;
    use emns::runtime::safety::SafetyConfig;
    use emns::sim::rig::SimOptions;
    let setup = find_setup("octomag-2x3d").expect("ships");
    let cfg = LoopConfig {
        paradigm: RunParadigm::Torque,
        allocation: "one_step".into(),
        saturation: emns::allocation::SaturationPolicy::Report,
        integrator_until_s: Some(1e9),
        gravity_offset_rad: vec![[0.0; 2]; 2],
        weights: Default::default(),
        velocity_cutoff_hz: None,
        delay: None,
    };
    let mut rt = Runtime::new_sim(
        &setup,
        setup.system.field.clone(),
        setup.system.field.clone(),
        &cfg,
        SimOptions::default(),
        SafetyConfig::default(),
    )
    .expect("builds");
    let path = std::env::temp_dir().join(format!("emns-noalloc-{}.mcap", std::process::id()));
    let (rec, sink) = Recording::start(RecordingSpec {
        path: path.clone(),
        agent_names: vec!["left".into(), "right".into()],
        n_coils: 8,
        block_when_full: false,
        ..Default::default()
    })
    .expect("recording");
    rt.set_sink(Box::new(sink));
    for _ in 0..20 {
        rt.tick();
    }
    let before = allocs();
    for _ in 0..400 {
        assert_eq!(rt.tick(), emns::runtime::engine::TickStatus::Running);
    }
    assert_eq!(
        allocs() - before,
        0,
        "heap allocations in the recorded tick"
    );
    drop(rt.take_sink());
    let sum = rec.finish(Vec::new()).expect("finish");
    assert_eq!(sum.ticks + sum.dropped, 420);
    let _ = std::fs::remove_file(&path);
}

/// The UDP backend's half of the tick (drain both sockets, decode, angles from quaternions,
/// encode and send the command) allocates nothing: a thread here plays the driver (a
/// status per command) and the motion capture (a frame per period).
#[test]
fn the_udp_backend_tick_is_heap_free() {
    use emns::config::setup::find_setup;
    use emns::hw::protocol::{self, Body, Frame, Header, Packet, Status, MAX_COILS, MAX_PACKET};
    use emns::hw::udp::{UdpBackend, UdpConfig};
    use emns::runtime::controller::{Controller, LoopConfig, RunParadigm};
    use emns::runtime::engine::{Runtime, TickStatus};
    use emns::runtime::safety::SafetyConfig;
    use std::net::UdpSocket;
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    let setup = find_setup("octomag-2x3d").expect("ships");
    let driver = UdpSocket::bind("127.0.0.1:0").expect("bind");
    let mocap_port = UdpSocket::bind("127.0.0.1:0")
        .and_then(|s| s.local_addr())
        .expect("port")
        .port();
    let cfg = UdpConfig::parse(
        &format!(
            "driver={},mocap=127.0.0.1:{mocap_port},stale_ms=100,link_ms=500",
            driver.local_addr().expect("addr")
        ),
        0.005,
    )
    .expect("spec");
    let stop = Arc::new(AtomicBool::new(false));
    let s2 = stop.clone();
    let peer = std::thread::spawn(move || {
        driver
            .set_read_timeout(Some(std::time::Duration::from_millis(2)))
            .expect("timeout");
        let mocap = UdpSocket::bind("127.0.0.1:0").expect("bind");
        let mut buf = [0u8; 2048];
        let mut out = [0u8; MAX_PACKET];
        let mut frame = 0u64;
        let upright = emns::hw::mocap::quat_for_axis(&Vector3::z());
        while !s2.load(Ordering::Relaxed) {
            if let Ok((n, from)) = driver.recv_from(&mut buf) {
                if let Ok(Packet::Command(c)) = protocol::decode(&buf[..n]) {
                    let mut st = Status {
                        header: Header::default(),
                        applied_seq: c.header.seq,
                        heartbeat: c.header.seq as u32,
                        faults: 0,
                        enabled: c.enable,
                        n_coils: 8,
                        currents_a: [0.0; MAX_COILS],
                        temperatures_c: None,
                    };
                    st.currents_a[..8].copy_from_slice(&c.currents_a[..8]);
                    let len = protocol::encode_status(&mut out, &st);
                    let _ = driver.send_to(&out[..len], from);
                }
            }
            frame += 1;
            let mut f = Frame::empty();
            f.header.seq = frame;
            f.header.stamp_ns = protocol::unix_ns();
            f.n_bodies = 4;
            for (j, b) in f.bodies.iter_mut().take(4).enumerate() {
                *b = Body {
                    id: j as u16 + 1,
                    valid: true,
                    position_m: [0.0; 3],
                    quat_wxyz: upright,
                };
            }
            let len = protocol::encode_frame(&mut out, &f);
            let _ = mocap.send_to(&out[..len], ("127.0.0.1", mocap_port));
        }
    });
    let backend = UdpBackend::connect(cfg, &setup).expect("connects to the peer");
    let lc = LoopConfig::new(RunParadigm::Torque, 2);
    let controller = Controller::new(&setup, setup.system.field.clone(), &lc).expect("controller");
    let mut rt = Runtime::new(
        &setup,
        Box::new(backend),
        controller,
        SafetyConfig {
            stale_budget_periods: 20.0,
            ..SafetyConfig::default()
        },
    );
    for _ in 0..20 {
        assert_eq!(rt.tick(), TickStatus::Running);
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    let mut counted = 0;
    for _ in 0..300 {
        let before = allocs();
        let st = rt.tick();
        counted += allocs() - before;
        assert_eq!(st, TickStatus::Running, "{:?}", rt.last_error());
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    stop.store(true, Ordering::Relaxed);
    let _ = peer.join();
    assert_eq!(counted, 0, "heap allocations in the UDP tick");
    let n = rt.shutdown(emns::runtime::safety::StopReason::Completed);
    assert!(
        rt.last_command().iter().all(|&i| i == 0.0),
        "after {n} shutdown ticks: {:?}, state {:?}, {:?}",
        rt.last_command(),
        rt.safety().state(),
        rt.last_error()
    );
}

#[test]
fn the_realtime_driver_ticks_without_heap_allocation() {
    use emns::config::setup::find_setup;
    use emns::runtime::controller::{LoopConfig, RunParadigm};
    use emns::runtime::driver::{realtime, Driven, LoopTiming, RealtimeDriven};
    use emns::runtime::engine::{Runtime, TickStatus};
    use emns::runtime::realtime::RtConfig;
    use emns::runtime::safety::{SafetyConfig, StopReason};
    use emns::sim::rig::SimOptions;
    struct Probe {
        rt: Runtime,
        ticks: usize,
        at_20: usize,
        at_420: usize,
        timing: LoopTiming,
    }
    impl Driven for Probe {
        type Halt = ();
        fn runtime(&mut self) -> &mut Runtime {
            &mut self.rt
        }
        fn after_tick(&mut self, _status: TickStatus) -> Result<(), ()> {
            self.ticks += 1;
            if self.ticks == 20 {
                self.at_20 = allocs();
            }
            if self.ticks == 420 {
                self.at_420 = allocs();
                return Err(());
            }
            Ok(())
        }
    }
    impl RealtimeDriven for Probe {
        fn timing(&mut self) -> &mut LoopTiming {
            &mut self.timing
        }
        fn halted(&mut self, _: ()) {
            self.rt.request_stop(StopReason::Completed);
        }
    }
    let setup = find_setup("octomag-2x3d").expect("ships");
    let m = setup.system.field.clone();
    let rt = Runtime::new_sim(
        &setup,
        m.clone(),
        m,
        &LoopConfig::new(RunParadigm::Torque, 2),
        SimOptions::default(),
        SafetyConfig::default(),
    )
    .expect("designs");
    let pace_s = rt.period_s() / 20.0;
    let mut p = Probe {
        rt,
        ticks: 0,
        at_20: 0,
        at_420: 0,
        timing: LoopTiming {
            jitter_s: Vec::with_capacity(4096),
            latency_s: Vec::with_capacity(4096),
            ..LoopTiming::default()
        },
    };
    // a plain thread paced 20× faster than real time: 400 ticks in 0.1 s
    realtime(&mut p, &RtConfig::plain(), pace_s);
    assert_eq!(p.ticks, 420);
    assert_eq!(
        p.at_420 - p.at_20,
        0,
        "heap allocations while the real-time driver ticks"
    );
    assert!(
        p.timing.jitter_s.len() > 420,
        "every tick's lateness measured"
    );
}
