//! `PlanGrasps`: the planner on the compute pool, its events streamed as it goes.

use super::events::EventQueue;
use super::types::{PlanCall, PlanStreamEvent, PlanSummary};
use super::{RequestContext, Service, ServiceError};
use crate::telemetry::Op;
use futures::stream::{BoxStream, Stream, StreamExt};
use graspd_core::planner::PlannedGrasp;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// Sets a cancel flag when dropped: owned by a response stream, so a client that goes away
/// stops the computation behind it.
struct CancelOnDrop(Arc<AtomicBool>);

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

impl Service {
    /// `PlanGrasps`: checks the limits, validates the request, takes an admission ticket,
    /// runs the planner on the compute pool and streams its events: progress (coalesced),
    /// each grasp as soon as it is final, then a summary. Dropping the stream sets the
    /// planner's cancel flag; so does the deadline.
    ///
    /// The stream's guarantee: it ends with its summary, or with one error
    /// (`DeadlineExceeded` at the deadline; `Internal` when the planner failed or stopped
    /// before its summary). Adapters only convert it.
    pub async fn plan(
        &self,
        call: PlanCall,
        ctx: &RequestContext,
    ) -> Result<BoxStream<'static, Result<PlanStreamEvent, ServiceError>>, ServiceError> {
        let start = Instant::now();
        let deadline = self.deadline(ctx);
        self.limits().check_plan(&call.request)?;
        call.request.validate()?;
        let ticket = self.admit()?;
        let mesh = self.mesh(&call.mesh_id, ctx).await?;
        let queue = Arc::new(EventQueue::default());
        let cancel = Arc::new(AtomicBool::new(false));
        let (q, c) = (queue.clone(), cancel.clone());
        let mut req = call.request;
        let mesh_id = call.mesh_id.clone();
        // The grasps' frame is the mesh's: named by its id unless the request names it.
        req.robot
            .frame_id
            .get_or_insert_with(|| mesh_id.as_str().to_string());
        let pool = self.inner.pool.clone();
        let job = async move {
            pool.run(Op::Plan, move || {
                if c.load(Ordering::Relaxed) {
                    return;
                }
                let on_event = |e: &graspd_core::planner::PlanEvent| {
                    q.push(match e {
                        graspd_core::planner::PlanEvent::Progress { phase, done, total } => {
                            PlanStreamEvent::Progress {
                                phase: *phase,
                                done: *done,
                                total: *total,
                            }
                        }
                        graspd_core::planner::PlanEvent::Grasp(g) => {
                            PlanStreamEvent::Grasp(g.clone())
                        }
                    })
                };
                match graspd_core::planner::plan(&mesh, &req, &on_event, &c) {
                    Ok(r) => q.close_with(PlanStreamEvent::Summary(Box::new(PlanSummary {
                        mesh_id,
                        metric: r.metric,
                        frame_id: r.frame_id,
                        grasps: r.grasps.len(),
                        message: r.message,
                        warnings: r.warnings,
                        reason: r.reason,
                        stats: r.stats,
                        gripper: r.gripper,
                        support_plane: r.support_plane,
                        cancelled: r.cancelled,
                    }))),
                    Err(e) => {
                        tracing::error!(error = %e, "plan failed after validation");
                        q.fail(ServiceError::internal(format!(
                            "the plan failed after validation: {e}"
                        )));
                    }
                }
            })
            .await
        };
        let (q, c, this) = (queue.clone(), cancel.clone(), self.clone());
        tokio::spawn(async move {
            tokio::select! {
                out = job => {
                    if let Err(e) = out {
                        q.fail(e);
                    }
                }
                () = tokio::time::sleep_until(deadline) => {
                    // A job not started yet is skipped (its future is dropped here); a
                    // running one stops at its next check of the cancel flag.
                    c.store(true, Ordering::Relaxed);
                    if !q.fail(ServiceError::DeadlineExceeded { elapsed: start.elapsed() }) {
                        return;
                    }
                    this.inner.telemetry.service.deadline_exceeded.inc();
                }
            }
        });
        let guard = (CancelOnDrop(cancel), ticket);
        Ok(summary_or_error(queue, guard).boxed())
    }
}

/// The events of `queue`, then, when it ended with neither a summary nor an error, one
/// `Internal` error: the stream ends with its summary or with exactly one error. `guard`
/// lives as long as the stream.
fn summary_or_error<G: Send + 'static>(
    queue: Arc<EventQueue>,
    guard: G,
) -> impl Stream<Item = Result<PlanStreamEvent, ServiceError>> {
    futures::stream::unfold(Some((queue, guard)), |state| async move {
        let (queue, guard) = state?;
        match queue.next().await {
            Some(Ok(e @ PlanStreamEvent::Summary(_))) => Some((Ok(e), None)),
            Some(Ok(e)) => Some((Ok(e), Some((queue, guard)))),
            Some(Err(e)) => Some((Err(e), None)),
            None => {
                tracing::error!("a plan stream ended without a summary");
                Some((
                    Err(ServiceError::internal(
                        "the planner stopped before its summary (see the server log)",
                    )),
                    None,
                ))
            }
        }
    })
}

/// The grasps and summary of a plan stream, or its error.
pub async fn collect_plan(
    mut events: BoxStream<'static, Result<PlanStreamEvent, ServiceError>>,
) -> Result<(Vec<PlannedGrasp>, PlanSummary), ServiceError> {
    let mut grasps = Vec::new();
    while let Some(e) = events.next().await {
        match e? {
            PlanStreamEvent::Progress { .. } => {}
            PlanStreamEvent::Grasp(g) => grasps.push(*g),
            PlanStreamEvent::Summary(s) => return Ok((grasps, *s)),
        }
    }
    // `summary_or_error` never ends without one of the two.
    Err(ServiceError::internal(
        "the plan stream ended without a summary",
    ))
}
