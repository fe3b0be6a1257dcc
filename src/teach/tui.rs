//! The full-screen pendant (ratatui on crossterm). Keys are shown on the
//! screen. Where the terminal reports key release (the kitty keyboard
//! protocol), holding + or - jogs continuously at the speed's rate until
//! the key is let go; elsewhere each press (and each auto-repeat) jogs one
//! step. `:` opens a prompt taking the line-mode commands.

use std::io;
use std::time::{Duration, Instant};

use ratatui::crossterm::event::{
    self, Event, KeyCode, KeyEventKind, KeyModifiers, KeyboardEnhancementFlags, PopKeyboardEnhancementFlags,
    PushKeyboardEnhancementFlags,
};
use ratatui::crossterm::execute;
use ratatui::layout::{Constraint, Direction, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Paragraph, Wrap};
use ratatui::Frame;

use crate::exit;
use crate::kinematics::pose::fmt_num;

use super::{JogAxis, Mode, Pendant, State};

/// Step sizes (deg / mm) offered by `i`.
const STEPS: [f64; 4] = [0.1, 1.0, 5.0, 10.0];
/// Continuous jog rates at full speed for Cartesian axes.
const MM_PER_S: f64 = 100.0;
const DEG_PER_S: f64 = 30.0;
const TICK: Duration = Duration::from_millis(50);

struct Ui {
    /// Selected joint (JOINT) or axis 0..6 (X Y Z RX RY RZ).
    select: usize,
    step: usize,
    /// Entry cursor (0-based) in the selected array.
    entry: usize,
    message: String,
    prompt: Option<String>,
    /// Continuous jog in progress: direction.
    held: Option<f64>,
    continuous: bool,
    state: State,
}

impl Ui {
    fn axis(&self, mode: Mode) -> JogAxis {
        match mode {
            Mode::Joint => JogAxis::Joint(self.select),
            _ if self.select < 3 => JogAxis::Move(self.select),
            _ => JogAxis::Turn(self.select - 3),
        }
    }
}

/// Runs the full-screen pendant until `q`; returns the exit code.
pub fn run(p: &mut Pendant) -> io::Result<u8> {
    let mut terminal = ratatui::try_init()?;
    let continuous = matches!(ratatui::crossterm::terminal::supports_keyboard_enhancement(), Ok(true));
    if continuous {
        let _ = execute!(
            io::stdout(),
            PushKeyboardEnhancementFlags(
                KeyboardEnhancementFlags::REPORT_EVENT_TYPES | KeyboardEnhancementFlags::DISAMBIGUATE_ESCAPE_CODES
            )
        );
    }
    let state = p.state();
    let mut ui = Ui {
        select: 0,
        step: 1,
        entry: 0,
        message: format!(
            "teaching on {}; positions -> {}",
            p.bus_name().unwrap_or_else(|| "the model (no --port)".into()),
            p.positions_path().map_or("-".into(), |x| x.display().to_string())
        ),
        prompt: None,
        held: None,
        continuous,
        state,
    };
    let result = (|| -> io::Result<()> {
        let mut last = Instant::now();
        loop {
            terminal.draw(|f| draw(f, p, &ui))?;
            let timeout = if ui.held.is_some() { TICK } else { Duration::from_millis(250) };
            if event::poll(timeout)? {
                if let Event::Key(k) = event::read()? {
                    if k.kind == KeyEventKind::Release {
                        if matches!(k.code, KeyCode::Char('+' | '-' | '=')) {
                            ui.held = None;
                            ui.state = p.state();
                        }
                        continue;
                    }
                    if let Some(text) = ui.prompt.as_mut() {
                        match k.code {
                            KeyCode::Enter => {
                                let cmd = text.clone();
                                ui.prompt = None;
                                ui.message = command(p, &cmd);
                                ui.state = p.state();
                            }
                            KeyCode::Esc => ui.prompt = None,
                            KeyCode::Backspace => {
                                text.pop();
                            }
                            KeyCode::Char(c) => text.push(c),
                            _ => {}
                        }
                        continue;
                    }
                    if k.code == KeyCode::Char('c') && k.modifiers.contains(KeyModifiers::CONTROL) {
                        return Ok(());
                    }
                    if !key(p, &mut ui, k.code, k.kind == KeyEventKind::Repeat) {
                        return Ok(());
                    }
                    last = Instant::now();
                }
            } else if let Some(dir) = ui.held {
                // Continuous jog: rate x elapsed time.
                let dt = last.elapsed().as_secs_f64().min(0.2);
                last = Instant::now();
                continuous_step(p, &mut ui, dir, dt);
            }
        }
    })();
    if continuous {
        let _ = execute!(io::stdout(), PopKeyboardEnhancementFlags);
    }
    ratatui::try_restore()?;
    result?;
    Ok(exit::OK)
}

