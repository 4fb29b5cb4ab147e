//! The terminal side of the live status view: raw mode and the alternate screen (restored on
//! every exit: a guard's `Drop` and a panic hook), input, and a 25 Hz render loop that
//! reads the runtime's snapshot and events ([`Telemetry`]) and computes the live
//! feasibility margin off the tick (4 Hz, with the configuration in force).
//!
//! Keys map to [`Command`]s ([`on_key`] is pure, so the mapping is tested without a
//! terminal); abort and zero set the run's Ctrl-C flags, so they take the Ctrl-C paths.

use super::console_pane::{ConsolePane, Input, Language, PaneAction, ToFront};
use super::model::{Dialog, LiveMargin, RunInfo, ViewModel};
use crate::runtime::preflight::{preflight, Pose};
use crate::runtime::telemetry::Telemetry;
use ratatui::backend::CrosstermBackend;
use ratatui::crossterm::event::{self, Event, KeyCode, KeyEvent, KeyEventKind, KeyModifiers};
use ratatui::crossterm::{cursor, execute, terminal};
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::Terminal;
use std::io::{IsTerminal, Stdout};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Render period (s): 25 Hz.
pub const FRAME_S: f64 = 0.04;
/// Margin recomputation period (s).
pub const MARGIN_S: f64 = 0.25;

/// What a key asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Command {
    /// Controlled abort (the first Ctrl-C).
    Abort,
    /// Immediate zero (the second Ctrl-C).
    Zero,
    /// Pause (true) / resume the schedules.
    Pause(bool),
    /// Confirm the operator prompt.
    Confirm,
    /// Leave the view (playback only).
    Quit,
    /// Seek (playback; s).
    Seek(i32),
    /// Playback speed up (+1) / down (−1).
    Speed(i32),
}

/// Map a key to the view's reaction (dialogs, focus) and a command, if any.
pub fn on_key(m: &mut ViewModel, k: KeyEvent) -> Option<Command> {
    if k.kind == KeyEventKind::Release {
        return None;
    }
    if k.code == KeyCode::Char('c') && k.modifiers.contains(KeyModifiers::CONTROL) {
        // raw mode swallows SIGINT: Ctrl-C arrives here and takes the Ctrl-C paths
        m.status = "Ctrl-C".into();
        return Some(Command::Abort);
    }
    let playback = m.playback.is_some();
    match m.dialog {
        Dialog::Help => {
            m.dialog = Dialog::None;
            return None;
        }
        Dialog::ConfirmAbort => {
            return match k.code {
                KeyCode::Char('y') | KeyCode::Char('q') | KeyCode::Enter => {
                    m.dialog = Dialog::None;
                    m.status = "abort requested: ramping down".into();
                    Some(Command::Abort)
                }
                _ => {
                    m.dialog = Dialog::None;
                    m.status = "continuing".into();
                    None
                }
            };
        }
        Dialog::None => {}
    }
    match k.code {
        KeyCode::Char('q') | KeyCode::Esc if playback => Some(Command::Quit),
        KeyCode::Char('q') | KeyCode::Esc => {
            m.dialog = Dialog::ConfirmAbort;
            None
        }
        KeyCode::Char('?') | KeyCode::Char('h') => {
            m.dialog = Dialog::Help;
            None
        }
        KeyCode::Char('z') if !playback => {
            m.status = "immediate zero requested".into();
            Some(Command::Zero)
        }
        KeyCode::Char(' ') => {
            if let Some(p) = &mut m.playback {
                p.2 = !p.2;
                return None;
            }
            m.paused = !m.paused;
            m.status = if m.paused {
                "schedules paused (balancing at the present setpoints)".into()
            } else {
                "schedules resumed".into()
            };
            Some(Command::Pause(m.paused))
        }
        KeyCode::Char('r') if !playback => {
            if m.prompt.is_some() {
                m.status = "release confirmed".into();
                Some(Command::Confirm)
            } else {
                m.status = "no release prompt is open".into();
                None
            }
        }
        KeyCode::Tab | KeyCode::Down => {
            m.move_focus(1);
            None
        }
        KeyCode::BackTab | KeyCode::Up => {
            m.move_focus(-1);
            None
        }
        KeyCode::Right if playback => Some(Command::Seek(1)),
        KeyCode::Left if playback => Some(Command::Seek(-1)),
        KeyCode::Right => {
            m.move_focus(1);
            None
        }
        KeyCode::Left => {
            m.move_focus(-1);
            None
        }
        KeyCode::Char('+') | KeyCode::Char('=') if playback => Some(Command::Speed(1)),
        KeyCode::Char('-') if playback => Some(Command::Speed(-1)),
        _ => None,
    }
}

