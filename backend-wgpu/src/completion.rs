//! A one-shot completion: the future a wgpu callback (`map_async`, `on_submitted_work_done`)
//! completes, so that the async API awaits it instead of blocking.
//!
//! # Design
//! wgpu reports a finished map or submission through a callback, on native from inside
//! `Device::poll`, in a browser from the WebGPU promise's resolution. The callback gets a
//! [`Completer`] and the awaiting code the matching [`Completion`]; no executor or channel
//! crate is needed, so the crate keeps its dependencies and runs under any executor
//! (`pollster` on native, the browser's microtask queue through `wasm-bindgen-futures`).

use std::future::Future;
use std::pin::Pin;
use std::sync::{Arc, Mutex};
use std::task::{Context, Poll, Waker};

#[derive(Debug)]
struct Slot<T> {
    value: Option<T>,
    waker: Option<Waker>,
    /// The completer was dropped without a value (wgpu dropped the callback).
    abandoned: bool,
}

/// The callback's end: [`Completer::complete`] once.
#[derive(Debug)]
pub(crate) struct Completer<T> {
    slot: Arc<Mutex<Slot<T>>>,
}

/// The awaiting end: ready with `Some(value)` once completed, `None` if the completer was
/// dropped without completing.
#[derive(Debug)]
pub(crate) struct Completion<T> {
    slot: Arc<Mutex<Slot<T>>>,
}

/// A new completer and the completion it completes.
pub(crate) fn completion<T>() -> (Completer<T>, Completion<T>) {
    let slot = Arc::new(Mutex::new(Slot {
        value: None,
        waker: None,
        abandoned: false,
    }));
    (Completer { slot: slot.clone() }, Completion { slot })
}

impl<T> Completer<T> {
    /// Stores `value` and wakes the awaiting task.
    pub(crate) fn complete(self, value: T) {
        let waker = match self.slot.lock() {
            Ok(mut s) => {
                s.value = Some(value);
                s.waker.take()
            }
            // A poisoned slot: the awaiting side sees it and reports it.
            Err(_) => None,
        };
        if let Some(w) = waker {
            w.wake();
        }
    }
}

impl<T> Drop for Completer<T> {
    fn drop(&mut self) {
        // After `complete` the value is set and this changes nothing the awaiting side reads.
        let waker = match self.slot.lock() {
            Ok(mut s) if s.value.is_none() => {
                s.abandoned = true;
                s.waker.take()
            }
            _ => None,
        };
        if let Some(w) = waker {
            w.wake();
        }
    }
}

impl<T> Future for Completion<T> {
    type Output = Option<T>;

    fn poll(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<Option<T>> {
        let Ok(mut s) = self.slot.lock() else {
            return Poll::Ready(None);
        };
        if let Some(v) = s.value.take() {
            return Poll::Ready(Some(v));
        }
        if s.abandoned {
            return Poll::Ready(None);
        }
        s.waker = Some(cx.waker().clone());
        Poll::Pending
    }
}

#[cfg(all(test, not(target_arch = "wasm32")))]
mod tests {
    use super::*;

    #[test]
    fn completes_with_the_value_sent_before_or_after_the_first_poll() {
        let (tx, rx) = completion();
        tx.complete(7u32);
        assert_eq!(pollster::block_on(rx), Some(7));

        let (tx, rx) = completion();
        let t = std::thread::spawn(move || {
            std::thread::sleep(std::time::Duration::from_millis(20));
            tx.complete("late");
        });
        assert_eq!(pollster::block_on(rx), Some("late"));
        t.join().unwrap();
    }

    #[test]
    fn a_dropped_completer_ends_the_wait_with_none() {
        let (tx, rx) = completion::<u8>();
        drop(tx);
        assert_eq!(pollster::block_on(rx), None);

        let (tx, rx) = completion::<u8>();
        let t = std::thread::spawn(move || {
            std::thread::sleep(std::time::Duration::from_millis(20));
            drop(tx);
        });
        assert_eq!(pollster::block_on(rx), None);
        t.join().unwrap();
    }
}
