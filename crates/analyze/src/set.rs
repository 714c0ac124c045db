//! A fixed-capacity bit set of small indices (equations, variables), `Copy` and cheap: the
//! structural algorithms work on sets of at most [`CAPACITY`] equations and variables.

/// Largest number of elements (equations or variables) a [`Set`] holds.
pub const CAPACITY: usize = 256;

const WORDS: usize = CAPACITY / 64;

/// A set of indices below [`CAPACITY`].
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct Set([u64; WORDS]);

impl Set {
    /// The empty set.
    pub const EMPTY: Set = Set([0; WORDS]);

    /// `{0, 1, ..., n - 1}` (`n` at most [`CAPACITY`]).
    pub fn first(n: usize) -> Set {
        let mut s = Set::EMPTY;
        for i in 0..n.min(CAPACITY) {
            s.insert(i);
        }
        s
    }

    /// The set of the given indices (those at or above [`CAPACITY`] are ignored).
    pub fn of(items: impl IntoIterator<Item = usize>) -> Set {
        let mut s = Set::EMPTY;
        for i in items {
            s.insert(i);
        }
        s
    }

    /// Adds `i` (ignored at or above [`CAPACITY`]).
    #[inline]
    pub fn insert(&mut self, i: usize) {
        if let Some(w) = self.0.get_mut(i / 64) {
            *w |= 1 << (i % 64);
        }
    }

    /// Removes `i`.
    #[inline]
    pub fn remove(&mut self, i: usize) {
        if let Some(w) = self.0.get_mut(i / 64) {
            *w &= !(1 << (i % 64));
        }
    }

    /// Whether `i` is in the set.
    #[inline]
    pub fn contains(&self, i: usize) -> bool {
        self.0.get(i / 64).is_some_and(|w| w & (1 << (i % 64)) != 0)
    }

    /// Number of elements.
    #[inline]
    pub fn len(&self) -> usize {
        self.0.iter().map(|w| w.count_ones() as usize).sum()
    }

    /// Whether the set is empty.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.0.iter().all(|w| *w == 0)
    }

    /// `self ∪ other`.
    #[inline]
    pub fn union(&self, other: &Set) -> Set {
        Set(core::array::from_fn(|k| self.0[k] | other.0[k]))
    }

    /// `self ∩ other`.
    #[inline]
    pub fn intersection(&self, other: &Set) -> Set {
        Set(core::array::from_fn(|k| self.0[k] & other.0[k]))
    }

    /// `self \ other`.
    #[inline]
    pub fn difference(&self, other: &Set) -> Set {
        Set(core::array::from_fn(|k| self.0[k] & !other.0[k]))
    }

    /// Whether every element of `self` is in `other`.
    #[inline]
    pub fn is_subset(&self, other: &Set) -> bool {
        self.0.iter().zip(&other.0).all(|(a, b)| a & !b == 0)
    }

    /// Whether the sets share an element.
    #[inline]
    pub fn intersects(&self, other: &Set) -> bool {
        self.0.iter().zip(&other.0).any(|(a, b)| a & b != 0)
    }

    /// The smallest element.
    #[inline]
    pub fn smallest(&self) -> Option<usize> {
        self.0
            .iter()
            .enumerate()
            .find(|(_, w)| **w != 0)
            .map(|(k, w)| 64 * k + w.trailing_zeros() as usize)
    }

    /// The elements in increasing order.
    pub fn iter(&self) -> impl Iterator<Item = usize> + '_ {
        self.0.iter().enumerate().flat_map(|(k, &w)| {
            let mut w = w;
            core::iter::from_fn(move || {
                if w == 0 {
                    return None;
                }
                let b = w.trailing_zeros() as usize;
                w &= w - 1;
                Some(64 * k + b)
            })
        })
    }
}

impl core::fmt::Debug for Set {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_set().entries(self.iter()).finish()
    }
}

impl FromIterator<usize> for Set {
    fn from_iter<I: IntoIterator<Item = usize>>(iter: I) -> Self {
        Set::of(iter)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_operations() {
        let a = Set::of([0, 3, 64, 200]);
        let b = Set::of([3, 64, 65]);
        assert_eq!(a.len(), 4);
        assert!(a.contains(200) && !a.contains(199));
        assert_eq!(a.intersection(&b), Set::of([3, 64]));
        assert_eq!(a.union(&b).len(), 5);
        assert_eq!(a.difference(&b), Set::of([0, 200]));
        assert!(Set::of([3, 64]).is_subset(&a));
        assert!(!b.is_subset(&a));
        assert_eq!(a.iter().collect::<Vec<_>>(), [0, 3, 64, 200]);
        assert_eq!(b.smallest(), Some(3));
        assert_eq!(Set::EMPTY.smallest(), None);
        let mut c = a;
        c.remove(3);
        c.insert(CAPACITY + 5);
        assert_eq!(c, Set::of([0, 64, 200]));
        assert_eq!(Set::first(3), Set::of([0, 1, 2]));
    }
}
