//! The threads of a run's per-step parallel regions (force loop, kick, neighbour build): the caller is member 0,
//! the other members are threads of the team that wait for the next region by spinning, and sleep only after a
//! while without work.
//!
//! Why not rayon's pool for these: a step of the LAMMPS chute takes about a millisecond and has two or three
//! parallel regions. On rayon's pool each region ended 30-40 us after its slowest share (measured on a 2-core VM:
//! the idle worker had gone to sleep and was woken through the kernel, and so was the caller that waited for it),
//! several percent of the step. A team member that spins between regions starts at once, as an OpenMP thread with
//! an active wait policy or a busy-polling MPI rank does. Results do not depend on the team: every region hands out
//! fixed shares and the caller combines them in order.

use std::any::Any;
use std::cell::UnsafeCell;
use std::panic::{self, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long a member spins for the next region before it sleeps (between runs, or in a long serial stretch).
const SPIN: Duration = Duration::from_millis(2);

type Job<'a> = dyn Fn(usize) + Sync + 'a;

struct Shared {
    /// Counts the regions (and the stop); a member runs the job once it sees a new value.
    epoch: AtomicU64,
    /// The current region's job. Written by the caller only while no member runs one (all finished the last
    /// region), before the epoch is advanced (release); read by a member after it sees that epoch (acquire).
    job: UnsafeCell<Option<*const Job<'static>>>,
    /// Members (other than the caller) done with the current region.
    done: AtomicUsize,
    stop: AtomicBool,
    /// Members asleep, or on their way to sleep (changed under `lock`).
    sleeping: AtomicUsize,
    lock: Mutex<()>,
    wake: Condvar,
    panic: Mutex<Option<Box<dyn Any + Send>>>,
}

// SAFETY: `job` is the only field without its own synchronisation; its accesses are ordered by `epoch` and `done`
// as described there.
unsafe impl Sync for Shared {}
unsafe impl Send for Shared {}

/// A team of `members` threads (the caller and `members - 1` spawned ones). Cheap to share; a region started
/// while another runs on the same team (another thread's, or one nested in a job) runs all its shares on its caller.
pub struct Team {
    members: usize,
    shared: Arc<Shared>,
    busy: AtomicBool,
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
            done: AtomicUsize::new(0),
            stop: AtomicBool::new(false),
            sleeping: AtomicUsize::new(0),
            lock: Mutex::new(()),
            wake: Condvar::new(),
            panic: Mutex::new(None),
        });
        let mut team = Team { members, shared, busy: AtomicBool::new(false), handles: Vec::new() };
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

    /// Runs `share(k)` for every member k in 0..members (k = 0 on the caller) and returns when all have returned. A
    /// panic in a share is raised here once every share has ended.
    pub fn run<F: Fn(usize) + Sync>(&self, share: F) {
        if self.members == 1 || self.busy.compare_exchange(false, true, Ordering::Acquire, Ordering::Relaxed).is_err() {
            for k in 0..self.members {
                share(k);
            }
            return;
        }
        let s = &*self.shared;
        let job: &Job<'_> = &share;
        // SAFETY: the lifetime is erased only while the job runs: `Finish` below waits, also when the caller's share
        // panics, until every member has returned from it, and no member reads `job` before the next epoch.
        unsafe {
            *s.job.get() = Some(std::mem::transmute::<*const Job<'_>, *const Job<'static>>(job as *const Job<'_>));
        }
        s.done.store(0, Ordering::Relaxed);
        s.epoch.fetch_add(1, Ordering::SeqCst);
        if s.sleeping.load(Ordering::SeqCst) > 0 {
            let _guard = s.lock.lock().unwrap_or_else(|e| e.into_inner());
            s.wake.notify_all();
        }
        struct Finish<'a>(&'a Team);
        impl Drop for Finish<'_> {
            fn drop(&mut self) {
                let s = &*self.0.shared;
                let clock = Instant::now();
                let mut spins = 0u32;
                while s.done.load(Ordering::Acquire) < self.0.members - 1 {
                    std::hint::spin_loop();
                    spins = spins.wrapping_add(1);
                    // A member the system has descheduled: let it have the core.
                    if spins.is_multiple_of(1024) && clock.elapsed() > SPIN {
                        std::thread::yield_now();
                    }
                }
                // SAFETY: no member runs the job now; the pointer must not outlive the region.
                unsafe { *s.job.get() = None };
                if std::thread::panicking() {
                    // The caller's own panic is the one raised; a member's would otherwise surface in the next region.
                    s.panic.lock().unwrap_or_else(|e| e.into_inner()).take();
                }
                self.0.busy.store(false, Ordering::Release);
            }
        }
        let finish = Finish(self);
        share(0);
        drop(finish);
        if let Some(payload) = s.panic.lock().unwrap_or_else(|e| e.into_inner()).take() {
            panic::resume_unwind(payload);
        }
    }

    /// `f` applied to each item, in parallel, the results in item order. Member k takes the k-th of `members`
    /// contiguous blocks of items (items k * n / members up to (k + 1) * n / members).
    pub fn map<T: Send, U: Send, F: Fn(T) -> U + Sync>(&self, items: Vec<T>, f: F) -> Vec<U> {
        let n = items.len();
        if self.members == 1 || n <= 1 {
            return items.into_iter().map(f).collect();
        }
        let members = self.members;
        let inputs: Vec<Mutex<Option<T>>> = items.into_iter().map(|t| Mutex::new(Some(t))).collect();
        let outputs: Vec<Mutex<Option<U>>> = (0..n).map(|_| Mutex::new(None)).collect();
        self.run(|k| {
            for i in k * n / members..(k + 1) * n / members {
                let item = inputs[i].lock().unwrap_or_else(|e| e.into_inner()).take().expect("each item is taken once");
                let result = f(item);
                *outputs[i].lock().unwrap_or_else(|e| e.into_inner()) = Some(result);
            }
        });
        outputs.into_iter().map(|u| u.into_inner().unwrap_or_else(|e| e.into_inner()).expect("every item has a result")).collect()
    }

    /// `f` applied to each item, in parallel, the results in item order; each member takes the next item not yet
    /// taken (for items of uneven cost).
    pub fn map_balanced<T: Send, U: Send, F: Fn(T) -> U + Sync>(&self, items: Vec<T>, f: F) -> Vec<U> {
        let n = items.len();
        if self.members == 1 || n <= 1 {
            return items.into_iter().map(f).collect();
        }
        let next = AtomicUsize::new(0);
        let inputs: Vec<Mutex<Option<T>>> = items.into_iter().map(|t| Mutex::new(Some(t))).collect();
        let outputs: Vec<Mutex<Option<U>>> = (0..n).map(|_| Mutex::new(None)).collect();
        self.run(|_| loop {
            let i = next.fetch_add(1, Ordering::Relaxed);
            if i >= n {
                break;
            }
            let item = inputs[i].lock().unwrap_or_else(|e| e.into_inner()).take().expect("each item is taken once");
            let result = f(item);
            *outputs[i].lock().unwrap_or_else(|e| e.into_inner()) = Some(result);
        });
        outputs.into_iter().map(|u| u.into_inner().unwrap_or_else(|e| e.into_inner()).expect("every item has a result")).collect()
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
}

