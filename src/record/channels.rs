//! The channel table of an emns recording (ARCHITECTURE §9): every channel's topic, its
//! message and every field's name, protobuf number, type, unit and description, stated
//! once. Everything else is generated from it: the JSON Schemas ([`super::schema`]), the
//! protobuf descriptors, encoder and decoder ([`super::proto`]), the writer's field order
//! (the encoders check each field the writer passes against it) and the tick reader's
//! channel list ([`super::ticks`]).
//!
//! Invariants: field numbers are unique within a message and never reused (a recording
//! written before a change still decodes); a field's `json` key is what the JSON encoding
//! and every reader use; `nullable` marks the numbers that are `null` (not a number) in a
//! normal run (JSON has no NaN), so the JSON Schema says `["number", "null"]` for them and
//! `"number"` for the others; units are SI and named in the description.

/// How a field is encoded, and how it reads back as JSON.
#[derive(Clone, Copy, Debug)]
pub enum Kind {
    /// `double` (NaN and ±∞ read back as `null`, as in JSON).
    Double,
    /// `uint64`.
    Uint64,
    /// `int64` (the timestamp's seconds).
    Int64,
    /// `int32` (the timestamp's nanoseconds).
    Int32,
    /// `fixed32` (foxglove.Log's line).
    Fixed32,
    /// `bool`.
    Bool,
    /// `string`.
    Str,
    /// `repeated double`, packed.
    Doubles,
    /// `repeated bool`, packed.
    Bools,
    /// A nested message.
    Msg(&'static MsgDef),
    /// `repeated emns.Vector3`, read back as an array of `[x, y, z]` arrays.
    Rows3,
    /// An enum (foxglove.Log.Level): a varint, read back as its number.
    Enum(&'static EnumDef),
}

/// One field: protobuf name and number, its name in the JSON value, its kind, and what it
/// means (description with the unit; empty when the name says it all).
#[derive(Debug)]
pub struct FieldDef {
    /// Protobuf field name.
    pub name: &'static str,
    /// Key of the field in the JSON encoding.
    pub json: &'static str,
    /// Field number.
    pub number: u32,
    /// Encoding.
    pub kind: Kind,
    /// Description, with the unit.
    pub doc: &'static str,
    /// A number that is `null` in the JSON encoding in normal runs (NaN: "not computed").
    pub nullable: bool,
    /// The values a string field takes (empty: any string).
    pub values: &'static [&'static str],
}

impl FieldDef {
    /// A field whose JSON key is its protobuf name.
    pub const fn new(name: &'static str, number: u32, kind: Kind) -> FieldDef {
        FieldDef {
            name,
            json: name,
            number,
            kind,
            doc: "",
            nullable: false,
            values: &[],
        }
    }

    /// With a description.
    pub const fn doc(mut self, doc: &'static str) -> FieldDef {
        self.doc = doc;
        self
    }

    /// A number that may be `null` (NaN).
    pub const fn nullable(mut self) -> FieldDef {
        self.nullable = true;
        self
    }

    /// A string with these values only.
    pub const fn one_of(mut self, values: &'static [&'static str]) -> FieldDef {
        self.values = values;
        self
    }

    /// A different key in the JSON encoding.
    pub const fn json(mut self, json: &'static str) -> FieldDef {
        self.json = json;
        self
    }
}

/// A message: fully qualified name (`package.Name`) and fields in writing order.
#[derive(Debug)]
pub struct MsgDef {
    /// Fully qualified name; the MCAP schema name and the JSON Schema's title.
    pub full_name: &'static str,
    /// Description of the message (empty for emns's own).
    pub doc: &'static str,
    /// Fields, in the order the writer writes them.
    pub fields: &'static [FieldDef],
}

impl MsgDef {
    /// The field whose JSON key is `json`.
    pub fn field(&'static self, json: &str) -> Option<&'static FieldDef> {
        self.fields.iter().find(|f| f.json == json)
    }
}

/// An enum nested in a message.
#[derive(Debug)]
pub struct EnumDef {
    /// Name inside its message.
    pub name: &'static str,
    /// The message it is nested in.
    pub parent: &'static str,
    /// (name, number).
    pub values: &'static [(&'static str, i32)],
}

