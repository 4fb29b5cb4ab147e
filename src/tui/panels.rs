//! The panels of the live status view, drawn with ratatui's widgets from a [`ViewModel`]:
//! header, agents, coils, loop, script, footer, and the help and confirm dialogs.
//!
//! Layout: one screen from 80×24 up; at 80×24 every panel is there in compact form (one
//! line per coil, one sparkline row per angle), from 40 rows a detailed panel of the
//! focused agent is added. Units: degrees and mN·m on screen (SI inside), currents in A.

use super::model::{safety_word, Dialog, ViewModel, HISTORY_S};
use crate::runtime::sample::SafetyLevel;
use ratatui::layout::{Constraint, Direction, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{
    Bar, BarChart, BarGroup, Block, Borders, Clear, Paragraph, Sparkline, Wrap,
};
use ratatui::Frame;

/// Rows from which the focused agent gets its detailed panel.
pub const DETAIL_MIN_ROWS: u16 = 40;

const DIM: Style = Style::new().fg(Color::DarkGray);

fn title(t: &str) -> Block<'static> {
    Block::default()
        .borders(Borders::TOP)
        .border_style(DIM)
        .title(Span::styled(
            format!(" {t} "),
            Style::new().add_modifier(Modifier::BOLD),
        ))
}

fn deg(rad: f64) -> String {
    format!("{:+.2}°", rad.to_degrees())
}

/// The safety state's colour.
pub fn safety_style(state: SafetyLevel) -> Style {
    let c = match state {
        SafetyLevel::Normal => Color::Green,
        SafetyLevel::Holding => Color::Yellow,
        SafetyLevel::RampDown => Color::LightRed,
        SafetyLevel::Off => Color::Red,
    };
    Style::new().fg(c).add_modifier(Modifier::BOLD)
}

/// Draw the whole view on the whole frame.
pub fn draw(f: &mut Frame, m: &ViewModel) {
    draw_in(f, f.area(), m);
}

/// Draw the whole view into `area` (the rest of the frame is another's: the console pane).
pub fn draw_in(f: &mut Frame, area: Rect, m: &ViewModel) {
    let n_agents = m.info.agents.len().max(1) as u16;
    let detail = area.height >= DETAIL_MIN_ROWS;
    let coils_h = (m.info.coils.len() as u16 + 3).max(6);
    let agents_h = if area.height >= 30 { 9 } else { 7 };
    let rows = Layout::vertical([
        Constraint::Length(2),
        Constraint::Length(agents_h),
        Constraint::Length(if detail { 10 } else { 0 }),
        Constraint::Length(coils_h),
        Constraint::Min(3),
        Constraint::Length(1),
    ])
    .split(area);
    header(f, rows[0], m);
    let cols = Layout::horizontal(vec![
        Constraint::Ratio(1, n_agents as u32);
        n_agents as usize
    ])
    .split(rows[1]);
    for (k, r) in cols.iter().enumerate() {
        agent(f, *r, m, k);
    }
    if detail {
        agent_detail(f, rows[2], m, m.focus);
    }
    let mid =
        Layout::horizontal([Constraint::Percentage(58), Constraint::Percentage(42)]).split(rows[3]);
    coils(f, mid[0], m);
    loop_panel(f, mid[1], m);
    script(f, rows[4], m);
    footer(f, rows[5], m);
    match m.dialog {
        Dialog::None => {}
        Dialog::Help => help(f, area),
        Dialog::ConfirmAbort => confirm(f, area),
    }
}

