//! The chunks of one indexed read, read by this thread and by pool tasks beside it, and handed
//! on here in their order, within the read budget.
//!
//! The model: chunks are *taken* in their order, by whichever thread asks first, and each is
//! read by the thread that took it. Taking a chunk reserves its cost; the delivering thread
//! gives the cost back ([`Pipeline::release`]) once the chunk is wholly delivered, so what has
//! been taken and not given back never exceeds the budget (a chunk costlier than the whole
//! budget is taken alone), and no chunk is taken more than a few past the one being delivered.
//! The delivering thread asks for each chunk in turn ([`Pipeline::next_read`]): while that chunk
//! is not read yet it reads the next one itself rather than wait, so that the read keeps as many
//! threads busy as the pool has, with none waiting for a core's share; and it never waits for
//! the budget, which only it gives back. Helpers ([`Pipeline::help`]) run from the first chunk
//! to the last without a barrier: the reader before this one stopped at each batch of chunks
//! and woke a sleeping pool thread for the next (benches/README.md has what that cost).
//!
//! Hand-written because what it does is the budget: rayon's parallel iterators and channels
//! know no cost of what is in flight, and a bounded channel counts items, not bytes.

use std::sync::{Condvar, Mutex, MutexGuard, PoisonError};

/// One read's chunks, `C`, each read into an `R`, with the state the threads share.
pub(super) struct Pipeline<'a, C, R> {
    chunks: &'a [C],
    cost: &'a (dyn Fn(&C) -> u64 + Sync),
    budget: u64,
    /// How many chunks past the one the delivering thread waits for may be taken.
    most_ahead: usize,
    state: Mutex<State<R>>,
    /// A chunk was read, cost was given back, or the read stopped.
    changed: Condvar,
}

struct State<R> {
    /// The first chunk no thread has taken.
    next: usize,
    /// The chunk the delivering thread asked for last.
    asked: usize,
    /// The cost of the chunks taken and not given back.
    used: u64,
    /// Chunks read and not yet handed to the delivering thread, by place.
    read: Vec<Option<R>>,
    /// The delivering thread is done (or unwinding), or a helper is unwinding: take no more.
    stop: bool,
}

impl<'a, C: Sync, R: Send> Pipeline<'a, C, R> {
    /// The read of `chunks`, in order, whose in-flight cost stays within `budget` bytes and
    /// which takes no chunk more than `most_ahead` (at least 1) past the one the delivering
    /// thread waits for: the budget bounds the memory, this the distance, so that a chunk is
    /// still in the cache when it is delivered.
    pub(super) fn new(
        chunks: &'a [C],
        cost: &'a (dyn Fn(&C) -> u64 + Sync),
        budget: u64,
        most_ahead: usize,
    ) -> Self {
        let read = chunks.iter().map(|_| None).collect();
        Self {
            chunks,
            cost,
            budget,
            most_ahead: most_ahead.max(1),
            state: Mutex::new(State { next: 0, asked: 0, used: 0, read, stop: false }),
            changed: Condvar::new(),
        }
    }

    fn lock(&self) -> MutexGuard<'_, State<R>> {
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Takes the next chunk if it is near enough and the budget has room for it (or nothing
    /// else is taken).
    fn take(&self, state: &mut State<R>) -> Option<usize> {
        let i = state.next;
        if i >= state.asked.saturating_add(self.most_ahead) {
            return None;
        }
        let cost = (self.cost)(self.chunks.get(i)?);
        if state.used > 0 && state.used.saturating_add(cost) > self.budget {
            return None;
        }
        state.used = state.used.saturating_add(cost);
        state.next += 1;
        Some(i)
    }

    /// Reads chunk `i`, which this thread took, outside the lock, and hands its result over.
    fn read_taken(&self, i: usize, read: &(dyn Fn(&C) -> R + Sync)) -> MutexGuard<'_, State<R>> {
        let r = read(&self.chunks[i]);
        let mut state = self.lock();
        state.read[i] = Some(r);
        self.changed.notify_all();
        state
    }

    /// A helper's part, on a pool task: takes and reads chunks until none is left or the read
    /// stops, waiting when the next chunk is too far ahead or the budget has no room for it.
    pub(super) fn help(&self, read: &(dyn Fn(&C) -> R + Sync)) {
        let _stop_if_unwinding = StopOnDrop { pipeline: self, always: false };
        let mut state = self.lock();
        while !state.stop && state.next < self.chunks.len() {
            state = match self.take(&mut state) {
                Some(i) => {
                    drop(state);
                    self.read_taken(i, read)
                }
                None => self.changed.wait(state).unwrap_or_else(PoisonError::into_inner),
            };
        }
    }

    /// The delivering thread's part: chunk `k`'s result, read by whichever thread took it,
    /// reading later chunks here while it is not read yet. When chunk `k` is not taken and the
    /// budget has no room for it, what the budget holds is the chunks before it still being
    /// delivered: `make_room` delivers them (and gives their cost back) so that `k` fits.
    /// `None` when the read stopped (a helper unwound) before `k` was read.
    pub(super) fn next_read(
        &self,
        k: usize,
        read: &(dyn Fn(&C) -> R + Sync),
        make_room: &mut dyn FnMut(&Self),
    ) -> Option<R> {
        let mut state = self.lock();
        if state.asked != k {
            state.asked = k;
            self.changed.notify_all();
        }
        loop {
            if let Some(r) = state.read.get_mut(k)?.take() {
                return Some(r);
            }
            if state.stop {
                return None;
            }
            if let Some(i) = self.take(&mut state) {
                drop(state);
                state = self.read_taken(i, read);
            } else if state.next <= k {
                drop(state);
                make_room(self);
                state = self.lock();
            } else {
                state = self.changed.wait(state).unwrap_or_else(PoisonError::into_inner);
            }
        }
    }

