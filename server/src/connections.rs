//! Connections: at most so many at once, and per client address, and none that stays idle. A crowd of half-open
//! connections (1 100 of them stopped the server answering) is turned away at the door, and a connection that
//! neither sends nor receives for [`ConnectionLimits::idle`] is closed — a slow sender of headers included. The
//! live standings stream sends a keep-alive every 15 s, so it is never idle.

use std::collections::BTreeMap;
use std::future::Future;
use std::io;
use std::net::{IpAddr, SocketAddr};
use std::pin::Pin;
use std::sync::{Arc, Mutex};
use std::task::{Context, Poll};
use std::time::Duration;

use axum::serve::Listener;
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{OwnedSemaphorePermit, Semaphore};
use tokio::time::{Instant, Sleep};

/// The address of the client at the other end of a connection (what `ConnectInfo<ClientAddr>` gives a handler).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ClientAddr(pub SocketAddr);

impl axum::extract::connect_info::Connected<axum::serve::IncomingStream<'_, GuardedListener>> for ClientAddr {
    fn connect_info(stream: axum::serve::IncomingStream<'_, GuardedListener>) -> Self {
        Self(*stream.remote_addr())
    }
}

/// How many connections, and for how long idle.
#[derive(Clone, Copy, Debug)]
pub struct ConnectionLimits {
    /// Open connections at once (kept under the process's file limit, usually 1 024).
    pub total: usize,
    /// Open connections from one address (a class behind one school address shares it: 30 browsers keep ≈ 6
    /// each); not counted behind a reverse proxy, where every connection comes from the proxy.
    pub per_address: Option<usize>,
    /// A connection that sends and receives nothing this long is closed.
    pub idle: Duration,
}

impl Default for ConnectionLimits {
    fn default() -> Self {
        Self { total: 768, per_address: Some(256), idle: Duration::from_secs(60) }
    }
}

/// Open connections per address.
type PerAddress = Arc<Mutex<BTreeMap<IpAddr, usize>>>;

/// A TCP listener that hands out only connections within the [`ConnectionLimits`]; those over them are closed
/// at once (so they do not wait in the kernel's queue, and the next ones still get in).
pub struct GuardedListener {
    listener: TcpListener,
    limits: ConnectionLimits,
    open: Arc<Semaphore>,
    per_address: PerAddress,
}

impl GuardedListener {
    /// `listener` within `limits`.
    pub fn new(listener: TcpListener, limits: ConnectionLimits) -> Self {
        Self { listener, limits, open: Arc::new(Semaphore::new(limits.total)), per_address: PerAddress::default() }
    }
}

impl Listener for GuardedListener {
    type Io = GuardedStream;
    type Addr = SocketAddr;

    async fn accept(&mut self) -> (Self::Io, Self::Addr) {
        loop {
            let (stream, addr) = match self.listener.accept().await {
                Ok(accepted) => accepted,
                // Out of file descriptors and the like: wait a moment instead of spinning.
                Err(_) => {
                    tokio::time::sleep(Duration::from_millis(20)).await;
                    continue;
                }
            };
            let Ok(permit) = self.open.clone().try_acquire_owned() else { continue };
            let Some(slot) = AddressSlot::take(&self.per_address, addr.ip(), self.limits.per_address) else { continue };
            let _ = stream.set_nodelay(true);
            return (GuardedStream::new(stream, permit, slot, self.limits.idle), addr);
        }
    }

    fn local_addr(&self) -> io::Result<Self::Addr> {
        self.listener.local_addr()
    }
}

/// One address's share of the connections, given back when the connection closes.
struct AddressSlot {
    per_address: PerAddress,
    address: IpAddr,
}

impl AddressSlot {
    fn take(per_address: &PerAddress, address: IpAddr, most: Option<usize>) -> Option<Self> {
        let mut open = per_address.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        let count = open.entry(address).or_default();
        if most.is_some_and(|most| *count >= most) {
            return None;
        }
        *count += 1;
        Some(Self { per_address: per_address.clone(), address })
    }
}

impl Drop for AddressSlot {
    fn drop(&mut self) {
        let mut open = self.per_address.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some(count) = open.get_mut(&self.address) {
            *count -= 1;
            if *count == 0 {
                open.remove(&self.address);
            }
        }
    }
}

/// A connection within the limits: closed with a timeout error once idle too long.
pub struct GuardedStream {
    stream: TcpStream,
    idle: Duration,
    deadline: Pin<Box<Sleep>>,
    _permit: OwnedSemaphorePermit,
    _slot: AddressSlot,
}

impl GuardedStream {
    fn new(stream: TcpStream, permit: OwnedSemaphorePermit, slot: AddressSlot, idle: Duration) -> Self {
        Self { stream, idle, deadline: Box::pin(tokio::time::sleep(idle)), _permit: permit, _slot: slot }
    }

    /// Something moved: the idle clock starts again.
    fn active(&mut self) {
        let next = Instant::now() + self.idle;
        self.deadline.as_mut().reset(next);
    }

    /// Whether the connection has been idle too long (and so is to be closed).
    fn timed_out(&mut self, cx: &mut Context<'_>) -> bool {
        self.deadline.as_mut().poll(cx).is_ready()
    }
}

fn idle_error() -> io::Error {
    io::Error::new(io::ErrorKind::TimedOut, "the connection was idle too long")
}

impl AsyncRead for GuardedStream {
    fn poll_read(mut self: Pin<&mut Self>, cx: &mut Context<'_>, buf: &mut ReadBuf<'_>) -> Poll<io::Result<()>> {
        let before = buf.filled().len();
        match Pin::new(&mut self.stream).poll_read(cx, buf) {
            Poll::Ready(result) => {
                if buf.filled().len() > before {
                    self.active();
                }
                Poll::Ready(result)
            }
            Poll::Pending if self.timed_out(cx) => Poll::Ready(Err(idle_error())),
            Poll::Pending => Poll::Pending,
        }
    }
}

impl AsyncWrite for GuardedStream {
    fn poll_write(mut self: Pin<&mut Self>, cx: &mut Context<'_>, data: &[u8]) -> Poll<io::Result<usize>> {
        match Pin::new(&mut self.stream).poll_write(cx, data) {
            Poll::Ready(result) => {
                if result.as_ref().is_ok_and(|n| *n > 0) {
                    self.active();
                }
                Poll::Ready(result)
            }
            // A client that reads nothing (a slow reader) is as idle as one that sends nothing.
            Poll::Pending if self.timed_out(cx) => Poll::Ready(Err(idle_error())),
            Poll::Pending => Poll::Pending,
        }
    }

    fn poll_flush(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.stream).poll_flush(cx)
    }

    fn poll_shutdown(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.stream).poll_shutdown(cx)
    }
}
