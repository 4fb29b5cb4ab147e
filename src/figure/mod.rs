//! Figures (floor 10, beside `study`): PNGs of recordings — the panels of `emns plot` and of
//! the reproduction report, their series read from a recording by field path ([`recording`])
//! — the drawing primitives the workspace maps and the live view's PNG use ([`draw`]), and a
//! study's heatmap over two axes ([`study`]), a terminal screen as a PNG ([`terminal`]), a
//! recording's 3D scene as a still ([`scene`]), learning control's trials ([`trials`]).
//! Nothing here runs a loop; everything renders what a recording or a result holds.

pub mod draw;
pub mod recording;
pub mod scene;
pub mod study;
pub mod terminal;
pub mod trials;

/// A figure could not be made: what and where (a file, a channel, a field), and the fix.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct FigureError(pub String);

impl FigureError {
    /// An error with this message.
    pub fn input(message: impl Into<String>) -> FigureError {
        FigureError(message.into())
    }
}