    /// Gives back `cost` of what was taken: chunks wholly delivered.
    pub(super) fn release(&self, cost: u64) {
        if cost > 0 {
            let mut state = self.lock();
            state.used = state.used.saturating_sub(cost);
            self.changed.notify_all();
        }
    }

    /// Ends the read for the helpers: they take no more chunks. Also done when the guard
    /// returned by [`Pipeline::stop_when_dropped`] is dropped, so that helpers waiting for
    /// room are not left waiting when the delivering thread unwinds.
    fn stop(&self) {
        self.lock().stop = true;
        self.changed.notify_all();
    }

    /// A guard that stops the read when dropped, for the delivering thread to hold.
    pub(super) fn stop_when_dropped(&self) -> impl Drop + '_ {
        StopOnDrop { pipeline: self, always: true }
    }
}

/// Stops the read when dropped: always (the delivering thread's), or only while unwinding (a
/// helper's: one that panicked must not leave the delivering thread waiting for its chunk).
struct StopOnDrop<'p, 'a, C: Sync, R: Send> {
    pipeline: &'p Pipeline<'a, C, R>,
    always: bool,
}

impl<C: Sync, R: Send> Drop for StopOnDrop<'_, '_, C, R> {
    fn drop(&mut self) {
        if self.always || std::thread::panicking() {
            self.pipeline.stop();
        }
    }
}

#[cfg(test)]
mod tests {
    use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

    use super::Pipeline;

    /// Runs a read of `n` chunks of `cost(i)` bytes each on a pool of `threads` with `helpers`
    /// helpers, a budget and a distance ahead, delivering each chunk and giving back its cost
    /// at once: every chunk is read once, handed on in order, none further ahead than allowed,
    /// and what is in flight never exceeds the budget (unless a single chunk does).
    fn run(threads: usize, helpers: usize, n: usize, budget: u64, ahead: usize, cost: fn(usize) -> u64) {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("a pool");
        let chunks: Vec<usize> = (0..n).collect();
        let reads = AtomicUsize::new(0);
        let in_flight = AtomicU64::new(0);
        let peak = AtomicU64::new(0);
        let asking = AtomicUsize::new(0);
        let cost_of = |c: &usize| cost(*c);
        let read = |c: &usize| {
            reads.fetch_add(1, Ordering::Relaxed);
            assert!(*c < asking.load(Ordering::SeqCst) + ahead, "chunk {c} read too far ahead");
            let now = in_flight.fetch_add(cost(*c), Ordering::SeqCst) + cost(*c);
            peak.fetch_max(now, Ordering::SeqCst);
            std::thread::sleep(std::time::Duration::from_micros(100));
            *c * 10
        };
        let delivered = pool.install(|| {
            let pipeline = Pipeline::new(&chunks, &cost_of, budget, ahead);
            let mut out = Vec::new();
            rayon::in_place_scope(|s| {
                for _ in 0..helpers {
                    s.spawn(|_| pipeline.help(&read));
                }
                let _stop = pipeline.stop_when_dropped();
                for k in 0..n {
                    asking.store(k, Ordering::SeqCst);
                    let r = pipeline.next_read(k, &read, &mut |_| ()).expect("no helper unwound");
                    out.push(r);
                    in_flight.fetch_sub(cost(k), Ordering::SeqCst);
                    pipeline.release(cost(k));
                }
            });
            out
        });
        assert_eq!(delivered, chunks.iter().map(|c| c * 10).collect::<Vec<_>>());
        assert_eq!(reads.load(Ordering::Relaxed), n, "{threads} threads, {helpers} helpers");
        let largest = (0..n).map(cost).max().unwrap_or(0);
        assert!(peak.load(Ordering::SeqCst) <= budget.max(largest), "{threads} threads, {helpers} helpers");
    }

    #[test]
    fn every_chunk_is_read_once_and_handed_on_in_order_within_the_budget() {
        for (threads, helpers) in [(1, 0), (1, 2), (2, 1), (4, 3), (4, 8)] {
            for n in [0, 1, 2, 7, 40] {
                for ahead in [1, 2, 8] {
                    run(threads, helpers, n, 1 << 20, ahead, |_| 100);
                    // Room for two chunks at a time, then for one: readers wait for the budget.
                    run(threads, helpers, n, 250, ahead, |i| 100 + (i as u64 % 3) * 10);
                    run(threads, helpers, n, 100, ahead, |_| 100);
                    // A chunk costlier than the budget is taken alone.
                    run(threads, helpers, n, 50, ahead, |i| if i % 4 == 0 { 500 } else { 20 });
                }
            }
        }
    }

    /// When the budget is held by chunks the delivering thread has not given back, it is asked
    /// to make room, and the read goes on once it has.
    #[test]
    fn the_delivering_thread_makes_room_when_what_it_holds_fills_the_budget() {
        let chunks: Vec<usize> = (0..6).collect();
        let cost = |_: &usize| 100;
        let read = |c: &usize| *c;
        let pipeline = Pipeline::new(&chunks, &cost, 250, 8);
        let mut held = 0u64;
        let mut made_room = 0;
        for k in 0..chunks.len() {
            let r = pipeline.next_read(k, &read, &mut |p: &Pipeline<'_, usize, usize>| {
                made_room += 1;
                p.release(held);
                held = 0;
            });
            assert_eq!(r, Some(k));
            held += 100;
        }
        // Two chunks fit: room is made before the third, the fifth.
        assert_eq!(made_room, 2);
    }
}
