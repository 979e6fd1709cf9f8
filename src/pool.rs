//! Worker threads kept from frame to frame, so that a frame split across threads does
//! not start its threads anew: a scoped spawn and join costs 45–100 µs on a shared
//! 2-core VM, and a frame splits three times (vertices, culling marks, faces).
//!
//! [`Pool::scope`] is [`std::thread::scope`] run on these workers: the tasks spawned in
//! it may borrow what outlives the scope, and it returns (or unwinds) only once every
//! task has ended; a task's panic is resumed by the caller.

use std::cell::Cell;
use std::marker::PhantomData;
use std::panic::{self, AssertUnwindSafe};
use std::sync::mpsc::{self, Receiver, Sender};
use std::thread::{self, JoinHandle};

/// What a panicking task left.
type Payload = Box<dyn std::any::Any + Send>;

/// A task for a worker, and where it says it has ended.
struct Job {
    task: Box<dyn FnOnce() + Send + 'static>,
    done: Sender<Result<(), Payload>>,
}

struct Worker {
    jobs: Sender<Job>,
    thread: JoinHandle<()>,
    /// The thread's id for the scheduler, once it has said it (see [`affinity`]).
    #[cfg(all(target_os = "linux", feature = "cli"))]
    tid: Option<libc::pid_t>,
}

/// Worker threads, started when first needed and kept until dropped.
#[derive(Default)]
pub(crate) struct Pool {
    workers: Vec<Worker>,
    /// The caller's CPU that the workers were last kept off, and how many workers there
    /// were then (see [`affinity`]).
    #[cfg(all(target_os = "linux", feature = "cli"))]
    kept_off: Option<(i32, usize)>,
}

impl Clone for Pool {
    /// A new, empty pool: threads are not shared between renderers.
    fn clone(&self) -> Self {
        Pool::default()
    }
}

impl std::fmt::Debug for Pool {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Pool({} workers)", self.workers.len())
    }
}

impl Drop for Pool {
    fn drop(&mut self) {
        for worker in self.workers.drain(..) {
            drop(worker.jobs); // its loop ends
            let _ = worker.thread.join();
        }
    }
}

/// The tasks of one [`Pool::scope`]; `'scope` is the scope's own span, `'env` what the
/// tasks may borrow (as in [`std::thread::Scope`]).
pub(crate) struct Scope<'scope, 'env: 'scope> {
    workers: &'scope [Worker],
    /// Tasks spawned so far, and those handed to a worker (the others ran here).
    spawned: Cell<usize>,
    sent: Cell<usize>,
    /// Where the workers say a task has ended (taken once the scope's tasks are spawned).
    done: Cell<Option<Sender<Result<(), Payload>>>>,
    finished: Receiver<Result<(), Payload>>,
    scope: PhantomData<&'scope mut &'scope ()>,
    env: PhantomData<&'env mut &'env ()>,
}