const fn f(name: &'static str, number: u32, kind: Kind) -> FieldDef {
    FieldDef::new(name, number, kind)
}

/// `google.protobuf.Timestamp` (JSON: `{sec, nsec}`).
pub static TIMESTAMP: MsgDef = MsgDef {
    full_name: "google.protobuf.Timestamp",
    doc: "",
    fields: &[
        f("seconds", 1, Kind::Int64).json("sec"),
        f("nanos", 2, Kind::Int32).json("nsec"),
    ],
};

/// The four angles of an agent, in this order in every array of them.
pub const ANGLE_NAMES: [&str; 4] = ["alpha", "beta", "phi", "theta"];

/// Actuator and pendulum angles (rad) or their rates (rad/s).
pub static ANGLES: MsgDef = MsgDef {
    full_name: "emns.Angles",
    doc: "",
    fields: &[
        f("alpha", 1, Kind::Double),
        f("beta", 2, Kind::Double),
        f("phi", 3, Kind::Double),
        f("theta", 4, Kind::Double),
    ],
};

/// A 3-vector.
pub static VECTOR3: MsgDef = MsgDef {
    full_name: "emns.Vector3",
    doc: "",
    fields: &[
        f("x", 1, Kind::Double),
        f("y", 2, Kind::Double),
        f("z", 3, Kind::Double),
    ],
};

const STAMP: FieldDef = f("timestamp", 1, Kind::Msg(&TIMESTAMP));
const T_S: FieldDef = f("t_s", 2, Kind::Double).doc("run time (s)");

/// `/agent/NAME/state`.
pub static AGENT_STATE: MsgDef = MsgDef {
    full_name: "emns.AgentState",
    doc: "",
    fields: &[
        STAMP,
        T_S,
        f("true_rad", 3, Kind::Msg(&ANGLES)).doc(
            "true angles (rad): actuator α, β; pendulum φ, θ (simulated rig; on hardware = measured)",
        ),
        f("measured_rad", 4, Kind::Msg(&ANGLES))
            .doc("motion-capture angles as the controller received them (rad)"),
        f("rate_rad_s", 5, Kind::Msg(&ANGLES)).doc("controller's velocity estimates (rad/s)"),
        f("magnet_m", 6, Kind::Msg(&VECTOR3))
            .doc("magnet position used by the allocation (m, W frame)"),
        f("released", 7, Kind::Bool),
        f("active", 8, Kind::Bool).doc("in the allocation (not tripped)"),
    ],
};

/// `/agent/NAME/setpoint`.
pub static AGENT_SETPOINT: MsgDef = MsgDef {
    full_name: "emns.AgentSetpoint",
    doc: "",
    fields: &[
        STAMP,
        T_S,
        f("alpha", 3, Kind::Double).doc("rad"),
        f("beta", 4, Kind::Double).doc("rad"),
        f("alpha_rate", 5, Kind::Double).doc("rad/s"),
        f("beta_rate", 6, Kind::Double).doc("rad/s"),
    ],
};

/// The paradigm names of `/agent/NAME/control`.
pub const PARADIGMS: [&str; 2] = ["torque", "field"];

/// `/agent/NAME/control`.
pub static AGENT_CONTROL: MsgDef = MsgDef {
    full_name: "emns.AgentControl",
    doc: "",
    fields: &[
        STAMP,
        T_S,
        f("paradigm", 3, Kind::Str).one_of(&PARADIGMS),
        f("u_alpha", 4, Kind::Double)
            .doc("torque paradigm: N·m about the α axis; field: field angle (rad)"),
        f("u_beta", 5, Kind::Double).doc("as u_alpha for the β plane"),
        f("integrator_alpha", 6, Kind::Double).doc("k_I·∫e of the α plane (units of u)"),
        f("integrator_beta", 7, Kind::Double),
        f("integrator_on", 8, Kind::Bool),
        f("lever_m", 9, Kind::Double).doc("pivot-to-magnet lever of the torque task (m)"),
        f("moment_am2", 10, Kind::Double).doc("signed dipole moment of the torque task (A·m²)"),
        f("field_cmd_t", 11, Kind::Double).doc("field paradigm: |b| with polarity (T)"),
    ],
};

