//! A minimal zip writer (deflate via `flate2`, CRC-32 via `crc32fast`): the FMU container
//! is a plain zip archive of a few files, no directories entries, no zip64.

use std::io::Write;

/// Local header, data and central-directory entry of each file.
pub fn archive(files: &[(&str, &[u8])]) -> std::io::Result<Vec<u8>> {
    let mut out = Vec::new();
    let mut central = Vec::new();
    for (name, data) in files {
        let mut enc = flate2::write::DeflateEncoder::new(Vec::new(), flate2::Compression::best());
        enc.write_all(data)?;
        let packed = enc.finish()?;
        let crc = crc32fast::hash(data);
        let too_big = |n: usize| {
            u32::try_from(n).map_err(|_| std::io::Error::other("a file over 4 GiB needs zip64"))
        };
        let (size, packed_size, offset) = (
            too_big(data.len())?,
            too_big(packed.len())?,
            too_big(out.len())?,
        );
        let name_len =
            u16::try_from(name.len()).map_err(|_| std::io::Error::other("file name too long"))?;
        // 1980-01-01 00:00: a fixed date keeps two exports byte-identical.
        let (time, date) = (0u16, (1u16 << 5) | 1);
        let mut local = Vec::new();
        local.extend(0x0403_4b50u32.to_le_bytes());
        local.extend(20u16.to_le_bytes()); // version needed
        local.extend(0u16.to_le_bytes()); // flags
        local.extend(8u16.to_le_bytes()); // deflate
        local.extend(time.to_le_bytes());
        local.extend(date.to_le_bytes());
        local.extend(crc.to_le_bytes());
        local.extend(packed_size.to_le_bytes());
        local.extend(size.to_le_bytes());
        local.extend(name_len.to_le_bytes());
        local.extend(0u16.to_le_bytes()); // extra
        local.extend(name.as_bytes());
        out.extend(&local);
        out.extend(&packed);
        central.extend(0x0201_4b50u32.to_le_bytes());
        central.extend(20u16.to_le_bytes()); // made by
        central.extend(20u16.to_le_bytes()); // needed
        central.extend(0u16.to_le_bytes());
        central.extend(8u16.to_le_bytes());
        central.extend(time.to_le_bytes());
        central.extend(date.to_le_bytes());
        central.extend(crc.to_le_bytes());
        central.extend(packed_size.to_le_bytes());
        central.extend(size.to_le_bytes());
        central.extend(name_len.to_le_bytes());
        central.extend(0u16.to_le_bytes()); // extra
        central.extend(0u16.to_le_bytes()); // comment
        central.extend(0u16.to_le_bytes()); // disk
        central.extend(0u16.to_le_bytes()); // internal attributes
        central.extend(0u32.to_le_bytes()); // external attributes
        central.extend(offset.to_le_bytes());
        central.extend(name.as_bytes());
    }
    let count = u16::try_from(files.len()).map_err(|_| std::io::Error::other("too many files"))?;
    let cd_offset =
        u32::try_from(out.len()).map_err(|_| std::io::Error::other("archive over 4 GiB"))?;
    let cd_size =
        u32::try_from(central.len()).map_err(|_| std::io::Error::other("archive over 4 GiB"))?;
    out.extend(&central);
    out.extend(0x0605_4b50u32.to_le_bytes());
    out.extend(0u16.to_le_bytes());
    out.extend(0u16.to_le_bytes());
    out.extend(count.to_le_bytes());
    out.extend(count.to_le_bytes());
    out.extend(cd_size.to_le_bytes());
    out.extend(cd_offset.to_le_bytes());
    out.extend(0u16.to_le_bytes());
    Ok(out)
}
