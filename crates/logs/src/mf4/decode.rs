//! One channel's value out of a record: the raw value by data type and bit position
//! (`##CN`: cn_data_type, cn_byte_offset, cn_bit_offset, cn_bit_count), the physical value by
//! conversion (`##CC`, ASAM MDF 4.1.1 section 6.17), and the invalidation bit (cn_flags bit 1,
//! cn_inval_bit_pos in the record's cg_inval_bytes). Decoders are built and checked against the
//! record size once, when the file is opened, so decoding a row cannot fail.

/// How the raw value is stored.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Raw {
    /// IEEE 754 binary64, little endian.
    F64,
    /// IEEE 754 binary32, little endian.
    F32,
    /// IEEE 754 binary16, little endian.
    F16,
    /// IEEE 754 binary64 / binary32, big endian.
    F64Be,
    F32Be,
    /// An integer of `bits` bits starting `shift` bits into the `bytes` little-endian bytes at
    /// the channel's offset, sign-extended if `signed`.
    Int {
        bytes: u8,
        shift: u8,
        bits: u8,
        signed: bool,
    },
    /// A byte-aligned big-endian integer of `bytes` bytes.
    IntBe {
        bytes: u8,
        signed: bool,
    },
    /// No stored value: the record index (virtual master and virtual data channels).
    Index,
}

impl Raw {
    /// Whether the raw value is an integer (conversion type 6 compares integers inclusively).
    fn is_int(self) -> bool {
        matches!(self, Raw::Int { .. } | Raw::IntBe { .. } | Raw::Index)
    }
}

/// A conversion from raw to physical value.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Conversion {
    /// Type 0: physical = raw.
    Identity,
    /// Type 1: physical = offset + factor · raw.
    Linear { offset: f64, factor: f64 },
    /// Type 2: physical = (p1 x² + p2 x + p3) / (p4 x² + p5 x + p6).
    Rational([f64; 6]),
    /// Types 4 and 5: value-to-value table, `keys` ascending; with interpolation (type 4:
    /// linear between keys, clamped outside) or without (type 5: the nearest key's value, the
    /// lower one on a tie).
    Table {
        keys: Vec<f64>,
        values: Vec<f64>,
        interpolate: bool,
    },
    /// Type 6: value range to value: `values[i]` where `lower[i] <= raw < upper[i]` (`<=` for
    /// integer raw values), else `default`.
    Range {
        lower: Vec<f64>,
        upper: Vec<f64>,
        values: Vec<f64>,
        default: f64,
    },
    /// Types 7, 8 and 11 (value-to-text, value-range-to-text, bit-field text): the texts name
    /// the raw values of an enum, which read as their numeric codes. A raw value that is not
    /// among a value-to-text table's `keys` goes through its default conversion `fallback` if
    /// it has one (a `##CC` as the table's default).
    Codes {
        keys: Vec<f64>,
        fallback: Option<Box<Conversion>>,
    },
}

impl Conversion {
    /// Parses a `##CC` block's type and value parameters; `None` if the conversion does not
    /// give a number (text, algebraic formula, bit field).
    pub fn from_cc(cc_type: u8, vals: &[f64]) -> Option<Conversion> {
        match cc_type {
            0 => Some(Conversion::Identity),
            1 => match vals {
                [offset, factor, ..] => Some(Conversion::Linear {
                    offset: *offset,
                    factor: *factor,
                }),
                _ => None,
            },
            2 => vals
                .get(..6)
                .and_then(|v| v.try_into().ok())
                .map(Conversion::Rational),
            4 | 5 => {
                let pairs = vals.chunks_exact(2);
                let keys: Vec<f64> = pairs.clone().map(|p| p[0]).collect();
                let values: Vec<f64> = pairs.map(|p| p[1]).collect();
                let sorted = keys.windows(2).all(|w| w[0] <= w[1]);
                (!keys.is_empty() && sorted).then_some(Conversion::Table {
                    keys,
                    values,
                    interpolate: cc_type == 4,
                })
            }
            6 => {
                let (&default, triples) = vals.split_last()?;
                let t = triples.chunks_exact(3);
                Some(Conversion::Range {
                    lower: t.clone().map(|p| p[0]).collect(),
                    upper: t.clone().map(|p| p[1]).collect(),
                    values: t.map(|p| p[2]).collect(),
                    default,
                })
            }
            _ => None,
        }
    }