/// `/coils/command` and `/coils/measured`.
pub static COIL_CURRENTS: MsgDef = MsgDef {
    full_name: "emns.CoilCurrents",
    doc: "",
    fields: &[
        STAMP,
        T_S,
        f("currents_a", 3, Kind::Doubles).doc("per coil (A)"),
    ],
};

/// `/allocation`.
pub static ALLOCATION: MsgDef = MsgDef {
    full_name: "emns.Allocation",
    doc: "",
    fields: &[
        STAMP,
        T_S,
        f("strategy", 3, Kind::Str),
        f("policy", 4, Kind::Str),
        f("controlling", 5, Kind::Bool).doc("an allocation was computed this tick"),
        f("currents_a", 6, Kind::Doubles).doc("allocation output before the safety filter (A)"),
        f("norm2_a", 7, Kind::Double).doc("‖i‖₂ (A)").nullable(),
        f("norm_inf_a", 8, Kind::Double).doc("‖i‖∞ (A)").nullable(),
        f("condition", 9, Kind::Double)
            .doc("condition number of the stacked task matrix")
            .nullable(),
        f("limits_a", 10, Kind::Doubles).doc("per coil current limits the allocation used (A)"),
        f("saturated", 11, Kind::Bools),
        f("any_saturated", 12, Kind::Bool),
        f("infeasible", 13, Kind::Bool),
        f("shadow_strategy", 14, Kind::Str),
        f("shadow_norm2_a", 15, Kind::Double).nullable(),
        f("field_t", 16, Kind::Rows3).doc("per agent field at the magnet (T): [bx, by, bz]"),
    ],
};

/// `/safety`.
pub static SAFETY: MsgDef = MsgDef {
    full_name: "emns.Safety",
    doc: "",
    fields: &[
        STAMP,
        T_S,
        f("state", 3, Kind::Str).one_of(&["normal", "holding", "ramp_down", "off"]),
        f("thermal_max", 4, Kind::Double).doc("highest coil I²t level (fraction of the budget)"),
        f("event", 5, Kind::Str).doc("what happened (empty for periodic state messages)"),
        f("coil_temp_c", 6, Kind::Doubles).doc(
            "hardware: the board's newest coil temperature readings per coil (°C); empty when it reports none",
        ),
        f("drive_temp_c", 7, Kind::Doubles).doc(
            "hardware: the board's newest drive temperature readings per coil (°C); empty when it reports none",
        ),
    ],
};

/// `/loop`.
pub static LOOP: MsgDef = MsgDef {
    full_name: "emns.Loop",
    doc: "",
    fields: &[
        STAMP,
        T_S,
        f("tick", 3, Kind::Uint64),
        f("period_s", 4, Kind::Double),
        f("jitter_s", 5, Kind::Double).doc("wake-up lateness (s); 0 in lockstep"),
        f("overrun", 6, Kind::Bool),
        f("latency_s", 7, Kind::Double)
            .doc("hardware: capture of the measurement → command sent (s); null on the simulated rig")
            .nullable(),
    ],
};

/// The kinds of `/events`.
pub const EVENT_KINDS: [&str; 7] = [
    "mark",
    "release",
    "control",
    "param",
    "expect",
    "safety",
    "preflight",
];

/// `/events`.
pub static EVENT: MsgDef = MsgDef {
    full_name: "emns.Event",
    doc: "",
    fields: &[
        STAMP,
        T_S,
        f("kind", 3, Kind::Str).one_of(&EVENT_KINDS),
        f("label", 4, Kind::Str),
        f("passed", 5, Kind::Bool).doc("expectations only"),
    ],
};

