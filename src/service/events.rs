//! A non-blocking, coalescing event queue from a compute job to an async stream.
//!
//! The planner's callback runs on compute threads and must never block on a slow client:
//! it pushes into this queue, where a progress event replaces a pending progress event of the
//! same phase, so the queue holds at most a few progress events plus the grasps (at most the
//! request's `top`). The reading side awaits new events.

use super::types::PlanStreamEvent;
use std::collections::VecDeque;
use std::sync::Mutex;
use tokio::sync::Notify;

/// The queue between a plan job and its stream.
#[derive(Default)]
pub struct EventQueue {
    inner: Mutex<(VecDeque<PlanStreamEvent>, bool)>,
    notify: Notify,
}

impl EventQueue {
    /// Pushes an event (coalescing progress of the same phase).
    pub fn push(&self, event: PlanStreamEvent) {
        let mut g = self.inner.lock().expect("event queue lock");
        if let PlanStreamEvent::Progress { phase, .. } = &event {
            if let Some(PlanStreamEvent::Progress { phase: last, .. }) = g.0.back() {
                if last == phase {
                    g.0.pop_back();
                }
            }
        }
        g.0.push_back(event);
        drop(g);
        self.notify.notify_one();
    }

    /// Pushes the last event and closes the queue.
    pub fn close_with(&self, event: PlanStreamEvent) {
        let mut g = self.inner.lock().expect("event queue lock");
        g.0.push_back(event);
        g.1 = true;
        drop(g);
        self.notify.notify_one();
    }

    /// Closes the queue without a last event (the job failed; the caller reports why).
    pub fn close(&self) {
        self.inner.lock().expect("event queue lock").1 = true;
        self.notify.notify_one();
    }

    /// The next event, or `None` once the queue is closed and drained.
    pub async fn next(&self) -> Option<PlanStreamEvent> {
        loop {
            let notified = self.notify.notified();
            {
                let mut g = self.inner.lock().expect("event queue lock");
                if let Some(e) = g.0.pop_front() {
                    return Some(e);
                }
                if g.1 {
                    return None;
                }
            }
            notified.await;
        }
    }

    /// Events waiting to be read.
    pub fn pending(&self) -> usize {
        self.inner.lock().expect("event queue lock").0.len()
    }
}