    fn apply(&self, x: f64, int: bool) -> f64 {
        match self {
            Conversion::Identity => x,
            Conversion::Linear { offset, factor } => offset + factor * x,
            Conversion::Rational([p1, p2, p3, p4, p5, p6]) => {
                (p1 * x * x + p2 * x + p3) / (p4 * x * x + p5 * x + p6)
            }
            Conversion::Table {
                keys,
                values,
                interpolate,
            } => table(keys, values, *interpolate, x),
            Conversion::Range {
                lower,
                upper,
                values,
                default,
            } => lower
                .iter()
                .zip(upper)
                .zip(values)
                .find(|((lo, hi), _)| **lo <= x && (x < **hi || (int && x <= **hi)))
                .map_or(*default, |(_, v)| *v),
            Conversion::Codes { keys, fallback } => match fallback {
                Some(f) if !keys.contains(&x) => f.apply(x, int),
                _ => x,
            },
        }
    }
}

/// Table look-up (conversion types 4 and 5) over ascending `keys`.
fn table(keys: &[f64], values: &[f64], interpolate: bool, x: f64) -> f64 {
    let i = keys.partition_point(|k| *k < x);
    let (Some(&k_hi), Some(&v_hi)) = (keys.get(i), values.get(i)) else {
        return values.last().copied().unwrap_or(f64::NAN);
    };
    let Some(j) = i.checked_sub(1) else {
        return v_hi;
    };
    let (Some(&k_lo), Some(&v_lo)) = (keys.get(j), values.get(j)) else {
        return v_hi;
    };
    if interpolate {
        if k_hi == k_lo {
            v_hi
        } else {
            v_lo + (v_hi - v_lo) * (x - k_lo) / (k_hi - k_lo)
        }
    } else if (x - k_hi).abs() >= (x - k_lo).abs() {
        v_lo
    } else {
        v_hi
    }
}

/// Decodes one channel from a record.
#[derive(Clone, Debug)]
pub(super) struct Decoder {
    /// Byte offset in the record (record id included).
    pub offset: usize,
    pub raw: Raw,
    pub conversion: Conversion,
    /// Invalidation bit: byte offset in the record and bit mask; `None` if always valid.
    pub invalid: Option<(usize, u8)>,
    /// cn_flags bit 0: every value is invalid.
    pub all_invalid: bool,
}

impl Decoder {
    /// Bytes of the record the stored value occupies, after `offset`.
    pub fn width(&self) -> usize {
        match self.raw {
            Raw::F64 | Raw::F64Be => 8,
            Raw::F32 | Raw::F32Be => 4,
            Raw::F16 => 2,
            Raw::Int { bytes, .. } | Raw::IntBe { bytes, .. } => usize::from(bytes),
            Raw::Index => 0,
        }
    }

    /// The physical value of record number `index` (0-based) held in `rec`, `NaN` if invalid.
    /// `rec` must hold `offset + width()` bytes and the invalidation byte (checked at open);
    /// a shorter record gives `NaN`.
    #[inline]
    pub fn decode(&self, rec: &[u8], index: u64) -> f64 {
        if self.all_invalid {
            return f64::NAN;
        }
        if let Some((byte, mask)) = self.invalid
            && rec.get(byte).is_none_or(|b| b & mask != 0)
        {
            return f64::NAN;
        }
        let x = match self.raw {
            Raw::F64 => match rec.get(self.offset..self.offset + 8) {
                Some(b) => f64::from_le_bytes(array(b)),
                None => return f64::NAN,
            },
            Raw::F32 => match rec.get(self.offset..self.offset + 4) {
                Some(b) => f64::from(f32::from_le_bytes(array(b))),
                None => return f64::NAN,
            },
            Raw::F16 => match rec.get(self.offset..self.offset + 2) {
                Some(b) => f16_to_f64(u16::from_le_bytes(array(b))),
                None => return f64::NAN,
            },
            Raw::F64Be => match rec.get(self.offset..self.offset + 8) {
                Some(b) => f64::from_be_bytes(array(b)),
                None => return f64::NAN,
            },
            Raw::F32Be => match rec.get(self.offset..self.offset + 4) {
                Some(b) => f64::from(f32::from_be_bytes(array(b))),
                None => return f64::NAN,
            },
            Raw::Int {
                bytes,
                shift,
                bits,
                signed,
            } => {
                let Some(b) = rec.get(self.offset..self.offset + usize::from(bytes)) else {
                    return f64::NAN;
                };
                let mut w = [0u8; 8];
                w.get_mut(..b.len())
                    .map(|d| d.copy_from_slice(b))
                    .unwrap_or_default();
                int_value(u64::from_le_bytes(w) >> shift, bits, signed)
            }
            Raw::IntBe { bytes, signed } => {
                let Some(b) = rec.get(self.offset..self.offset + usize::from(bytes)) else {
                    return f64::NAN;
                };
                let v = b.iter().fold(0u64, |acc, &d| (acc << 8) | u64::from(d));
                int_value(v, bytes * 8, signed)
            }
            Raw::Index => index as f64,
        };
        match self.conversion {
            Conversion::Identity => x,
            Conversion::Linear { offset, factor } => offset + factor * x,
            ref c => c.apply(x, self.raw.is_int()),
        }
    }
}

