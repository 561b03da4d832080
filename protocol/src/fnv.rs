// FNV-1a, 64 bits: a digest that is the same on every platform and compiler (std's hasher
// is not). It guards against accidents, not attacks. The worker's build script includes this
// file as it is (`include!`), so it holds nothing but these two items.

/// FNV-1a's starting value.
pub const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// `hash` (start from [`FNV_OFFSET`]) extended by `bytes`.
pub fn fnv1a(bytes: &[u8], mut hash: u64) -> u64 {
    for b in bytes {
        hash ^= *b as u64;
        hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
    }
    hash
}