/// foxglove.Log's level.
pub static LOG_LEVEL: EnumDef = EnumDef {
    name: "Level",
    parent: "foxglove.Log",
    values: &[
        ("UNKNOWN", 0),
        ("DEBUG", 1),
        ("INFO", 2),
        ("WARNING", 3),
        ("ERROR", 4),
        ("FATAL", 5),
    ],
};

/// `/script/log`: Foxglove's `foxglove.Log`.
pub static LOG: MsgDef = MsgDef {
    full_name: "foxglove.Log",
    doc: "A log message",
    fields: &[
        STAMP,
        f("level", 2, Kind::Enum(&LOG_LEVEL)).doc("1 DEBUG, 2 INFO, 3 WARNING, 4 ERROR, 5 FATAL"),
        f("message", 3, Kind::Str),
        f("name", 4, Kind::Str),
        f("file", 5, Kind::Str),
        f("line", 6, Kind::Fixed32),
    ],
};

/// Every top-level channel message.
pub static CHANNEL_MESSAGES: [&MsgDef; 9] = [
    &AGENT_STATE,
    &AGENT_SETPOINT,
    &AGENT_CONTROL,
    &COIL_CURRENTS,
    &ALLOCATION,
    &SAFETY,
    &LOOP,
    &EVENT,
    &LOG,
];

/// The definition of a channel's schema name (`None`: not an emns message).
pub fn by_schema_name(name: &str) -> Option<&'static MsgDef> {
    CHANNEL_MESSAGES
        .iter()
        .copied()
        .find(|d| d.full_name == name)
}

/// Where a channel's topic comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Topic {
    /// One channel of the run: the topic itself.
    Run(&'static str),
    /// One channel per agent: `/agent/NAME/{suffix}`.
    Agent(&'static str),
}

/// How often a channel has a message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rate {
    /// One message per tick (the tick reader aligns these).
    Tick,
    /// Every [`super::writer::SAFETY_EVERY_TICKS`] ticks and at every safety event.
    Periodic,
    /// At events only.
    Event,
}

/// One channel: its topic, its message, its rate.
#[derive(Debug)]
pub struct ChannelDef {
    /// Topic (or per-agent topic suffix).
    pub topic: Topic,
    /// Message.
    pub msg: &'static MsgDef,
    /// Rate.
    pub rate: Rate,
}

impl ChannelDef {
    /// The topic of this channel for agent `name` (ignored for run channels).
    pub fn topic_of(&self, agent: &str) -> String {
        match self.topic {
            Topic::Run(t) => t.to_string(),
            Topic::Agent(s) => format!("/agent/{agent}/{s}"),
        }
    }
}

/// Every channel of a recording, in the order the writer adds them: the per-agent ones
/// (repeated for each agent, state, setpoint, control) first.
pub static CHANNELS: [ChannelDef; 10] = [
    ChannelDef {
        topic: Topic::Agent("state"),
        msg: &AGENT_STATE,
        rate: Rate::Tick,
    },
    ChannelDef {
        topic: Topic::Agent("setpoint"),
        msg: &AGENT_SETPOINT,
        rate: Rate::Tick,
    },
    ChannelDef {
        topic: Topic::Agent("control"),
        msg: &AGENT_CONTROL,
        rate: Rate::Tick,
    },
    ChannelDef {
        topic: Topic::Run("/coils/command"),
        msg: &COIL_CURRENTS,
        rate: Rate::Tick,
    },
    ChannelDef {
        topic: Topic::Run("/coils/measured"),
        msg: &COIL_CURRENTS,
        rate: Rate::Tick,
    },
    ChannelDef {
        topic: Topic::Run("/allocation"),
        msg: &ALLOCATION,
        rate: Rate::Tick,
    },
    ChannelDef {
        topic: Topic::Run("/safety"),
        msg: &SAFETY,
        rate: Rate::Periodic,
    },
    ChannelDef {
        topic: Topic::Run("/loop"),
        msg: &LOOP,
        rate: Rate::Tick,
    },
    ChannelDef {
        topic: Topic::Run("/script/log"),
        msg: &LOG,
        rate: Rate::Event,
    },
    ChannelDef {
        topic: Topic::Run("/events"),
        msg: &EVENT,
        rate: Rate::Event,
    },
];

