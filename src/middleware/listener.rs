//! One accept loop per listener, feeding a server with [`Conn`]s: plain TCP or TLS (the
//! handshake runs in its own task, with a timeout, so a slow client cannot hold the loop),
//! `TCP_NODELAY` set (small streamed messages: no Nagle delay). The loop stops, closing the
//! listening socket, when `stop` resolves; [`super::shutdown::Drain::close_connections`]
//! fails every connection it accepted.
//!
//! The same [`Conn`] serves both transports: tonic takes [`Incoming::into_stream`], and
//! [`serve_http`] serves the REST router on an [`Incoming`] with hyper.
//!
//! Slow and idle clients cannot hold connections ([`ConnLimits`]): each listener takes at
//! most `max_connections` at once (past it an HTTP client is answered `503` with a problem
//! document and the connection closed; a gRPC or TLS client's connection is closed), a
//! connection must send its first byte within `header_timeout` (an HTTP/2 or gRPC client
//! its preface), and an HTTP/1 request its whole header within it, keep-alive waits for the
//! next request included. HTTP/2 connections of both listeners are pinged every
//! [`KEEPALIVE_INTERVAL`] and closed when a ping goes unanswered for [`KEEPALIVE_TIMEOUT`].

use super::shutdown::Drain;
use std::future::Future;
use std::io;
use std::net::SocketAddr;
use std::pin::Pin;
use std::task::{Context, Poll};
use std::time::Duration;
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::{TcpListener, TcpStream};
use tokio_rustls::TlsAcceptor;
use tokio_util::sync::WaitForCancellationFutureOwned;

/// Longest TLS handshake.
pub const HANDSHAKE_TIMEOUT: Duration = Duration::from_secs(10);

/// How often an HTTP/2 connection (gRPC, or REST over h2) is pinged.
pub const KEEPALIVE_INTERVAL: Duration = Duration::from_secs(30);

/// How long a ping may go unanswered before its HTTP/2 connection is closed.
pub const KEEPALIVE_TIMEOUT: Duration = Duration::from_secs(20);

/// What one listener lets its clients hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ConnLimits {
    /// Most connections open at once (`--max-connections`).
    pub max_connections: usize,
    /// Longest wait for a connection's first byte, and for each HTTP/1 request's header
    /// (`--header-timeout`).
    pub header_timeout: Duration,
}

impl Default for ConnLimits {
    fn default() -> Self {
        Self {
            max_connections: 1024,
            header_timeout: Duration::from_secs(10),
        }
    }
}

/// Most [`Refusal::Http`] answers being written at once (each for at most a second).
const MAX_REFUSALS_IN_FLIGHT: usize = 64;

/// How a listener turns away a connection over its limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refusal {
    /// An HTTP/1.1 `503` problem document with `Retry-After`, then close (plain HTTP).
    Http,
    /// Close at once (gRPC, and TLS, which would need a handshake first).
    Close,
}

/// The answer of [`Refusal::Http`].
fn http_refusal(max: usize) -> Vec<u8> {
    let body = format!(
        "{{\"type\":\"about:blank\",\"title\":\"Service Unavailable\",\"status\":503,\
         \"detail\":\"the server holds its most connections ({max}, --max-connections): \
         retry later, or reuse a connection\"}}"
    );
    format!(
        "HTTP/1.1 503 Service Unavailable\r\ncontent-type: application/problem+json\r\n\
         retry-after: 1\r\nconnection: close\r\ncontent-length: {}\r\n\r\n{body}",
        body.len()
    )
    .into_bytes()
}

enum Io {
    Plain(TcpStream),
    Tls(Box<tokio_rustls::server::TlsStream<TcpStream>>),
}

/// An accepted connection (plain or TLS) that fails once connections are closed, or when
/// its first byte does not come in time. It holds its place under the listener's
/// `max_connections` until it is dropped.
pub struct Conn {
    io: Io,
    closed: Pin<Box<WaitForCancellationFutureOwned>>,
    /// Until the first byte is read: when the client has waited too long.
    first_byte: Option<Pin<Box<tokio::time::Sleep>>>,
    local: SocketAddr,
    remote: SocketAddr,
    _place: tokio::sync::OwnedSemaphorePermit,
}

impl Conn {
    /// The client's address.
    pub fn remote_addr(&self) -> SocketAddr {
        self.remote
    }

    fn check(&mut self, cx: &mut Context<'_>) -> io::Result<()> {
        match self.closed.as_mut().poll(cx) {
            Poll::Ready(()) => Err(io::Error::new(
                io::ErrorKind::ConnectionAborted,
                "the server shut down",
            )),
            Poll::Pending => Ok(()),
        }
    }
}

