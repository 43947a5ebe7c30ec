//! Packed occupancy bits (contract §2): bit i is bit (i mod 64) of u64 word ⌊i/64⌋.

/// A packed bitmap of `len` bits; 1 = collision. Unused trailing bits are always 0.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Bitmap {
    words: Vec<u64>,
    len: usize,
}

impl Bitmap {
    /// All-free bitmap of `len` bits.
    pub fn new(len: usize) -> Self {
        Bitmap {
            words: vec![0; len.div_ceil(64)],
            len,
        }
    }

    /// From packed words; fails if the length does not match or trailing bits are set.
    pub fn from_words(words: Vec<u64>, len: usize) -> Result<Self, String> {
        let b = Bitmap { words, len };
        b.check()?;
        Ok(b)
    }

    /// Number of bits.
    pub fn len(&self) -> usize {
        self.len
    }
    /// True when there are no bits.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// Packed words.
    pub fn words(&self) -> &[u64] {
        &self.words
    }
    /// Packed words, mutable. Callers must keep trailing bits 0 (see [`Bitmap::check`]).
    pub fn words_mut(&mut self) -> &mut [u64] {
        &mut self.words
    }

    /// Bit `i`.
    #[inline]
    pub fn get(&self, i: usize) -> bool {
        debug_assert!(i < self.len);
        (self.words[i >> 6] >> (i & 63)) & 1 == 1
    }

    /// Set bit `i` to `v`.
    #[inline]
    pub fn set(&mut self, i: usize, v: bool) {
        debug_assert!(i < self.len);
        let m = 1u64 << (i & 63);
        if v {
            self.words[i >> 6] |= m;
        } else {
            self.words[i >> 6] &= !m;
        }
    }

    /// Number of set bits.
    pub fn count_ones(&self) -> usize {
        self.words.iter().map(|w| w.count_ones() as usize).sum()
    }

    /// Bitwise OR with another bitmap of the same length.
    pub fn or_assign(&mut self, other: &Bitmap) {
        assert_eq!(self.len, other.len, "bitmap lengths differ");
        for (a, b) in self.words.iter_mut().zip(&other.words) {
            *a |= *b;
        }
    }

    /// OR the bits of `src` into bits `at .. at + src.len()` (used by shard merge, where the
    /// shards' bit runs start anywhere inside a word).
    pub fn or_bits_at(&mut self, at: usize, src: &Bitmap) {
        assert!(at + src.len <= self.len, "bit range past the end");
        let (w0, sh) = (at / 64, at % 64);
        for (k, &w) in src.words.iter().enumerate() {
            self.words[w0 + k] |= w << sh;
            if sh != 0 && w0 + k + 1 < self.words.len() {
                self.words[w0 + k + 1] |= w >> (64 - sh);
            }
        }
    }

    /// IEEE CRC-32 of the little-endian bytes (the file's `occupancy` section), computed in
    /// place: no copy of the bits.
    pub fn crc32(&self) -> u32 {
        super::file::crc32_words(&self.words)
    }

    /// Little-endian bytes, as stored in the file.
    pub fn to_le_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.words.len() * 8);
        for w in &self.words {
            out.extend_from_slice(&w.to_le_bytes());
        }
        out
    }

    /// Invariant checker: word count is ⌈len/64⌉ and unused trailing bits are 0.
    pub fn check(&self) -> Result<(), String> {
        if self.words.len() != self.len.div_ceil(64) {
            return Err(format!(
                "bitmap of {} bits needs {} words, has {}",
                self.len,
                self.len.div_ceil(64),
                self.words.len()
            ));
        }
        let tail = self.len % 64;
        if tail != 0 {
            let last = *self.words.last().unwrap();
            if last >> tail != 0 {
                return Err("bitmap has set bits past its length".into());
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn set_get_count() {
        let mut b = Bitmap::new(130);
        b.set(0, true);
        b.set(129, true);
        b.set(64, true);
        b.set(64, false);
        assert!(b.get(0) && b.get(129) && !b.get(64));
        assert_eq!(b.count_ones(), 2);
        b.check().unwrap();
        assert!(Bitmap::from_words(vec![0, 0, 1 << 5], 130).is_err());
    }

    #[test]
    fn or_bits_at_matches_bit_by_bit() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(13);
        for _ in 0..200 {
            let n = rng.random_range(1..400);
            let at = rng.random_range(0..200);
            let mut src = Bitmap::new(n);
            for i in 0..n {
                src.set(i, rng.random_bool(0.5));
            }
            let mut dst = Bitmap::new(at + n + rng.random_range(0..70));
            dst.or_bits_at(at, &src);
            dst.check().unwrap();
            for i in 0..dst.len() {
                let want = i >= at && i < at + n && src.get(i - at);
                assert_eq!(dst.get(i), want);
            }
        }
    }
}
