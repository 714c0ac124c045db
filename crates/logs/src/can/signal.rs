//! A DBC signal's raw bits out of a frame's payload, as DBC files lay them out (Vector's
//! convention, also cantools'): `start|size@order` with order 1 Intel (little endian, `start`
//! the least significant bit, bits numbered from bit 0 of byte 0 upwards) or 0 Motorola (big
//! endian, `start` the most significant bit in the "sawtooth" numbering: bit 7 of byte 0 is 7,
//! bit 0 of byte 0 is 0, bit 7 of byte 1 is 15); `+` unsigned, `-` two's complement;
//! `SIG_VALTYPE_` 1 or 2 an IEEE float of 32 or 64 bits. Physical value = raw · factor + offset.

/// How a signal's raw value is stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// An integer, two's complement if signed.
    Int {
        /// Sign-extended.
        signed: bool,
    },
    /// IEEE 754 binary32 (size 32).
    F32,
    /// IEEE 754 binary64 (size 64).
    F64,
}

/// Where a signal's bits are.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    /// First byte of the payload holding the signal.
    first: usize,
    /// Bytes holding it (1-9).
    bytes: usize,
    /// Shift of the signal's least significant bit within those bytes read as one integer
    /// (little endian for Intel, big endian for Motorola).
    shift: u32,
    /// Bits, 1-64.
    size: u32,
    big_endian: bool,
    kind: Kind,
}

impl Layout {
    /// The layout of `start|size@order`; `Err` says why it cannot be decoded (a size of 0 or
    /// over 64, a float of another size, bits beyond 64 bytes).
    pub fn new(start: u64, size: u64, big_endian: bool, kind: Kind) -> Result<Layout, String> {
        if !(1..=64).contains(&size) {
            return Err(format!("a signal of {size} bits (1 to 64 are decoded)"));
        }
        match (kind, size) {
            (Kind::F32, 32) | (Kind::F64, 64) | (Kind::Int { .. }, _) => {}
            (_, n) => return Err(format!("a float signal of {n} bits")),
        }
        if start >= 512 {
            return Err(format!("start bit {start} lies beyond 64 bytes"));
        }
        let (lsb_lin, msb_lin) = if big_endian {
            // Position in a big-endian bit numbering of the payload (0 = bit 7 of byte 0).
            let msb = (start / 8) * 8 + (7 - start % 8);
            (msb + size - 1, msb)
        } else {
            (start, start + size - 1)
        };
        let (first, last) = if big_endian {
            (msb_lin / 8, lsb_lin / 8)
        } else {
            (lsb_lin / 8, msb_lin / 8)
        };
        if last >= 64 {
            return Err(format!(
                "start bit {start} and {size} bits run beyond 64 bytes"
            ));
        }
        let bytes = (last - first + 1) as usize;
        let shift = if big_endian {
            // Bits after the signal's LSB to the end of its last byte.
            (7 - lsb_lin % 8) as u32
        } else {
            (lsb_lin % 8) as u32
        };
        Ok(Layout {
            first: first as usize,
            bytes,
            shift,
            size: size as u32,
            big_endian,
            kind,
        })
    }

    /// Bytes of payload the signal needs.
    pub fn needs(&self) -> usize {
        self.first + self.bytes
    }

    /// The raw value in `payload`, `None` if the payload is too short.
    #[inline]
    pub fn raw(&self, payload: &[u8]) -> Option<f64> {
        let b = payload.get(self.first..self.first + self.bytes)?;
        let word: u128 = if self.big_endian {
            b.iter().fold(0u128, |acc, &x| (acc << 8) | u128::from(x))
        } else {
            b.iter()
                .rev()
                .fold(0u128, |acc, &x| (acc << 8) | u128::from(x))
        };
        let mask = if self.size == 64 {
            u64::MAX
        } else {
            (1u64 << self.size) - 1
        };
        let v = ((word >> self.shift) as u64) & mask;
        Some(match self.kind {
            Kind::Int { signed: false } => v as f64,
            Kind::Int { signed: true } => {
                let s = 64 - self.size;
                (((v << s) as i64) >> s) as f64
            }
            Kind::F32 => f64::from(f32::from_bits(v as u32)),
            Kind::F64 => f64::from_bits(v),
        })
    }