macro_rules! io {
    ($self:ident, $s:ident => $e:expr) => {
        match &mut $self.io {
            Io::Plain($s) => {
                let $s = Pin::new($s);
                $e
            }
            Io::Tls($s) => {
                let $s = Pin::new($s.as_mut());
                $e
            }
        }
    };
}

impl AsyncRead for Conn {
    fn poll_read(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        let this = self.get_mut();
        this.check(cx)?;
        let before = buf.filled().len();
        let read = io!(this, s => s.poll_read(cx, buf));
        if let Some(timer) = this.first_byte.as_mut() {
            if matches!(read, Poll::Ready(Ok(()))) && buf.filled().len() > before {
                this.first_byte = None;
            } else if read.is_pending() && timer.as_mut().poll(cx).is_ready() {
                return Poll::Ready(Err(io::Error::new(
                    io::ErrorKind::TimedOut,
                    "the client sent nothing within --header-timeout",
                )));
            }
        }
        read
    }
}

impl AsyncWrite for Conn {
    fn poll_write(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<io::Result<usize>> {
        let this = self.get_mut();
        this.check(cx)?;
        io!(this, s => s.poll_write(cx, buf))
    }

    fn poll_write_vectored(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[io::IoSlice<'_>],
    ) -> Poll<io::Result<usize>> {
        let this = self.get_mut();
        this.check(cx)?;
        io!(this, s => s.poll_write_vectored(cx, bufs))
    }

    fn is_write_vectored(&self) -> bool {
        match &self.io {
            Io::Plain(s) => s.is_write_vectored(),
            Io::Tls(s) => s.is_write_vectored(),
        }
    }

    fn poll_flush(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        let this = self.get_mut();
        this.check(cx)?;
        io!(this, s => s.poll_flush(cx))
    }

    fn poll_shutdown(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        let this = self.get_mut();
        if this.check(cx).is_err() {
            return Poll::Ready(Ok(()));
        }
        io!(this, s => s.poll_shutdown(cx))
    }
}

impl tonic::transport::server::Connected for Conn {
    type ConnectInfo = tonic::transport::server::TcpConnectInfo;

    fn connect_info(&self) -> Self::ConnectInfo {
        tonic::transport::server::TcpConnectInfo {
            local_addr: Some(self.local),
            remote_addr: Some(self.remote),
        }
    }
}

/// The connections of one listener.
pub struct Incoming {
    rx: tokio::sync::mpsc::Receiver<Conn>,
}

impl Incoming {
    /// Starts the accept loop on `listener` (TLS when `tls` is given) until `stop` resolves,
    /// holding at most `limits.max_connections` connections (`refusal` says how to turn away
    /// the others).
    pub fn start(
        listener: TcpListener,
        tls: Option<TlsAcceptor>,
        drain: Drain,
        stop: impl Future<Output = ()> + Send + 'static,
        limits: ConnLimits,
        refusal: Refusal,
    ) -> io::Result<Self> {
        let local = listener.local_addr()?;
        let (tx, rx) = tokio::sync::mpsc::channel(64);
        let places = std::sync::Arc::new(tokio::sync::Semaphore::new(limits.max_connections));
        let mut refused = 0u64;
        // Refusals being written at once: past these, a connection over the limit is closed
        // without an answer (a flood must not hold sockets in refusals either).
        let refusals = std::sync::Arc::new(tokio::sync::Semaphore::new(MAX_REFUSALS_IN_FLIGHT));
        tokio::spawn(async move {
            tokio::pin!(stop);
            loop {
                let (tcp, remote) = tokio::select! {
                    () = &mut stop => break,
                    r = listener.accept() => match r {
                        Ok(c) => c,
                        Err(e) => {
                            // Out of file descriptors and the like: back off a little.
                            tracing::warn!(error = %e, %local, "accept failed");
                            tokio::time::sleep(Duration::from_millis(50)).await;
                            continue;
                        }
                    },
                };
                let _ = tcp.set_nodelay(true);
                let Ok(place) = places.clone().try_acquire_owned() else {
                    // Logged on the first refusal and every 1000th: a flood must not flood
                    // the log too.
                    refused += 1;
                    if refused % 1000 == 1 {
                        tracing::warn!(%local, max = limits.max_connections, refused,
                            "connection refused: the listener holds its most connections");
                    }
                    let writing = refusals.clone().try_acquire_owned();
                    if let (Refusal::Http, None, Ok(writing)) = (refusal, &tls, writing) {
                        let answer = http_refusal(limits.max_connections);
                        tokio::spawn(async move {
                            let _writing = writing;
                            use tokio::io::AsyncWriteExt;
                            let mut tcp = tcp;
                            let _ = tokio::time::timeout(Duration::from_secs(1), async {
                                tcp.write_all(&answer).await?;
                                tcp.shutdown().await
                            })
                            .await;
                        });
                    }
                    continue;
                };
                let closed = Box::pin(drain.connections_closed());
                let first_byte = Some(Box::pin(tokio::time::sleep(limits.header_timeout)));
                match &tls {
                    None => {
                        let conn = Conn {
                            io: Io::Plain(tcp),
                            closed,
                            first_byte,
                            local,
                            remote,
                            _place: place,
                        };
                        if tx.send(conn).await.is_err() {
                            break;
                        }
                    }
                    Some(acceptor) => {
                        let (acceptor, tx) = (acceptor.clone(), tx.clone());
                        tokio::spawn(async move {
                            match tokio::time::timeout(HANDSHAKE_TIMEOUT, acceptor.accept(tcp))
                                .await
                            {
                                Ok(Ok(s)) => {
                                    let conn = Conn {
                                        io: Io::Tls(Box::new(s)),
                                        closed,
                                        first_byte,
                                        local,
                                        remote,
                                        _place: place,
                                    };
                                    let _ = tx.send(conn).await;
                                }
                                Ok(Err(e)) => {
                                    tracing::debug!(error = %e, %remote, "TLS handshake failed")
                                }
                                Err(_) => tracing::debug!(%remote, "TLS handshake timed out"),
                            }
                        });
                    }
                }
            }
            tracing::debug!(%local, "listener closed");
        });
        Ok(Self { rx })
    }

    /// As a stream (for tonic's `serve_with_incoming_shutdown`); it ends when the loop stops.
    pub fn into_stream(self) -> impl futures::Stream<Item = io::Result<Conn>> {
        futures::StreamExt::map(tokio_stream::wrappers::ReceiverStream::new(self.rx), Ok)
    }
}

/// Serves `app` (HTTP/1.1 and HTTP/2, by what each client speaks) on the connections of
/// `incoming` until `stop` resolves, then shuts each connection down gracefully (in-flight
/// requests finish, idle connections close) and returns once all are closed;
/// [`Drain::close_connections`] ends the ones still open after the server's grace.
///
/// hyper's HTTP/1 header timeout (`limits.header_timeout`) applies to every request's
/// header, and to the wait for the next request on a kept-alive connection.
pub async fn serve_http(
    mut incoming: Incoming,
    app: axum::Router,
    limits: ConnLimits,
    stop: impl Future<Output = ()>,
) {
    use hyper_util::rt::{TokioExecutor, TokioIo, TokioTimer};
    let (shutdown_tx, shutdown_rx) = tokio::sync::watch::channel(false);
    let (done_tx, done_rx) = tokio::sync::mpsc::channel::<()>(1);
    tokio::pin!(stop);
    loop {
        let conn = tokio::select! {
            c = incoming.rx.recv() => match c {
                Some(c) => c,
                None => break,
            },
            () = &mut stop => break,
        };
        let service = hyper_util::service::TowerToHyperService::new(app.clone());
        let mut shutdown = shutdown_rx.clone();
        let done = done_tx.clone();
        tokio::spawn(async move {
            let mut builder = hyper_util::server::conn::auto::Builder::new(TokioExecutor::new());
            builder
                .http1()
                .timer(TokioTimer::new())
                .header_read_timeout(limits.header_timeout);
            builder
                .http2()
                .timer(TokioTimer::new())
                .keep_alive_interval(KEEPALIVE_INTERVAL)
                .keep_alive_timeout(KEEPALIVE_TIMEOUT);
            let remote = conn.remote;
            let served = builder.serve_connection_with_upgrades(TokioIo::new(conn), service);
            tokio::pin!(served);
            let mut shutting_down = false;
            loop {
                tokio::select! {
                    r = served.as_mut() => {
                        if let Err(e) = r {
                            tracing::debug!(error = %e, %remote, "HTTP connection ended");
                        }
                        break;
                    }
                    _ = shutdown.wait_for(|s| *s), if !shutting_down => {
                        shutting_down = true;
                        served.as_mut().graceful_shutdown();
                    }
                }
            }
            drop(done);
        });
    }
    let _ = shutdown_tx.send(true);
    drop(done_tx);
    // Every connection task holds a sender: the channel closes when the last one ends.
    let mut done_rx = done_rx;
    let _ = done_rx.recv().await;
}
