//! Recording (ARCHITECTURE §9): MCAP files with JSON messages and JSON Schemas (or, with
//! `--record-encoding protobuf`, protobuf messages and descriptor schemas: [`encode`],
//! [`proto`]), readable by Foxglove and the Python `mcap` package. [`channels`] is the one
//! table of channels and fields everything else is generated from ([`schema`], [`proto`]);
//! [`writer`] is the writer thread behind the tick's bounded queue; [`reader`] reads (also
//! truncated) recordings back in bounded memory, [`ticks`] turns them back into the ticks
//! the writer was given (the writer's inverse) and [`csv`] into the tick CSV; [`inspect`] is
//! `emns inspect`'s pass over the messages; [`meta`] collects the run's provenance.

pub mod channels;
pub mod csv;
pub mod decimate;
pub mod encode;
pub mod events;
pub mod fields;
pub mod index;
pub mod inspect;
pub mod json;
pub mod live;
pub mod live_control;
pub mod message;
pub mod meta;
pub mod playback;
pub mod proto;
pub mod reader;
pub mod recover;
pub mod replay;
pub mod ring;
pub mod scene;
pub mod schema;
pub mod split;
pub mod ticks;
pub mod writer;