/// The low `bits` bits of `v` as a number, two's complement if `signed`.
#[inline]
fn int_value(v: u64, bits: u8, signed: bool) -> f64 {
    let bits = u32::from(bits.clamp(1, 64));
    let v = if bits == 64 {
        v
    } else {
        v & ((1u64 << bits) - 1)
    };
    if signed {
        let s = 64 - bits;
        (((v << s) as i64) >> s) as f64
    } else {
        v as f64
    }
}

/// The first N bytes of `b` (callers pass exactly N).
#[inline]
fn array<const N: usize>(b: &[u8]) -> [u8; N] {
    let mut a = [0u8; N];
    a.iter_mut().zip(b).for_each(|(d, s)| *d = *s);
    a
}

/// IEEE 754 binary16 to f64.
fn f16_to_f64(h: u16) -> f64 {
    let sign = if h & 0x8000 != 0 { -1.0 } else { 1.0 };
    let exp = i32::from((h >> 10) & 0x1f);
    let frac = f64::from(h & 0x3ff);
    match exp {
        0 => sign * frac * 2f64.powi(-24),
        31 if frac == 0.0 => sign * f64::INFINITY,
        31 => f64::NAN,
        e => sign * (1.0 + frac / 1024.0) * 2f64.powi(e - 15),
    }
}

