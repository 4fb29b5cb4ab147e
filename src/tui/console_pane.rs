//! The console pane of the live view (`emns repl --tui`): the view's bottom rows hold the
//! console's scrollback (commands and their results) and its input line, so the live view
//! and the prompt share one terminal. The pane edits text only: completion, `:help` and
//! evaluation are the script thread's (`script::prompt`, `script::console`); it sends
//! [`Input`]s and shows the [`ToFront`]s it receives.
//!
//! Keys ([`ConsolePane::on_key`] is pure, so the mapping is tested without a terminal):
//! printable characters edit the line (Left/Right, Home/End, Ctrl-A/E/U/K/W, Backspace,
//! Delete), Up/Down walk the history, Tab completes, Enter submits when the brackets are
//! closed (else the input continues on the next line), PageUp/PageDown scroll. Ctrl-C
//! clears the line, or while a command runs cancels it; Ctrl-D on an empty line ends the
//! session. Esc gives the keys to the view (abort, zero, pause, release, focus) and back.
//! While a command runs, what is entered is queued and goes out in order at the next
//! prompts (type-ahead, a paste); Enter on an empty line then confirms an open operator
//! release prompt (as the plain console's operator prompt does).

use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyEventKind, KeyModifiers};
use ratatui::layout::{Position, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Paragraph};
use ratatui::Frame;
use std::collections::VecDeque;

/// Lines of scrollback kept.
pub const SCROLLBACK_LINES: usize = 2000;

/// From a console's front end to the script thread.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Input {
    /// An input (a command, or a `:` console command), complete (brackets closed).
    Line(String),
    /// Ctrl-C at the prompt.
    Cleared,
    /// Ctrl-D, `:quit` of the front end, or the terminal went away.
    End,
    /// SIGTERM, SIGHUP, or a second Ctrl-C during a command.
    Signal,
    /// The operator aborted (q) or zeroed (z) the run from the live view.
    Abort,
}

/// From the script thread to a console's front end.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ToFront {
    /// Text to show (a result, an error, help), one or more lines.
    Say(String),
    /// Ready for the next input; the prompt to show (`emns 12.30 s> `).
    Prompt(String),
}

/// What the pane asks of the language it edits.
pub trait Language {
    /// Whether `src` is a whole input (no bracket, block comment or backtick string open).
    fn is_complete(&self, src: &str) -> bool;
    /// Completion at byte `pos` of `line`: where the word starts and its candidates
    /// (sorted, distinct).
    fn complete(&self, line: &str, pos: usize) -> (usize, Vec<String>);
}

/// The longest common prefix of `candidates` (what Tab inserts when several match).
pub fn common_prefix(candidates: &[String]) -> &str {
    let Some(first) = candidates.first() else {
        return "";
    };
    let mut n = first.len();
    for c in &candidates[1..] {
        n = n.min(
            first
                .char_indices()
                .zip(c.chars())
                .find(|((_, a), b)| a != b)
                .map_or(first.len().min(c.len()), |((i, _), _)| i),
        );
    }
    &first[..n]
}

/// What a key asks of the pane's owner (the view's loop).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PaneAction {
    /// Send this to the script thread.
    Send(Input),
    /// Cancel the running command (Ctrl-C while it runs).
    Cancel,
    /// Confirm the open operator release prompt (Enter while a command runs).
    Confirm,
}