fn continuous_step(p: &mut Pendant, ui: &mut Ui, dir: f64, dt: f64) {
    let axis = ui.axis(p.mode);
    let f = p.speed.fraction();
    let rate = match axis {
        JogAxis::Joint(k) => p.chain.joints.get(k).map_or(0.0, |j| j.to_user(j.max_speed)),
        JogAxis::Move(_) => MM_PER_S,
        JogAxis::Turn(_) => DEG_PER_S,
    };
    match p.jog(axis, dir * rate * f * dt) {
        Ok(o) => {
            if o.stopped.is_some() {
                ui.held = None;
                ui.message = o.text();
            } else {
                ui.message = format!("jogging {} {}", axis.name(), if dir > 0.0 { "+" } else { "-" });
            }
        }
        Err(e) => {
            ui.held = None;
            ui.message = e.0;
        }
    }
    ui.state = p.state();
}

/// Runs a line-mode command from the prompt; returns the message.
fn command(p: &mut Pendant, text: &str) -> String {
    let mut out = Vec::new();
    let mut err = Vec::new();
    super::line::run(p, io::Cursor::new(text.to_string()), &mut out, &mut err, true);
    let err = String::from_utf8_lossy(&err).trim().replace("line 1: ", "");
    if !err.is_empty() {
        return err;
    }
    // The message of the command's JSON line.
    String::from_utf8_lossy(&out)
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter(|v| v["line"] == 1)
        .map(|v| v["message"].as_str().map(str::to_string).unwrap_or_else(|| v["type"].to_string()))
        .next_back()
        .unwrap_or_default()
}

/// Handles one key; false quits.
fn key(p: &mut Pendant, ui: &mut Ui, code: KeyCode, repeat: bool) -> bool {
    let n_axes = if p.mode == Mode::Joint { p.chain.dof() } else { 6 };
    match code {
        KeyCode::Char('q') | KeyCode::Esc => return false,
        KeyCode::Char(c @ '1'..='9') => {
            let k = c as usize - '1' as usize;
            if k < n_axes {
                ui.select = k;
            } else {
                ui.message =
                    format!("keys 1..{n_axes} select {}", if p.mode == Mode::Joint { "a joint" } else { "an axis" });
            }
        }
        KeyCode::Up => ui.select = (ui.select + n_axes - 1) % n_axes,
        KeyCode::Down | KeyCode::Tab => ui.select = (ui.select + 1) % n_axes,
        KeyCode::Char(c @ ('+' | '=' | '-')) => {
            let dir = if c == '-' { -1.0 } else { 1.0 };
            // A press jogs one step; where the terminal reports release,
            // holding the key then goes on continuously until let go.
            if !(ui.continuous && repeat) {
                let axis = ui.axis(p.mode);
                ui.message = match p.jog(axis, dir * STEPS[ui.step]) {
                    Ok(o) => {
                        if ui.continuous && o.stopped.is_none() {
                            ui.held = Some(dir);
                        }
                        o.text()
                    }
                    Err(e) => e.0,
                };
            }
        }
        KeyCode::Char('m') => {
            p.set_mode(p.mode.next());
            let n = if p.mode == Mode::Joint { p.chain.dof() } else { 6 };
            ui.select = ui.select.min(n - 1);
            ui.message = format!("mode {}", p.mode.name());
        }
        KeyCode::Char('s') => {
            p.set_speed(p.speed.next());
            ui.message = format!("speed {}", p.speed.name());
        }
        KeyCode::Char('i') => {
            ui.step = (ui.step + 1) % STEPS.len();
            ui.message = format!("step {}", fmt_num(STEPS[ui.step]));
        }
        KeyCode::Char('c') => {
            let names: Vec<String> = p.declared().iter().map(|d| d.name.clone()).collect();
            if names.is_empty() {
                ui.prompt = Some("coord ".into());
            } else {
                let next = match p.coord().and_then(|c| names.iter().position(|n| n == c)) {
                    Some(i) => names[(i + 1) % names.len()].clone(),
                    None => names[0].clone(),
                };
                ui.message = p.select_coord(&next).unwrap_or_else(|e| e.0);
                ui.entry = 0;
            }
        }
        KeyCode::Char('[') | KeyCode::Left => ui.entry = ui.entry.saturating_sub(1),
        KeyCode::Char(']') | KeyCode::Right => {
            let len = p.coord().map_or(0, |c| p.entries(c).len());
            ui.entry = (ui.entry + 1).min(len.saturating_sub(1));
        }
        KeyCode::Char('h') => {
            ui.message = p.hold(None).unwrap_or_else(|e| {
                if p.next_index().is_none() {
                    format!("{}: here [ ] pick the entry and o overwrites it", e.0.split(';').next().unwrap_or(""))
                } else {
                    e.0
                }
            });
            if let Some(n) = p.next_index() {
                ui.entry = n - 1;
            }
        }
        KeyCode::Char('o') => ui.message = p.hold(Some(ui.entry + 1)).unwrap_or_else(|e| e.0),
        KeyCode::Char('g') => {
            ui.message = match p.coord().map(str::to_string) {
                None => "no COORD array selected: press c".into(),
                Some(c) => match p.goto(&c, ui.entry + 1) {
                    Ok(o) => o.text(),
                    Err(e) => e.0,
                },
            }
        }
        KeyCode::Char('w') => ui.message = p.save().map(|s| format!("saved{s}")).unwrap_or_else(|e| e.0),
        KeyCode::Char('p') => ui.message = p.snap(std::path::Path::new("teach-snap.png")).unwrap_or_else(|e| e.0),
        KeyCode::Char(':') => ui.prompt = Some(String::new()),
        _ => {}
    }
    ui.state = p.state();
    true
}