/// Builds the raw layout of a channel from its `##CN` fields; `Err` says why the channel is not
/// a number this reader decodes.
pub(super) fn raw_layout(data_type: u8, bit_offset: u8, bit_count: u32) -> Result<Raw, String> {
    let aligned_bytes = (bit_offset == 0 && bit_count % 8 == 0 && (8..=64).contains(&bit_count))
        .then_some((bit_count / 8) as u8);
    match (data_type, bit_count, bit_offset) {
        (4, 64, 0) => Ok(Raw::F64),
        (4, 32, 0) => Ok(Raw::F32),
        (4, 16, 0) => Ok(Raw::F16),
        (5, 64, 0) => Ok(Raw::F64Be),
        (5, 32, 0) => Ok(Raw::F32Be),
        (4 | 5, n, o) => Err(format!("float of {n} bits at bit offset {o}")),
        (0 | 2, 1..=64, 0..=7) => {
            let span = u32::from(bit_offset) + bit_count;
            if span > 64 {
                return Err(format!(
                    "integer of {bit_count} bits at bit offset {bit_offset} spans 9 bytes"
                ));
            }
            Ok(Raw::Int {
                bytes: span.div_ceil(8) as u8,
                shift: bit_offset,
                bits: bit_count as u8,
                signed: data_type == 2,
            })
        }
        (1 | 3, _, _) => aligned_bytes
            .map(|bytes| Raw::IntBe {
                bytes,
                signed: data_type == 3,
            })
            .ok_or_else(|| {
                format!("big-endian integer of {bit_count} bits at bit offset {bit_offset}")
            }),
        (0..=3, n, o) => Err(format!("integer of {n} bits at bit offset {o}")),
        (t, _, _) => Err(format!("data type {t} is not numeric")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dec(raw: Raw, conversion: Conversion) -> Decoder {
        Decoder {
            offset: 1,
            raw,
            conversion,
            invalid: Some((0, 0x04)),
            all_invalid: false,
        }
    }

    #[test]
    fn integers_of_any_width_and_bit_offset_decode_with_sign() {
        // 12-bit signed value -3 (0xFFD) at bit offset 4 of bytes 1..3: 0xFFD << 4 = 0xFFD0.
        let rec = [0u8, 0xD0, 0xFF, 0x00];
        let r = raw_layout(2, 4, 12).unwrap();
        assert_eq!(
            r.clone(),
            Raw::Int {
                bytes: 2,
                shift: 4,
                bits: 12,
                signed: true
            }
        );
        assert_eq!(dec(r, Conversion::Identity).decode(&rec, 0), -3.0);
        let u = raw_layout(0, 4, 12).unwrap();
        assert_eq!(dec(u, Conversion::Identity).decode(&rec, 0), 4093.0);
        // Big-endian u16 0x0102 = 258.
        let be = raw_layout(1, 0, 16).unwrap();
        assert_eq!(dec(be, Conversion::Identity).decode(&[0, 1, 2], 0), 258.0);
        // u64 max and i64 min stay exact to f64 rounding.
        let rec = [0u8, 0, 0, 0, 0, 0, 0, 0, 0x80];
        let i = raw_layout(2, 0, 64).unwrap();
        assert_eq!(
            dec(i, Conversion::Identity).decode(&rec, 0),
            -(2f64.powi(63))
        );
        assert!(raw_layout(7, 0, 8).is_err());
        assert!(raw_layout(0, 7, 64).is_err());
    }

    #[test]
    fn invalidation_bit_and_conversions() {
        let lin = Conversion::from_cc(1, &[1.0, 0.5]).unwrap();
        let d = dec(
            Raw::Int {
                bytes: 1,
                shift: 0,
                bits: 8,
                signed: false,
            },
            lin,
        );
        assert_eq!(d.decode(&[0x00, 10], 0), 6.0);
        assert!(d.decode(&[0x04, 10], 0).is_nan());
        assert_eq!(d.decode(&[0xFB, 10], 0), 6.0);
        // Rational x / (x + 1) at x = 3.
        let rat = Conversion::from_cc(2, &[0.0, 1.0, 0.0, 0.0, 1.0, 1.0]).unwrap();
        assert_eq!(rat.apply(3.0, false), 0.75);
        // Table with interpolation, clamped outside.
        let t = Conversion::from_cc(4, &[0.0, 10.0, 2.0, 20.0]).unwrap();
        assert_eq!(t.apply(1.0, false), 15.0);
        assert_eq!(t.apply(-5.0, false), 10.0);
        assert_eq!(t.apply(5.0, false), 20.0);
        // Without interpolation: nearest key, the lower on a tie.
        let t = Conversion::from_cc(5, &[0.0, 10.0, 2.0, 20.0]).unwrap();
        assert_eq!(t.apply(1.0, false), 10.0);
        assert_eq!(t.apply(1.5, false), 20.0);
        // Ranges: [0, 1) -> 5, else default 9; integer raw values include the upper bound.
        let r = Conversion::from_cc(6, &[0.0, 1.0, 5.0, 9.0]).unwrap();
        assert_eq!(r.apply(0.5, false), 5.0);
        assert_eq!(r.apply(1.0, false), 9.0);
        assert_eq!(r.apply(1.0, true), 5.0);
        // Enum codes: the raw value, or the default conversion outside the table.
        let e = Conversion::Codes {
            keys: vec![0.0, 1.0, 2.0],
            fallback: Some(Box::new(Conversion::Linear {
                offset: 0.0,
                factor: 10.0,
            })),
        };
        assert_eq!(e.apply(2.0, true), 2.0);
        assert_eq!(e.apply(5.0, true), 50.0);
        let e = Conversion::Codes {
            keys: vec![],
            fallback: None,
        };
        assert_eq!(e.apply(7.0, true), 7.0);
        assert!(Conversion::from_cc(3, &[]).is_none());
        assert!(Conversion::from_cc(7, &[1.0]).is_none());
    }

    #[test]
    fn half_floats() {
        assert_eq!(f16_to_f64(0x3C00), 1.0);
        assert_eq!(f16_to_f64(0xC000), -2.0);
        assert_eq!(f16_to_f64(0x0001), 2f64.powi(-24));
        assert!(f16_to_f64(0x7E00).is_nan());
    }
}
