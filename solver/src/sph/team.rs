//! A step's threads as a team: every thread of the team runs the whole
//! step, each over its own share of every loop, and the threads wait for
//! one another at a spinning barrier between loops, as the ranks of an MPI
//! code do (LAMMPS's among them).
//!
//! Handing each of a step's dozen loops to a thread pool and back costs a
//! few microseconds a loop, and more when an idle thread has fallen
//! asleep, while a step of a thousand particles takes a few tens of
//! microseconds in all; a barrier costs a fraction of a microsecond. Every
//! thread takes the same share of every loop, so what it wrote in one loop
//! is in its cache for the next, and which thread does what does not
//! depend on timing: the shares and the order of every sum are fixed, and
//! the numbers are those of one thread.
//!
//! The team is the calling thread and threads of a crew kept for teams
//! alone. Between teams a crew thread spins, then yields, then sleeps: a
//! run of steps finds it awake, where a pool's thread, asleep between two
//! steps, took tens of microseconds to wake (on a 2-core virtual machine,
//! where a sleeping thread's processor halts), which was as long as a
//! small step. It sleeps after a few milliseconds without a team, so that
//! it takes no processor from the work between runs. Member k runs on the
//! k-th processor the process may use (`processors`), as MPI binds its
//! ranks to cores, and the caller goes back where it ran before when its
//! team is done, or, inside `pinned`, when its run of steps is.
//!
//! One team runs at a time. A step that finds a team running (another
//! thread's, or its own from inside a team) runs on its own thread
//! instead.

use std::marker::PhantomData;
use std::ops::Range;
use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, OnceLock, TryLockError};
use std::thread::Thread;
use std::time::{Duration, Instant};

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
    fn wait(&self) {
        let generation = self.generation.load(Ordering::Acquire);
        if self.arrived.fetch_add(1, Ordering::AcqRel) + 1 == self.threads {
            self.arrived.store(0, Ordering::Relaxed);
            self.generation.fetch_add(1, Ordering::Release);
            return;
        }
        wait_until(|| {
            if self.broken.load(Ordering::Relaxed) {
                panic!("another thread of the step's team panicked");
            }
            self.generation.load(Ordering::Acquire) != generation
        });
    }
}

/// Spins until `done`, yielding the processor between every thousand
/// spins or so (about a microsecond): a team may share its cores with
/// other work.
fn wait_until(mut done: impl FnMut() -> bool) {
    const SPINS: u32 = 1 << 10;
    let mut spins = 0;
    while !done() {
        if spins < SPINS {
            spins += 1;
            std::hint::spin_loop();
        } else {
            std::thread::yield_now();
        }
    }
}

/// Held while a team runs.
static RUNNING: Mutex<()> = Mutex::new(());

/// Runs `work` on a team and returns each thread's result in thread
/// order: on the calling thread and `rayon::current_num_threads() − 1`
/// crew threads if `parallel`, that is more than one and no other team is
/// running, else on the calling thread alone.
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
    let Some(running) = running else {
        return vec![work(&Team::alone())];
    };
    #[cfg(test)]
    FORMED.with(|formed| formed.set(formed.get() + 1));
    let barrier = Barrier {
        threads,
        arrived: AtomicUsize::new(0),
        generation: AtomicUsize::new(0),
        broken: AtomicBool::new(false),
    };
    let results: Vec<Mutex<Option<std::thread::Result<R>>>> =
        (0..threads).map(|_| Mutex::new(None)).collect();
    let member = |index: usize| {
        let team = Team {
            index,
            threads,
            barrier: Some(&barrier),
        };
        let result = catch_unwind(AssertUnwindSafe(|| work(&team)));
        if result.is_err() {
            barrier.broken.store(true, Ordering::Relaxed);
        }
        *lock(&results[index]) = Some(result);
    };
    Crew::get().run(threads, &member, &running);
    results
        .into_iter()
        .map(|slot| {
            let result = slot.into_inner().unwrap_or_else(|p| p.into_inner());
            match result.expect("every member of the team ran") {
                Ok(value) => value,
                Err(panic) => resume_unwind(panic),
            }
        })
        .collect()
}