/// Raw mode + alternate screen + hidden cursor for the guard's lifetime; restored on drop
/// and by the panic hook (installed once).
pub struct TerminalGuard {
    /// The ratatui terminal.
    pub terminal: Terminal<CrosstermBackend<Stdout>>,
}

/// Put the terminal back into its normal mode (idempotent).
pub fn restore_terminal() {
    let _ = terminal::disable_raw_mode();
    let _ = execute!(
        std::io::stdout(),
        terminal::LeaveAlternateScreen,
        cursor::Show
    );
}

fn install_panic_hook() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            restore_terminal();
            previous(info);
        }));
    });
}

impl TerminalGuard {
    /// Enter the view's terminal mode; errors when stdout is not a terminal.
    pub fn enter() -> Result<TerminalGuard, String> {
        if !std::io::stdout().is_terminal() {
            return Err(
                "--tui needs a terminal: stdout is not one (run without --tui, or in a terminal / tmux)"
                    .into(),
            );
        }
        install_panic_hook();
        terminal::enable_raw_mode().map_err(|e| format!("--tui: cannot enter raw mode: {e}"))?;
        let mut out = std::io::stdout();
        if let Err(e) = execute!(out, terminal::EnterAlternateScreen, cursor::Hide) {
            restore_terminal();
            return Err(format!("--tui: cannot switch to the alternate screen: {e}"));
        }
        match Terminal::new(CrosstermBackend::new(out)) {
            Ok(terminal) => Ok(TerminalGuard { terminal }),
            Err(e) => {
                restore_terminal();
                Err(format!("--tui: {e}"))
            }
        }
    }
}

impl Drop for TerminalGuard {
    fn drop(&mut self) {
        restore_terminal();
    }
}

/// The live margin at the present poses with the configuration in force.
pub fn live_margin(
    cfg: &crate::runtime::telemetry::LiveConfig,
    m: &ViewModel,
) -> Option<LiveMargin> {
    let s = m.sample()?;
    let poses: Vec<Pose> = cfg
        .setup
        .agents
        .iter()
        .enumerate()
        .map(|(k, a)| Pose {
            pivot_m: a.pivot_m,
            alpha: s.agents[k.min(s.agents.len() - 1)].meas_rad[0],
            beta: s.agents[k.min(s.agents.len() - 1)].meas_rad[1],
        })
        .collect();
    if poses
        .iter()
        .any(|p| !(p.alpha.is_finite() && p.beta.is_finite()))
    {
        return None;
    }
    let p = preflight(
        &cfg.setup,
        &cfg.model,
        &cfg.cfg,
        &cfg.limits_a,
        &poses,
        "present",
    )
    .ok()?;
    Some(LiveMargin {
        who: p
            .needs
            .iter()
            .map(|n| {
                let who = n.who.trim_end_matches(" (its share)").to_string();
                (who, n.margin_a, n.worst_coil)
            })
            .collect(),
        task: p.task(),
    })
}

/// The run's controls the view acts on.
#[derive(Clone)]
pub struct Controls {
    /// The runtime's board.
    pub telemetry: Arc<Telemetry>,
    /// First Ctrl-C flag (abort the script, ramp down).
    pub abort: Arc<AtomicBool>,
    /// Second Ctrl-C flag (zero at once).
    pub hard: Arc<AtomicBool>,
    /// Set when the run has ended (the view leaves).
    pub done: Arc<AtomicBool>,
    /// The recording being written.
    pub recording: Option<std::path::PathBuf>,
}

fn apply(c: &Controls, cmd: Command) {
    match cmd {
        Command::Abort => crate::runtime::telemetry::request_abort(&c.abort, &c.hard),
        Command::Zero => crate::runtime::telemetry::request_zero(&c.abort, &c.hard),
        Command::Pause(on) => c.telemetry.set_paused(on),
        Command::Confirm => c.telemetry.confirm(),
        Command::Quit | Command::Seek(_) | Command::Speed(_) => {}
    }
}

/// Feeds a [`ViewModel`] from the board: the newest tick, the events, the prompt and the
/// counters every frame; the margin at 4 Hz and the recording's size at 2 Hz.
pub struct Feed {
    seen: u64,
    last_margin: Instant,
    last_stat: Instant,
}