impl Pool {
    /// Runs `f`, whose spawned tasks go to `workers` threads of the pool (started now if
    /// there are fewer; a task runs on the calling thread when none can be started), and
    /// returns once every task has ended.
    pub(crate) fn scope<'env, T>(
        &mut self,
        workers: usize,
        f: impl for<'scope> FnOnce(&'scope Scope<'scope, 'env>) -> T,
    ) -> T {
        self.grow(workers);
        #[cfg(all(target_os = "linux", feature = "cli"))]
        affinity::keep_off_caller(self);
        let (done, finished) = mpsc::channel();
        let workers = &self.workers[..workers.min(self.workers.len())];
        let scope = Scope {
            workers,
            spawned: Cell::new(0),
            sent: Cell::new(0),
            done: Cell::new(Some(done)),
            finished,
            scope: PhantomData,
            env: PhantomData,
        };
        let result = panic::catch_unwind(AssertUnwindSafe(|| f(&scope)));
        // Whatever `f` did, wait for every task sent: they may borrow what `f` was given.
        // (With this scope's own sender gone, the receiver fails only once every job has
        // been dropped, run or not.)
        drop(scope.done.take());
        let mut panicked = None;
        for _ in 0..scope.sent.get() {
            match receive(&scope.finished) {
                Ok(Ok(())) => {}
                Ok(Err(payload)) => {
                    panicked.get_or_insert(payload);
                }
                Err(_) => break,
            }
        }
        match (result, panicked) {
            (Err(payload), _) | (Ok(_), Some(payload)) => panic::resume_unwind(payload),
            (Ok(value), None) => value,
        }
    }

    /// Starts workers until there are `n` (fewer when the system will not start more).
    fn grow(&mut self, n: usize) {
        while self.workers.len() < n {
            let (jobs, incoming) = mpsc::channel::<Job>();
            #[cfg(all(target_os = "linux", feature = "cli"))]
            let (tid_out, tid_in) = mpsc::sync_channel(1);
            let started = thread::Builder::new()
                .name("tty3d-render".into())
                .spawn(move || {
                    #[cfg(all(target_os = "linux", feature = "cli"))]
                    // SAFETY: gettid has no preconditions.
                    let _ = tid_out.send(unsafe { libc::gettid() });
                    while let Ok(Job { task, done }) = receive(&incoming) {
                        // The task and what it holds are dropped before it is said done.
                        let ended = panic::catch_unwind(AssertUnwindSafe(task));
                        let _ = done.send(ended);
                    }
                });
            match started {
                Ok(thread) => self.workers.push(Worker {
                    jobs,
                    thread,
                    #[cfg(all(target_os = "linux", feature = "cli"))]
                    tid: tid_in.recv().ok(),
                }),
                Err(_) => break,
            }
        }
    }
}

/// Keeping the workers off the caller's CPU. A worker that sleeps between frames (the
/// viewer's, 20–33 ms apart) is woken by the caller, and Linux wakes it on the caller's
/// own CPU; the two then took turns on that one core (each waiting exactly as long as
/// the other ran, by `perf sched`) while the other core idled, so two threads drew a
/// paced frame no faster than one: the 200,500-face sphere 6.66 against 6.63 ms. So
/// before each split each worker is allowed one of the caller's other CPUs, and any
/// further workers all its CPUs (a syscall for each worker, made only when the caller
/// has moved or the pool has grown): 3.27 → 2.11 ms a paced frame (3.9–4.7 → 2.5–2.7 on
/// a busier host).
#[cfg(all(target_os = "linux", feature = "cli"))]
mod affinity {
    use super::Pool;

    /// Allows each worker of `pool` one of the CPUs the caller may use other than the
    /// one it is on, and any further workers all the caller's CPUs; nothing when the
    /// caller has not moved nor the pool grown since, the caller may use one CPU only,
    /// or the system does not say.
    pub(super) fn keep_off_caller(pool: &mut Pool) {
        // SAFETY: sched_getcpu has no preconditions.
        let here = unsafe { libc::sched_getcpu() };
        let now = (here, pool.workers.len());
        if here < 0 || pool.kept_off == Some(now) || pool.workers.is_empty() {
            return;
        }
        let Some(allowed) = allowed_cpus() else {
            return;
        };
        let size = std::mem::size_of::<libc::cpu_set_t>();
        let mut others = (0..libc::CPU_SETSIZE as usize)
            // SAFETY: c < CPU_SETSIZE, inside the set.
            .filter(|&c| c != here as usize && unsafe { libc::CPU_ISSET(c, &allowed) });
        for worker in &pool.workers {
            let Some(tid) = worker.tid else { continue };
            // Workers past the other CPUs' number go wherever the caller may: pinned two
            // to a CPU, three threads on two cores drew the sphere 12% slower.
            let set = match others.next() {
                Some(cpu) => {
                    // SAFETY: as above; `cpu` is below CPU_SETSIZE.
                    let mut one: libc::cpu_set_t = unsafe { std::mem::zeroed() };
                    unsafe { libc::CPU_SET(cpu, &mut one) };
                    one
                }
                None => allowed,
            };
            // SAFETY: `set` is a cpu_set_t of `size` bytes; `tid` is this pool's thread,
            // alive until the pool is dropped. A failure leaves the worker as it was.
            unsafe { libc::sched_setaffinity(tid, size, &set) };
        }
        pool.kept_off = Some(now);
    }

