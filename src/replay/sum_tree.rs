//! Sum-tree and min-tree over the priorities of a prioritized replay buffer.
//!
//! A complete binary tree in one array (node i has children 2i and 2i + 1,
//! leaves at `leaves..2·leaves`): setting a leaf is O(log n), the total and the
//! minimum are read at the root, and finding the leaf where a prefix sum
//! crosses a given mass is one descent.

/// Sums and minima of non-negative leaf values (f64, so long runs do not drift).
#[derive(Debug, Clone)]
pub struct SumTree {
    leaves: usize,
    sum: Vec<f64>,
    min: Vec<f64>,
}

impl SumTree {
    /// A tree of at least `capacity` leaves, all 0 (and absent from the minimum).
    pub fn new(capacity: usize) -> Self {
        let leaves = capacity.max(1).next_power_of_two();
        SumTree { leaves, sum: vec![0.0; 2 * leaves], min: vec![f64::INFINITY; 2 * leaves] }
    }

    /// Bytes the tree takes.
    pub fn bytes(&self) -> usize {
        8 * (self.sum.len() + self.min.len())
    }

    /// Sets leaf `i` to `value` (≥ 0) and updates its ancestors.
    pub fn set(&mut self, i: usize, value: f64) {
        debug_assert!(value >= 0.0 && value.is_finite());
        let mut node = i + self.leaves;
        self.sum[node] = value;
        self.min[node] = value;
        while node > 1 {
            node /= 2;
            self.sum[node] = self.sum[2 * node] + self.sum[2 * node + 1];
            self.min[node] = self.min[2 * node].min(self.min[2 * node + 1]);
        }
    }

    /// The value of leaf `i`.
    pub fn get(&self, i: usize) -> f64 {
        self.sum[i + self.leaves]
    }

    /// Sum of all leaves.
    pub fn total(&self) -> f64 {
        self.sum[1]
    }

    /// Minimum over the leaves that were set (∞ if none).
    pub fn min(&self) -> f64 {
        self.min[1]
    }

    /// The leaf i where the prefix sum crosses `mass`: the first i with
    /// value(0) + … + value(i) > mass. Never returns a leaf of value 0 while
    /// the total is positive, even when rounding puts `mass` at or past the total.
    pub fn find_prefix(&self, mut mass: f64) -> usize {
        let mut node = 1;
        while node < self.leaves {
            let left = 2 * node;
            if mass < self.sum[left] || self.sum[left + 1] <= 0.0 {
                node = left;
            } else {
                mass -= self.sum[left];
                node = left + 1;
            }
        }
        node - self.leaves
    }
}

impl SumTree {
    /// The first `n` leaves (the slots written so far).
    pub fn leaves(&self, n: usize) -> &[f64] {
        &self.sum[self.leaves..self.leaves + n]
    }

    /// Sets the first leaves to `values` (the rest unset) and rebuilds every
    /// inner node from its children — the same numbers [`set`](Self::set)
    /// leaves there, since each node is always recomputed from its children.
    pub fn rebuild(&mut self, values: &[f64]) {
        assert!(values.len() <= self.leaves, "more values than leaves");
        self.sum.fill(0.0);
        self.min.fill(f64::INFINITY);
        for (i, &v) in values.iter().enumerate() {
            self.sum[self.leaves + i] = v;
            self.min[self.leaves + i] = v;
        }
        for node in (1..self.leaves).rev() {
            self.sum[node] = self.sum[2 * node] + self.sum[2 * node + 1];
            self.min[node] = self.min[2 * node].min(self.min[2 * node + 1]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng;
    use rand::Rng as _;

    #[test]
    fn totals_and_minima_match_the_leaves_after_random_updates() {
        let mut rng = rng::seeded(11);
        for capacity in [1, 2, 3, 7, 8, 100] {
            let mut tree = SumTree::new(capacity);
            let mut leaves = vec![None::<f64>; capacity];
            // Many more writes than leaves: every leaf is overwritten (wrap-around).
            for _ in 0..20 * capacity {
                let i = rng.random_range(0..capacity);
                let v = rng.random_range(0.0..10.0);
                tree.set(i, v);
                leaves[i] = Some(v);
                let set: Vec<f64> = leaves.iter().flatten().copied().collect();
                let sum: f64 = set.iter().sum();
                assert!((tree.total() - sum).abs() <= 1e-9 * sum.max(1.0));
                assert_eq!(tree.min(), set.iter().copied().fold(f64::INFINITY, f64::min));
                assert_eq!(tree.get(i), v);
            }
        }
    }

    #[test]
    fn a_rebuilt_tree_is_the_updated_tree_bit_for_bit() {
        let mut rng = rng::seeded(3);
        let mut tree = SumTree::new(100);
        for _ in 0..2000 {
            tree.set(rng.random_range(0..60), rng.random_range(0.0..10.0));
        }
        let mut rebuilt = SumTree::new(100);
        rebuilt.rebuild(tree.leaves(60));
        assert_eq!(
            rebuilt.sum.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            tree.sum.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
        assert_eq!(rebuilt.min, tree.min);
    }

    #[test]
    fn find_prefix_walks_the_cumulative_sum() {
        let mut tree = SumTree::new(5);
        for (i, v) in [1.0, 0.0, 2.0, 3.0, 0.0].into_iter().enumerate() {
            tree.set(i, v);
        }
        // Cumulative: [1, 1, 3, 6, 6].
        let cases = [(0.0, 0), (0.99, 0), (1.0, 2), (2.99, 2), (3.0, 3), (5.99, 3)];
        for (mass, leaf) in cases {
            assert_eq!(tree.find_prefix(mass), leaf, "mass {mass}");
        }
        // At or past the total (rounding), still a leaf with positive value.
        assert_eq!(tree.find_prefix(6.0), 3);
        assert_eq!(tree.find_prefix(7.0), 3);
    }
}
