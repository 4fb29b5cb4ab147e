//! A terminal's screen (a ratatui buffer, as the live view draws it) as text or as a PNG
//! screenshot: 9×18 px cells on a dark background, the ANSI colours of a common terminal
//! theme, the bundled font (`emns view --at S --print`/`--png`).

use super::FigureError;

/// The buffer as text, one line per row, trailing blanks trimmed.
pub fn buffer_text(b: &ratatui::buffer::Buffer) -> String {
    let mut out = String::new();
    for y in 0..b.area.height {
        let mut line = String::new();
        for x in 0..b.area.width {
            line.push_str(b[(x, y)].symbol());
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}

fn rgb(c: ratatui::style::Color, default: (u8, u8, u8)) -> (u8, u8, u8) {
    use ratatui::style::Color as C;
    match c {
        C::Reset => default,
        C::Black => (0, 0, 0),
        C::Red => (205, 49, 49),
        C::Green => (13, 188, 121),
        C::Yellow => (229, 229, 16),
        C::Blue => (36, 114, 200),
        C::Magenta => (188, 63, 188),
        C::Cyan => (17, 168, 205),
        C::Gray => (204, 204, 204),
        C::DarkGray => (118, 118, 118),
        C::LightRed => (241, 76, 76),
        C::LightGreen => (35, 209, 139),
        C::LightYellow => (245, 245, 67),
        C::LightBlue => (59, 142, 234),
        C::LightMagenta => (214, 112, 214),
        C::LightCyan => (41, 184, 219),
        C::White => (242, 242, 242),
        C::Rgb(r, g, b) => (r, g, b),
        C::Indexed(_) => default,
    }
}

/// Draw the buffer as a terminal screenshot (9×18 px cells, dark background, the bundled
/// font).
pub fn buffer_png(b: &ratatui::buffer::Buffer, out: &std::path::Path) -> Result<(), FigureError> {
    use plotters::prelude::*;
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    super::draw::register_font();
    let (cw, ch) = (9u32, 18u32);
    let (w, h) = (u32::from(b.area.width) * cw, u32::from(b.area.height) * ch);
    let fail = super::draw::err(out);
    let root = BitMapBackend::new(out, (w, h)).into_drawing_area();
    let bg0 = (30, 30, 30);
    let fg0 = (212, 212, 212);
    root.fill(&RGBColor(bg0.0, bg0.1, bg0.2)).map_err(&fail)?;
    for y in 0..b.area.height {
        for x in 0..b.area.width {
            let cell = &b[(x, y)];
            let mut fg = rgb(cell.fg, fg0);
            let mut bg = rgb(cell.bg, bg0);
            if cell.modifier.contains(ratatui::style::Modifier::REVERSED) {
                std::mem::swap(&mut fg, &mut bg);
            }
            let (px, py) = ((u32::from(x) * cw) as i32, (u32::from(y) * ch) as i32);
            if bg != bg0 {
                root.draw(&Rectangle::new(
                    [(px, py), (px + cw as i32, py + ch as i32)],
                    RGBColor(bg.0, bg.1, bg.2).filled(),
                ))
                .map_err(&fail)?;
            }
            let sym = cell.symbol();
            if sym.trim().is_empty() {
                continue;
            }
            let style = ("sans-serif", 15)
                .into_font()
                .color(&RGBColor(fg.0, fg.1, fg.2))
                .pos(Pos::new(HPos::Center, VPos::Center));
            root.draw(&Text::new(
                sym.to_string(),
                (px + cw as i32 / 2, py + ch as i32 / 2),
                style,
            ))
            .map_err(&fail)?;
        }
    }
    root.present().map_err(&fail)?;
    Ok(())
}
