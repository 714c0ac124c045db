//! A minimal zip writer (PKZIP 2.0: deflate, CRC-32, no zip64), enough for an FMU: entries in
//! the order given, fixed timestamps (1980-01-01, so the same inputs give the same bytes), Unix
//! modes kept (the shared library stays executable).

use flate2::Crc;
use flate2::write::DeflateEncoder;
use std::io::{self, Write};

/// One file of the archive.
pub struct Entry<'a> {
    /// Path inside the archive, `/`-separated.
    pub name: &'a str,
    /// Contents.
    pub data: &'a [u8],
    /// Unix mode (e.g. `0o644`, `0o755`).
    pub mode: u32,
}

fn le16(out: &mut Vec<u8>, x: u16) {
    out.extend_from_slice(&x.to_le_bytes());
}

fn le32(out: &mut Vec<u8>, x: u32) {
    out.extend_from_slice(&x.to_le_bytes());
}

fn too_big(what: &str) -> io::Error {
    io::Error::new(
        io::ErrorKind::InvalidInput,
        format!("{what} too large for a zip without zip64"),
    )
}

/// The archive of `entries`.
pub fn archive(entries: &[Entry<'_>]) -> io::Result<Vec<u8>> {
    const DOS_DATE: u16 = (1 << 5) | 1; // 1980-01-01
    let mut out = Vec::new();
    let mut central = Vec::new();
    for e in entries {
        let mut crc = Crc::new();
        crc.update(e.data);
        let mut enc = DeflateEncoder::new(Vec::new(), flate2::Compression::default());
        enc.write_all(e.data)?;
        let packed = enc.finish()?;
        let (method, body): (u16, &[u8]) = if packed.len() < e.data.len() {
            (8, &packed)
        } else {
            (0, e.data)
        };
        let size = u32::try_from(e.data.len()).map_err(|_| too_big(e.name))?;
        let csize = u32::try_from(body.len()).map_err(|_| too_big(e.name))?;
        let name_len = u16::try_from(e.name.len()).map_err(|_| too_big(e.name))?;
        let offset = u32::try_from(out.len()).map_err(|_| too_big("archive"))?;
        // Local file header.
        le32(&mut out, 0x0403_4b50);
        le16(&mut out, 20);
        le16(&mut out, 0x0800); // UTF-8 names
        le16(&mut out, method);
        le16(&mut out, 0);
        le16(&mut out, DOS_DATE);
        le32(&mut out, crc.sum());
        le32(&mut out, csize);
        le32(&mut out, size);
        le16(&mut out, name_len);
        le16(&mut out, 0);
        out.extend_from_slice(e.name.as_bytes());
        out.extend_from_slice(body);
        // Central directory record.
        le32(&mut central, 0x0201_4b50);
        le16(&mut central, (3 << 8) | 20); // made by Unix, version 2.0
        le16(&mut central, 20);
        le16(&mut central, 0x0800);
        le16(&mut central, method);
        le16(&mut central, 0);
        le16(&mut central, DOS_DATE);
        le32(&mut central, crc.sum());
        le32(&mut central, csize);
        le32(&mut central, size);
        le16(&mut central, name_len);
        le16(&mut central, 0);
        le16(&mut central, 0);
        le16(&mut central, 0);
        le16(&mut central, 0);
        le32(&mut central, (0o100_000 | e.mode) << 16);
        le32(&mut central, offset);
        central.extend_from_slice(e.name.as_bytes());
    }
    let n = u16::try_from(entries.len()).map_err(|_| too_big("entry count"))?;
    let cd_offset = u32::try_from(out.len()).map_err(|_| too_big("archive"))?;
    let cd_size = u32::try_from(central.len()).map_err(|_| too_big("directory"))?;
    out.extend_from_slice(&central);
    le32(&mut out, 0x0605_4b50);
    le16(&mut out, 0);
    le16(&mut out, 0);
    le16(&mut out, n);
    le16(&mut out, n);
    le32(&mut out, cd_size);
    le32(&mut out, cd_offset);
    le16(&mut out, 0);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use flate2::read::DeflateDecoder;
    use std::io::Read;

    #[test]
    fn entries_come_back_from_the_local_headers() {
        let big = "abc".repeat(1000);
        let entries = [
            Entry {
                name: "a.txt",
                data: big.as_bytes(),
                mode: 0o644,
            },
            Entry {
                name: "b/c.bin",
                data: &[1, 2, 3],
                mode: 0o755,
            },
        ];
        let z = archive(&entries).unwrap();
        // First entry: deflated, then inflated back.
        let u16_at = |i: usize| u16::from_le_bytes([z[i], z[i + 1]]);
        let u32_at = |i: usize| u32::from_le_bytes([z[i], z[i + 1], z[i + 2], z[i + 3]]);
        assert_eq!(u32_at(0), 0x0403_4b50);
        assert_eq!(u16_at(8), 8);
        let csize = u32_at(18) as usize;
        let start = 30 + u16_at(26) as usize;
        let mut back = String::new();
        DeflateDecoder::new(&z[start..start + csize])
            .read_to_string(&mut back)
            .unwrap();
        assert_eq!(back, big);
        // Second: stored (deflate would not be smaller).
        let second = start + csize;
        assert_eq!(u16_at(second + 8), 0);
        assert_eq!(&z[second + 30 + 7..second + 30 + 10], &[1, 2, 3]);
        // End of central directory: two entries.
        let end = z.len() - 22;
        assert_eq!(u32_at(end), 0x0605_4b50);
        assert_eq!(u16_at(end + 10), 2);
        // Deterministic.
        assert_eq!(archive(&entries).unwrap(), z);
    }
}
