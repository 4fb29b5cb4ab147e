//! The allocation runs without heap allocation after construction (counting allocator).

use emns::allocation::feasibility::{MarginEvaluator, MarginKind};
use emns::allocation::{AgentTask, Allocation, Allocator, FieldTask, SaturationPolicy, TorqueTask};
use emns::magnetics::system::find_system;
use nalgebra::Vector3;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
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
    let before = ALLOCS.load(Ordering::SeqCst);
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
    let after = ALLOCS.load(Ordering::SeqCst);
    assert_eq!(after - before, 0, "heap allocations on the allocation path");
}
