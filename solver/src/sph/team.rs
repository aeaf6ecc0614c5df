//! A step's threads as a team: every thread of the thread pool runs the
//! whole step, each over its own share of every loop, and the threads wait
//! for one another at a spinning barrier between loops, as the ranks of an
//! MPI code do (LAMMPS's among them).
//!
//! Handing each of a step's dozen loops to the pool and back costs a few
//! microseconds a loop, and more when an idle thread has fallen asleep,
//! while a step of a thousand particles takes a few tens of microseconds
//! in all; a barrier costs a fraction of a microsecond. Every thread takes
//! the same share of every loop, so what it wrote in one loop is in its
//! cache for the next, and which thread does what does not depend on
//! timing: the shares and the order of every sum are fixed, and the
//! numbers are those of one thread.
//!
//! One team runs at a time. Two teams in one pool could each wait at a
//! barrier for a thread that is running the other's work; a step that
//! finds a team running runs on its own thread instead.

use std::marker::PhantomData;
use std::ops::Range;
use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Mutex, TryLockError};

/// One thread's place in a team.
pub struct Team<'a> {
    index: usize,
    threads: usize,
    barrier: Option<&'a Barrier>,
}

impl Team<'_> {
    /// A team of the calling thread alone.
    pub fn alone() -> Team<'static> {
        Team {
            index: 0,
            threads: 1,
            barrier: None,
        }
    }

    /// This thread's share of 0..n: the index-th of the team's runs of
    /// nearly equal length, in thread order.
    pub fn share(&self, n: usize) -> Range<usize> {
        n * self.index / self.threads..n * (self.index + 1) / self.threads
    }

    /// This thread's number in the team, and the team's size.
    pub fn index(&self) -> usize {
        self.index
    }

    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Waits until every thread of the team has come here: what each
    /// wrote before is then visible to all.
    pub fn wait(&self) {
        if let Some(barrier) = self.barrier {
            barrier.wait();
        }
    }
}

/// A barrier that spins, then yields the processor while it waits (a
/// team may share its cores with other work).
struct Barrier {
    threads: usize,
    arrived: AtomicUsize,
    generation: AtomicUsize,
    /// Set when a thread of the team panicked: the others then stop
    /// waiting for it and panic too.
    broken: AtomicBool,
}

impl Barrier {
    /// Spins before each yield: about a microsecond.
    const SPINS: u32 = 1 << 10;

    fn wait(&self) {
        let generation = self.generation.load(Ordering::Acquire);
        if self.arrived.fetch_add(1, Ordering::AcqRel) + 1 == self.threads {
            self.arrived.store(0, Ordering::Relaxed);
            self.generation.fetch_add(1, Ordering::Release);
            return;
        }
        let mut spins = 0;
        while self.generation.load(Ordering::Acquire) == generation {
            if self.broken.load(Ordering::Relaxed) {
                panic!("another thread of the step's team panicked");
            }
            if spins < Self::SPINS {
                spins += 1;
                std::hint::spin_loop();
            } else {
                std::thread::yield_now();
            }
        }
    }
}

/// Held while a team runs.
static RUNNING: Mutex<()> = Mutex::new(());

/// Runs `work` on a team and returns each thread's result in thread
/// order: on every thread of the current pool if `parallel`, the pool has
/// more than one and no other team is running, else on the calling thread
/// alone.
pub fn run<R: Send>(parallel: bool, work: impl Fn(&Team) -> R + Sync) -> Vec<R> {
    let threads = rayon::current_num_threads();
    let running = match parallel && threads > 1 {
        true => match RUNNING.try_lock() {
            Ok(guard) => Some(guard),
            Err(TryLockError::Poisoned(poisoned)) => Some(poisoned.into_inner()),
            Err(TryLockError::WouldBlock) => None,
        },
        false => None,
    };
    if running.is_none() {
        return vec![work(&Team::alone())];
    }
    #[cfg(test)]
    FORMED.with(|formed| formed.set(formed.get() + 1));
    let barrier = Barrier {
        threads,
        arrived: AtomicUsize::new(0),
        generation: AtomicUsize::new(0),
        broken: AtomicBool::new(false),
    };
    rayon::broadcast(|context| {
        let team = Team {
            index: context.index(),
            threads: context.num_threads(),
            barrier: Some(&barrier),
        };
        catch_unwind(AssertUnwindSafe(|| work(&team))).unwrap_or_else(|panic| {
            barrier.broken.store(true, Ordering::Relaxed);
            resume_unwind(panic)
        })
    })
}