/// Header: safety state (first, so it is never cut off), run time, the script's line;
/// then setup, backend, clock and the last safety event.
pub fn header(f: &mut Frame, r: Rect, m: &ViewModel) {
    let at = if m.script_at.is_empty() {
        m.info.script.clone()
    } else {
        m.script_at.clone()
    };
    let (t, state) = m
        .sample()
        .map_or((0.0, SafetyLevel::Normal), |s| (s.t_s, s.safety_state));
    let mut l1 = vec![
        Span::raw("safety "),
        Span::styled(safety_word(state), safety_style(state)),
        Span::raw(format!("  t = {t:.2} s  ")),
        Span::raw(at),
    ];
    if m.paused {
        l1.push(Span::styled(
            "  PAUSED",
            Style::new().fg(Color::Yellow).add_modifier(Modifier::BOLD),
        ));
    }
    if let Some(p) = &m.playback {
        l1.push(Span::styled(
            format!(
                "  {} ×{} at {:.2} s",
                if p.2 { "▶" } else { "paused" },
                p.1,
                p.0
            ),
            Style::new().fg(Color::Cyan),
        ));
    }
    // the clock before the backend, whose description is cut at its first comma (an
    // address list would push the clock and the last safety event off an 80-column line)
    let backend = m.info.backend.split(',').next().unwrap_or_default();
    let mut l2 = vec![
        Span::raw(m.info.setup.clone()),
        Span::styled(" · ", DIM),
        Span::raw(m.info.clock.clone()),
        Span::styled(" · ", DIM),
        Span::raw(backend.to_string()),
    ];
    match &m.last_safety {
        Some((_, text)) => {
            l2.push(Span::styled(" · last: ", DIM));
            l2.push(Span::raw(text.clone()));
        }
        None => l2.push(Span::styled(" · no safety events", DIM)),
    }
    f.render_widget(Paragraph::new(vec![Line::from(l1), Line::from(l2)]), r);
}

/// Resample the last [`HISTORY_S`] of one angle onto `width` columns, scaled to 0..=8
/// between the window's min and max; returns the bars and (min, max) in degrees.
pub fn spark(m: &ViewModel, k: usize, which: usize, width: usize) -> (Vec<u64>, f64, f64) {
    let Some(h) = m.history.get(k) else {
        return (Vec::new(), 0.0, 0.0);
    };
    let (Some(last), true) = (h.back(), width > 0) else {
        return (Vec::new(), 0.0, 0.0);
    };
    let t1 = last.0;
    let t0 = t1 - HISTORY_S;
    let mut cols: Vec<Option<f64>> = vec![None; width];
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (t, v) in h {
        let x = v[which].to_degrees();
        let c = (((t - t0) / HISTORY_S) * width as f64).floor();
        let c = (c.max(0.0) as usize).min(width - 1);
        cols[c] = Some(x);
        lo = lo.min(x);
        hi = hi.max(x);
    }
    let span = (hi - lo).max(1e-3);
    let bars = cols
        .iter()
        .map(|v| v.map_or(0, |x| 1 + ((x - lo) / span * 7.0).round() as u64))
        .collect();
    (bars, lo, hi)
}

fn sparkline_row(f: &mut Frame, r: Rect, m: &ViewModel, k: usize, pairs: &[(usize, &str)]) {
    let parts =
        Layout::horizontal(vec![Constraint::Ratio(1, pairs.len() as u32); pairs.len()]).split(r);
    for ((which, label), area) in pairs.iter().zip(parts.iter()) {
        let w = area.width.saturating_sub(3) as usize;
        let (bars, lo, hi) = spark(m, k, *which, w);
        let cells = Layout::horizontal([Constraint::Length(2), Constraint::Min(1)]).split(*area);
        f.render_widget(Paragraph::new(Span::styled(*label, DIM)), cells[0]);
        f.render_widget(
            Sparkline::default()
                .data(&bars)
                .max(8)
                .style(Style::new().fg(Color::Cyan)),
            cells[1],
        );
        let _ = (lo, hi);
    }
}

fn integrator_word(m: &ViewModel, on: bool) -> &'static str {
    let holding = m
        .sample()
        .is_some_and(|s| !s.controlling && s.safety_state != SafetyLevel::Normal);
    match (on, holding) {
        (false, _) => "off",
        (true, true) => "held",
        (true, false) => "on",
    }
}

fn task_unit(m: &ViewModel) -> (&'static str, f64) {
    if m.sample().is_some_and(|s| s.field_paradigm) {
        ("°", 180.0 / std::f64::consts::PI)
    } else {
        ("mN·m", 1e3)
    }
}