    /// The raw value as an unsigned integer (a multiplexor's), `None` if the payload is too
    /// short.
    pub fn raw_unsigned(&self, payload: &[u8]) -> Option<u64> {
        let plain = Layout {
            kind: Kind::Int { signed: false },
            ..*self
        };
        plain.raw(payload).map(|v| v as u64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn int(start: u64, size: u64, be: bool, signed: bool) -> Layout {
        Layout::new(start, size, be, Kind::Int { signed }).unwrap()
    }

    #[test]
    fn intel_signals_count_bits_up_from_the_lsb_of_byte_0() {
        let p = [0x34, 0x12, 0xF0, 0xFF, 0, 0, 0, 0];
        assert_eq!(int(0, 16, false, false).raw(&p), Some(f64::from(0x1234)));
        // 12 bits from bit 4: 0x123.
        assert_eq!(int(4, 12, false, false).raw(&p), Some(f64::from(0x123)));
        // 16 signed bits from bit 16: 0xFFF0 = -16.
        assert_eq!(int(16, 16, false, true).raw(&p), Some(-16.0));
        assert_eq!(int(16, 16, false, false).raw(&p), Some(65520.0));
        // A 64-bit value spanning the whole frame; a 3-bit one inside a byte.
        let q = [0x80, 0, 0, 0, 0, 0, 0, 0x80];
        assert_eq!(
            int(0, 64, false, false).raw(&q),
            Some((0x8000_0000_0000_0080u64) as f64)
        );
        assert_eq!(int(5, 3, false, false).raw(&q), Some(4.0));
        // Too short a payload.
        assert_eq!(int(56, 8, false, false).raw(&p[..7]), None);
    }

    #[test]
    fn motorola_signals_start_at_their_msb_in_the_sawtooth_numbering() {
        // 16 bits, MSB at bit 7 of byte 0: bytes 0-1 big endian.
        let p = [0x12, 0x34, 0x56, 0, 0, 0, 0, 0];
        assert_eq!(int(7, 16, true, false).raw(&p), Some(f64::from(0x1234)));
        // 12 bits with the MSB at bit 3 of byte 0 (start 3): 0x2_34.
        assert_eq!(int(3, 12, true, false).raw(&p), Some(f64::from(0x234)));
        // 8 bits with the MSB at bit 3 of byte 1 (start 11): low nibble of byte 1, high
        // nibble of byte 2: 0x45.
        assert_eq!(int(11, 8, true, false).raw(&p), Some(f64::from(0x45)));
        // Signed: 0xFF80 = -128.
        assert_eq!(int(7, 16, true, true).raw(&[0xFF, 0x80]), Some(-128.0));
        assert_eq!(int(7, 16, true, false).needs(), 2);
    }

    #[test]
    fn floats_and_bad_layouts() {
        let x = 1.25f32.to_le_bytes();
        let f = Layout::new(0, 32, false, Kind::F32).unwrap();
        assert_eq!(f.raw(&x), Some(1.25));
        let y = (-3.5f64).to_be_bytes();
        let d = Layout::new(7, 64, true, Kind::F64).unwrap();
        assert_eq!(d.raw(&y), Some(-3.5));
        assert!(Layout::new(0, 16, false, Kind::F32).is_err());
        assert!(Layout::new(0, 0, false, Kind::Int { signed: false }).is_err());
        assert!(Layout::new(510, 8, false, Kind::Int { signed: false }).is_err());
        // A CAN FD signal at byte 60.
        let mut fd = [0u8; 64];
        fd[60] = 7;
        assert_eq!(int(480, 8, false, false).raw(&fd), Some(7.0));
    }
}
