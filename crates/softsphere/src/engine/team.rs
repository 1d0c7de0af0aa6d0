//! The threads of a run's per-step parallel regions (force loop, kick, neighbour build): the caller is member 0,
//! the other members are threads of the team that wait for the next region by spinning, and sleep only after a
//! while without work.
//!
//! Why not rayon's pool for these: a step of the LAMMPS chute takes about a millisecond and has two or three
//! parallel regions. On rayon's pool each region ended 30-40 us after its slowest share (measured on a 2-core VM:
//! the idle worker had gone to sleep and was woken through the kernel, and so was the caller that waited for it),
//! several percent of the step. A team member that spins between regions starts at once, as an OpenMP thread with
//! an active wait policy or a busy-polling MPI rank does.
//!
//! A region is a list of items. Member k first takes the k-th contiguous block of them (the same rows on the same
//! core at every step: their data stay in its cache), then any item no member has begun: a member the system has
//! descheduled (more runnable threads than cores) delays a region only by the item it is in (or the moment it
//! takes to look at the region), not by its whole share. Results do not depend on who computed what: each item's
//! result is kept in its place, and the caller combines them in order.

use std::any::Any;
use std::cell::UnsafeCell;
use std::panic::{self, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long a thread waits on a core it keeps to itself: longer than a region's imbalance and the serial code
/// between regions take, short enough that a wait for a thread the system has descheduled soon lets others have
/// the core.
const SPIN: Duration = Duration::from_micros(50);
/// How long a member waits for the next region, yielding its core to any other runnable thread, before it sleeps
/// (between runs, or in a long serial stretch such as a neighbour rebuild).
const WAIT: Duration = Duration::from_millis(2);

/// A wait: spinning for `SPIN`, then yielding the core at every round.
struct Waiter {
    clock: Instant,
    spins: u32,
    yielding: bool,
}

impl Waiter {
    fn new() -> Waiter {
        Waiter { clock: Instant::now(), spins: 0, yielding: false }
    }

    #[inline(always)]
    fn pause(&mut self) {
        if self.yielding {
            std::thread::yield_now();
            return;
        }
        std::hint::spin_loop();
        self.spins = self.spins.wrapping_add(1);
        if self.spins.is_multiple_of(64) && self.clock.elapsed() > SPIN {
            self.yielding = true;
        }
    }

    /// Whether the wait has lasted `WAIT` (known only once it yields).
    fn long(&self) -> bool {
        self.yielding && self.clock.elapsed() > WAIT
    }
}

/// A region's work for one member (its index). It may be called for a member more than once, or not at all: it
/// takes its items through `Items`, which hands each out once.
type Job<'a> = dyn Fn(usize) + Sync + 'a;

struct Shared {
    /// Counts the regions (and the stop); a member looks at the region once it sees a new value.
    epoch: AtomicU64,
    /// The open region's job. Written by the caller while the region is closed and no member is inside, before it
    /// opens the region (`closed` set false, release); read by a member that has entered and seen it open (acquire).
    job: UnsafeCell<Option<*const Job<'static>>>,
    /// No member may enter the region (its items are all done, or none is open).
    closed: AtomicBool,
    /// Members inside the region: counted before they look at `closed` (the caller closes it and then waits for
    /// none to be inside: one that entered before the close is waited for, one after sees it closed).
    inside: AtomicUsize,
    stop: AtomicBool,
    /// Members asleep, or on their way to sleep (changed under `lock`).
    sleeping: AtomicUsize,
    lock: Mutex<()>,
    wake: Condvar,
}

// SAFETY: `job` is the only field without its own synchronisation; its accesses are ordered by `closed` and
// `inside` as described there.
unsafe impl Sync for Shared {}
unsafe impl Send for Shared {}

/// A team of `members` threads (the caller and `members - 1` spawned ones). Cheap to share; a region started
/// while another runs on the same team (another thread's, or one nested in an item) runs on its caller alone.
pub struct Team {
    members: usize,
    shared: Arc<Shared>,
    busy: AtomicBool,
    /// The process that started the members (a forked child has none of them).
    pid: u32,
    handles: Vec<JoinHandle<()>>,
}

impl Default for Team {
    fn default() -> Self {
        Team::serial()
    }
}

impl std::fmt::Debug for Team {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Team").field("members", &self.members).finish()
    }
}