    /// Allows the calling thread every CPU it may use but `cpu`; nothing when it may use
    /// fewer than two, or the system does not say.
    pub(super) fn keep_this_thread_off(cpu: i32) {
        let Some(mut allowed) = allowed_cpus() else {
            return;
        };
        // SAFETY: `allowed` is a cpu_set_t; `cpu` is checked below CPU_SETSIZE first.
        let listed = (0..libc::CPU_SETSIZE).contains(&cpu)
            && unsafe { libc::CPU_ISSET(cpu as usize, &allowed) };
        if !listed {
            return;
        }
        let size = std::mem::size_of::<libc::cpu_set_t>();
        // SAFETY: as above; `allowed` is a cpu_set_t of `size` bytes. A failure leaves the
        // thread as it was.
        unsafe {
            libc::CPU_CLR(cpu as usize, &mut allowed);
            libc::sched_setaffinity(0, size, &allowed);
        }
    }

    /// The CPUs the calling thread may use, when they are two or more and the system says.
    fn allowed_cpus() -> Option<libc::cpu_set_t> {
        let size = std::mem::size_of::<libc::cpu_set_t>();
        // SAFETY: an all-zero cpu_set_t is the empty set.
        let mut allowed: libc::cpu_set_t = unsafe { std::mem::zeroed() };
        // SAFETY: `allowed` is a cpu_set_t of `size` bytes, written by the call.
        if unsafe { libc::sched_getaffinity(0, size, &mut allowed) } != 0 {
            return None;
        }
        // SAFETY: `allowed` is a cpu_set_t.
        (unsafe { libc::CPU_COUNT(&allowed) } >= 2).then_some(allowed)
    }
}

/// The CPU a thread was on, for a helper thread it starts to keep off (Linux, in the
/// build with the viewer; see [`affinity`]): a helper that hands it work, woken or
/// waking it, is otherwise run on that same CPU, and the two take turns there.
#[derive(Clone, Copy, Debug)]
pub(crate) struct CallerCpu(
    #[cfg_attr(not(all(target_os = "linux", feature = "cli")), allow(dead_code))] i32,
);

impl CallerCpu {
    /// The CPU the calling thread is on now (-1 where that is not known or not used).
    pub(crate) fn here() -> CallerCpu {
        #[cfg(all(target_os = "linux", feature = "cli"))]
        // SAFETY: sched_getcpu has no preconditions.
        return CallerCpu(unsafe { libc::sched_getcpu() });
        #[cfg(not(all(target_os = "linux", feature = "cli")))]
        CallerCpu(-1)
    }

    /// Allows the calling thread (the helper) every CPU it may use but this one, when it
    /// may use two or more.
    pub(crate) fn keep_this_thread_off(self) {
        #[cfg(all(target_os = "linux", feature = "cli"))]
        affinity::keep_this_thread_off(self.0);
    }
}

/// How long a thread waiting on a channel polls it before it sleeps: longer than the
/// serial work between the splits of a frame, far shorter than the time between frames.
/// (A sleeping thread takes 80–120 µs to wake on a shared VM; a frame splits three times,
/// and the caller waits for the workers three times too.) Between polls it yields, so
/// that more threads than cores still share them: spinning instead, 3 threads on 2 cores
/// took 2.9 ms a frame of the 100,000-triangle sphere, against 1.8 without polling and
/// 1.7 with yields.
const POLL: std::time::Duration = std::time::Duration::from_micros(250);

/// The next message of `channel`, polled (yielding) for [`POLL`] before sleeping on it; `Err` once
/// every sender is gone and it is empty.
fn receive<T>(channel: &Receiver<T>) -> Result<T, mpsc::RecvError> {
    let start = std::time::Instant::now();
    loop {
        match channel.try_recv() {
            Ok(message) => return Ok(message),
            Err(mpsc::TryRecvError::Disconnected) => return Err(mpsc::RecvError),
            Err(mpsc::TryRecvError::Empty) if start.elapsed() < POLL => thread::yield_now(),
            Err(mpsc::TryRecvError::Empty) => return channel.recv(),
        }
    }
}

