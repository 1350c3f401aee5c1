//! Threads: a map over a slice on several workers, and a closure run on a thread with a stack of
//! a given size (for values too large to be built on a default stack before they are boxed).
//!
//! Both use scoped threads, so borrowed data can be handed to the workers; a worker's panic
//! becomes an [`Error`] of the map, and a panic of [`on_stack`]'s closure is resumed in the
//! caller.

use crate::error::Error;

/// `f` over `items`, in order, on up to `workers` threads (contiguous chunks, one a worker),
/// each worker with its own state from `init`. `stack` sets the workers' stack size (bytes;
/// `None`: the default). `what` names the work in the error of a worker that panicked.
///
/// # Errors
/// The first error in item order of the chunks that fail (a worker stops at its first), a
/// thread that does not spawn, or a worker that panicked.
pub fn par_map<T, S, R, F>(
    items: &[T],
    workers: usize,
    stack: Option<usize>,
    what: &str,
    init: impl Fn() -> S + Sync,
    f: F,
) -> Result<Vec<R>, Error>
where
    T: Sync,
    R: Send,
    F: Fn(&mut S, &T) -> Result<R, Error> + Sync,
{
    let chunk = items.len().div_ceil(workers.max(1)).max(1);
    std::thread::scope(|s| {
        let handles = items
            .chunks(chunk)
            .map(|part| {
                let (init, f) = (&init, &f);
                let mut b = std::thread::Builder::new();
                if let Some(size) = stack {
                    b = b.stack_size(size);
                }
                b.spawn_scoped(s, move || -> Result<Vec<R>, Error> {
                    let mut state = init();
                    part.iter().map(|x| f(&mut state, x)).collect()
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mut out = Vec::with_capacity(items.len());
        for h in handles {
            let part = h
                .join()
                .unwrap_or_else(|_| Err(Error::new(format!("a {what} worker panicked"))))?;
            out.extend(part);
        }
        Ok(out)
    })
}

/// Run `f` on a thread with a stack of `size` bytes and return its result.
///
/// # Panics
/// When the thread cannot be spawned, or when `f` panics (its panic is resumed).
pub fn on_stack<R: Send>(size: usize, f: impl FnOnce() -> R + Send) -> R {
    std::thread::scope(|s| {
        let h = std::thread::Builder::new()
            .stack_size(size)
            .spawn_scoped(s, f)
            .expect("spawning a thread with a large stack");
        match h.join() {
            Ok(r) => r,
            Err(p) => std::panic::resume_unwind(p),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn par_map_keeps_order_and_the_first_error() {
        let items: Vec<u32> = (0..10).collect();
        let out = par_map(
            &items,
            3,
            None,
            "test",
            || 0u32,
            |n, &x| {
                *n += 1;
                Ok(x * 2)
            },
        )
        .unwrap();
        assert_eq!(out, (0..10).map(|x| x * 2).collect::<Vec<_>>());
        let err = par_map(
            &items,
            3,
            None,
            "test",
            || (),
            |_, &x| {
                if x == 5 || x == 8 {
                    Err(Error::new(format!("bad {x}")))
                } else {
                    Ok(x)
                }
            },
        )
        .unwrap_err();
        assert_eq!(err.to_string(), "bad 5");
        assert!(
            par_map(&[] as &[u32], 2, None, "test", || (), |_, &x| Ok(x))
                .unwrap()
                .is_empty()
        );
    }

    #[test]
    fn on_stack_returns_the_result() {
        assert_eq!(on_stack(8 << 20, || [0u8; 4 << 20].len()), 4 << 20);
    }
}
