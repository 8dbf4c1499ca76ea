//! `ScoreGrasps`: a batch of grasps scored on the compute pool, streamed as each finishes.

use super::types::{ItemError, ScoreItem, ScoreRequest};
use super::{ErrorKind, RequestContext, Service, ServiceError, Ticket};
use crate::telemetry::Op;
use futures::stream::{BoxStream, FuturesUnordered, Stream, StreamExt};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

impl Service {
    /// `ScoreGrasps`: checks the limits, validates the request, takes an admission ticket,
    /// then scores each grasp on the compute pool and streams each result as it is done
    /// (not in request order; each carries its index). At most `score_in_flight` grasps of
    /// one request run at once, and no more are started while the client has not read the
    /// finished ones; dropping the stream stops it.
    ///
    /// The stream's guarantee: it ends after one item per grasp, or with one error (at the
    /// deadline no more grasps are started, those being scored stop (no further metric or
    /// Monte Carlo sample: [`graspd_core::score::score_spec_until`]), and it ends with
    /// `Err(DeadlineExceeded)`; if the
    /// scoring stopped short for any other reason, with `Err(Internal)`). Adapters only
    /// convert it.
    pub async fn score(
        &self,
        req: ScoreRequest,
        ctx: &RequestContext,
    ) -> Result<BoxStream<'static, Result<ScoreItem, ServiceError>>, ServiceError> {
        let start = Instant::now();
        let deadline = self.deadline(ctx);
        let limits = self.limits();
        limits.check_grasps(req.grasps.len())?;
        limits.check_score_settings("settings", &req.settings)?;
        req.settings.validate()?;
        if req.grasps.is_empty() {
            return Err(ServiceError::invalid("grasps", "give at least one grasp"));
        }
        let mesh_id = req.mesh_id.as_ref().ok_or_else(|| {
            ServiceError::invalid("mesh_id", "give the mesh id, as returned by UploadMesh")
        })?;
        let ticket = self.admit()?;
        let mesh = self.mesh(mesh_id, ctx).await?;
        let expected = req.grasps.len();
        let settings = Arc::new(req.settings);
        let pool = self.inner.pool.clone();
        let in_flight = self.inner.config.score_in_flight.max(1);
        let (tx, rx) = tokio::sync::mpsc::channel::<Result<ScoreItem, ServiceError>>(in_flight);
        let this = self.clone();
        // Raised at the deadline, or when the client is gone: the grasps being scored stop
        // (no further metric, no further Monte Carlo samples) and free the pool.
        let stop = StopOnDrop(Arc::new(AtomicBool::new(false)));
        tokio::spawn(async move {
            let stop = stop;
            let mut grasps = req.grasps.into_iter().enumerate();
            let mut running = FuturesUnordered::new();
            let timer = tokio::time::sleep_until(deadline);
            tokio::pin!(timer);
            loop {
                while running.len() < in_flight && !tx.is_closed() {
                    let Some((i, spec)) = grasps.next() else {
                        break;
                    };
                    let (mesh, settings, flag) = (mesh.clone(), settings.clone(), stop.0.clone());
                    let job = pool.run(Op::Score, move || {
                        graspd_core::score::score_spec_until(&mesh, &spec, i, &settings, &flag)
                    });
                    running.push(async move { (i, job.await) });
                }
                let next = tokio::select! {
                    n = running.next() => Some(n),
                    () = &mut timer => None,
                    () = tx.closed() => break,
                };
                let Some(next) = next else {
                    // Dropping the jobs not started yet skips them; those running stop.
                    stop.0.store(true, Ordering::Relaxed);
                    drop(running);
                    let _ = tx.send(Err(this.deadline_exceeded(start))).await;
                    break;
                };
                let Some((index, out)) = next else {
                    break;
                };
                let item = match out {
                    Ok(Ok(score)) => ScoreItem {
                        index,
                        score: Some(score),
                        error: None,
                    },
                    Ok(Err(e)) => ScoreItem {
                        index,
                        score: None,
                        error: Some(ItemError::grasp(
                            index,
                            ErrorKind::InvalidArgument,
                            e.to_string(),
                        )),
                    },
                    Err(e) => ScoreItem {
                        index,
                        score: None,
                        error: Some(ItemError::grasp(index, e.kind(), e.to_string())),
                    },
                };
                if tx.send(Ok(item)).await.is_err() {
                    break;
                }
            }
        });
        // The stream holds the ticket: it is released when the stream ends or is dropped.
        Ok(complete_or_error(rx, ticket, expected).boxed())
    }
}

/// Raises its flag when dropped (the scoring task ended, however it ended).
struct StopOnDrop(Arc<AtomicBool>);

impl Drop for StopOnDrop {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

/// The items of `rx`, then, when the channel closed after fewer than `expected` items and no
/// error, one `Internal` error: the stream ends complete or with exactly one error.
fn complete_or_error(
    rx: tokio::sync::mpsc::Receiver<Result<ScoreItem, ServiceError>>,
    ticket: Ticket,
    expected: usize,
) -> impl Stream<Item = Result<ScoreItem, ServiceError>> {
    struct State {
        rx: tokio::sync::mpsc::Receiver<Result<ScoreItem, ServiceError>>,
        seen: usize,
        _ticket: Ticket,
    }
    let state = State {
        rx,
        seen: 0,
        _ticket: ticket,
    };
    futures::stream::unfold(Some(state), move |state| async move {
        let mut state = state?;
        match state.rx.recv().await {
            Some(Ok(item)) => {
                state.seen += 1;
                Some((Ok(item), Some(state)))
            }
            Some(Err(e)) => Some((Err(e), None)),
            None if state.seen >= expected => None,
            None => {
                tracing::error!(
                    scored = state.seen,
                    expected,
                    "a score stream stopped short"
                );
                Some((
                    Err(ServiceError::internal(format!(
                        "scoring stopped after {} of {expected} grasps (see the server log)",
                        state.seen
                    ))),
                    None,
                ))
            }
        }
    })
}

/// The items of a complete score stream in request order, or its error.
pub async fn collect_scores(
    items: BoxStream<'static, Result<ScoreItem, ServiceError>>,
) -> Result<Vec<ScoreItem>, ServiceError> {
    let mut results: Vec<ScoreItem> = futures::TryStreamExt::try_collect(items).await?;
    results.sort_by_key(|r| r.index);
    Ok(results)
}
