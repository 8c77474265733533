//! How a batch is split across the servers of a fleet: contiguous shares of the
//! configurations, in proportion to each server's workers.

use std::ops::Range;

/// Splits `0..count` into one contiguous range per weight (weights of 0 count as 1), in
/// order, sizes in proportion to the weights and adding up to `count`; servers whose share
/// rounds to nothing get an empty range.
pub(crate) fn shares(count: usize, weights: &[usize]) -> Vec<Range<usize>> {
    let weights: Vec<usize> = weights.iter().map(|&w| w.max(1)).collect();
    let total: usize = weights.iter().sum();
    let mut ranges = Vec::with_capacity(weights.len());
    let mut start = 0;
    let mut weight_so_far = 0;
    for w in weights {
        weight_so_far += w;
        // The end of each share at its cumulative weight, rounded down: the last ends at count.
        let end = ((count as u128 * weight_so_far as u128) / total.max(1) as u128) as usize;
        ranges.push(start..end);
        start = end;
    }
    ranges
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_cover_the_batch_in_order_and_in_proportion() {
        assert_eq!(shares(10, &[1, 1]), vec![0..5, 5..10]);
        assert_eq!(
            shares(20_000, &[2, 2, 4]),
            vec![0..5000, 5000..10_000, 10_000..20_000]
        );
        assert_eq!(shares(3, &[1, 1, 1, 1]), vec![0..0, 0..1, 1..2, 2..3]);
        assert_eq!(shares(7, &[0]), vec![0..7]);
        for count in [0, 1, 2, 17, 4096, 20_001] {
            for weights in [&[1][..], &[3, 1], &[2, 5, 1], &[1, 1, 1]] {
                let ranges = shares(count, weights);
                assert_eq!(ranges.len(), weights.len());
                assert_eq!(ranges.first().map(|r| r.start), Some(0));
                assert_eq!(ranges.last().map(|r| r.end), Some(count));
                assert!(ranges.windows(2).all(|w| w[0].end == w[1].start));
            }
        }
    }
}