/// One agent's compact column.
pub fn agent(f: &mut Frame, r: Rect, m: &ViewModel, k: usize) {
    let name = m.info.agents.get(k).cloned().unwrap_or_default();
    let state = m.agent_state(k);
    let focused = k == m.focus;
    let st = match state {
        "active" => Style::new().fg(Color::Green),
        "tripped" => Style::new().fg(Color::Red).add_modifier(Modifier::BOLD),
        _ => Style::new().fg(Color::Yellow),
    };
    let mut t = vec![
        Span::styled(
            format!(" {name} "),
            if focused {
                Style::new().add_modifier(Modifier::BOLD | Modifier::REVERSED)
            } else {
                Style::new().add_modifier(Modifier::BOLD)
            },
        ),
        Span::styled(format!(" {state} "), st),
    ];
    let block = Block::default().borders(Borders::TOP).border_style(DIM);
    let inner = block.inner(r);
    let Some(s) = m.sample() else {
        f.render_widget(block.title(Line::from(t)), r);
        return;
    };
    let a = &s.agents[k.min(s.agents.len() - 1)];
    let int = integrator_word(m, a.integrator_on);
    t.push(Span::styled(format!(" ∫ {int} "), DIM));
    f.render_widget(block.title(Line::from(t)), r);
    let (unit, scale) = task_unit(m);
    let margin = m.margin.as_ref().and_then(|mg| {
        mg.who
            .iter()
            .find(|(w, _, _)| *w == name)
            .map(|(_, v, c)| (*v, *c))
    });
    let margin_span = match margin {
        Some((v, c)) => Span::styled(
            format!(
                "margin {v:+.1} A {}",
                m.info.coils.get(c).cloned().unwrap_or_default()
            ),
            if v < 0.0 {
                Style::new().fg(Color::Red).add_modifier(Modifier::BOLD)
            } else if v < 2.0 {
                Style::new().fg(Color::Yellow)
            } else {
                Style::new().fg(Color::Green)
            },
        ),
        None => Span::styled("margin —", DIM),
    };
    let e_a = a.setpoint[0] - a.meas_rad[0];
    let e_b = a.setpoint[1] - a.meas_rad[1];
    let lines = vec![
        Line::from(vec![
            Span::styled("φ ", DIM),
            Span::raw(deg(a.meas_rad[2])),
            Span::styled(" θ ", DIM),
            Span::raw(deg(a.meas_rad[3])),
            Span::raw(" "),
            margin_span,
        ]),
        Line::from(vec![
            Span::styled("α ", DIM),
            Span::raw(format!("{} → {}", deg(a.meas_rad[0]), deg(a.setpoint[0]))),
            Span::styled(" e ", DIM),
            Span::raw(deg(e_a)),
        ]),
        Line::from(vec![
            Span::styled("β ", DIM),
            Span::raw(format!("{} → {}", deg(a.meas_rad[1]), deg(a.setpoint[1]))),
            Span::styled(" e ", DIM),
            Span::raw(deg(e_b)),
        ]),
        Line::from(vec![
            Span::styled("∫ ", DIM),
            Span::raw(format!(
                "{:+.3} {:+.3} {unit}",
                a.integrator[0] * scale,
                a.integrator[1] * scale
            )),
        ]),
    ];
    let spark_rows = inner.height.saturating_sub(lines.len() as u16);
    let parts = Layout::vertical([
        Constraint::Length(lines.len() as u16),
        Constraint::Length(spark_rows),
    ])
    .split(inner);
    f.render_widget(Paragraph::new(lines), parts[0]);
    if spark_rows >= 2 {
        let half =
            Layout::vertical([Constraint::Ratio(1, 2), Constraint::Ratio(1, 2)]).split(parts[1]);
        sparkline_row(f, half[0], m, k, &[(0, "φ"), (1, "θ")]);
        sparkline_row(f, half[1], m, k, &[(2, "α"), (3, "β")]);
    } else if spark_rows == 1 {
        sparkline_row(f, parts[1], m, k, &[(0, "φ"), (1, "θ"), (2, "α"), (3, "β")]);
    }
}

