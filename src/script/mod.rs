//! The experiment language: the Rhai engine (sandbox and limits), the host API, scripted
//! sessions on the lockstep simulated rig, the test runner and its JUnit report, and the
//! warm-start/gravity stores, the periodic schedules learning control runs on.

pub mod api;
pub mod check;
pub mod console;
pub mod console_driver;
pub mod engine;
pub mod envelope;
pub mod handle;
pub mod junit;
pub mod ledger;
pub mod periodic;
pub mod prompt;
pub mod reference;
pub mod request;
pub mod runner;
pub mod session;
pub mod stores;
pub mod trajectory;