impl Default for Feed {
    fn default() -> Self {
        let long_ago = Instant::now() - Duration::from_secs(1);
        Feed {
            seen: 0,
            last_margin: long_ago,
            last_stat: long_ago,
        }
    }
}

impl Feed {
    /// Bring `m` up to date with the run (the view's side; never touches the tick).
    pub fn pump(&mut self, c: &Controls, m: &mut ViewModel) {
        if let Some(t) = c.telemetry.latest_after(self.seen) {
            self.seen = t.seq;
            m.ingest_tick(&t);
        }
        for e in c.telemetry.drain_events() {
            m.ingest_event(&e);
        }
        m.script_at = c.telemetry.script_at();
        m.prompt = c.telemetry.prompt();
        m.events_dropped = c.telemetry.events_dropped();
        m.recorder_dropped = c.telemetry.recorder_dropped();
        // the header's setup and backend as soon as the run publishes them, then the
        // margin at its rate
        if m.info.backend.is_empty() || self.last_margin.elapsed().as_secs_f64() >= MARGIN_S {
            if let Some(cfg) = c.telemetry.config() {
                m.adopt_config(&cfg);
                m.margin = live_margin(&cfg, m);
            }
            self.last_margin = Instant::now();
        }
        if self.last_stat.elapsed().as_secs_f64() >= 0.5 {
            m.recording_bytes = c
                .recording
                .as_ref()
                .and_then(|p| std::fs::metadata(p).ok())
                .map(|md| md.len());
            self.last_stat = Instant::now();
        }
    }
}

/// The console beside the view (`emns repl --tui`): the pane's channels to the script
/// thread.
pub struct ConsoleLink {
    /// Inputs to the script thread.
    pub inputs: Sender<Input>,
    /// Its results and prompts.
    pub from: Receiver<ToFront>,
    /// The session's cancel flag (Ctrl-C during a command).
    pub cancel: Arc<AtomicBool>,
    /// The language the pane edits (completion, whether an input is whole).
    pub language: Box<dyn Language + Send>,
    /// The history at the start (oldest first); the pane's history is put back here at the end.
    pub history: Arc<Mutex<Vec<String>>>,
}

/// The pane's share of a frame: the bottom third, at least 6 rows (the view keeps the rest).
pub fn split_for_console(area: Rect) -> (Rect, Rect) {
    let pane_h = (area.height / 3).max(6).min(area.height);
    let [view, pane] =
        Layout::vertical([Constraint::Min(0), Constraint::Length(pane_h)]).areas(area);
    (view, pane)
}

/// The console's side of a key: the pane edits; its actions go to the script thread or to
/// the run's flags. Returns whether the key was the pane's.
fn console_key(
    link: &ConsoleLink,
    pane: &mut ConsolePane,
    c: &Controls,
    m: &ViewModel,
    k: KeyEvent,
) -> bool {
    let ctrl_c = k.code == KeyCode::Char('c') && k.modifiers.contains(KeyModifiers::CONTROL);
    if k.code == KeyCode::Esc && (!pane.view_has_keys || m.dialog == Dialog::None) {
        pane.view_has_keys = !pane.view_has_keys;
        return true;
    }
    if pane.view_has_keys && !ctrl_c {
        return false;
    }
    let action = pane.on_key(k, link.language.as_ref(), m.prompt.is_some());
    act(link, c, action);
    true
}

/// Carry out what the pane asks.
fn act(link: &ConsoleLink, c: &Controls, action: Option<PaneAction>) {
    match action {
        Some(PaneAction::Send(i)) => {
            if matches!(i, Input::Line(_)) {
                link.cancel.store(false, Ordering::SeqCst);
            }
            let _ = link.inputs.send(i);
        }
        // the first Ctrl-C cancels the command; a second one ends the session
        Some(PaneAction::Cancel) if link.cancel.swap(true, Ordering::SeqCst) => {
            let _ = link.inputs.send(Input::Signal);
        }
        Some(PaneAction::Cancel) => {}
        Some(PaneAction::Confirm) => c.telemetry.confirm(),
        None => {}
    }
}

/// Run the live view until `controls.done` (the run has ended). The terminal is restored
/// when this returns, whatever the path.
pub fn run(info: RunInfo, c: Controls) -> Result<(), String> {
    run_with_console(info, c, None)
}