/// The items of one region: who may take which, their results, and the first panic.
struct Items<T, U> {
    members: usize,
    inputs: Vec<Mutex<Option<T>>>,
    taken: Vec<AtomicBool>,
    outputs: Vec<Mutex<Option<U>>>,
    finished: AtomicUsize,
    panic: Mutex<Option<Box<dyn Any + Send>>>,
}

fn lock<X>(m: &Mutex<X>) -> std::sync::MutexGuard<'_, X> {
    // A panic inside an item is caught and raised by the caller; no guard is held across it.
    m.lock().unwrap_or_else(|e| e.into_inner())
}

impl<T: Send, U: Send> Items<T, U> {
    fn new(items: Vec<T>, members: usize) -> Self {
        let n = items.len();
        Items {
            members,
            inputs: items.into_iter().map(|t| Mutex::new(Some(t))).collect(),
            taken: (0..n).map(|_| AtomicBool::new(false)).collect(),
            outputs: (0..n).map(|_| Mutex::new(None)).collect(),
            finished: AtomicUsize::new(0),
            panic: Mutex::new(None),
        }
    }

    fn len(&self) -> usize {
        self.inputs.len()
    }

    /// Member `k`'s work: its own block in order, then what is left of the others' (from their ends).
    fn work<F: Fn(T) -> U>(&self, k: usize, f: &F) {
        let (n, m) = (self.len(), self.members);
        for i in k * n / m..(k + 1) * n / m {
            self.take(i, f);
        }
        for other in (1..m).map(|o| (k + o) % m) {
            for i in (other * n / m..(other + 1) * n / m).rev() {
                self.take(i, f);
            }
        }
    }

    fn take<F: Fn(T) -> U>(&self, i: usize, f: &F) {
        if self.taken[i].load(Ordering::Relaxed) || self.taken[i].swap(true, Ordering::Acquire) {
            return;
        }
        let item = lock(&self.inputs[i]).take().expect("an item is taken once");
        match panic::catch_unwind(AssertUnwindSafe(|| f(item))) {
            Ok(result) => *lock(&self.outputs[i]) = Some(result),
            Err(payload) => {
                let mut first = lock(&self.panic);
                if first.is_none() {
                    *first = Some(payload);
                } else {
                    drop(first);
                    // Only the first is raised; a payload's Drop may itself panic, which must not unwind from here.
                    if let Err(p) = panic::catch_unwind(AssertUnwindSafe(move || drop(payload))) {
                        std::mem::forget(p);
                    }
                }
            }
        }
        self.finished.fetch_add(1, Ordering::Release);
    }

    fn all_finished(&self) -> bool {
        self.finished.load(Ordering::Acquire) == self.len()
    }

    fn results(self) -> Vec<U> {
        if let Some(payload) = self.panic.into_inner().unwrap_or_else(|e| e.into_inner()) {
            panic::resume_unwind(payload);
        }
        self.outputs.into_iter().map(|u| u.into_inner().unwrap_or_else(|e| e.into_inner()).expect("every item has a result")).collect()
    }
}

impl Team {
    /// A team of one: every region runs on the caller.
    pub fn serial() -> Team {
        Team::with_threads(1).expect("a team of one starts no thread")
    }

    /// A team of `members` threads (at least 1), or the error of starting one.
    pub fn with_threads(members: usize) -> std::io::Result<Team> {
        let members = members.max(1);
        let shared = Arc::new(Shared {
            epoch: AtomicU64::new(0),
            job: UnsafeCell::new(None),
            closed: AtomicBool::new(true),
            inside: AtomicUsize::new(0),
            stop: AtomicBool::new(false),
            sleeping: AtomicUsize::new(0),
            lock: Mutex::new(()),
            wake: Condvar::new(),
        });
        let mut team = Team { members, shared, busy: AtomicBool::new(false), pid: std::process::id(), handles: Vec::new() };
        for member in 1..members {
            let shared = team.shared.clone();
            // On an error the team made so far is dropped, which stops its threads.
            let handle = std::thread::Builder::new().name(format!("softsphere-{member}")).spawn(move || member_loop(&shared, member))?;
            team.handles.push(handle);
        }
        Ok(team)
    }

    pub fn members(&self) -> usize {
        self.members
    }