thread_local! {
    /// Whether this thread is kept on a team's first processor by
    /// `pinned`, so that its teams leave it there.
    static PINNED: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Runs `body` with the calling thread kept where a team's member 0 runs,
/// and puts it back where it could run before when `body` returns (or
/// unwinds). A team placed the caller there and back each time, two
/// system calls and a migration: about 2.5 µs a team, a twentieth of a
/// step of a few hundred particles. A run of steps inside `pinned` places
/// it once. One thread at a time holds the place: a run on another thread
/// meanwhile (whose steps mostly find the team taken and run alone) is
/// left where the system puts it, rather than crowded onto the same
/// processor. Nested, the inner call only runs `body`.
pub fn pinned<R>(body: impl FnOnce() -> R) -> R {
    /// Whether some thread holds the first processor for its run.
    static HELD: AtomicBool = AtomicBool::new(false);
    if PINNED.get() || HELD.swap(true, Ordering::AcqRel) {
        return body();
    }
    /// Puts the thread back, and lets the place go, on drop.
    struct Home(Option<processors::Placement>);
    impl Drop for Home {
        fn drop(&mut self) {
            PINNED.set(false);
            if let Some(placement) = &self.0 {
                processors::restore(placement);
            }
            HELD.store(false, Ordering::Release);
        }
    }
    let home = Home(Crew::get().place_caller());
    PINNED.set(home.0.is_some());
    let result = body();
    drop(home);
    result
}

/// A mutex's guard, poisoned or not: what it guards here stays whole.
fn lock<T>(mutex: &Mutex<T>) -> MutexGuard<'_, T> {
    mutex
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// A member's part of a team's work, by its index, with its lifetime
/// erased: `Crew::run` returns only once every member has finished it.
type Job = *const (dyn Fn(usize) + Sync);

/// The team posted last: its number, its size and its job.
struct Posted {
    epoch: usize,
    threads: usize,
    job: Job,
}

// SAFETY: the job is a `Sync` closure, which `Crew::run` keeps alive while
// any member can reach it.
unsafe impl Send for Posted {}

/// The threads that join a caller's team as its members 1, 2, …: spawned
/// as teams first need them, and kept.
struct Crew {
    posted: Mutex<Posted>,
    /// The posted team's number, read while spinning.
    epoch: AtomicUsize,
    /// Members of the posted team done with its job.
    finished: AtomicUsize,
    /// Each crew thread, and whether it sleeps.
    members: Mutex<Vec<(Thread, Arc<AtomicBool>)>>,
    /// The processors the process may run on: member k of a team runs on
    /// the k-th while the team does, where there are enough of them.
    processors: Vec<usize>,
}

impl Crew {
    /// A crew thread spins this long after a team before it yields, and
    /// yields this long before it sleeps.
    const SPIN: Duration = Duration::from_micros(50);
    const YIELD: Duration = Duration::from_millis(2);

    fn get() -> &'static Crew {
        static CREW: OnceLock<Crew> = OnceLock::new();
        CREW.get_or_init(|| Crew {
            posted: Mutex::new(Posted {
                epoch: 0,
                threads: 1,
                job: std::ptr::null::<fn(usize)>() as Job,
            }),
            epoch: AtomicUsize::new(0),
            finished: AtomicUsize::new(0),
            members: Mutex::new(Vec::new()),
            processors: processors::allowed(),
        })
    }

    /// Runs `member(0)` here and `member(1..threads)` on crew threads,
    /// and returns when all have. `_running` is the proof that no other
    /// team is posted meanwhile.
    fn run(
        &'static self,
        threads: usize,
        member: &(dyn Fn(usize) + Sync),
        _running: &MutexGuard<()>,
    ) {
        let members = self.enlist(threads - 1);
        // SAFETY: the lifetime is erased; this returns only after every
        // member that reads the job has finished with it.
        let job: Job = unsafe { std::mem::transmute(member as *const (dyn Fn(usize) + Sync + '_)) };
        self.finished.store(0, Ordering::Relaxed);
        {
            let mut posted = lock(&self.posted);
            posted.epoch += 1;
            posted.threads = threads;
            posted.job = job;
            self.epoch.store(posted.epoch, Ordering::SeqCst);
        }
        for (thread, asleep) in &members[..threads - 1] {
            if asleep.load(Ordering::SeqCst) {
                thread.unpark();
            }
        }
        drop(members);
        // The caller goes back where it could run before once the team
        // is done, it may be any thread of the program; unless `pinned`
        // keeps it there for a run of teams.
        let home = (threads <= self.processors.len() && !PINNED.get())
            .then(|| self.place_caller())
            .flatten();
        #[cfg(test)]
        PLACED.with(|placed| placed.set(placed.get() + usize::from(home.is_some())));
        member(0);
        wait_until(|| self.finished.load(Ordering::Acquire) == threads - 1);
        if let Some(home) = home {
            processors::restore(&home);
        }
    }

    /// Keeps the calling thread on the first processor, where a team's
    /// member 0 runs; returns where it could run before, for `restore`.
    fn place_caller(&self) -> Option<processors::Placement> {
        self.processors
            .first()
            .and_then(|&cpu| processors::pin(cpu))
    }

    /// The crew, with at least `count` threads.
    fn enlist(&'static self, count: usize) -> MutexGuard<'static, Vec<(Thread, Arc<AtomicBool>)>> {
        let mut members = lock(&self.members);
        while members.len() < count {
            let index = members.len() + 1;
            let asleep = Arc::new(AtomicBool::new(false));
            let (seen, flag) = (self.epoch.load(Ordering::SeqCst), asleep.clone());
            let handle = std::thread::Builder::new()
                .name(format!("sph-team-{index}"))
                .spawn(move || self.serve(index, seen, &flag))
                .expect("the system starts a thread for the SPH team");
            members.push((handle.thread().clone(), asleep));
        }
        members
    }

    /// A crew thread's life: waits for each new team and, if it is one of
    /// its members, does its part.
    fn serve(&self, index: usize, mut seen: usize, asleep: &AtomicBool) {
        if let Some(&cpu) = self.processors.get(index) {
            // A crew thread stays there: it runs nothing but teams.
            processors::pin(cpu);
        }
        loop {
            self.await_team(seen, asleep);
            let (epoch, threads, job) = {
                let posted = lock(&self.posted);
                (posted.epoch, posted.threads, posted.job)
            };
            seen = epoch;
            if index < threads {
                // SAFETY: the poster waits for this member to finish.
                unsafe { (*job)(index) };
                self.finished.fetch_add(1, Ordering::Release);
            }
        }
    }

    /// Waits until a team after `seen` is posted: spinning, then
    /// yielding, then asleep.
    fn await_team(&self, seen: usize, asleep: &AtomicBool) {
        let since = Instant::now();
        let mut spins = 0u32;
        while self.epoch.load(Ordering::Acquire) == seen {
            // The clock is read one spin in 64.
            spins = spins.wrapping_add(1);
            let idle = match spins.is_multiple_of(64) {
                true => since.elapsed(),
                false => Duration::ZERO,
            };
            if idle < Self::SPIN {
                std::hint::spin_loop();
            } else if idle < Self::YIELD {
                std::thread::yield_now();
            } else {
                asleep.store(true, Ordering::SeqCst);
                if self.epoch.load(Ordering::SeqCst) == seen {
                    std::thread::park();
                }
                asleep.store(false, Ordering::SeqCst);
            }
        }
    }
}

/// Where a team's threads run (Linux; elsewhere they run where the system
/// puts them). Two threads of a team left to the scheduler on a 2-core
/// machine sometimes shared one core for a whole run, each barrier then
/// waiting a time slice: the Poiseuille channel's 352 particles stepped in
/// 11 ms or, in about one run in three, 22 to 30 ms (`vv bench-worker`,
/// 2-core AMD EPYC virtual machine). With member k on the k-th processor
/// the process may use, as MPI binds its ranks to cores, every run took
/// 11 ms.
mod processors {
    /// The processors this process may run on, in order.
    #[cfg(target_os = "linux")]
    pub fn allowed() -> Vec<usize> {
        match mask() {
            Some(set) => (0..libc::CPU_SETSIZE as usize)
                // SAFETY: c is below the set's size.
                .filter(|&c| unsafe { libc::CPU_ISSET(c, &set) })
                .collect(),
            None => Vec::new(),
        }
    }

    /// Keeps the calling thread on processor `cpu`; returns where it could
    /// run before, for `restore`.
    #[cfg(target_os = "linux")]
    pub fn pin(cpu: usize) -> Option<Placement> {
        let before = mask()?;
        // SAFETY: an empty set, then one processor below its size.
        let mut set = unsafe { std::mem::zeroed::<libc::cpu_set_t>() };
        unsafe { libc::CPU_SET(cpu, &mut set) };
        set_mask(&set).then_some(Placement(before))
    }

    /// Lets the calling thread run where it could before `pin`.
    #[cfg(target_os = "linux")]
    pub fn restore(placement: &Placement) {
        set_mask(&placement.0);
    }

    #[cfg(target_os = "linux")]
    pub struct Placement(libc::cpu_set_t);

    #[cfg(target_os = "linux")]
    fn mask() -> Option<libc::cpu_set_t> {
        // SAFETY: the call fills a set of the size it is told.
        unsafe {
            let mut set = std::mem::zeroed::<libc::cpu_set_t>();
            let size = std::mem::size_of::<libc::cpu_set_t>();
            (libc::sched_getaffinity(0, size, &mut set) == 0).then_some(set)
        }
    }

    #[cfg(target_os = "linux")]
    fn set_mask(set: &libc::cpu_set_t) -> bool {
        // SAFETY: the call reads a set of the size it is told.
        unsafe { libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), set) == 0 }
    }

    #[cfg(not(target_os = "linux"))]
    pub fn allowed() -> Vec<usize> {
        Vec::new()
    }

    #[cfg(not(target_os = "linux"))]
    pub fn pin(_: usize) -> Option<Placement> {
        None
    }

    #[cfg(not(target_os = "linux"))]
    pub fn restore(_: &Placement) {}

    #[cfg(not(target_os = "linux"))]
    pub struct Placement;
}

#[cfg(test)]
thread_local! {
    /// The teams of more than one thread that `run` formed on this thread,
    /// and those of them that placed it and put it back.
    static FORMED: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
    static PLACED: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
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

    /// Teams of three, two and three threads in a row, the crew asleep
    /// before the last: each member runs once, with its own index, and
    /// the crew wakes for the next team.
    #[test]
    fn the_crew_serves_teams_of_any_size_and_wakes_from_sleep() {
        for (threads, pause) in [(3, 0), (2, 0), (3, 5 * Crew::YIELD.as_millis() as u64)] {
            std::thread::sleep(std::time::Duration::from_millis(pause));
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let ran = pool.install(|| {
                until_a_team_forms(|| {
                    run(true, |team| {
                        team.wait();
                        (team.index(), team.threads())
                    })
                })
            });
            let expected: Vec<(usize, usize)> = (0..threads).map(|k| (k, threads)).collect();
            assert_eq!(ran, expected, "a team of {threads}");
        }
    }

    /// Inside `pinned` the caller runs on the crew's first processor, and
    /// its teams leave it there rather than placing it and putting it
    /// back each; once `pinned` returns it may run where it could before.
    /// Meanwhile a run on another thread is not placed there too. Outside,
    /// a team places its caller itself (where there are processors to
    /// place it on).
    #[cfg(target_os = "linux")]
    #[test]
    fn a_pinned_run_places_its_thread_once_for_all_its_teams() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let placed = || PLACED.with(|placed| placed.get());
        let team = || until_a_team_forms(|| run(true, |team| team.index()));
        let (before, inside, placements, after, alone) = pool.install(|| {
            let before = processors::allowed();
            // Another thread, started here, where it may run anywhere,
            // starts its run once this one holds the place.
            let (go, ready) = std::sync::mpsc::channel::<()>();
            let other = std::thread::spawn(move || {
                let before = processors::allowed();
                ready.recv().unwrap();
                (before, pinned(processors::allowed))
            });
            let (inside, placements) = pinned(|| {
                let (inside, start) = (processors::allowed(), placed());
                team();
                team();
                go.send(()).unwrap();
                let (other_before, other_inside) = other.join().unwrap();
                assert_eq!(
                    other_inside, other_before,
                    "a second run took the place too"
                );
                (inside, placed() - start)
            });
            let after = processors::allowed();
            let start = placed();
            team();
            (before, inside, placements, after, placed() - start)
        });
        let first = Crew::get().processors[0];
        assert_eq!(inside, vec![first]);
        assert_eq!(placements, 0, "the teams inside `pinned` placed the caller");
        assert_eq!(after, before);
        assert_eq!(alone, usize::from(Crew::get().processors.len() >= 2));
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
