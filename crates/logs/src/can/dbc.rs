//! A DBC file (Vector's CAN database) as far as decoding needs it, parsed by the `can-dbc`
//! crate: each message's identifier and size, its signals' bit layouts ([`Layout`]), factors
//! and offsets, `SIG_VALTYPE_` floats, and simple multiplexing (one `M` multiplexor per
//! message, signals `mN` present where it reads `N`). A file that is not UTF-8 is read as
//! Windows-1252 / Latin-1, as DBC editors write it.

use super::signal::{Kind, Layout};
use crate::LogError;
use can_dbc::{ByteOrder, Dbc, MessageId, MultiplexIndicator, SignalExtendedValueType, ValueType};
use std::path::Path;

/// A DBC file, for decoding.
#[derive(Clone, Debug)]
pub struct Database {
    /// Its messages, in file order.
    pub messages: Vec<MessageDef>,
}

/// One message (`BO_`).
#[derive(Clone, Debug)]
pub struct MessageDef {
    /// Name.
    pub name: String,
    /// Identifier (without the extended flag).
    pub id: u32,
    /// 29-bit identifier.
    pub extended: bool,
    /// Payload bytes the DBC gives it.
    pub size: u64,
    /// Its multiplexor (`M`), if any; `Err` if it has several or one that cannot be decoded.
    pub mux: Option<Result<Layout, String>>,
    /// Its signals.
    pub signals: Vec<SignalDef>,
}

impl MessageDef {
    /// "IMU (0x101)", for messages.
    pub fn label(&self) -> String {
        format!(
            "{} ({:#x}{})",
            self.name,
            self.id,
            if self.extended { ", extended" } else { "" }
        )
    }
}

/// One signal (`SG_`).
#[derive(Clone, Debug)]
pub struct SignalDef {
    /// Name.
    pub name: String,
    /// Where its bits are, or why it cannot be decoded.
    pub layout: Result<Layout, String>,
    /// Physical = raw · factor + offset.
    pub factor: f64,
    /// Physical = raw · factor + offset.
    pub offset: f64,
    /// `mN`: present only in frames whose multiplexor reads `N`.
    pub mux: Option<u64>,
}

/// Why a signal name does not give one signal.
pub enum Lookup {
    /// No such signal.
    Missing,
    /// The messages holding a signal of that name.
    Ambiguous(Vec<String>),
}