/// [`run`], with the console's pane under the view when `link` is given.
pub fn run_with_console(
    info: RunInfo,
    c: Controls,
    link: Option<ConsoleLink>,
) -> Result<(), String> {
    let mut guard = TerminalGuard::enter()?;
    let mut m = ViewModel::new(info);
    let mut feed = Feed::default();
    let mut pane = link.as_ref().map(|l| {
        ConsolePane::new(std::mem::take(
            &mut *l.history.lock().unwrap_or_else(|e| e.into_inner()),
        ))
    });
    let r = view_loop(
        &mut guard,
        &mut m,
        &mut feed,
        &c,
        link.as_ref(),
        pane.as_mut(),
    );
    if let (Some(l), Some(p)) = (&link, pane) {
        *l.history.lock().unwrap_or_else(|e| e.into_inner()) = p.history;
    }
    r
}

fn view_loop(
    guard: &mut TerminalGuard,
    m: &mut ViewModel,
    feed: &mut Feed,
    c: &Controls,
    link: Option<&ConsoleLink>,
    mut pane: Option<&mut ConsolePane>,
) -> Result<(), String> {
    loop {
        let frame_start = Instant::now();
        feed.pump(c, m);
        if let (Some(l), Some(p)) = (link, pane.as_deref_mut()) {
            for msg in l.from.try_iter() {
                let action = p.receive(msg);
                act(l, c, action);
            }
            p.now_s = m.sample().map(|s| s.t_s);
            p.release_prompt = m.prompt.clone();
            m.console = true;
        }
        guard
            .terminal
            .draw(|f| match pane.as_deref() {
                Some(p) => {
                    let (view, console) = split_for_console(f.area());
                    super::panels::draw_in(f, view, m);
                    super::console_pane::draw(f, console, p);
                }
                None => super::panels::draw(f, m),
            })
            .map_err(|e| format!("--tui: drawing failed: {e}"))?;
        if c.done.load(Ordering::Acquire) {
            return Ok(());
        }
        let budget = Duration::from_secs_f64(FRAME_S).saturating_sub(frame_start.elapsed());
        let deadline = Instant::now() + budget;
        loop {
            // never past the frame's deadline: a terminal that has gone away (a closed pty,
            // a dropped SSH session) can report input without end, and this loop then spun
            // forever without seeing `done`; bounded, every frame checks `done` and draws
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() || !event::poll(left).map_err(|e| format!("--tui: input: {e}"))? {
                break;
            }
            match event::read().map_err(|e| format!("--tui: input: {e}"))? {
                Event::Key(k) => {
                    if let (Some(l), Some(p)) = (link, pane.as_deref_mut()) {
                        if console_key(l, p, c, m, k) {
                            break; // echo the edit at once
                        }
                    }
                    if let Some(cmd) = on_key(m, k) {
                        apply(c, cmd);
                        // an abort or zero from the view ends the console's session too
                        if let (Some(l), Command::Abort | Command::Zero) = (link, cmd) {
                            let _ = l.inputs.send(Input::Abort);
                        }
                    }
                }
                Event::Resize(_, _) => break,
                _ => {}
            }
        }
    }
}

