//! Latency statistics and a log-spaced histogram.

use serde::Serialize;

#[derive(Debug, Clone, Serialize)]
pub struct Bin {
    /// Upper edge of the bin in µs (the lower edge is the previous bin's upper edge).
    pub upper_us: f64,
    pub count: usize,
}

#[derive(Debug, Clone, Serialize)]
pub struct LatencyStats {
    pub samples: usize,
    pub min_us: f64,
    pub mean_us: f64,
    pub p50_us: f64,
    pub p90_us: f64,
    pub p99_us: f64,
    pub p999_us: f64,
    pub max_us: f64,
    /// Ten bins per decade from 0.1 µs, empty bins left out.
    pub histogram: Vec<Bin>,
}

/// Sorts `ns` in place and summarises it. Percentiles are exact (read off the sorted
/// samples, which a benchmark keeps anyway); a histogram crate would only approximate them.
pub fn latency_stats(ns: &mut [u64]) -> LatencyStats {
    assert!(!ns.is_empty(), "no samples");
    ns.sort_unstable();
    let us = |v: u64| v as f64 / 1000.0;
    let pick = |p: f64| us(ns[((ns.len() - 1) as f64 * p).round() as usize]);
    let mut histogram: Vec<Bin> = Vec::new();
    let edge = |k: i32| 0.1 * 10f64.powf(k as f64 / 10.0);
    let mut k = 1;
    let mut count = 0;
    for &v in ns.iter() {
        let v = us(v);
        while v > edge(k) {
            if count > 0 {
                histogram.push(Bin {
                    upper_us: edge(k),
                    count,
                });
            }
            count = 0;
            k += 1;
        }
        count += 1;
    }
    histogram.push(Bin {
        upper_us: edge(k),
        count,
    });
    LatencyStats {
        samples: ns.len(),
        min_us: us(ns[0]),
        mean_us: ns.iter().map(|&v| v as f64).sum::<f64>() / ns.len() as f64 / 1000.0,
        p50_us: pick(0.5),
        p90_us: pick(0.9),
        p99_us: pick(0.99),
        p999_us: pick(0.999),
        max_us: us(*ns.last().unwrap()),
        histogram,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_and_histogram_cover_every_sample() {
        let mut ns: Vec<u64> = (1..=1000).map(|i| i * 1000).collect();
        let s = latency_stats(&mut ns);
        assert_eq!(s.samples, 1000);
        assert!((s.p50_us - 500.0).abs() <= 1.0);
        assert_eq!(s.max_us, 1000.0);
        assert_eq!(s.histogram.iter().map(|b| b.count).sum::<usize>(), 1000);
    }
}
