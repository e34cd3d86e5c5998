//! Running the nodes' SPI transfers side by side: the sampler's work on all 17 nodes is one
//! future (the nodes joined), polled here; when every node waits for a transfer the board's
//! [`Progress`] moves the transfers on.
//!
//! No interrupts or wakers are involved: a transfer that cannot finish at once waits until
//! [`Progress::progress`] has run, so the loop is "poll, progress, poll". With [`Blocking`]
//! devices every transfer finishes when first polled and `progress` is never called; the nodes
//! then run one after the other, exactly as blocking code would.
//!
//! [`Blocking`]: crate::drivers::Blocking

use core::future::Future;
use core::pin::pin;
use core::task::{Context, Poll, Waker};

/// The board's part in running transfers side by side.
pub trait Progress {
    /// Called when every node is waiting for a transfer: makes the waiting transfers go on
    /// (the QEMU board's tunnel sends them all in one message and takes the answers; a DMA
    /// board would wait for its transfer-complete interrupt). Returns false if nothing was
    /// waiting for it, which would leave the nodes waiting forever.
    fn progress(&mut self) -> bool;
}

/// For devices whose transfers finish when first polled: there is never anything to move on.
#[derive(Clone, Copy, Debug, Default)]
pub struct Immediate;

impl Progress for Immediate {
    fn progress(&mut self) -> bool {
        false
    }
}

/// Polls `work` to completion, calling `board.progress()` whenever it waits; `None` if it
/// waits on something the board has nothing for (a board bug: the work is abandoned rather
/// than the hub hanging).
pub fn run<F: Future>(work: F, board: &mut impl Progress) -> Option<F::Output> {
    let mut work = pin!(work);
    let mut cx = Context::from_waker(Waker::noop());
    loop {
        if let Poll::Ready(out) = work.as_mut().poll(&mut cx) {
            return Some(out);
        }
        if !board.progress() {
            return None;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::cell::Cell;

    /// Waits until the shared counter has reached `at`.
    async fn wait_for(counter: &Cell<u32>, at: u32) -> u32 {
        core::future::poll_fn(|_| {
            if counter.get() >= at {
                Poll::Ready(counter.get())
            } else {
                Poll::Pending
            }
        })
        .await
    }

    struct Counting<'a>(&'a Cell<u32>, u32);
    impl Progress for Counting<'_> {
        fn progress(&mut self) -> bool {
            self.1 += 1;
            self.0.set(self.0.get() + 1);
            true
        }
    }

    #[test]
    fn progress_runs_once_per_round_of_waiting_not_once_per_waiter() {
        let c = Cell::new(0);
        let mut board = Counting(&c, 0);
        let work =
            embassy_futures::join::join_array([wait_for(&c, 1), wait_for(&c, 1), wait_for(&c, 2)]);
        assert_eq!(run(work, &mut board), Some([1, 1, 2]));
        assert_eq!(board.1, 2);
    }

    #[test]
    fn work_that_never_finishes_is_abandoned_not_spun_on() {
        let c = Cell::new(0);
        assert_eq!(run(wait_for(&c, 1), &mut Immediate), None);
        assert_eq!(run(async { 7 }, &mut Immediate), Some(7));
    }
}