/// The view without a terminal (benchmarks): feed and draw into ratatui's `TestBackend`
/// (`cols`×`rows`) every frame until `done`; returns the frames drawn.
pub fn run_headless(info: RunInfo, c: Controls, cols: u16, rows: u16) -> Result<u64, String> {
    let mut term =
        Terminal::new(ratatui::backend::TestBackend::new(cols, rows)).map_err(|e| e.to_string())?;
    let mut m = ViewModel::new(info);
    let mut feed = Feed::default();
    let mut frames = 0;
    while !c.done.load(Ordering::Acquire) {
        let t0 = Instant::now();
        feed.pump(&c, &mut m);
        term.draw(|f| super::panels::draw(f, &m))
            .map_err(|e| e.to_string())?;
        frames += 1;
        std::thread::sleep(Duration::from_secs_f64(FRAME_S).saturating_sub(t0.elapsed()));
    }
    Ok(frames)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(c: KeyCode) -> KeyEvent {
        KeyEvent::new(c, KeyModifiers::NONE)
    }

    #[test]
    fn q_asks_once_and_y_aborts_n_continues() {
        let mut m = ViewModel::new(RunInfo::default());
        assert_eq!(on_key(&mut m, key(KeyCode::Char('q'))), None);
        assert_eq!(m.dialog, Dialog::ConfirmAbort);
        assert_eq!(on_key(&mut m, key(KeyCode::Char('n'))), None);
        assert_eq!(m.dialog, Dialog::None);
        on_key(&mut m, key(KeyCode::Esc));
        assert_eq!(
            on_key(&mut m, key(KeyCode::Char('y'))),
            Some(Command::Abort)
        );
    }

    #[test]
    fn space_pauses_and_resumes_z_zeroes_r_needs_a_prompt() {
        let mut m = ViewModel::new(RunInfo::default());
        assert_eq!(
            on_key(&mut m, key(KeyCode::Char(' '))),
            Some(Command::Pause(true))
        );
        assert_eq!(
            on_key(&mut m, key(KeyCode::Char(' '))),
            Some(Command::Pause(false))
        );
        assert_eq!(on_key(&mut m, key(KeyCode::Char('z'))), Some(Command::Zero));
        assert_eq!(on_key(&mut m, key(KeyCode::Char('r'))), None);
        m.prompt = Some("left".into());
        assert_eq!(
            on_key(&mut m, key(KeyCode::Char('r'))),
            Some(Command::Confirm)
        );
        let ctrl_c = KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL);
        assert_eq!(on_key(&mut m, ctrl_c), Some(Command::Abort));
    }

    #[test]
    fn the_abort_command_takes_the_ctrl_c_paths() {
        let c = Controls {
            telemetry: Arc::new(Telemetry::new()),
            abort: Arc::new(AtomicBool::new(false)),
            hard: Arc::new(AtomicBool::new(false)),
            done: Arc::new(AtomicBool::new(false)),
            recording: None,
        };
        apply(&c, Command::Abort);
        assert!(c.abort.load(Ordering::SeqCst) && !c.hard.load(Ordering::SeqCst));
        apply(&c, Command::Abort); // a second abort is the second Ctrl-C
        assert!(c.hard.load(Ordering::SeqCst));
        let c2 = Controls {
            abort: Arc::new(AtomicBool::new(false)),
            hard: Arc::new(AtomicBool::new(false)),
            ..c
        };
        apply(&c2, Command::Zero);
        assert!(c2.abort.load(Ordering::SeqCst) && c2.hard.load(Ordering::SeqCst));
    }

    #[test]
    fn the_live_margin_is_the_preflight_at_the_present_pose() {
        let setup = crate::config::setup::find_setup("octomag-2x3d").expect("bundled setup");
        let cfg = crate::runtime::telemetry::LiveConfig {
            model: setup.system.field.clone(),
            cfg: crate::runtime::controller::LoopConfig::new(
                crate::runtime::controller::RunParadigm::Torque,
                2,
            ),
            limits_a: setup.system.coils.iter().map(|c| c.max_current_a).collect(),
            backend: "simulated rig".into(),
            hardware: false,
            setup,
        };
        let mut m = ViewModel::new(RunInfo::default());
        m.adopt_config(&cfg);
        let mut t = crate::runtime::telemetry::LiveTick::default();
        t.sample.n_agents = 2;
        t.seq = 1;
        m.ingest_tick(&t);
        let live = live_margin(&cfg, &m).expect("a margin");
        let poses = crate::runtime::preflight::start_poses(&cfg.setup);
        let want = preflight(
            &cfg.setup,
            &cfg.model,
            &cfg.cfg,
            &cfg.limits_a,
            &poses,
            "start",
        )
        .expect("preflight");
        assert_eq!(live.who.len(), want.needs.len());
        for (l, w) in live.who.iter().zip(&want.needs) {
            assert_eq!(l.0, w.who.trim_end_matches(" (its share)"));
            assert!((l.1 - w.margin_a).abs() < 1e-9, "{} vs {}", l.1, w.margin_a);
        }
        assert!(live.who.iter().all(|w| w.1 > 0.0), "upright is feasible");
        assert_eq!(m.info.coils.len(), 8);
        assert_eq!(live.who[0].0, "left");
        assert_eq!(live.who[2].0, "left+right");
    }

    #[test]
    fn tab_cycles_the_focus() {
        let mut m = ViewModel::new(RunInfo {
            agents: vec!["a".into(), "b".into()],
            ..RunInfo::default()
        });
        on_key(&mut m, key(KeyCode::Tab));
        assert_eq!(m.focus, 1);
        on_key(&mut m, key(KeyCode::Tab));
        assert_eq!(m.focus, 0);
        on_key(&mut m, key(KeyCode::BackTab));
        assert_eq!(m.focus, 1);
    }
}
