//! Running uneven pieces of work on every core: the largest first, each
//! worker taking the next piece when it is free (the longest-processing-time
//! rule), so that no large piece starts last while the other cores idle.
//! Which worker runs a piece changes nothing in its result: the results come
//! back in the input order whatever the thread count.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// `work(item)` for every item, on rayon's threads, in order of decreasing
/// `cost` (ties: input order); returns the results in the input order.
pub fn largest_first<T: Sync, R: Send>(items: &[T], cost: impl Fn(&T) -> u64, work: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let mut order: Vec<usize> = (0..items.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(cost(&items[i])));
    let next = AtomicUsize::new(0);
    let done: Mutex<Vec<Option<R>>> = Mutex::new(items.iter().map(|_| None).collect());
    let workers = rayon::current_num_threads().clamp(1, items.len().max(1));
    rayon::scope(|s| {
        for _ in 0..workers {
            s.spawn(|_| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(&i) = order.get(k) else { break };
                let r = work(&items[i]);
                done.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(r);
            });
        }
    });
    done.into_inner().unwrap_or_else(|e| e.into_inner()).into_iter().map(|r| r.expect("every item ran")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every item runs once, the largest first on one thread, and the
    /// results keep the input order whatever the thread count.
    #[test]
    fn every_item_once_largest_first_results_in_order() {
        let items: Vec<u64> = vec![3, 9, 1, 9, 4];
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let started = Mutex::new(Vec::new());
            let out = pool.install(|| {
                largest_first(
                    &items,
                    |&c| c,
                    |&c| {
                        started.lock().unwrap().push(c);
                        c * 10
                    },
                )
            });
            assert_eq!(out, vec![30, 90, 10, 90, 40], "{threads} threads");
            let mut s = started.into_inner().unwrap();
            if threads == 1 {
                assert_eq!(s, vec![9, 9, 4, 3, 1]);
            }
            s.sort_unstable();
            assert_eq!(s, vec![1, 3, 4, 9, 9]);
        }
        assert!(largest_first(&[] as &[u64], |&c| c, |&c| c).is_empty());
    }
}
