//! An axis cache's keys held in fewer bytes: each as its difference from
//! one of a few reference keys (the first keys the cache saw that differ
//! much from those before). Two axis jobs of one sweep differ in a few of
//! their ~36 numbers, so a key of 288 bytes is kept in ~100 on the 3^8
//! grid. The coding is a function of the key alone once the references
//! are set, and they are never changed, only added (see [`KeyCoder::code`]):
//! equal keys always have equal codes and different keys different codes,
//! so the cache's map, keyed on codes, is still keyed on whole keys.

use std::sync::OnceLock;

/// Reference keys at most.
const REFERENCES: usize = 2;

/// The reference keys of one cache.
#[derive(Default)]
pub(super) struct KeyCoder {
    references: [OnceLock<Box<[u8]>>; REFERENCES],
}

impl KeyCoder {
    /// Writes the code of `key` into `out` (cleared first): the first
    /// reference whose difference codes in fewer than half of the key's
    /// bytes; else, while a reference is free, `key` itself becomes one;
    /// else the reference that codes it shortest (the first on a tie).
    /// A reference is chosen only by what is set when it is set, so a key
    /// codes the same way every time.
    pub(super) fn code(&self, key: &[u8], out: &mut Vec<u8>) {
        let good = |out: &Vec<u8>| 2 * out.len() < key.len();
        for (i, slot) in self.references.iter().enumerate() {
            let reference = match slot.get() {
                Some(r) => r,
                None => slot.get_or_init(|| key.into()),
            };
            diff(i, reference, key, out);
            if good(out) {
                return;
            }
        }
        // No reference is good and none is free: the shortest code.
        let mut best: Option<(usize, usize)> = None;
        for (i, slot) in self.references.iter().enumerate() {
            let reference = slot.get().expect("every reference is set");
            diff(i, reference, key, out);
            if best.is_none_or(|(_, len)| out.len() < len) {
                best = Some((i, out.len()));
            }
        }
        let (i, _) = best.expect("at least one reference");
        diff(i, self.references[i].get().expect("set"), key, out);
    }

    /// The key whose code is `code` (None: not a code of these references).
    pub(super) fn decode(&self, code: &[u8]) -> Option<Vec<u8>> {
        let (&i, rest) = code.split_first()?;
        let reference = self.references.get(usize::from(i))?.get()?;
        let (len, mut rest) = read_len(rest)?;
        let mut key = Vec::with_capacity(len);
        while key.len() < len {
            let (&[zeros, literal], after) = rest.split_first_chunk::<2>()?;
            let (bytes, after) = after.split_at_checked(usize::from(literal))?;
            rest = after;
            let start = key.len();
            key.extend((start..start + usize::from(zeros)).map(|k| at(reference, k)));
            let start = key.len();
            key.extend(
                bytes
                    .iter()
                    .enumerate()
                    .map(|(k, b)| b ^ at(reference, start + k)),
            );
        }
        (rest.is_empty() && key.len() == len).then_some(key)
    }
}

/// Byte `k` of `reference`, 0 past its end.
fn at(reference: &[u8], k: usize) -> u8 {
    reference.get(k).copied().unwrap_or(0)
}

/// The code of `key` against reference `i`: `i`, the key's length
/// (LEB128), then runs of (zero bytes, literal bytes, the literals) of its
/// XOR with the reference, each run's counts at most 255.
fn diff(i: usize, reference: &[u8], key: &[u8], out: &mut Vec<u8>) {
    out.clear();
    out.push(i as u8);
    let mut len = key.len();
    loop {
        let low = (len & 0x7f) as u8;
        len >>= 7;
        if len == 0 {
            out.push(low);
            break;
        }
        out.push(low | 0x80);
    }
    let mut k = 0;
    while k < key.len() {
        let zeros = key[k..]
            .iter()
            .enumerate()
            .take(255)
            .take_while(|&(j, b)| b ^ at(reference, k + j) == 0)
            .count();
        k += zeros;
        let literal = key[k..]
            .iter()
            .enumerate()
            .take(255)
            .take_while(|&(j, b)| b ^ at(reference, k + j) != 0)
            .count();
        out.extend_from_slice(&[zeros as u8, literal as u8]);
        out.extend((k..k + literal).map(|j| key[j] ^ at(reference, j)));
        k += literal;
    }
}

/// A LEB128 length at the start of `bytes`, and the bytes after it.
fn read_len(bytes: &[u8]) -> Option<(usize, &[u8])> {
    let mut len = 0usize;
    for (n, &b) in bytes.iter().enumerate().take(9) {
        len |= usize::from(b & 0x7f) << (7 * n);
        if b & 0x80 == 0 {
            return Some((len, &bytes[n + 1..]));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Keys that share most bytes, keys of another kind, of other lengths
    /// and empty: each codes the same way every time, decodes back to
    /// itself, and different keys have different codes.
    #[test]
    fn codes_are_stable_short_and_one_to_one() {
        let base: Vec<u8> = (0..288u32).map(|k| (k * 37 % 251) as u8).collect();
        let other: Vec<u8> = (0..288u32).map(|k| (k * 91 % 241 + 3) as u8).collect();
        let mut keys = vec![base.clone(), other.clone(), Vec::new(), vec![0; 600]];
        for k in 0..40 {
            let mut near = if k % 2 == 0 {
                base.clone()
            } else {
                other.clone()
            };
            near[(k * 7) % 288] ^= 0x5a;
            near[(k * 13 + 100) % 288] = 0;
            keys.push(near);
            let mut longer = base.clone();
            longer.extend(std::iter::repeat_n(k as u8, k));
            keys.push(longer);
        }
        keys.push(base[..200].to_vec());
        let coder = KeyCoder::default();
        let mut codes = Vec::new();
        for key in &keys {
            let mut out = Vec::new();
            coder.code(key, &mut out);
            assert_eq!(coder.decode(&out).as_deref(), Some(key.as_slice()));
            codes.push(out);
        }
        // Again, once every reference is set: the same codes.
        for (key, first) in keys.iter().zip(&codes) {
            let mut out = Vec::new();
            coder.code(key, &mut out);
            assert_eq!(&out, first);
        }
        let distinct_keys: std::collections::HashSet<_> = keys.iter().collect();
        let distinct_codes: std::collections::HashSet<_> = codes.iter().collect();
        assert_eq!(distinct_keys.len(), distinct_codes.len());
        // Near keys of both kinds code short.
        for (key, code) in keys.iter().zip(&codes).skip(4).step_by(2).take(40) {
            assert!(code.len() < 20, "{} bytes for {}", code.len(), key.len());
        }
        // Not a code: refused.
        assert_eq!(coder.decode(&[7, 0]), None);
        assert_eq!(coder.decode(&codes[0][..codes[0].len() - 1]), None);
    }
}