/// The focused agent in detail (tall sparklines with their ranges, rates, outputs).
pub fn agent_detail(f: &mut Frame, r: Rect, m: &ViewModel, k: usize) {
    let name = m.info.agents.get(k).cloned().unwrap_or_default();
    let block = title(&format!("{name} (Tab: next agent) · last {HISTORY_S:.0} s"));
    let inner = block.inner(r);
    f.render_widget(block, r);
    let Some(s) = m.sample() else { return };
    let a = &s.agents[k.min(s.agents.len() - 1)];
    let (unit, scale) = task_unit(m);
    let rows = Layout::vertical([Constraint::Length(2), Constraint::Min(2)]).split(inner);
    f.render_widget(
        Paragraph::new(vec![
            Line::from(format!(
                "rates α' {:+.1} β' {:+.1} φ' {:+.1} θ' {:+.1} °/s   u {:+.3} {:+.3} {unit}",
                a.rate_rad_s[0].to_degrees(),
                a.rate_rad_s[1].to_degrees(),
                a.rate_rad_s[2].to_degrees(),
                a.rate_rad_s[3].to_degrees(),
                a.output[0] * scale,
                a.output[1] * scale
            )),
            Line::from(format!(
                "magnet ({:+.1}, {:+.1}, {:+.1}) mm   |b| {:.2} mT   lever {:.1} mm   m {:+.3} A·m²",
                a.magnet_m[0] * 1e3,
                a.magnet_m[1] * 1e3,
                a.magnet_m[2] * 1e3,
                1e3 * (a.field_t[0].powi(2) + a.field_t[1].powi(2) + a.field_t[2].powi(2)).sqrt(),
                a.lever_m * 1e3,
                a.moment_am2
            )),
        ]),
        rows[0],
    );
    let cols = Layout::horizontal(vec![Constraint::Ratio(1, 4); 4]).split(rows[1]);
    for (which, (label, area)) in ["φ", "θ", "α", "β"].iter().zip(cols.iter()).enumerate() {
        let w = area.width.saturating_sub(1) as usize;
        let (bars, lo, hi) = spark(m, k, which, w);
        let b = Block::default()
            .borders(Borders::TOP)
            .border_style(DIM)
            .title(format!("{label} {lo:+.2}…{hi:+.2}°"));
        f.render_widget(
            Sparkline::default()
                .block(b)
                .data(&bars)
                .max(8)
                .style(Style::new().fg(Color::Cyan)),
            *area,
        );
    }
}

/// Coil bars (ratatui's horizontal `BarChart`): |commanded| against the limit — the bar's
/// full length is the limit, marked `│` — with the signed command, the actual current (the
/// drivers' output, `m…`; `m —` where the backend measures none and the commands would only
/// repeat) and the I²t level beside it, saturation in red; then the allocation's norms and
/// strategy. The title says which number is which.
pub fn coils(f: &mut Frame, r: Rect, m: &ViewModel) {
    let lim = m
        .sample()
        .map(|s| {
            s.limits_a[..s.n_coils.max(1)]
                .iter()
                .cloned()
                .fold(0.0, f64::max)
        })
        .unwrap_or(0.0);
    let measured = m.sample().is_none_or(|s| s.currents_measured);
    let block = title(&format!(
        "coils: cmd A · m {} (│ = limit {lim:.0} A)",
        if measured { "actual A" } else { "not measured" }
    ));
    let inner = block.inner(r);
    f.render_widget(block, r);
    let Some(s) = m.sample() else { return };
    let t = m.tick.as_ref();
    let n = s.n_coils as u16;
    let rows = Layout::vertical([Constraint::Length(n), Constraint::Min(1)]).split(inner);
    let cols = Layout::horizontal([
        Constraint::Min(10),
        Constraint::Length(1),
        Constraint::Length(29),
    ])
    .split(rows[0]);
    let bars: Vec<Bar> = (0..s.n_coils)
        .map(|c| {
            let name = m
                .info
                .coils
                .get(c)
                .cloned()
                .unwrap_or_else(|| format!("{c}"));
            let limit = s.limits_a[c].max(1e-9);
            // milliamps of the limit's fraction: every bar on the same scale, its limit
            let v = (1000.0 * (s.cmd_a[c].abs() / limit).min(1.0)).round() as u64;
            Bar::default()
                .value(v)
                .text_value(String::new())
                .label(Line::from(name))
                .style(coil_style(s.saturated[c], v as f64 / 1000.0))
        })
        .collect();
    f.render_widget(
        BarChart::default()
            .direction(Direction::Horizontal)
            .bar_width(1)
            .bar_gap(0)
            .max(1000)
            .data(BarGroup::default().bars(&bars)),
        cols[0],
    );
    let marks: Vec<Line> = (0..n).map(|_| Line::from(Span::styled("│", DIM))).collect();
    f.render_widget(Paragraph::new(marks), cols[1]);
    let text: Vec<Line> = (0..s.n_coils)
        .map(|c| {
            let sat = s.saturated[c];
            let ratio = s.cmd_a[c].abs() / s.limits_a[c].max(1e-9);
            let thermal = t.map_or(0.0, |t| t.thermal[c]);
            Line::from(vec![
                Span::styled(format!("{:+6.2} A", s.cmd_a[c]), coil_style(sat, ratio)),
                Span::styled(
                    if s.currents_measured {
                        format!(" m{:+6.2}", s.meas_a[c])
                    } else {
                        " m    — ".to_string()
                    },
                    DIM,
                ),
                Span::raw(if thermal.is_finite() {
                    format!(" I²t{:3.0}%", 100.0 * thermal)
                } else {
                    " I²t  —".to_string() // a recording keeps only the highest level
                }),
                Span::styled(
                    if sat { " SAT" } else { "" },
                    Style::new().fg(Color::Red).add_modifier(Modifier::BOLD),
                ),
            ])
        })
        .collect();
    f.render_widget(Paragraph::new(text), cols[2]);
    let norms = Line::from(format!(
        "‖i‖₂ {:.2} A  ‖i‖∞ {:.2} A  κ {:.1}",
        s.norm2_a, s.norm_inf_a, s.condition
    ));
    let mut more = vec![Span::styled(
        format!("{}/{}  ", s.strategy, s.policy),
        Style::new().fg(Color::Cyan),
    )];
    if !s.shadow.is_empty() {
        more.push(Span::raw(format!(
            "shadow {} ‖i‖₂ {:.2} A  ",
            s.shadow, s.shadow_norm2_a
        )));
    }
    // the run's task (all agents stacked), after the per-agent shares
    if let Some((who, v, _)) = m.margin.as_ref().and_then(|g| g.who.last()) {
        if who.contains('+') {
            more.push(Span::raw(format!("margin all {v:+.1} A  ")));
        }
    }
    if s.infeasible {
        more.push(Span::styled(
            "INFEASIBLE",
            Style::new().fg(Color::Red).add_modifier(Modifier::BOLD),
        ));
    }
    f.render_widget(Paragraph::new(vec![norms, Line::from(more)]), rows[1]);
}