impl Drop for Team {
    fn drop(&mut self) {
        if self.handles.is_empty() {
            return;
        }
        let s = &*self.shared;
        s.stop.store(true, Ordering::SeqCst);
        s.epoch.fetch_add(1, Ordering::SeqCst);
        {
            let _guard = s.lock.lock().unwrap_or_else(|e| e.into_inner());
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
        // SAFETY: the caller set the job before advancing the epoch and keeps it alive until `done` counts us.
        let job = unsafe { &*(*s.job.get()).expect("a region's job is set before its epoch") };
        if let Err(payload) = panic::catch_unwind(AssertUnwindSafe(|| job(member))) {
            *s.panic.lock().unwrap_or_else(|e| e.into_inner()) = Some(payload);
        }
        s.done.fetch_add(1, Ordering::Release);
    }
}

/// Waits for an epoch after `seen`: spinning, then (after `SPIN` without one) asleep.
fn next_epoch(s: &Shared, seen: u64) -> u64 {
    let clock = Instant::now();
    let mut spins = 0u32;
    loop {
        let e = s.epoch.load(Ordering::Acquire);
        if e != seen {
            return e;
        }
        std::hint::spin_loop();
        spins = spins.wrapping_add(1);
        if spins.is_multiple_of(1024) && clock.elapsed() > SPIN {
            let mut guard = s.lock.lock().unwrap_or_else(|e| e.into_inner());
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
    use std::sync::atomic::AtomicUsize;

    #[test]
    fn every_member_runs_its_share_once_per_region() {
        for members in 1..=4 {
            let team = Team::with_threads(members).unwrap();
            let counts: Vec<AtomicUsize> = (0..members).map(|_| AtomicUsize::new(0)).collect();
            for _ in 0..2000 {
                team.run(|k| {
                    counts[k].fetch_add(1, Ordering::Relaxed);
                });
            }
            assert!(counts.iter().all(|c| c.load(Ordering::Relaxed) == 2000), "{members} members");
        }
    }

    #[test]
    fn map_keeps_item_order_and_fill_covers_every_index() {
        let team = Team::with_threads(3).unwrap();
        let items: Vec<usize> = (0..17).collect();
        assert_eq!(team.map(items, |x| x * x), (0..17).map(|x| x * x).collect::<Vec<_>>());
        let mut out = vec![0usize; 1001];
        team.fill(&mut out, |k| k + 1);
        assert!(out.iter().enumerate().all(|(k, &v)| v == k + 1));
        assert_eq!(team.map_balanced((0..40).collect(), |x: u64| x + 1), (1..41).collect::<Vec<u64>>());
    }

    #[test]
    fn members_asleep_are_woken() {
        let team = Team::with_threads(2).unwrap();
        let hits = AtomicUsize::new(0);
        for _ in 0..3 {
            std::thread::sleep(SPIN * 3);
            team.run(|_| {
                hits.fetch_add(1, Ordering::Relaxed);
            });
        }
        assert_eq!(hits.load(Ordering::Relaxed), 6);
    }

    #[test]
    fn nested_and_concurrent_regions_run_all_shares() {
        let team = Arc::new(Team::with_threads(2).unwrap());
        let hits = AtomicUsize::new(0);
        team.run(|_| team.run(|_| {
            hits.fetch_add(1, Ordering::Relaxed);
        }));
        assert_eq!(hits.load(Ordering::Relaxed), 4);
        let total = Arc::new(AtomicUsize::new(0));
        let threads: Vec<_> = (0..3)
            .map(|_| {
                let (team, total) = (team.clone(), total.clone());
                std::thread::spawn(move || {
                    for _ in 0..500 {
                        team.run(|_| {
                            total.fetch_add(1, Ordering::Relaxed);
                        });
                    }
                })
            })
            .collect();
        threads.into_iter().for_each(|t| t.join().unwrap());
        assert_eq!(total.load(Ordering::Relaxed), 3000);
    }

    #[test]
    fn a_panicking_share_is_raised_after_all_shares_end() {
        let team = Team::with_threads(2).unwrap();
        let finished = AtomicUsize::new(0);
        let result = panic::catch_unwind(AssertUnwindSafe(|| {
            team.run(|k| {
                if k == 1 {
                    panic!("share 1 fails");
                }
                std::thread::sleep(Duration::from_millis(5));
                finished.fetch_add(1, Ordering::SeqCst);
            })
        }));
        assert!(result.is_err());
        assert_eq!(finished.load(Ordering::SeqCst), 1);
        // The team still works.
        let hits = AtomicUsize::new(0);
        team.run(|_| {
            hits.fetch_add(1, Ordering::Relaxed);
        });
        assert_eq!(hits.load(Ordering::Relaxed), 2);
    }
}
