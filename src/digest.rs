//! A 64-bit FNV-1a digest (Fowler, Noll & Vo), written as 16 hex digits: how run files recognise
//! the study and the case table they belong to. It detects accidental mismatches (another seed,
//! an edited study, a copied file); it is not a cryptographic hash.

const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const PRIME: u64 = 0x0000_0100_0000_01b3;

/// The digest of `bytes`.
pub fn digest(bytes: &[u8]) -> String {
    let mut h = Fnv::new();
    h.update(bytes);
    h.hex()
}

/// A digest taken piece by piece, for files streamed out or read back in parts: the digest of
/// the concatenation of every `update`.
#[derive(Debug, Clone, Copy)]
pub struct Fnv(u64);

impl Default for Fnv {
    fn default() -> Self {
        Fnv::new()
    }
}

impl Fnv {
    pub fn new() -> Fnv {
        Fnv(OFFSET)
    }
    pub fn update(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(PRIME);
        }
    }
    /// The 16 hex digits of what has been seen so far.
    pub fn hex(&self) -> String {
        format!("{:016x}", self.0)
    }
}

/// The digest of the file at `path`, read in pieces (memory does not grow with the file).
pub fn digest_file(path: &std::path::Path) -> std::io::Result<String> {
    use std::io::Read;
    let mut f = std::fs::File::open(path)?;
    let mut h = Fnv::new();
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let k = f.read(&mut buf)?;
        if k == 0 {
            return Ok(h.hex());
        }
        h.update(&buf[..k]);
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn matches_the_published_fnv1a_test_vectors() {
        assert_eq!(super::digest(b""), "cbf29ce484222325");
        assert_eq!(super::digest(b"a"), "af63dc4c8601ec8c");
        assert_eq!(super::digest(b"foobar"), "85944171f73967e8");
        let mut h = super::Fnv::new();
        h.update(b"foo");
        h.update(b"bar");
        assert_eq!(h.hex(), "85944171f73967e8");
    }
}