/// The pane's state: scrollback, the line being edited, history, who has the keys.
#[derive(Debug, Default)]
pub struct ConsolePane {
    /// Scrollback, oldest first.
    pub lines: VecDeque<String>,
    /// The line being edited.
    pub input: String,
    /// Cursor: a byte offset into `input`, on a character boundary.
    pub cursor: usize,
    /// The earlier lines of a multi-line input (brackets still open).
    pub pending: String,
    /// Accepted inputs, oldest first (loaded from and saved to the history file).
    pub history: Vec<String>,
    hist_at: Option<usize>,
    /// The prompt when the script thread waits for input; `None` while a command runs.
    pub prompt: Option<String>,
    /// Lines scrolled up from the bottom.
    pub scroll: usize,
    /// The view has the keys (Esc toggles).
    pub view_has_keys: bool,
    /// Inputs entered while a command ran, sent in order at the next prompts (type-ahead, a
    /// paste of several lines).
    pub queued: VecDeque<String>,
    /// The agent of an open operator release prompt, as the view last saw it.
    pub release_prompt: Option<String>,
    /// The run's time as the view last saw it (s): the prompt shows it, as time runs on
    /// between commands beside a view.
    pub now_s: Option<f64>,
}

fn ctrl(k: &KeyEvent, c: char) -> bool {
    k.code == KeyCode::Char(c) && k.modifiers.contains(KeyModifiers::CONTROL)
}

impl ConsolePane {
    /// A pane with the given history (oldest first).
    pub fn new(history: Vec<String>) -> ConsolePane {
        ConsolePane {
            history,
            ..ConsolePane::default()
        }
    }

    /// Add text to the scrollback (each of its lines).
    pub fn say(&mut self, text: &str) {
        for l in text.lines() {
            self.lines.push_back(l.to_string());
        }
        if text.is_empty() {
            self.lines.push_back(String::new());
        }
        while self.lines.len() > SCROLLBACK_LINES {
            self.lines.pop_front();
        }
        self.scroll = 0;
    }

    /// Take a message of the script thread; at a prompt, the next queued input goes out.
    pub fn receive(&mut self, m: ToFront) -> Option<PaneAction> {
        match m {
            ToFront::Say(t) => self.say(&t),
            ToFront::Prompt(p) => {
                if let Some(next) = self.queued.pop_front() {
                    self.say(&format!("{p}{next}"));
                    return Some(PaneAction::Send(Input::Line(next)));
                }
                self.prompt = Some(p);
            }
        }
        None
    }

    /// Whether a command is being evaluated.
    pub fn busy(&self) -> bool {
        self.prompt.is_none()
    }

    fn prompt_text(&self) -> String {
        match &self.prompt {
            None if self.release_prompt.is_some() && self.input.is_empty() => format!(
                "(release the pendulum of `{}` now, then press Enter) ",
                self.release_prompt.as_deref().unwrap_or_default()
            ),
            None => "(running — Ctrl-C cancels) ".into(),
            Some(_) if !self.pending.is_empty() => "...> ".into(),
            Some(_) if self.now_s.is_some() => {
                format!("emns {:.2} s> ", self.now_s.unwrap_or_default())
            }
            Some(p) => p.clone(),
        }
    }

    fn set_input(&mut self, s: String) {
        self.input = s;
        self.cursor = self.input.len();
    }

    fn prev_boundary(&self) -> usize {
        self.input[..self.cursor]
            .char_indices()
            .next_back()
            .map_or(0, |(i, _)| i)
    }

    fn next_boundary(&self) -> usize {
        self.input[self.cursor..]
            .chars()
            .next()
            .map_or(self.cursor, |c| self.cursor + c.len_utf8())
    }