fn draw(f: &mut Frame, p: &Pendant, ui: &Ui) {
    let s = &ui.state;
    let rows = Layout::default()
        .direction(Direction::Vertical)
        .constraints([
            Constraint::Length(1),
            Constraint::Length(p.chain.dof().max(11) as u16 + 2),
            Constraint::Min(5),
            Constraint::Length(4),
            Constraint::Length(3),
        ])
        .split(f.area());
    let title = Line::from(vec![
        Span::styled(" modarm teach ", Style::default().add_modifier(Modifier::BOLD).bg(Color::Blue).fg(Color::White)),
        Span::raw(format!("  {}  on {}  ", s.scheme, p.bus_name().unwrap_or_else(|| "model".into()))),
        Span::styled(format!(" {} ", s.mode.name()), Style::default().bg(Color::Yellow).fg(Color::Black)),
        Span::raw(format!("  speed {}  step {}", s.speed, fmt_num(STEPS[ui.step]))),
        Span::raw(if ui.continuous { "  (hold +/- to jog)" } else { "  (each +/- press jogs one step)" }),
    ]);
    f.render_widget(Paragraph::new(title), rows[0]);
    let cols = Layout::default()
        .direction(Direction::Horizontal)
        .constraints([Constraint::Percentage(55), Constraint::Percentage(45)])
        .split(rows[1]);
    draw_joints(f, p, ui, cols[0]);
    draw_tool(f, ui, cols[1]);
    // COORD
    let coord = match &s.coord {
        None => Line::from(if s.arrays.is_empty() {
            "no array selected: c then a name (e.g. PICK)".to_string()
        } else {
            format!(
                "no array selected: c picks one of {}",
                s.arrays.iter().map(|d| format!("{}[{}]", d.name, d.size)).collect::<Vec<_>>().join(", ")
            )
        }),
        Some(c) => {
            let mut spans = vec![Span::styled(format!("{c} "), Style::default().add_modifier(Modifier::BOLD))];
            for (i, filled) in s.entries.iter().enumerate() {
                let txt = format!("[{}{}]", i + 1, if *filled { " ■" } else { " ·" });
                let mut st =
                    if *filled { Style::default().fg(Color::Green) } else { Style::default().fg(Color::DarkGray) };
                if i == ui.entry {
                    st = st.add_modifier(Modifier::REVERSED);
                }
                spans.push(Span::styled(txt, st));
                spans.push(Span::raw(" "));
            }
            spans.push(Span::raw(s.next.map_or("  full".into(), |n| format!("  next HOLD -> {c}[{n}]"))));
            Line::from(spans)
        }
    };
    let file = Line::from(format!(
        "file {} (written after every HOLD)",
        s.positions_file.clone().unwrap_or_else(|| "-".into())
    ));
    let mut text = vec![coord, file];
    if let Some(c) = &s.coord {
        if let Some(elems) = p.positions().arrays.get(c) {
            for (i, e) in elems.iter().enumerate() {
                let mark = if i == ui.entry { '>' } else { ' ' };
                text.push(Line::from(match e {
                    None => format!("{mark} {c}[{}]  not taught", i + 1),
                    Some(t) => format!(
                        "{mark} {c}[{}]  J({})  W({})",
                        i + 1,
                        t.joints.iter().map(|v| fmt_num(*v)).collect::<Vec<_>>().join(", "),
                        t.world.iter().map(|v| fmt_num(*v)).collect::<Vec<_>>().join(", ")
                    ),
                }));
            }
        }
    }
    f.render_widget(
        Paragraph::new(text).block(Block::default().borders(Borders::ALL).title(" COORD / HOLD ")),
        rows[2],
    );
    // Message or prompt.
    let msg = match &ui.prompt {
        Some(t) => Line::from(vec![
            Span::styled(": ", Style::default().fg(Color::Yellow)),
            Span::raw(t.clone()),
            Span::raw("█"),
        ]),
        None => {
            let st = if ui.message.contains("REFUSED") || ui.message.contains("STOP") {
                Style::default().fg(Color::Red).add_modifier(Modifier::BOLD)
            } else {
                Style::default()
            };
            Line::styled(ui.message.clone(), st)
        }
    };
    f.render_widget(
        Paragraph::new(msg).wrap(Wrap { trim: false }).block(Block::default().borders(Borders::ALL).title(" message ")),
        rows[3],
    );
    let sel = if s.mode == Mode::Joint { format!("1-{} joint", p.chain.dof()) } else { "1-6 X Y Z RX RY RZ".into() };
    let keys = vec![
        Line::from(format!(
            " {sel}  ↑↓ select   +/- jog   m mode   s speed   i step   c coord   h HOLD   [ ] entry   o overwrite entry"
        )),
        Line::from(
            " g go to entry   w save   p snap PNG   : command (e.g. jog x +10, coord PICK, goto PICK[2])   q quit",
        ),
    ];
    f.render_widget(
        Paragraph::new(keys).wrap(Wrap { trim: false }).block(Block::default().borders(Borders::TOP).title(" keys ")),
        rows[4],
    );
}

