//! A non-blocking, coalescing event queue from a compute job to an async stream.
//!
//! The planner's callback runs on compute threads and must never block on a slow client:
//! it pushes into this queue, where a progress event replaces a pending progress event of the
//! same phase, so the queue holds at most a few progress events plus the grasps (at most the
//! request's `top`). The reading side awaits new events. The queue ends with a summary
//! ([`EventQueue::close_with`]) or an error ([`EventQueue::fail`]); once closed, further
//! pushes are ignored.

use super::error::ServiceError;
use super::types::PlanStreamEvent;
use std::collections::VecDeque;
use std::sync::Mutex;
use tokio::sync::Notify;

/// The queue between a plan job and its stream.
#[derive(Default)]
pub struct EventQueue {
    inner: Mutex<State>,
    notify: Notify,
}

#[derive(Default)]
struct State {
    events: VecDeque<PlanStreamEvent>,
    closed: bool,
    error: Option<ServiceError>,
}

impl EventQueue {
    /// Pushes an event (coalescing progress of the same phase).
    pub fn push(&self, event: PlanStreamEvent) {
        let mut g = self.inner.lock().expect("event queue lock");
        if g.closed {
            return;
        }
        if let PlanStreamEvent::Progress { phase, .. } = &event {
            if let Some(PlanStreamEvent::Progress { phase: last, .. }) = g.events.back() {
                if last == phase {
                    g.events.pop_back();
                }
            }
        }
        g.events.push_back(event);
        drop(g);
        self.notify.notify_one();
    }

    /// Pushes the last event and closes the queue.
    pub fn close_with(&self, event: PlanStreamEvent) {
        let mut g = self.inner.lock().expect("event queue lock");
        if g.closed {
            return;
        }
        g.events.push_back(event);
        g.closed = true;
        drop(g);
        self.notify.notify_one();
    }

    /// Closes the queue with an error after the events already pushed (the job failed or
    /// ran out of time). Returns whether it closed the queue (false: it was closed already).
    pub fn fail(&self, error: ServiceError) -> bool {
        let mut g = self.inner.lock().expect("event queue lock");
        if g.closed {
            return false;
        }
        g.closed = true;
        g.error = Some(error);
        drop(g);
        self.notify.notify_one();
        true
    }

    /// The next event, then the error the queue was closed with, if any; `None` once the
    /// queue is closed and drained.
    pub async fn next(&self) -> Option<Result<PlanStreamEvent, ServiceError>> {
        loop {
            let notified = self.notify.notified();
            {
                let mut g = self.inner.lock().expect("event queue lock");
                if let Some(e) = g.events.pop_front() {
                    return Some(Ok(e));
                }
                if g.closed {
                    return g.error.take().map(Err);
                }
            }
            notified.await;
        }
    }

    /// Events waiting to be read.
    pub fn pending(&self) -> usize {
        self.inner.lock().expect("event queue lock").events.len()
    }
}
