//! A fixed-capacity signal history with a contiguous, latest-first view.
//!
//! Each value is written twice, at `head` and `head + capacity`, so the last
//! `capacity` samples are always the contiguous slice `buf[head..head + capacity]`,
//! latest first. Reading a lag is then a plain slice index, with no modulo, which
//! is what keeps the law's two dot products as fast as a hand-written loop.

use alloc::vec;
use alloc::vec::Vec;
use selftune_core::Scalar;

/// The last `capacity` samples of a signal, latest first.
///
/// # Examples
///
/// ```
/// use selftune_control::SignalHistory;
///
/// let mut h = SignalHistory::new(3, 0.0);
/// for x in [1.0, 2.0, 3.0, 4.0] {
///     h.push(x);
/// }
/// assert_eq!(h.as_slice(), &[4.0, 3.0, 2.0]);
/// assert_eq!(h.lag(0), 4.0);
/// ```
#[derive(Debug, Clone)]
pub struct SignalHistory<T> {
    buf: Vec<T>,
    head: usize,
    capacity: usize,
}

impl<T: Scalar> SignalHistory<T> {
    /// A history of `capacity` samples, all equal to `initial`. A zero capacity
    /// is raised to one.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::SignalHistory;
    ///
    /// let h = SignalHistory::new(3, 1.5);
    /// assert_eq!(h.as_slice(), &[1.5, 1.5, 1.5]);
    /// assert_eq!(SignalHistory::new(0, 0.0).capacity(), 1);
    /// ```
    pub fn new(capacity: usize, initial: T) -> Self {
        let capacity = capacity.max(1);
        Self {
            buf: vec![initial; 2 * capacity],
            head: 0,
            capacity,
        }
    }

    /// The number of samples kept.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::SignalHistory;
    ///
    /// let mut h = SignalHistory::new(4, 0.0);
    /// h.push(1.0);
    /// assert_eq!(h.capacity(), 4);
    /// assert_eq!(h.as_slice().len(), h.capacity());
    /// ```
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Records a new latest sample, dropping the oldest.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::SignalHistory;
    ///
    /// let mut h = SignalHistory::new(2, 0.0);
    /// h.push(1.0);
    /// assert_eq!(h.as_slice(), &[1.0, 0.0]);
    /// h.push(2.0);
    /// h.push(3.0); // 1.0 is dropped
    /// assert_eq!(h.as_slice(), &[3.0, 2.0]);
    /// ```
    #[inline]
    pub fn push(&mut self, x: T) {
        self.head = if self.head == 0 {
            self.capacity - 1
        } else {
            self.head - 1
        };
        self.buf[self.head] = x;
        self.buf[self.head + self.capacity] = x;
    }

    /// The samples, latest first (`as_slice()[k]` is `k` samples before the latest).
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::SignalHistory;
    ///
    /// let mut h = SignalHistory::new(3, 0.0);
    /// for x in [1.0, 2.0, 3.0, 4.0, 5.0] {
    ///     h.push(x);
    /// }
    /// // A dot product with the lags is a plain slice operation.
    /// let b = [1.0, 0.5, 0.25];
    /// let s: f64 = b.iter().zip(h.as_slice()).map(|(b, u)| b * u).sum();
    /// assert_eq!(s, 5.0 + 0.5 * 4.0 + 0.25 * 3.0);
    /// ```
    #[inline]
    pub fn as_slice(&self) -> &[T] {
        &self.buf[self.head..self.head + self.capacity]
    }

    /// The sample `k` samples before the latest; zero beyond the capacity.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::SignalHistory;
    ///
    /// let mut h = SignalHistory::new(2, 7.0);
    /// h.push(1.0);
    /// assert_eq!((h.lag(0), h.lag(1)), (1.0, 7.0));
    /// assert_eq!(h.lag(2), 0.0); // beyond the capacity
    /// ```
    #[inline]
    pub fn lag(&self, k: usize) -> T {
        if k < self.capacity {
            self.buf[self.head + k]
        } else {
            T::zero()
        }
    }

    /// Sets every sample to `x`.
    ///
    /// # Examples
    ///
    /// ```
    /// use selftune_control::SignalHistory;
    ///
    /// let mut h = SignalHistory::new(3, 0.0);
    /// h.push(1.0);
    /// h.push(2.0);
    /// h.fill(4.0);
    /// assert_eq!(h.as_slice(), &[4.0, 4.0, 4.0]);
    /// h.push(5.0);
    /// assert_eq!(h.as_slice(), &[5.0, 4.0, 4.0]);
    /// ```
    pub fn fill(&mut self, x: T) {
        self.buf.fill(x);
        self.head = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wraps_around_and_stays_contiguous() {
        let mut h = SignalHistory::new(4, 0.0);
        for k in 1..=11 {
            h.push(k as f64);
            let s = h.as_slice();
            for (i, v) in s.iter().enumerate() {
                let expected = (k as f64 - i as f64).max(0.0);
                assert_eq!(*v, expected);
            }
        }
        assert_eq!(h.lag(9), 0.0);
        h.fill(2.5);
        assert_eq!(h.as_slice(), &[2.5; 4]);
    }
}