fn coil_style(saturated: bool, ratio: f64) -> Style {
    if saturated {
        Style::new().fg(Color::Red).add_modifier(Modifier::BOLD)
    } else if ratio > 0.8 {
        Style::new().fg(Color::Yellow)
    } else {
        Style::new().fg(Color::Green)
    }
}

fn human_bytes(b: u64) -> String {
    if b >= 1 << 30 {
        format!("{:.2} GB", b as f64 / 1e9)
    } else if b >= 1 << 20 {
        format!("{:.1} MB", b as f64 / 1e6)
    } else {
        format!("{:.0} kB", b as f64 / 1e3)
    }
}

/// Loop: period, jitter p99 (last second), overruns, capture age, recorder.
pub fn loop_panel(f: &mut Frame, r: Rect, m: &ViewModel) {
    let block = title("loop");
    let inner = block.inner(r);
    f.render_widget(block, r);
    let Some(t) = m.tick.as_ref() else { return };
    let s = &t.sample;
    let p99 = t.jitter_p99_s();
    let age = if s.latency_s.is_finite() {
        format!("{:.1} ms", 1e3 * s.latency_s)
    } else {
        "— (simulated)".into()
    };
    let rec = match (&m.info.recording, m.recording_bytes) {
        (Some(p), Some(b)) => format!("{p} {}", human_bytes(b)),
        (Some(p), None) => p.clone(),
        (None, _) => "not recording".into(),
    };
    let jitter_style = if p99 > 0.5 * s.period_s.max(1e-9) {
        Style::new().fg(Color::Red)
    } else {
        Style::new()
    };
    let lines = vec![
        Line::from(vec![
            Span::raw(format!("period {:.3} ms  ", 1e3 * s.period_s)),
            Span::styled(format!("jitter p99 {:.0} µs", 1e6 * p99), jitter_style),
        ]),
        Line::from(format!("overruns {}  tick {}", t.overruns, s.tick)),
        Line::from(format!("capture→command {age}")),
        Line::from(format!(
            "recorder: {} dropped{}",
            m.recorder_dropped,
            if m.events_dropped > 0 {
                format!(" · view missed {} events", m.events_dropped)
            } else {
                String::new()
            }
        )),
        Line::from(Span::styled(rec, DIM)),
    ];
    f.render_widget(Paragraph::new(lines).wrap(Wrap { trim: true }), inner);
}