    /// Map a key (the pane has the keys) to an edit and an action, if any; `release_open`:
    /// an operator release prompt is open.
    pub fn on_key(
        &mut self,
        k: KeyEvent,
        lang: &dyn Language,
        release_open: bool,
    ) -> Option<PaneAction> {
        if k.kind == KeyEventKind::Release {
            return None;
        }
        if ctrl(&k, 'c') {
            if self.busy() {
                if !self.queued.is_empty() {
                    self.say(&format!(
                        "(Ctrl-C: {} queued input(s) dropped)",
                        self.queued.len()
                    ));
                    self.queued.clear();
                }
                return Some(PaneAction::Cancel);
            }
            self.input.clear();
            self.pending.clear();
            self.cursor = 0;
            self.hist_at = None;
            self.say("^C (Ctrl-C clears the line; Ctrl-D or :quit ends the session)");
            return None;
        }
        if ctrl(&k, 'd') {
            if self.input.is_empty() && self.pending.is_empty() && !self.busy() {
                self.prompt = None;
                return Some(PaneAction::Send(Input::End));
            }
            if self.cursor < self.input.len() {
                let n = self.next_boundary();
                self.input.replace_range(self.cursor..n, "");
            }
            return None;
        }
        if ctrl(&k, 'a') {
            self.cursor = 0;
            return None;
        }
        if ctrl(&k, 'e') {
            self.cursor = self.input.len();
            return None;
        }
        if ctrl(&k, 'u') {
            self.input.replace_range(..self.cursor, "");
            self.cursor = 0;
            return None;
        }
        if ctrl(&k, 'k') {
            self.input.truncate(self.cursor);
            return None;
        }
        if ctrl(&k, 'w') {
            let head = self.input[..self.cursor].trim_end();
            let start = head
                .char_indices()
                .rev()
                .find(|(_, c)| !(c.is_alphanumeric() || *c == '_'))
                .map_or(0, |(i, c)| i + c.len_utf8());
            self.input.replace_range(start..self.cursor, "");
            self.cursor = start;
            return None;
        }
        match k.code {
            KeyCode::Enter => return self.enter(lang, release_open),
            KeyCode::Tab => self.complete(lang),
            KeyCode::Backspace if self.cursor > 0 => {
                let p = self.prev_boundary();
                self.input.replace_range(p..self.cursor, "");
                self.cursor = p;
            }
            KeyCode::Delete if self.cursor < self.input.len() => {
                let n = self.next_boundary();
                self.input.replace_range(self.cursor..n, "");
            }
            KeyCode::Left => self.cursor = self.prev_boundary(),
            KeyCode::Right => self.cursor = self.next_boundary(),
            KeyCode::Home => self.cursor = 0,
            KeyCode::End => self.cursor = self.input.len(),
            KeyCode::Up => self.walk_history(-1),
            KeyCode::Down => self.walk_history(1),
            KeyCode::PageUp => {
                self.scroll = (self.scroll + 5).min(self.lines.len().saturating_sub(1))
            }
            KeyCode::PageDown => self.scroll = self.scroll.saturating_sub(5),
            KeyCode::Char(c)
                if !k.modifiers.contains(KeyModifiers::CONTROL)
                    && !k.modifiers.contains(KeyModifiers::ALT) =>
            {
                self.input.insert(self.cursor, c);
                self.cursor += c.len_utf8();
            }
            _ => {}
        }
        None
    }

    fn enter(&mut self, lang: &dyn Language, release_open: bool) -> Option<PaneAction> {
        let busy = self.busy();
        if busy && release_open && self.input.is_empty() && self.pending.is_empty() {
            return Some(PaneAction::Confirm);
        }
        let shown = if busy {
            format!("(queued) {}", self.input)
        } else {
            format!("{}{}", self.prompt_text(), self.input)
        };
        if !busy {
            self.say(&shown);
        }
        let whole = format!("{}{}", self.pending, self.input);
        self.input.clear();
        self.cursor = 0;
        self.hist_at = None;
        if !lang.is_complete(&whole) {
            if busy {
                self.say(&shown);
            }
            self.pending = whole + "\n";
            return None;
        }
        self.pending.clear();
        if !whole.trim().is_empty() && self.history.last() != Some(&whole) {
            self.history.push(whole.clone());
        }
        if busy {
            // echoed with the prompt of its turn when it goes out
            self.queued.push_back(whole);
            self.say(&shown);
            return None;
        }
        self.prompt = None;
        Some(PaneAction::Send(Input::Line(whole)))
    }