    /// `f` applied to each item, in parallel, the results in item order (see the module's notes for who takes
    /// which). A panic in `f` is raised here, on the team once every item has ended (serially: at once). In a
    /// process forked from the one that made the team (Python's multiprocessing), whose copy has no members, the
    /// items run serially on the caller.
    pub fn map<T: Send, U: Send, F: Fn(T) -> U + Sync>(&self, items: Vec<T>, f: F) -> Vec<U> {
        if self.members == 1 || items.len() <= 1 || self.pid != std::process::id() || self.busy.compare_exchange(false, true, Ordering::Acquire, Ordering::Relaxed).is_err() {
            return items.into_iter().map(f).collect();
        }
        let items = Items::new(items, self.members);
        let job = |k: usize| items.work(k, &f);
        self.region(&job, || items.all_finished());
        self.busy.store(false, Ordering::Release);
        items.results()
    }

    /// `out[k] = f(k)` for every k, in `members` contiguous blocks in parallel.
    pub fn fill<U: Send, F: Fn(usize) -> U + Sync>(&self, out: &mut [U], f: F) {
        let n = out.len();
        let block = n.div_ceil(self.members).max(1);
        let pieces: Vec<(usize, &mut [U])> = out.chunks_mut(block).enumerate().map(|(b, c)| (b * block, c)).collect();
        self.map(pieces, |(first, chunk)| {
            for (o, x) in chunk.iter_mut().enumerate() {
                *x = f(first + o);
            }
        });
    }

