//! The terminal live status view (ARCHITECTURE §2 `tui`): ratatui + crossterm. It touches the
//! runtime only through the [`Telemetry`](crate::runtime::telemetry::Telemetry) snapshot,
//! its event stream and its command flags; `emns view` feeds the same model from a
//! recording.
//!
//! - [`model`]: what is shown (pure data, built from ticks and events);
//! - [`panels`]: the widgets that draw it (tested on ratatui's `TestBackend`);
//! - [`live`]: the terminal, the keys and the render loop of a live run;
//! - [`console_pane`]: the console's scrollback and input line under the view
//!   (`emns repl --tui`);
//! - [`playback`]: a recording in the same view (`emns view`).

pub mod console_pane;
pub mod live;
pub mod model;
pub mod panels;
pub mod playback;
pub mod recording;

#[cfg(test)]
mod tests {
    use super::model::{fixture, Dialog};
    use ratatui::backend::TestBackend;
    use ratatui::Terminal;

    fn render(m: &super::model::ViewModel, w: u16, h: u16) -> String {
        let mut t = Terminal::new(TestBackend::new(w, h)).expect("test terminal");
        t.draw(|f| super::panels::draw(f, m)).expect("draw");
        let b = t.backend().buffer();
        let mut out = String::new();
        for y in 0..h {
            let mut line = String::new();
            for x in 0..w {
                line.push_str(b[(x, y)].symbol());
            }
            out.push_str(line.trim_end());
            out.push('\n');
        }
        out
    }

    #[test]
    fn the_80x24_view_shows_every_panel_with_units_and_limits() {
        let m = fixture();
        let s = render(&m, 80, 24);
        insta::assert_snapshot!("view_80x24", s);
        for needle in [
            "octomag_2x3d_circles.rhai:20",
            "safety normal",
            " left ",
            " right ",
            "margin +18.7 A coil3",
            "│ = limit 26 A",
            "SAT",
            "‖i‖₂",
            "one_step/scale",
            "period 5.000 ms",
            "jitter p99",
            "overruns 2",
            "tracking @ 6.0 s",
            "PASS",
            "q abort",
        ] {
            assert!(s.contains(needle), "missing {needle:?} in\n{s}");
        }
        for c in 0..8 {
            assert!(s.contains(&format!("coil{c} ")), "coil{c} missing\n{s}");
        }
    }

    #[test]
    fn the_160x48_view_adds_the_focused_agent_panel() {
        let mut m = fixture();
        m.focus = 1;
        let s = render(&m, 160, 48);
        insta::assert_snapshot!("view_160x48", s);
        assert!(s.contains("right (Tab: next agent)"), "{s}");
        assert!(s.contains("shadow two_step ‖i‖₂ 212.40 A"), "{s}");
        assert!(s.contains("circles.mcap 3.5 MB"), "{s}");
    }

    #[test]
    fn the_confirm_and_help_dialogs_and_the_release_prompt_are_drawn() {
        let mut m = fixture();
        m.dialog = Dialog::ConfirmAbort;
        let s = render(&m, 80, 24);
        assert!(s.contains("Abort the run?"), "{s}");
        m.dialog = Dialog::Help;
        let s = render(&m, 80, 24);
        assert!(s.contains("immediate zero"), "{s}");
        m.dialog = Dialog::None;
        m.prompt = Some("left".into());
        let s = render(&m, 80, 24);
        assert!(
            s.contains("release the pendulum of `left` now, then press r"),
            "{s}"
        );
    }

    #[test]
    fn a_safety_stop_and_a_trip_show_in_the_header_and_the_agent() {
        let mut m = fixture();
        let mut t = m.tick.expect("fixture tick");
        t.sample.safety_state = crate::runtime::sample::SafetyLevel::RampDown;
        t.sample.agents[0].active = false;
        t.seq += 1;
        m.ingest_tick(&t);
        m.ingest_event(&crate::runtime::sample::RunEvent {
            t_s: 21.0,
            kind: crate::runtime::sample::EventKind::Safety,
            text: "t = 21.000 s: agent left tripped at 26.1° — its currents are off".into(),
        });
        let s = render(&m, 80, 24);
        assert!(s.contains("safety ramp-down"), "{s}");
        assert!(s.contains("left  tripped"), "{s}");
        let s = render(&m, 160, 48);
        assert!(s.contains("last: t = 21.000 s: agent left tripped"), "{s}");
    }

    #[test]
    fn the_coils_say_which_current_is_which_and_show_none_where_none_is_measured() {
        let mut m = fixture();
        let s = render(&m, 80, 24);
        assert!(s.contains("coils: cmd A · m actual A"), "{s}");
        assert!(s.contains(" m+"), "{s}");
        let mut t = m.tick.expect("fixture tick");
        t.sample.currents_measured = false;
        t.seq += 1;
        m.ingest_tick(&t);
        let s = render(&m, 160, 48);
        assert!(s.contains("coils: cmd A · m not measured"), "{s}");
        assert!(s.contains(" m    — ") && !s.contains(" m+"), "{s}");
    }

    #[test]
    fn sparklines_follow_the_last_ten_seconds() {
        let m = fixture();
        let (bars, lo, hi) = super::panels::spark(&m, 0, 2, 40);
        assert_eq!(bars.len(), 40);
        // α of the left agent is a 1° circle
        assert!(
            (lo + 1.0).abs() < 0.05 && (hi - 1.0).abs() < 0.05,
            "{lo} {hi}"
        );
        assert!(bars.iter().all(|b| *b <= 8));
        assert!(bars.iter().filter(|b| **b > 0).count() >= 38);
    }
}
