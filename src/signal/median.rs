//! Running median over a fixed window: robust to isolated spikes, which a mean is not.
//!
//! Keeps the window twice, in arrival order (a ring) and sorted; each sample removes the oldest
//! value from the sorted copy and inserts the new one (binary search, O(window) shifting, no
//! allocation: both buffers are allocated once at construction).

/// Running median of the last `len` finite inputs.
#[derive(Debug, Clone, PartialEq)]
pub struct MedianFilter {
    ring: Vec<f64>,
    sorted: Vec<f64>,
    next: usize,
    rejected: u64,
}

impl MedianFilter {
    /// A median over `len` samples (at least 1).
    pub fn new(len: usize) -> Self {
        let len = len.max(1);
        Self { ring: Vec::with_capacity(len), sorted: Vec::with_capacity(len), next: 0, rejected: 0 }
    }

    /// Window length, samples.
    pub fn len(&self) -> usize {
        self.ring.capacity()
    }

    /// True before the first accepted input.
    pub fn is_empty(&self) -> bool {
        self.ring.is_empty()
    }

    /// Inputs rejected because they were NaN or infinite.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// Adds `y` and returns the median of the window (the mean of the two middle values for an
    /// even count). A non-finite `y` is rejected (counted, state unchanged) and gives `None`.
    pub fn update(&mut self, y: f64) -> Option<f64> {
        if !y.is_finite() {
            self.rejected += 1;
            return None;
        }
        let cap = self.ring.capacity();
        if self.ring.len() < cap {
            self.ring.push(y);
        } else {
            let old = std::mem::replace(&mut self.ring[self.next], y);
            let i = self.sorted.partition_point(|v| v.total_cmp(&old).is_lt());
            self.sorted.remove(i);
        }
        self.next = (self.next + 1) % cap;
        let i = self.sorted.partition_point(|v| v.total_cmp(&y).is_lt());
        self.sorted.insert(i, y);
        self.median()
    }

    /// Forgets every input (after a dropout); keeps the buffers, allocates nothing.
    pub fn clear(&mut self) {
        self.ring.clear();
        self.sorted.clear();
        self.next = 0;
    }

    /// Median of the current window, `None` before the first input.
    pub fn median(&self) -> Option<f64> {
        let n = self.sorted.len();
        match n {
            0 => None,
            _ if n % 2 == 1 => Some(self.sorted[n / 2]),
            _ => Some(0.5 * (self.sorted[n / 2 - 1] + self.sorted[n / 2])),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn removes_spikes_and_matches_sorting() {
        let mut m = MedianFilter::new(5);
        let x = [1.0, 2.0, 100.0, 3.0, 4.0, 5.0, -50.0, 6.0, 7.0, 7.0, 7.0];
        let mut out = Vec::new();
        for (i, &v) in x.iter().enumerate() {
            let got = m.update(v).unwrap();
            let mut w: Vec<f64> = x[i.saturating_sub(4)..=i].to_vec();
            w.sort_by(f64::total_cmp);
            let n = w.len();
            let expect = if n % 2 == 1 { w[n / 2] } else { 0.5 * (w[n / 2 - 1] + w[n / 2]) };
            assert_eq!(got, expect, "at {i}");
            out.push(got);
        }
        assert!(out[4..].iter().all(|v| v.abs() < 10.0), "{out:?}");
    }

    #[test]
    fn rejects_non_finite_and_never_grows() {
        let mut m = MedianFilter::new(3);
        assert_eq!(m.update(f64::NAN), None);
        assert!(m.is_empty());
        for i in 0..100 {
            m.update(i as f64);
        }
        assert_eq!((m.median(), m.rejected(), m.len()), (Some(98.0), 1, 3));
        assert_eq!(m.ring.capacity(), 3);
        assert_eq!(m.sorted.capacity(), 3);
        assert_eq!(MedianFilter::new(0).len(), 1);
    }
}