impl Database {
    /// Reads and parses the DBC file `path`.
    pub fn load(path: &Path) -> Result<Database, LogError> {
        let bytes = std::fs::read(path).map_err(|source| LogError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Database::parse(&bytes, path)
    }

    /// Parses the DBC text `bytes`; `path` names it in errors.
    pub fn parse(bytes: &[u8], path: &Path) -> Result<Database, LogError> {
        let text = match std::str::from_utf8(bytes) {
            Ok(t) => t.to_string(),
            // Windows-1252 / Latin-1: each byte one character (close enough for names).
            Err(_) => bytes.iter().map(|&b| char::from(b)).collect(),
        };
        let dbc = Dbc::try_from(text.as_str()).map_err(|e| LogError::Malformed {
            path: path.to_path_buf(),
            reason: format!("not a DBC file this reader parses: {e}"),
        })?;
        let messages = dbc
            .messages
            .iter()
            .filter(|m| m.name != "VECTOR__INDEPENDENT_SIG_MSG")
            .map(|m| message(&dbc, m))
            .collect();
        Ok(Database { messages })
    }

    /// The (message, signal) of `name`: `MESSAGE.SIGNAL`, or a `SIGNAL` name that only one
    /// message has.
    pub fn find(&self, name: &str) -> Result<(usize, usize), Lookup> {
        if let Some((m, s)) = name.split_once('.') {
            let hit = self.messages.iter().enumerate().find_map(|(mi, msg)| {
                (msg.name == m)
                    .then(|| msg.signals.iter().position(|sig| sig.name == s))
                    .flatten()
                    .map(|si| (mi, si))
            });
            if let Some(h) = hit {
                return Ok(h);
            }
        }
        let hits: Vec<(usize, usize)> = self
            .messages
            .iter()
            .enumerate()
            .flat_map(|(mi, msg)| {
                msg.signals
                    .iter()
                    .enumerate()
                    .filter(|(_, s)| s.name == name)
                    .map(move |(si, _)| (mi, si))
            })
            .collect();
        match hits.as_slice() {
            [] => Err(Lookup::Missing),
            [one] => Ok(*one),
            many => Err(Lookup::Ambiguous(
                many.iter()
                    .filter_map(|&(mi, _)| self.messages.get(mi).map(|m| m.name.clone()))
                    .collect(),
            )),
        }
    }

    /// Every signal as `MESSAGE.SIGNAL` (at most 60), for messages.
    pub fn names(&self) -> String {
        let all: Vec<String> = self
            .messages
            .iter()
            .flat_map(|m| {
                m.signals
                    .iter()
                    .map(move |s| format!("{}.{}", m.name, s.name))
            })
            .collect();
        let shown = all.iter().take(60).cloned().collect::<Vec<_>>().join(", ");
        if all.len() > 60 {
            format!("{shown}, ... ({} in all)", all.len())
        } else {
            shown
        }
    }
}

/// Our form of the message `m` of `dbc`.
fn message(dbc: &Dbc, m: &can_dbc::Message) -> MessageDef {
    let (id, extended) = match m.id {
        MessageId::Standard(id) => (u32::from(id), false),
        MessageId::Extended(id) => (id, true),
    };
    let layout_of = |s: &can_dbc::Signal| {
        let kind = match dbc.extended_value_type_for_signal(m.id, &s.name) {
            Some(SignalExtendedValueType::IEEEfloat32Bit) => Kind::F32,
            Some(SignalExtendedValueType::IEEEdouble64bit) => Kind::F64,
            _ => Kind::Int {
                signed: s.value_type == ValueType::Signed,
            },
        };
        Layout::new(
            s.start_bit,
            s.size,
            s.byte_order == ByteOrder::BigEndian,
            kind,
        )
    };
    let extended_mux = dbc.extended_multiplex.iter().any(|x| x.message_id == m.id);
    let muxes: Vec<&can_dbc::Signal> = m
        .signals
        .iter()
        .filter(|s| {
            matches!(
                s.multiplexer_indicator,
                MultiplexIndicator::Multiplexor
                    | MultiplexIndicator::MultiplexorAndMultiplexedSignal(_)
            )
        })
        .collect();
    let mux = match muxes.as_slice() {
        [] => None,
        [one] if !extended_mux
            && one.multiplexer_indicator == MultiplexIndicator::Multiplexor =>
        {
            Some(layout_of(one))
        }
        _ => Some(Err(
            "extended multiplexing (several multiplexors, SG_MUL_VAL_), which this reader does not decode"
                .to_string(),
        )),
    };
    let signals = m
        .signals
        .iter()
        .map(|s| {
            let (mux_value, layout) = match s.multiplexer_indicator {
                MultiplexIndicator::MultiplexedSignal(v) => match &mux {
                    Some(Ok(_)) => (Some(v), layout_of(s)),
                    Some(Err(why)) => (Some(v), Err(why.clone())),
                    None => (Some(v), Err("multiplexed without a multiplexor".into())),
                },
                MultiplexIndicator::MultiplexorAndMultiplexedSignal(v) => (
                    Some(v),
                    Err("extended multiplexing, which this reader does not decode".into()),
                ),
                _ => (None, layout_of(s)),
            };
            SignalDef {
                name: s.name.clone(),
                layout,
                factor: s.factor,
                offset: s.offset,
                mux: mux_value,
            }
        })
        .collect();
    MessageDef {
        name: m.name.clone(),
        id,
        extended,
        size: m.size,
        mux,
        signals,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DBC: &str = r#"VERSION ""

NS_ :

BS_:

BU_: ECU

BO_ 257 IMU: 8 ECU
 SG_ LongAccel : 0|16@1- (0.001,0) [-32|32] "m/s2" Vector__XXX
 SG_ YawRate : 23|16@0- (0.0001,0) [-3|3] "rad/s" Vector__XXX

BO_ 258 Wheels: 8 ECU
 SG_ Mux M : 0|2@1+ (1,0) [0|3] "" Vector__XXX
 SG_ Front m0 : 8|16@1+ (0.01,-10) [0|600] "rad/s" Vector__XXX
 SG_ Rear m1 : 8|16@1+ (0.01,-10) [0|600] "rad/s" Vector__XXX

BO_ 2566914305 Speed: 8 ECU
 SG_ Vx : 0|64@1- (1,0) [0|0] "m/s" Vector__XXX

SIG_VALTYPE_ 2566914305 Vx : 2;
"#;

    #[test]
    fn a_dbc_gives_layouts_floats_multiplexing_and_names() {
        let db = Database::parse(DBC.as_bytes(), Path::new("car.dbc")).unwrap();
        assert_eq!(db.messages.len(), 3);
        let (mi, si) = db.find("IMU.YawRate").ok().unwrap();
        let imu = &db.messages[mi];
        assert_eq!((imu.id, imu.extended, imu.size), (257, false, 8));
        let yaw = &imu.signals[si];
        assert_eq!((yaw.factor, yaw.mux), (0.0001, None));
        // Motorola 16 bits with the MSB at bit 23: bytes 2-3.
        assert_eq!(
            yaw.layout.as_ref().unwrap().raw(&[0, 0, 0xFF, 0x38]),
            Some(-200.0)
        );
        let (wi, ri) = db.find("Rear").ok().unwrap();
        assert_eq!(db.messages[wi].signals[ri].mux, Some(1));
        assert!(matches!(db.messages[wi].mux, Some(Ok(_))));
        let (vi, xi) = db.find("Speed.Vx").ok().unwrap();
        assert!(db.messages[vi].extended);
        assert_eq!(db.messages[vi].id, 0x1900_0101);
        let v = db.messages[vi].signals[xi].layout.as_ref().unwrap();
        assert_eq!(v.raw(&2.5f64.to_le_bytes()), Some(2.5));
        assert!(matches!(db.find("IMU.Nope"), Err(Lookup::Missing)));
        assert!(db.names().contains("Wheels.Front"));
    }

    #[test]
    fn a_file_that_is_not_a_dbc_is_malformed_with_the_parsers_position() {
        let e = Database::parse(b"BO_ x IMU: 8 ECU\n", Path::new("bad.dbc")).unwrap_err();
        let text = e.to_string();
        assert!(text.starts_with("bad.dbc: not a DBC file"), "{text}");
        assert!(text.contains("1:"), "{text}");
    }
}