    fn complete(&mut self, lang: &dyn Language) {
        let (start, cands) = lang.complete(&self.input, self.cursor);
        let word_end = self.cursor;
        let insert = match cands.len() {
            0 => return,
            1 => cands[0].clone(),
            _ => {
                self.say(&cands.join("  "));
                common_prefix(&cands).to_string()
            }
        };
        if insert.len() >= word_end - start {
            self.input.replace_range(start..word_end, &insert);
            self.cursor = start + insert.len();
        }
    }

    fn walk_history(&mut self, step: i64) {
        if self.history.is_empty() {
            return;
        }
        let last = self.history.len() as i64 - 1;
        let at = match (self.hist_at, step < 0) {
            (None, true) => last,
            (None, false) => return,
            (Some(i), _) => i as i64 + step,
        };
        if at > last {
            self.hist_at = None;
            self.set_input(String::new());
        } else {
            let at = at.max(0) as usize;
            self.hist_at = Some(at);
            self.set_input(self.history[at].clone());
        }
    }
}

/// Draw the pane into `r`: a titled rule, the scrollback, the input line (with the cursor
/// when the pane has the keys).
pub fn draw(f: &mut Frame, r: Rect, p: &ConsolePane) {
    let title = if p.view_has_keys {
        " console · the VIEW has the keys (q abort, z zero, space pause, r release) — Esc: back to the prompt "
    } else {
        " console · :help, Tab completes, Ctrl-D ends — Esc: keys to the view "
    };
    let block = Block::default()
        .borders(Borders::TOP)
        .border_style(Style::new().fg(if p.view_has_keys {
            Color::Yellow
        } else {
            Color::Cyan
        }))
        .title(Span::styled(
            title,
            Style::new().add_modifier(Modifier::BOLD),
        ));
    let inner = block.inner(r);
    f.render_widget(block, r);
    if inner.height == 0 || inner.width == 0 {
        return;
    }
    let text_h = inner.height.saturating_sub(1) as usize;
    let end = p.lines.len().saturating_sub(p.scroll);
    let start = end.saturating_sub(text_h);
    let shown: Vec<Line> = p
        .lines
        .range(start..end)
        .map(|l| Line::raw(l.as_str()))
        .collect();
    f.render_widget(
        Paragraph::new(shown),
        Rect {
            height: text_h as u16,
            ..inner
        },
    );
    // the input line: the tail that keeps the cursor on screen
    let prompt = p.prompt_text();
    let width = inner.width as usize;
    let before: String = p.input[..p.cursor].to_string();
    let prompt_w = prompt.chars().count();
    let before_w = before.chars().count();
    let skip = (prompt_w + before_w + 1).saturating_sub(width);
    let full: String = format!("{prompt}{}", p.input);
    let visible: String = full.chars().skip(skip).take(width).collect();
    let y = inner.y + inner.height - 1;
    let style = if p.busy() {
        Style::new().fg(Color::DarkGray)
    } else {
        Style::new()
    };
    f.render_widget(
        Paragraph::new(Line::styled(visible, style)),
        Rect {
            y,
            height: 1,
            ..inner
        },
    );
    if !p.view_has_keys {
        let x = inner.x + (prompt_w + before_w - skip) as u16;
        f.set_cursor_position(Position::new(x.min(inner.x + inner.width - 1), y));
    }
    if p.scroll > 0 {
        let note = format!(" ↑ {} lines (PageDown) ", p.scroll);
        let w = note.chars().count() as u16;
        if w < inner.width {
            f.render_widget(
                Paragraph::new(Span::styled(note, Style::new().fg(Color::Yellow))),
                Rect {
                    x: inner.x + inner.width - w,
                    y: r.y,
                    width: w,
                    height: 1,
                },
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(c: KeyCode) -> KeyEvent {
        KeyEvent::new(c, KeyModifiers::NONE)
    }

    /// A language of braces and a fixed vocabulary (the real one is `script::prompt`'s,
    /// tested there and through `emns repl` in tmux).
    #[derive(Default)]
    struct Braces(Vec<String>);

    impl Language for Braces {
        fn is_complete(&self, src: &str) -> bool {
            src.matches('{').count() <= src.matches('}').count()
        }
        fn complete(&self, line: &str, pos: usize) -> (usize, Vec<String>) {
            let start = line[..pos]
                .rfind(|c: char| !c.is_alphanumeric())
                .map_or(0, |i| i + 1);
            let word = &line[start..pos];
            (
                start,
                self.0
                    .iter()
                    .filter(|w| w.starts_with(word))
                    .cloned()
                    .collect(),
            )
        }
    }

    fn typed(p: &mut ConsolePane, s: &str) {
        for c in s.chars() {
            p.on_key(key(KeyCode::Char(c)), &Braces::default(), false);
        }
    }

    fn ready() -> ConsolePane {
        let mut p = ConsolePane::new(vec!["wait(1.0)".into()]);
        p.receive(ToFront::Prompt("emns 0.00 s> ".into()));
        p
    }

    #[test]
    fn enter_sends_a_complete_line_and_continues_an_open_one() {
        let mut p = ready();
        let n = Braces::default();
        typed(&mut p, "fn f(x) {");
        assert_eq!(p.on_key(key(KeyCode::Enter), &n, false), None);
        assert_eq!(p.pending, "fn f(x) {\n");
        typed(&mut p, "x }");
        assert_eq!(
            p.on_key(key(KeyCode::Enter), &n, false),
            Some(PaneAction::Send(Input::Line("fn f(x) {\nx }".into())))
        );
        assert!(p.busy() && p.pending.is_empty() && p.input.is_empty());
        assert_eq!(p.history.last().map(String::as_str), Some("fn f(x) {\nx }"));
        assert!(p.lines.iter().any(|l| l == "emns 0.00 s> fn f(x) {"));
        assert!(p.lines.iter().any(|l| l == "...> x }"));
    }

    #[test]
    fn ctrl_c_clears_at_the_prompt_and_cancels_a_running_command() {
        let mut p = ready();
        let n = Braces::default();
        typed(&mut p, "wait(100.0)");
        let cc = KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL);
        assert_eq!(p.on_key(cc, &n, false), None);
        assert!(p.input.is_empty());
        typed(&mut p, "wait(100.0)");
        p.on_key(key(KeyCode::Enter), &n, false);
        assert_eq!(p.on_key(cc, &n, false), Some(PaneAction::Cancel));
        // Enter on an empty line while it runs confirms an open release prompt
        assert_eq!(
            p.on_key(key(KeyCode::Enter), &n, true),
            Some(PaneAction::Confirm)
        );
        p.receive(ToFront::Say("cancelled (Ctrl-C) — the run goes on".into()));
        assert_eq!(p.receive(ToFront::Prompt("emns 3.00 s> ".into())), None);
        assert!(!p.busy());
        let cd = KeyEvent::new(KeyCode::Char('d'), KeyModifiers::CONTROL);
        assert_eq!(p.on_key(cd, &n, false), Some(PaneAction::Send(Input::End)));
    }

    #[test]
    fn inputs_typed_while_a_command_runs_go_out_in_order_at_the_next_prompts() {
        let mut p = ready();
        let n = Braces::default();
        typed(&mut p, "wait(1.0)");
        assert!(matches!(
            p.on_key(key(KeyCode::Enter), &n, false),
            Some(PaneAction::Send(_))
        ));
        typed(&mut p, "let a = 1");
        assert_eq!(p.on_key(key(KeyCode::Enter), &n, false), None);
        typed(&mut p, "a + 1");
        assert_eq!(p.on_key(key(KeyCode::Enter), &n, false), None);
        assert_eq!(p.queued.len(), 2);
        assert_eq!(
            p.receive(ToFront::Prompt("emns 1.00 s> ".into())),
            Some(PaneAction::Send(Input::Line("let a = 1".into())))
        );
        assert!(p.busy());
        assert_eq!(
            p.receive(ToFront::Prompt("emns 1.00 s> ".into())),
            Some(PaneAction::Send(Input::Line("a + 1".into())))
        );
        assert_eq!(p.receive(ToFront::Prompt("emns 1.00 s> ".into())), None);
        assert!(!p.busy());
        assert!(p.lines.iter().any(|l| l == "emns 1.00 s> a + 1"));
        // Ctrl-C while one runs drops the queue with the command
        typed(&mut p, "wait(9.0)");
        p.on_key(key(KeyCode::Enter), &n, false);
        typed(&mut p, "wait(9.0)");
        p.on_key(key(KeyCode::Enter), &n, false);
        let cc = KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL);
        assert_eq!(p.on_key(cc, &n, false), Some(PaneAction::Cancel));
        assert!(p.queued.is_empty());
    }

    #[test]
    fn the_common_prefix_is_what_every_candidate_shares() {
        let c: Vec<String> = vec!["release::sequential".into(), "release::single".into()];
        assert_eq!(common_prefix(&c), "release::s");
        assert_eq!(common_prefix(&c[..1]), "release::sequential");
        assert_eq!(common_prefix(&[]), "");
        let d: Vec<String> = vec!["wait".into(), "w".into()];
        assert_eq!(common_prefix(&d), "w");
    }

    #[test]
    fn editing_keys_and_history() {
        let mut p = ready();
        let n = Braces::default();
        typed(&mut p, "wiat");
        p.on_key(key(KeyCode::Left), &n, false);
        p.on_key(key(KeyCode::Left), &n, false);
        p.on_key(key(KeyCode::Backspace), &n, false);
        typed(&mut p, "ai");
        p.on_key(key(KeyCode::Delete), &n, false);
        assert_eq!(p.input, "wait");
        assert_eq!(p.cursor, 3);
        p.on_key(key(KeyCode::End), &n, false);
        p.on_key(
            KeyEvent::new(KeyCode::Char('w'), KeyModifiers::CONTROL),
            &n,
            false,
        );
        assert_eq!(p.input, "");
        p.on_key(key(KeyCode::Up), &n, false);
        assert_eq!(p.input, "wait(1.0)");
        p.on_key(key(KeyCode::Down), &n, false);
        assert_eq!(p.input, "");
        typed(&mut p, "°é");
        p.on_key(key(KeyCode::Home), &n, false);
        typed(&mut p, "x");
        assert_eq!(p.input, "x°é");
    }

    #[test]
    fn tab_completes_one_or_lists_many() {
        let mut p = ready();
        let n = Braces(["rig", "wait", "warm_start"].map(String::from).into());
        typed(&mut p, "ri");
        p.on_key(key(KeyCode::Tab), &n, false);
        assert_eq!(p.input, "rig");
        p.set_input("w".into());
        p.on_key(key(KeyCode::Tab), &n, false);
        assert_eq!(p.input, "wa");
        assert_eq!(p.lines.back().map(String::as_str), Some("wait  warm_start"));
    }

    #[test]
    fn the_pane_draws_its_scrollback_and_prompt() {
        let mut p = ready();
        p.say("= 42");
        typed(&mut p, "rig().time()");
        let mut term =
            ratatui::Terminal::new(ratatui::backend::TestBackend::new(60, 6)).expect("backend");
        term.draw(|f| draw(f, f.area(), &p)).expect("draw");
        let buf = term.backend().buffer().clone();
        let text: Vec<String> = (0..6)
            .map(|y| (0..60).map(|x| buf[(x, y)].symbol().to_string()).collect())
            .collect();
        assert!(text[0].contains("console"), "{text:?}");
        assert!(text.iter().any(|l| l.starts_with("= 42")), "{text:?}");
        assert!(text[5].starts_with("emns 0.00 s> rig().time()"), "{text:?}");
    }
}