fn draw_joints(f: &mut Frame, p: &Pendant, ui: &Ui, area: Rect) {
    let s = &ui.state;
    let mut lines = Vec::new();
    for (k, (v, j)) in s.joints.iter().zip(&p.chain.joints).enumerate() {
        let (lo, hi) = (j.to_user(j.min), j.to_user(j.max));
        let width = 20usize;
        let frac = if hi > lo { ((v - lo) / (hi - lo)).clamp(0.0, 1.0) } else { 0.5 };
        let at = ((frac * (width - 1) as f64).round() as usize).min(width - 1);
        let bar: String = (0..width).map(|i| if i == at { '█' } else { '─' }).collect();
        let unit = if j.unit() == "deg" { "°" } else { "mm" };
        let selected = s.mode == Mode::Joint && k == ui.select;
        let near = s
            .warnings
            .iter()
            .any(|w| w.kind == super::WarningKind::NearLimit && w.message.starts_with(&format!("J{} ", k + 1)));
        let mut st = Style::default();
        if near {
            st = st.fg(Color::Red);
        }
        if selected {
            st = st.add_modifier(Modifier::REVERSED);
        }
        lines.push(Line::styled(
            format!(
                "{} J{} {:>9}{unit:<2} {:>9} {bar} {:<9}",
                if selected { '>' } else { ' ' },
                k + 1,
                fmt_num(*v),
                fmt_num(lo),
                fmt_num(hi)
            ),
            st,
        ));
    }
    f.render_widget(Paragraph::new(lines).block(Block::default().borders(Borders::ALL).title(" joints ")), area);
}

fn draw_tool(f: &mut Frame, ui: &Ui, area: Rect) {
    let s = &ui.state;
    let names = ["X", "Y", "Z", "RX", "RY", "RZ"];
    let mut lines = Vec::new();
    for (i, n) in names.iter().enumerate() {
        let selected = s.mode != Mode::Joint && i == ui.select;
        let unit = if i < 3 { "mm" } else { "°" };
        let st = if selected { Style::default().add_modifier(Modifier::REVERSED) } else { Style::default() };
        lines.push(Line::styled(
            format!("{} {:<2} {:>10} {unit}", if selected { '>' } else { ' ' }, n, fmt_num(s.pose[i])),
            st,
        ));
    }
    lines.push(Line::from(""));
    lines.push(Line::from(format!(
        "nearest {}   σmin {}",
        s.nearest_mm.map_or("-".into(), |d| format!("{} mm", fmt_num(d))),
        fmt_num(s.sigma_min)
    )));
    for w in &s.warnings {
        lines.push(Line::styled(format!("⚠ {}", w.message), Style::default().fg(Color::Red)));
    }
    if s.warnings.is_empty() {
        lines.push(Line::styled("no warnings", Style::default().fg(Color::Green)));
    }
    let title = match s.mode {
        Mode::Joint => " tool pose (world) ".to_string(),
        m => format!(" tool pose (world); jogging in {} axes ", m.name()),
    };
    f.render_widget(
        Paragraph::new(lines).wrap(Wrap { trim: false }).block(Block::default().borders(Borders::ALL).title(title)),
        area,
    );
}
