//! One accept loop per listener, feeding a server with [`Conn`]s: plain TCP or TLS (the
//! handshake runs in its own task, with a timeout, so a slow client cannot hold the loop),
//! `TCP_NODELAY` set (small streamed messages: no Nagle delay). The loop stops, closing the
//! listening socket, when `stop` resolves; [`super::shutdown::Drain::close_connections`]
//! fails every connection it accepted.
//!
//! The same [`Conn`] serves both transports: tonic takes [`Incoming::into_stream`], axum
//! takes the [`Incoming`] as its [`axum::serve::Listener`].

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

enum Io {
    Plain(TcpStream),
    Tls(Box<tokio_rustls::server::TlsStream<TcpStream>>),
}

/// An accepted connection (plain or TLS) that fails once connections are closed.
pub struct Conn {
    io: Io,
    closed: Pin<Box<WaitForCancellationFutureOwned>>,
    local: SocketAddr,
    remote: SocketAddr,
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
        io!(this, s => s.poll_read(cx, buf))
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
    local: SocketAddr,
}

impl Incoming {
    /// Starts the accept loop on `listener` (TLS when `tls` is given) until `stop` resolves.
    pub fn start(
        listener: TcpListener,
        tls: Option<TlsAcceptor>,
        drain: Drain,
        stop: impl Future<Output = ()> + Send + 'static,
    ) -> io::Result<Self> {
        let local = listener.local_addr()?;
        let (tx, rx) = tokio::sync::mpsc::channel(64);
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
                let closed = Box::pin(drain.connections_closed());
                match &tls {
                    None => {
                        let conn = Conn {
                            io: Io::Plain(tcp),
                            closed,
                            local,
                            remote,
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
                                        local,
                                        remote,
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
        Ok(Self { rx, local })
    }

    /// As a stream (for tonic's `serve_with_incoming_shutdown`); it ends when the loop stops.
    pub fn into_stream(self) -> impl futures::Stream<Item = io::Result<Conn>> {
        futures::StreamExt::map(tokio_stream::wrappers::ReceiverStream::new(self.rx), Ok)
    }
}

impl axum::serve::Listener for Incoming {
    type Io = Conn;
    type Addr = SocketAddr;

    async fn accept(&mut self) -> (Conn, SocketAddr) {
        match self.rx.recv().await {
            Some(c) => {
                let remote = c.remote;
                (c, remote)
            }
            // The loop stopped: axum's own shutdown signal ends the server.
            None => std::future::pending().await,
        }
    }

    fn local_addr(&self) -> io::Result<SocketAddr> {
        Ok(self.local)
    }
}
