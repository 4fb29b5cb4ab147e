//! `emns view LOG.mcap`: play a recording back in the live status view (read by
//! [`crate::tui::recording::load`]); `--at S --print` prints the view at one time as text
//! instead (no terminal needed), `--png` renders it.

use super::window::WindowArgs;
use super::CliError;
use crate::tui::playback::Playback;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct ViewArgs {
    /// The recording (or the files of a split recording).
    #[arg(required = true)]
    log: Vec<PathBuf>,
    #[command(flatten)]
    window: WindowArgs,
    /// Start (or, with --print, show) at this run time (s).
    #[arg(long, value_name = "S")]
    at: Option<f64>,
    /// Playback speed (× real time).
    #[arg(long, value_name = "F", default_value_t = 1.0)]
    speed: f64,
    /// Print the view at --at as text (COLSxROWS, default 100x30) and exit.
    #[arg(long, value_name = "COLSxROWS", num_args = 0..=1, default_missing_value = "100x30")]
    print: Option<String>,
    /// Render the view at --at into a PNG (the size of --print, default 100x30) and exit.
    #[arg(long, value_name = "OUT.png")]
    png: Option<PathBuf>,
    /// Play the recording to Foxglove instead of the terminal: a WebSocket server on PORT
    /// (loopback) or ADDR:PORT with play, pause, seek and speed from the app's playback bar
    /// (paused at the start; --speed sets the first speed). Ctrl-C ends.
    #[arg(long, value_name = "[ADDR:]PORT")]
    foxglove: Option<String>,
    /// With --foxglove: start playing at once, and end at the recording's end.
    #[arg(long, requires = "foxglove")]
    autoplay: bool,
}

fn render_buffer(p: &Playback, t: f64, size: &str) -> Result<ratatui::buffer::Buffer, CliError> {
    let (w, h) = size
        .split_once('x')
        .and_then(|(w, h)| Some((w.parse::<u16>().ok()?, h.parse::<u16>().ok()?)))
        .filter(|(w, h)| *w >= 40 && *h >= 12 && *w <= 500 && *h <= 200)
        .ok_or_else(|| CliError::input(format!("--print {size}: write COLSxROWS, e.g. 100x30")))?;
    let mut m = p.model_at(t);
    m.playback = Some((t, 1.0, false));
    let mut term = ratatui::Terminal::new(ratatui::backend::TestBackend::new(w, h))
        .map_err(|e| CliError::input(e.to_string()))?;
    term.draw(|f| crate::tui::panels::draw(f, &m))
        .map_err(|e| CliError::input(e.to_string()))?;
    Ok(term.backend().buffer().clone())
}

pub fn run(a: ViewArgs) -> Result<(), CliError> {
    if !(a.speed.is_finite() && a.speed > 0.0) {
        return Err(CliError::input(format!(
            "--speed {}: a positive factor",
            a.speed
        )));
    }
    let log = a.window.open(&a.log)?;
    if let Some(addr) = &a.foxglove {
        let (stop, _) = super::interrupt::install_ctrl_c();
        let sum =
            crate::record::playback::serve(&log, addr, a.speed, a.autoplay, a.autoplay, &stop)
                .map_err(CliError::input)?;
        println!(
            "foxglove: {} — {} messages played, {} seek(s)",
            log.name(),
            sum.published,
            sum.seeks
        );
        return Ok(());
    }
    let p = crate::tui::recording::load(&log).map_err(|e| CliError::input(e.to_string()))?;
    if p.frames.is_empty() {
        return Err(CliError::input(format!(
            "{}: no ticks to show (the recording has no per-tick channels in this window)",
            log.name()
        )));
    }
    let (t0, t1) = p.span_s();
    let at = a.at.unwrap_or(t0);
    if !(at.is_finite()) {
        return Err(CliError::input("--at: a run time in s"));
    }
    if a.print.is_some() || a.png.is_some() {
        let size = a.print.as_deref().unwrap_or("100x30");
        let b = render_buffer(&p, at.clamp(t0, t1), size)?;
        if let Some(out) = &a.png {
            crate::figure::terminal::buffer_png(&b, out)?;
            println!(
                "{}: the view at t = {:.2} s",
                out.display(),
                at.clamp(t0, t1)
            );
        }
        if a.print.is_some() {
            print!("{}", crate::figure::terminal::buffer_text(&b));
        }
        return Ok(());
    }
    super::tui_run::check_terminal("emns view")?;
    crate::tui::playback::run(&p, at, a.speed).map_err(CliError::input)
}