#[cfg(test)]
thread_local! {
    /// The teams of more than one thread that `run` formed on this thread.
    static FORMED: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// Runs `attempt` until the teams it runs include one of more than one
/// thread (a team asked for while another test's runs is the caller
/// alone), up to a thousand times; returns its last result.
#[cfg(test)]
pub fn until_a_team_forms<R>(mut attempt: impl FnMut() -> R) -> R {
    for _ in 0..1000 {
        let before = FORMED.with(|formed| formed.get());
        let result = attempt();
        if FORMED.with(|formed| formed.get()) > before {
            return result;
        }
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    panic!("no team formed in a thousand attempts");
}

/// A slice that a team's threads write in disjoint parts between
/// barriers, and read after one.
pub struct Shared<'a, T> {
    start: *mut T,
    len: usize,
    life: PhantomData<&'a mut [T]>,
}

// SAFETY: the threads reach the elements only through `read` and
// `write`, whose callers keep them from racing.
unsafe impl<T: Send + Sync> Sync for Shared<'_, T> {}
unsafe impl<T: Send> Send for Shared<'_, T> {}

impl<'a, T> Shared<'a, T> {
    pub fn new(slice: &'a mut [T]) -> Self {
        Self {
            start: slice.as_mut_ptr(),
            len: slice.len(),
            life: PhantomData,
        }
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Elements `range`, to read.
    ///
    /// # Safety
    /// No thread may write any of them until the reference is gone.
    pub unsafe fn read(&self, range: Range<usize>) -> &[T] {
        assert!(range.start <= range.end && range.end <= self.len);
        // SAFETY: in bounds (checked); the caller keeps writers away.
        unsafe { std::slice::from_raw_parts(self.start.add(range.start), range.len()) }
    }

    /// Elements `range`, to write.
    ///
    /// # Safety
    /// No other thread may read or write any of them until the reference
    /// is gone.
    #[allow(clippy::mut_from_ref)]
    pub unsafe fn write(&self, range: Range<usize>) -> &mut [T] {
        assert!(range.start <= range.end && range.end <= self.len);
        // SAFETY: in bounds (checked); the caller keeps the part its own.
        unsafe { std::slice::from_raw_parts_mut(self.start.add(range.start), range.len()) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shares of 0..n over a team of t cover it once, in order, each
    /// of ⌊n/t⌋ or ⌈n/t⌉ elements.
    #[test]
    fn the_shares_cover_each_index_once_in_order() {
        for threads in 1..=5 {
            for n in [0, 1, 4, 7, 100] {
                let mut next = 0;
                for index in 0..threads {
                    let team = Team {
                        index,
                        threads,
                        barrier: None,
                    };
                    let share = team.share(n);
                    assert_eq!(share.start, next);
                    assert!(share.len() == n / threads || share.len() == n.div_ceil(threads));
                    next = share.end;
                }
                assert_eq!(next, n);
            }
        }
    }

    /// Three threads, each writing its share of a slice and then, past a
    /// barrier, summing all of it, 200 times over with different values:
    /// every thread sees every other's writes of the same round (a barrier
    /// that let one through early would show a stale sum).
    #[test]
    fn past_a_barrier_every_thread_sees_every_write() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let mut values = vec![0u64; 300];
        let shared = Shared::new(&mut values);
        let sums = pool.install(|| {
            until_a_team_forms(|| {
                run(true, |team| {
                    let mut seen = Vec::new();
                    for round in 0..200u64 {
                        let share = team.share(shared.len());
                        // SAFETY: each thread writes its own share.
                        for (k, v) in unsafe { shared.write(share.clone()) }
                            .iter_mut()
                            .enumerate()
                        {
                            *v = round * 1000 + (share.start + k) as u64;
                        }
                        team.wait();
                        // SAFETY: no thread writes until the next barrier.
                        seen.push(unsafe { shared.read(0..shared.len()) }.iter().sum::<u64>());
                        team.wait();
                    }
                    seen
                })
            })
        });
        assert_eq!(sums.len(), 3);
        for seen in sums {
            for (round, sum) in seen.into_iter().enumerate() {
                assert_eq!(sum, 300 * 1000 * round as u64 + 299 * 300 / 2);
            }
        }
    }

    /// A team asked for while another runs, or with `parallel` false, is
    /// the calling thread alone (two threads, each asking from inside a
    /// team of two).
    #[test]
    fn a_second_team_runs_alone() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let sizes = pool.install(|| {
            until_a_team_forms(|| {
                run(true, |team| {
                    let inner = run(true, |inner| inner.threads());
                    team.wait();
                    inner
                })
            })
        });
        assert_eq!(sizes, vec![vec![1], vec![1]]);
        assert_eq!(run(false, |team| team.threads()), vec![1]);
    }

    /// A panic on one thread reaches the caller instead of leaving the
    /// others waiting at the barrier for ever.
    #[test]
    fn a_panic_in_a_team_reaches_the_caller() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let outcome = pool.install(|| {
            until_a_team_forms(|| {
                catch_unwind(|| {
                    run(true, |team| {
                        if team.index() == team.threads() - 1 {
                            panic!("on purpose");
                        }
                        team.wait();
                    })
                })
            })
        });
        assert!(outcome.is_err());
    }
}