impl<'scope> Scope<'scope, '_> {
    /// Runs `task` on the next worker (on this thread when there is none).
    pub(crate) fn spawn(&'scope self, task: impl FnOnce() + Send + 'scope) {
        let k = self.spawned.get();
        self.spawned.set(k + 1);
        let Some(worker) = self.workers.get(k % self.workers.len().max(1)) else {
            return task();
        };
        let task: Box<dyn FnOnce() + Send + 'scope> = Box::new(task);
        // SAFETY: only the lifetime changes. `Pool::scope` neither returns nor unwinds
        // before every task sent has ended and been dropped (each worker says so after
        // dropping it), and 'scope lasts until then, so nothing the task borrows is gone
        // while it runs.
        let task: Box<dyn FnOnce() + Send + 'static> = unsafe { std::mem::transmute(task) };
        let Some(done) = self.done.take() else {
            return task(); // (not reached: the sender is taken only once `f` has returned)
        };
        let job = Job {
            task,
            done: done.clone(),
        };
        self.done.set(Some(done));
        match worker.jobs.send(job) {
            Ok(()) => self.sent.set(self.sent.get() + 1),
            Err(mpsc::SendError(job)) => (job.task)(), // the worker is gone: run it here
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tasks_borrow_and_write_what_outlives_the_scope_and_end_before_it_returns() {
        let mut pool = Pool::default();
        for round in 0..50 {
            let mut out = vec![0usize; 8];
            let base = round * 100;
            pool.scope(3, |s| {
                for (k, slot) in out.iter_mut().enumerate() {
                    s.spawn(move || {
                        std::thread::sleep(std::time::Duration::from_micros(50));
                        *slot = base + k;
                    });
                }
            });
            assert_eq!(out, (0..8).map(|k| base + k).collect::<Vec<_>>());
        }
        assert_eq!(pool.workers.len(), 3, "the workers are kept");
    }

    #[test]
    fn a_task_that_panics_panics_the_caller_after_the_others_end_and_the_pool_goes_on() {
        let mut pool = Pool::default();
        let ended = std::sync::atomic::AtomicUsize::new(0);
        let caught = panic::catch_unwind(AssertUnwindSafe(|| {
            pool.scope(2, |s| {
                s.spawn(|| panic!("task"));
                s.spawn(|| {
                    std::thread::sleep(std::time::Duration::from_millis(20));
                    ended.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                });
            })
        }));
        assert!(caught.is_err());
        assert_eq!(ended.load(std::sync::atomic::Ordering::SeqCst), 1);
        let mut x = 0;
        pool.scope(2, |s| s.spawn(|| x = 7));
        assert_eq!(x, 7);
    }

    #[test]
    fn a_renderer_with_its_pool_may_go_to_and_be_shared_by_other_threads() {
        fn send_and_sync<T: Send + Sync>() {}
        send_and_sync::<Pool>();
        send_and_sync::<crate::Renderer>();
    }

    /// A helper thread keeps off the CPU it is told: all the others it may use are left
    /// it (the binary STL reader's thread, which took turns with its caller on one CPU).
    #[cfg(all(target_os = "linux", feature = "cli"))]
    #[test]
    fn a_helper_is_kept_off_its_callers_cpu() {
        let size = std::mem::size_of::<libc::cpu_set_t>();
        let cpus = || {
            // SAFETY: as in the test below, for the calling thread.
            let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
            let rc = unsafe { libc::sched_getaffinity(0, size, &mut set) };
            assert_eq!(rc, 0);
            (0..libc::CPU_SETSIZE as usize)
                .filter(|&c| unsafe { libc::CPU_ISSET(c, &set) })
                .collect::<Vec<_>>()
        };
        let allowed = cpus();
        for &off in &allowed {
            let left = std::thread::scope(|s| {
                s.spawn(|| {
                    CallerCpu(off as i32).keep_this_thread_off();
                    cpus()
                })
                .join()
                .unwrap()
            });
            let expected = if allowed.len() < 2 {
                allowed.clone() // one CPU: nothing to keep off
            } else {
                allowed.iter().copied().filter(|&c| c != off).collect()
            };
            assert_eq!(left, expected);
        }
        // A CPU it may not use, or none known, leaves it as it was.
        for off in [-1, libc::CPU_SETSIZE - 1, libc::CPU_SETSIZE] {
            if allowed.contains(&(off as usize)) {
                continue;
            }
            let left = std::thread::scope(|s| {
                s.spawn(|| {
                    CallerCpu(off).keep_this_thread_off();
                    cpus()
                })
                .join()
                .unwrap()
            });
            assert_eq!(left, allowed, "{off}");
        }
        assert_eq!(cpus(), allowed, "the caller is left as it was");
    }

    /// Regression: a worker woken by the caller ran on the caller's own CPU, the two
    /// taking turns on one core while the other idled.
    #[cfg(all(target_os = "linux", feature = "cli"))]
    #[test]
    fn workers_are_kept_off_the_callers_cpu() {
        let size = std::mem::size_of::<libc::cpu_set_t>();
        let cpus = |tid: libc::pid_t| {
            // SAFETY: an all-zero cpu_set_t is the empty set, written by the call (of
            // `size` bytes); CPU_ISSET is asked below CPU_SETSIZE.
            let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
            let rc = unsafe { libc::sched_getaffinity(tid, size, &mut set) };
            assert_eq!(rc, 0);
            (0..libc::CPU_SETSIZE as usize)
                .filter(|&c| unsafe { libc::CPU_ISSET(c, &set) })
                .collect::<Vec<_>>()
        };
        let allowed = cpus(0);
        let mut pool = Pool::default();
        // More workers than CPUs.
        let workers = allowed.len() + 1;
        pool.scope(workers, |s| {
            for _ in 0..workers {
                s.spawn(|| {});
            }
        });
        if allowed.len() < 2 {
            return; // one CPU: nothing to keep off
        }
        let (caller, _) = pool.kept_off.expect("the workers were kept off a CPU");
        let caller = caller as usize;
        assert!(allowed.contains(&caller));
        // One worker a CPU other than the caller's; past those, any of the caller's.
        let mut pinned = Vec::new();
        for (k, worker) in pool.workers.iter().enumerate() {
            let theirs = cpus(worker.tid.expect("the worker said its id"));
            if k + 1 < allowed.len() {
                assert_eq!(theirs.len(), 1, "{theirs:?}");
                assert!(
                    allowed.contains(&theirs[0]) && theirs[0] != caller,
                    "{theirs:?}, {caller}"
                );
                pinned.push(theirs[0]);
            } else {
                assert_eq!(theirs, allowed);
            }
        }
        pinned.sort_unstable();
        pinned.dedup();
        assert_eq!(pinned.len(), allowed.len() - 1, "each on a CPU of its own");
    }

    /// A worker started after the others (a later frame split more ways) is kept off the
    /// caller's CPU too, though the caller has not moved.
    #[cfg(all(target_os = "linux", feature = "cli"))]
    #[test]
    fn a_worker_started_later_is_kept_off_the_callers_cpu_too() {
        let size = std::mem::size_of::<libc::cpu_set_t>();
        // SAFETY: as in the test above.
        let mut allowed: libc::cpu_set_t = unsafe { std::mem::zeroed() };
        assert_eq!(unsafe { libc::sched_getaffinity(0, size, &mut allowed) }, 0);
        let cpus = unsafe { libc::CPU_COUNT(&allowed) };
        if cpus < 2 {
            return; // one CPU: nothing to keep off
        }
        let mut pool = Pool::default();
        pool.scope(1, |s| s.spawn(|| {}));
        pool.scope(2, |s| s.spawn(|| {}));
        let (caller, workers) = pool.kept_off.expect("the workers were kept off a CPU");
        assert_eq!(workers, 2, "the second worker was seen to");
        if cpus < 3 {
            return; // the second worker may go anywhere the caller may
        }
        let tid = pool.workers[1].tid.expect("the worker said its id");
        let mut theirs: libc::cpu_set_t = unsafe { std::mem::zeroed() };
        assert_eq!(
            unsafe { libc::sched_getaffinity(tid, size, &mut theirs) },
            0
        );
        assert_eq!(unsafe { libc::CPU_COUNT(&theirs) }, 1);
        assert!(!unsafe { libc::CPU_ISSET(caller as usize, &theirs) });
    }

    #[test]
    fn without_workers_tasks_run_on_the_caller() {
        let mut pool = Pool::default();
        let mut x = 0;
        pool.scope(0, |s| s.spawn(|| x = 1));
        assert_eq!(x, 1);
    }
}