/// Script: where it is, the last marks, expectations, the log tail.
pub fn script(f: &mut Frame, r: Rect, m: &ViewModel) {
    let passed = m.expects.iter().filter(|e| e.0).count();
    let failed = m.expects.len() - passed;
    let block = title(&format!(
        "script · expectations {passed} passed, {failed} failed"
    ));
    let inner = block.inner(r);
    f.render_widget(block, r);
    let mut lines: Vec<Line> = Vec::new();
    let marks: Vec<String> = m
        .marks
        .iter()
        .rev()
        .take(4)
        .map(|(t, l)| format!("{l} @ {t:.1} s"))
        .collect();
    lines.push(Line::from(vec![
        Span::styled("marks ", DIM),
        Span::raw(if marks.is_empty() {
            "—".into()
        } else {
            marks.join(" · ")
        }),
    ]));
    for (ok, text) in m.expects.iter().rev().take(3).rev() {
        lines.push(Line::from(vec![
            Span::styled(
                if *ok { "PASS " } else { "FAIL " },
                Style::new()
                    .fg(if *ok { Color::Green } else { Color::Red })
                    .add_modifier(Modifier::BOLD),
            ),
            Span::raw(text.clone()),
        ]));
    }
    let room = (inner.height as usize).saturating_sub(lines.len());
    let tail: Vec<Line> = m
        .log
        .iter()
        .rev()
        .take(room)
        .rev()
        .map(|l| Line::from(l.clone()))
        .collect();
    lines.extend(tail);
    f.render_widget(Paragraph::new(lines), inner);
}

/// Footer: the keys (or the open operator prompt).
pub fn footer(f: &mut Frame, r: Rect, m: &ViewModel) {
    let line = if let Some(agent) = &m.prompt {
        Line::from(vec![Span::styled(
            if m.console {
                format!(" release the pendulum of `{agent}` now, then press Enter (or Esc, r) ")
            } else {
                format!(" release the pendulum of `{agent}` now, then press r ")
            },
            Style::new()
                .fg(Color::Black)
                .bg(Color::Yellow)
                .add_modifier(Modifier::BOLD),
        )])
    } else {
        let keys = if m.playback.is_some() {
            "q quit · space play/pause · ←/→ seek 1 s · +/- speed · Tab agent · ? help"
        } else {
            "q abort · space pause · r release · z zero · Tab agent · ? help"
        };
        let mut v = vec![Span::styled(
            keys,
            Style::new().add_modifier(Modifier::REVERSED),
        )];
        if !m.status.is_empty() {
            v.push(Span::raw(format!("  {}", m.status)));
        }
        Line::from(v)
    };
    f.render_widget(Paragraph::new(line), r);
}

fn centered(area: Rect, w: u16, h: u16) -> Rect {
    let w = w.min(area.width);
    let h = h.min(area.height);
    Rect {
        x: area.x + (area.width - w) / 2,
        y: area.y + (area.height - h) / 2,
        width: w,
        height: h,
    }
}

fn help(f: &mut Frame, area: Rect) {
    let r = centered(area, 64, 14);
    f.render_widget(Clear, r);
    let text = vec![
        Line::from("q / Esc   controlled abort (ramp down, as Ctrl-C); asks once"),
        Line::from("z         immediate zero (as a second Ctrl-C)"),
        Line::from("space     pause / resume the setpoint schedules"),
        Line::from("          (the agents keep balancing at their setpoints)"),
        Line::from("r         confirm the operator release prompt"),
        Line::from("Tab, ←/→  focus an agent (detailed panel from 40 rows)"),
        Line::from("Ctrl-C    as without the view: abort, twice: zero"),
        Line::from("?         this help (any key closes it)"),
        Line::from(""),
        Line::from("emns view: space play/pause, ←/→ seek, +/- speed, q quit"),
    ];
    f.render_widget(
        Paragraph::new(text).block(Block::bordered().title(" keys ")),
        r,
    );
}

fn confirm(f: &mut Frame, area: Rect) {
    let r = centered(area, 52, 5);
    f.render_widget(Clear, r);
    f.render_widget(
        Paragraph::new(vec![
            Line::from("Abort the run? The coils ramp down to zero."),
            Line::from(Span::styled(
                "y / q: abort    n / Esc: continue",
                Style::new().add_modifier(Modifier::BOLD),
            )),
        ])
        .block(
            Block::bordered()
                .border_style(Style::new().fg(Color::Red))
                .title(" abort "),
        ),
        r,
    );
}
