//! The checksum legged_sdk appends to every low-level packet.
//!
//! Facts (legged_sdk `crc32(unsigned int*, unsigned int)` in the shipped `libunitree_legged_sdk.a`,
//! and the reverse-engineered free-dog-sdk `genCrc`): CRC-32 with polynomial 0x04C11DB7, initial
//! register 0xFFFFFFFF, no input/output reflection, no final XOR, fed one 32-bit word at a time
//! (the word read little-endian from the packet, then shifted in most-significant bit first). It
//! covers `(len >> 2) − 1` words from byte 0 — the Go1 SDK's `refineCmd` passes 0x98 = 152 words for
//! the 614-byte LowCmd — and is stored little-endian in the packet's last four bytes. Because the
//! word count is rounded down, a few bytes just before the CRC are not covered (Go1 LowCmd
//! 608..610), which is the SDK's behaviour, reproduced here on purpose.

/// Generator polynomial (MSB-first form).
pub const POLYNOMIAL: u32 = 0x04C1_1DB7;
/// Initial register value.
pub const INIT: u32 = 0xFFFF_FFFF;

/// Byte-at-a-time table of the MSB-first CRC with [`POLYNOMIAL`], built at compile time.
const TABLE: [u32; 256] = {
    let mut table = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut crc = (i as u32) << 24;
        let mut bit = 0;
        while bit < 8 {
            crc = if crc & 0x8000_0000 != 0 {
                (crc << 1) ^ POLYNOMIAL
            } else {
                crc << 1
            };
            bit += 1;
        }
        table[i] = crc;
        i += 1;
    }
    table
};

/// CRC over `bytes` taken as consecutive little-endian 32-bit words; a trailing partial word is
/// ignored (as the SDK's word count does).
///
/// Feeding a little-endian word most-significant bit first is feeding its bytes 3, 2, 1, 0 to a
/// byte-wise MSB-first CRC, which is what the table loop does (≈ 8× fewer steps than the SDK's
/// bit loop; [`crc32_words_bitwise`] is that loop, kept as the cross-check).
pub fn crc32_words(bytes: &[u8]) -> u32 {
    let mut crc = INIT;
    for chunk in bytes.chunks_exact(4) {
        for &b in [chunk[3], chunk[2], chunk[1], chunk[0]].iter() {
            crc = (crc << 8) ^ TABLE[((crc >> 24) as u8 ^ b) as usize];
        }
    }
    crc
}

/// The same CRC computed one bit at a time, word by word, as the SDK's `crc32` does.
pub fn crc32_words_bitwise(bytes: &[u8]) -> u32 {
    let mut crc = INIT;
    for chunk in bytes.chunks_exact(4) {
        let word = u32::from_le_bytes([chunk[0], chunk[1], chunk[2], chunk[3]]);
        for bit in (0..32).rev() {
            let feedback = (crc >> 31) ^ ((word >> bit) & 1);
            crc <<= 1;
            if feedback != 0 {
                crc ^= POLYNOMIAL;
            }
        }
    }
    crc
}

/// Number of bytes a packet of `len` bytes has under its CRC: `((len >> 2) − 1) · 4`.
pub const fn covered_len(len: usize) -> usize {
    if len < 4 { 0 } else { ((len >> 2) - 1) * 4 }
}

/// The CRC a packet of `packet.len()` bytes must carry in its last four bytes.
pub fn packet_crc(packet: &[u8]) -> u32 {
    crc32_words(&packet[..covered_len(packet.len())])
}

/// Writes [`packet_crc`] into the last four bytes (little-endian). Packets shorter than 4 bytes
/// are left alone.
pub fn seal(packet: &mut [u8]) {
    let n = packet.len();
    if n < 4 {
        return;
    }
    let crc = packet_crc(packet);
    packet[n - 4..].copy_from_slice(&crc.to_le_bytes());
}

/// The CRC stored in the last four bytes, if the packet has them.
pub fn stored_crc(packet: &[u8]) -> Option<u32> {
    let n = packet.len();
    if n < 4 {
        return None;
    }
    Some(u32::from_le_bytes([
        packet[n - 4],
        packet[n - 3],
        packet[n - 2],
        packet[n - 1],
    ]))
}