/// The channel with run topic `topic`.
pub fn run_channel(topic: &str) -> Option<&'static ChannelDef> {
    CHANNELS
        .iter()
        .find(|c| matches!(c.topic, Topic::Run(t) if t == topic))
}

/// A scene channel: its message is Foxglove's own well-known one (protobuf with the SDK's
/// descriptors, whatever the recording's encoding), so Foxglove's 3D panel reads it without
/// configuration; [`super::scene`] builds the messages.
pub struct SceneChannelDef {
    /// Topic.
    pub topic: &'static str,
    /// The schema (name `foxglove.…`, encoding `protobuf`, a `FileDescriptorSet`).
    pub schema: fn() -> foxglove::Schema,
    /// What it carries.
    pub doc: &'static str,
}

fn schema_of<T: foxglove::Encode>() -> foxglove::Schema {
    T::get_schema().unwrap_or_else(|| foxglove::Schema::new("", "protobuf", Vec::new()))
}

/// The scene channels, written at the scene rate (`--record-scene-hz`, default 30 Hz).
pub static SCENE_CHANNELS: [SceneChannelDef; 2] = [
    SceneChannelDef {
        topic: "/scene/transforms",
        schema: schema_of::<foxglove::messages::FrameTransforms>,
        doc: "frames world → <agent>/pivot → <agent>/actuator → <agent>/pendulum from the \
              measured angles (m); on the simulated rig also true/<agent>/… from the true state",
    },
    SceneChannelDef {
        topic: "/scene/entities",
        schema: schema_of::<foxglove::messages::SceneUpdate>,
        doc: "workspace box, coils coloured by |commanded current| / limit, rods, magnets with \
              their moments, field and force at each magnet as arrows (m)",
    },
];

#[cfg(test)]
mod tests {
    use super::*;

    fn all_messages() -> Vec<&'static MsgDef> {
        let mut v = vec![&TIMESTAMP, &ANGLES, &VECTOR3];
        v.extend(CHANNEL_MESSAGES.iter().copied());
        v
    }

    #[test]
    fn field_numbers_and_keys_are_unique_within_each_message() {
        for m in all_messages() {
            for (i, a) in m.fields.iter().enumerate() {
                for b in &m.fields[i + 1..] {
                    assert_ne!(
                        a.number, b.number,
                        "{}: {} and {}",
                        m.full_name, a.name, b.name
                    );
                    assert_ne!(a.json, b.json, "{}", m.full_name);
                }
            }
        }
    }

    #[test]
    fn only_numbers_are_nullable_and_only_strings_have_values() {
        for m in all_messages() {
            for fd in m.fields {
                if fd.nullable {
                    assert!(
                        matches!(fd.kind, Kind::Double),
                        "{}.{}",
                        m.full_name,
                        fd.name
                    );
                }
                if !fd.values.is_empty() {
                    assert!(matches!(fd.kind, Kind::Str), "{}.{}", m.full_name, fd.name);
                }
            }
        }
    }

    #[test]
    fn every_channel_message_is_in_the_table_and_every_run_topic_is_distinct() {
        for c in &CHANNELS {
            assert!(CHANNEL_MESSAGES.iter().any(|m| std::ptr::eq(*m, c.msg)));
        }
        for (i, a) in CHANNELS.iter().enumerate() {
            for b in &CHANNELS[i + 1..] {
                assert_ne!(a.topic, b.topic);
            }
        }
        assert_eq!(CHANNELS[0].topic_of("a"), "/agent/a/state");
        assert_eq!(
            run_channel("/coils/command").map(|c| c.msg.full_name),
            Some("emns.CoilCurrents")
        );
    }
}
