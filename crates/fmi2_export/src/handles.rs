//! Opaque handles. What an importer holds for an instance (`fmi2Component`) or an FMU state
//! (`fmi2FMUstate`) is a token, never an address: it is looked up before anything is touched,
//! so a null, freed, foreign or made-up pointer (even one to unreadable memory) is an error
//! instead of a crash, and a stale handle cannot reach a newer object that happens to reuse
//! the memory of a freed one.
//!
//! Tokens are odd (never null, never aligned like a pointer to the FMU's own data, so even an
//! importer that dereferenced one could not be misled), never reused by one [`HandleMap`], and
//! start at a random offset per map, so that a token of another map (another instance, another
//! FMU loaded in the same process) is not mistaken for one of this map.

use std::ffi::c_void;

/// Twice an odd number: from an odd start, `token + k * STRIDE` stays odd and runs through every
/// odd usize before repeating.
const STRIDE: usize = (0x9e37_79b9_7f4a_7c15_u64 as usize | 1) << 1;

/// A random odd start (std's RandomState is seeded per process and changes with every call).
fn random_odd() -> usize {
    use std::hash::{BuildHasher, Hasher};
    let random = std::collections::hash_map::RandomState::new()
        .build_hasher()
        .finish() as usize;
    random | 1
}

/// Values by token.
#[derive(Debug)]
pub struct HandleMap<T> {
    last: usize,
    entries: Vec<(usize, T)>,
}

impl<T> Default for HandleMap<T> {
    fn default() -> Self {
        HandleMap {
            last: random_odd(),
            entries: Vec::new(),
        }
    }
}

impl<T> HandleMap<T> {
    /// Keeps `value` under a new token.
    pub fn insert(&mut self, value: T) -> usize {
        self.last = self.last.wrapping_add(STRIDE);
        self.entries.push((self.last, value));
        self.last
    }

    #[inline]
    fn position(&self, token: usize) -> Option<usize> {
        self.entries.iter().position(|(t, _)| *t == token)
    }

    #[inline]
    pub fn get(&self, token: usize) -> Option<&T> {
        self.position(token).map(|i| &self.entries[i].1)
    }

    pub fn get_mut(&mut self, token: usize) -> Option<&mut T> {
        self.position(token).map(|i| &mut self.entries[i].1)
    }

    pub fn remove(&mut self, token: usize) -> Option<T> {
        self.position(token).map(|i| self.entries.swap_remove(i).1)
    }
}

/// The pointer an importer gets for `token`: it has no provenance, it only names the object
/// and is never dereferenced.
pub fn as_pointer(token: usize) -> *mut c_void {
    std::ptr::without_provenance_mut(token)
}

/// The token an importer's pointer stands for (any pointer; the map decides if it is one).
#[inline]
pub fn token_of(pointer: *const c_void) -> usize {
    pointer.addr()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_are_odd_unique_and_never_reused() {
        let mut map = HandleMap::default();
        let a = map.insert('a');
        let b = map.insert('b');
        assert!(a % 2 == 1 && b % 2 == 1 && a != b);
        assert_eq!(map.remove(a), Some('a'));
        assert_eq!(map.get(a), None);
        let c = map.insert('c');
        assert!(c != a && c != b);
        assert_eq!(map.get(b), Some(&'b'));
        assert_eq!(map.get(0), None);
        *map.get_mut(c).unwrap() = 'd';
        assert_eq!(map.get(c), Some(&'d'));
        // Two maps start at unrelated offsets.
        let other: HandleMap<u8> = HandleMap::default();
        assert_ne!(other.last, map.last);
    }
}