    /// Opens a region with `job`, runs the caller's part, waits until `finished()`, closes the region and returns
    /// once no member is inside it. `job` must not panic (items catch their own panics).
    fn region(&self, job: &Job<'_>, finished: impl Fn() -> bool) {
        let s = &*self.shared;
        // SAFETY: the lifetime is erased only while the region is open: below, the region is closed and no member
        // is inside it when this returns, and no member reads `job` outside an open region.
        unsafe {
            *s.job.get() = Some(std::mem::transmute::<*const Job<'_>, *const Job<'static>>(job as *const Job<'_>));
        }
        s.closed.store(false, Ordering::SeqCst);
        s.epoch.fetch_add(1, Ordering::SeqCst);
        if s.sleeping.load(Ordering::SeqCst) > 0 {
            let _guard = lock(&s.lock);
            s.wake.notify_all();
        }
        let abort = AbortOnUnwind;
        job(0);
        let mut wait = Waiter::new();
        while !finished() {
            wait.pause();
        }
        s.closed.store(true, Ordering::SeqCst);
        let mut wait = Waiter::new();
        while s.inside.load(Ordering::SeqCst) > 0 {
            wait.pause();
        }
        // SAFETY: the region is closed and empty; the pointer must not outlive it.
        unsafe { *s.job.get() = None };
        std::mem::forget(abort);
    }
}

impl Drop for Team {
    fn drop(&mut self) {
        if self.handles.is_empty() || self.pid != std::process::id() {
            std::mem::forget(std::mem::take(&mut self.handles)); // forked child: the members are not ours
            return;
        }
        let s = &*self.shared;
        s.stop.store(true, Ordering::SeqCst);
        s.epoch.fetch_add(1, Ordering::SeqCst);
        {
            let _guard = lock(&s.lock);
            s.wake.notify_all();
        }
        for h in self.handles.drain(..) {
            let _ = h.join();
        }
    }
}

fn member_loop(s: &Shared, member: usize) {
    let mut seen = 0u64;
    loop {
        seen = next_epoch(s, seen);
        if s.stop.load(Ordering::SeqCst) {
            return;
        }
        s.inside.fetch_add(1, Ordering::SeqCst);
        if !s.closed.load(Ordering::SeqCst) {
            // SAFETY: the region is open and counts us inside: the caller keeps the job alive until we leave.
            let job = unsafe { &*(*s.job.get()).expect("an open region has a job") };
            let abort = AbortOnUnwind;
            job(member);
            std::mem::forget(abort);
        }
        s.inside.fetch_sub(1, Ordering::SeqCst);
    }
}

/// Waits for an epoch after `seen`: spinning, yielding, then (after `WAIT` without one) asleep.
fn next_epoch(s: &Shared, seen: u64) -> u64 {
    let mut wait = Waiter::new();
    loop {
        let e = s.epoch.load(Ordering::Acquire);
        if e != seen {
            return e;
        }
        wait.pause();
        if wait.long() {
            let mut guard = lock(&s.lock);
            // Counted before the epoch is checked again: a caller that advances it after this sees the count and
            // wakes us (it takes the lock, so not before we wait); one that advanced it before is seen here.
            s.sleeping.fetch_add(1, Ordering::SeqCst);
            while s.epoch.load(Ordering::SeqCst) == seen {
                guard = s.wake.wait(guard).unwrap_or_else(|e| e.into_inner());
            }
            s.sleeping.fetch_sub(1, Ordering::SeqCst);
            return s.epoch.load(Ordering::Acquire);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn map_keeps_item_order_for_any_team() {
        for members in 1..=4 {
            let team = Team::with_threads(members).unwrap();
            for n in [0usize, 1, 2, 3, 17, 64] {
                for _ in 0..200 {
                    assert_eq!(team.map((0..n).collect(), |x| x * x), (0..n).map(|x| x * x).collect::<Vec<_>>(), "{members} members");
                }
            }
        }
    }

    #[test]
    fn fill_covers_every_index() {
        let team = Team::with_threads(3).unwrap();
        let mut out = vec![0usize; 1001];
        team.fill(&mut out, |k| k + 1);
        assert!(out.iter().enumerate().all(|(k, &v)| v == k + 1));
    }

    #[test]
    fn members_asleep_are_woken() {
        let team = Team::with_threads(2).unwrap();
        for _ in 0..3 {
            std::thread::sleep(WAIT * 3);
            assert_eq!(team.map(vec![1, 2], |x| x + 1), vec![2, 3]);
        }
    }

    #[test]
    fn a_member_that_never_comes_leaves_its_items_to_the_others() {
        // More busy threads than cores: the regions still end, the caller taking over what is not begun.
        let team = Arc::new(Team::with_threads(2).unwrap());
        let hogs: Vec<_> = (0..3)
            .map(|_| {
                let team = team.clone();
                std::thread::spawn(move || {
                    let mut total = 0u64;
                    for r in 0..300u64 {
                        total += team.map((0..8u64).collect(), |x| x + r).iter().sum::<u64>();
                    }
                    total
                })
            })
            .collect();
        let expected: u64 = (0..300u64).map(|r| (0..8u64).map(|x| x + r).sum::<u64>()).sum();
        for h in hogs {
            assert_eq!(h.join().unwrap(), expected);
        }
    }

    #[test]
    fn nested_regions_run_on_their_caller() {
        let team = Team::with_threads(2).unwrap();
        let got = team.map(vec![10, 20], |x| team.map(vec![x, x + 1], |y| y * 2).iter().sum::<i32>());
        assert_eq!(got, vec![42, 82]);
    }

    #[test]
    fn a_second_panic_whose_payload_panics_when_dropped_is_contained() {
        struct Bomb;
        impl Drop for Bomb {
            fn drop(&mut self) {
                if !std::thread::panicking() {
                    panic!("a payload that panics when dropped");
                }
            }
        }
        let team = Team::with_threads(2).unwrap();
        let result = panic::catch_unwind(AssertUnwindSafe(|| {
            team.map((0..4).collect(), |k: usize| {
                if k % 2 == 0 {
                    panic::panic_any(Bomb);
                }
                std::thread::sleep(Duration::from_millis(1));
            })
        }));
        // The first payload comes back; the second was dropped inside the team, its panic contained. (Forgotten
        // here: dropping a Bomb outside a panic panics.)
        assert!(result.is_err());
        std::mem::forget(result);
        assert_eq!(team.map(vec![1, 2, 3], |x| x + 1), vec![2, 3, 4]);
    }

    #[test]
    fn a_panicking_item_is_raised_after_all_items_end() {
        let team = Team::with_threads(2).unwrap();
        let finished = AtomicUsize::new(0);
        let result = panic::catch_unwind(AssertUnwindSafe(|| {
            team.map((0..6).collect(), |k: usize| {
                if k == 4 {
                    panic!("item 4 fails");
                }
                std::thread::sleep(Duration::from_millis(2));
                finished.fetch_add(1, Ordering::SeqCst);
            })
        }));
        assert!(result.is_err());
        assert_eq!(finished.load(Ordering::SeqCst), 5);
        // The team still works, and the panic does not surface again.
        assert_eq!(team.map(vec![1, 2, 3], |x| x * 3), vec![3, 6, 9]);
    }
}

/// Aborts if dropped: armed where an unwind would leave a region open with a job that no longer exists (items
/// catch their panics, so only a bug in this file can fire it).
struct AbortOnUnwind;
impl Drop for AbortOnUnwind {
    fn drop(&mut self) {
        std::process::abort();
    }
}
