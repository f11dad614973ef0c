//! Accepting connections ourselves (instead of `axum::serve`) to bound
//! what slow or idle clients can hold:
//!
//! - a **header-read timeout**: a connection that has not sent a complete
//!   request head within [`HEADER_READ_TIMEOUT`] of connecting (or of its
//!   previous response, when kept alive) is closed (hyper's
//!   `header_read_timeout`);
//! - a **limit on plain-HTTP connections**, [`MAX_HTTP_CONNECTIONS`]: when
//!   every slot is taken, the connection that has waited longest for its
//!   request head is closed to make room, so that slow clients cannot
//!   lock out a browser whose request arrives at once; if every slot is
//!   busy answering a request, the newcomer gets a 503. A connection
//!   upgraded to a WebSocket leaves the HTTP slots (sessions have their
//!   own bound, [`crate::server::MAX_SESSIONS`]).
//!
//! Accept errors (the process out of file descriptors, say) pause
//! accepting briefly instead of spinning.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use axum::http::Request;
use axum::Router;
use hyper::body::Incoming;
use hyper_util::rt::{TokioIo, TokioTimer};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::Notify;

/// Time a client has to send a complete request head.
pub const HEADER_READ_TIMEOUT: Duration = Duration::from_secs(10);
/// Most plain-HTTP connections open at once.
pub const MAX_HTTP_CONNECTIONS: usize = 128;

/// Marks a connection answering a request (not waiting for one).
const BUSY: u64 = u64::MAX;

/// One admitted connection.
struct Conn {
    /// Milliseconds after [`Table::epoch`] since which the connection has
    /// been waiting for a request head, or [`BUSY`].
    waiting_since: AtomicU64,
    /// Told to close when evicted.
    evicted: Notify,
}

/// The admitted connections.
pub(crate) struct Table {
    epoch: Instant,
    max: usize,
    live: Mutex<Vec<Arc<Conn>>>,
}

impl Table {
    pub(crate) fn new(max: usize) -> Table {
        Table {
            epoch: Instant::now(),
            max: max.max(1),
            live: Mutex::new(Vec::new()),
        }
    }

    fn now(&self) -> u64 {
        self.epoch.elapsed().as_millis() as u64
    }

    /// Connections admitted now.
    pub(crate) fn len(&self) -> usize {
        self.live.lock().unwrap_or_else(|p| p.into_inner()).len()
    }

    /// Admits a connection, evicting the one that has waited longest for a
    /// request head when the table is full; `None` if every slot is busy.
    fn admit(&self) -> Option<Arc<Conn>> {
        let mut live = self.live.lock().unwrap_or_else(|p| p.into_inner());
        if live.len() >= self.max {
            let (k, _) = live
                .iter()
                .enumerate()
                .map(|(k, c)| (k, c.waiting_since.load(Ordering::Relaxed)))
                .filter(|&(_, since)| since != BUSY)
                .min_by_key(|&(_, since)| since)?;
            live.swap_remove(k).evicted.notify_one();
        }
        let conn = Arc::new(Conn {
            waiting_since: AtomicU64::new(self.now()),
            evicted: Notify::new(),
        });
        live.push(conn.clone());
        Some(conn)
    }

    fn leave(&self, conn: &Arc<Conn>) {
        let mut live = self.live.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(k) = live.iter().position(|c| Arc::ptr_eq(c, conn)) {
            live.swap_remove(k);
        }
    }
}

/// Takes a connection out of the table however its task ends.
struct Admitted {
    table: Arc<Table>,
    conn: Arc<Conn>,
}

impl Drop for Admitted {
    fn drop(&mut self) {
        self.table.leave(&self.conn);
    }
}

/// The address a request came from, for the per-client bound on viewers.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ClientAddr(pub(crate) std::net::IpAddr);

/// Accepts connections on `listener` and serves `app` on each, for ever.
pub(crate) async fn accept_loop(
    listener: TcpListener,
    app: Router,
    table: Arc<Table>,
    header_timeout: Duration,
) {
    loop {
        let (stream, peer) = match listener.accept().await {
            Ok(accepted) => accepted,
            Err(_) => {
                // Out of descriptors or a connection reset before accept:
                // wait for slots to free rather than spin.
                tokio::time::sleep(Duration::from_millis(50)).await;
                continue;
            }
        };
        let Some(conn) = table.admit() else {
            tokio::spawn(refuse_busy(stream));
            continue;
        };
        let admitted = Admitted {
            table: table.clone(),
            conn,
        };
        tokio::spawn(serve_connection(
            stream,
            ClientAddr(peer.ip()),
            app.clone(),
            admitted,
            header_timeout,
        ));
    }
}

async fn serve_connection(
    stream: TcpStream,
    client: ClientAddr,
    app: Router,
    admitted: Admitted,
    header_timeout: Duration,
) {
    let _ = stream.set_nodelay(true);
    let conn = admitted.conn.clone();
    let table = admitted.table.clone();
    let service = hyper::service::service_fn(move |mut req: Request<Incoming>| {
        req.extensions_mut().insert(client);
        let mut app = app.clone();
        let conn = conn.clone();
        let table = table.clone();
        conn.waiting_since.store(BUSY, Ordering::Relaxed);
        async move {
            let response = tower_service::Service::call(&mut app, req).await;
            conn.waiting_since.store(table.now(), Ordering::Relaxed);
            response
        }
    });
    let mut builder = hyper::server::conn::http1::Builder::new();
    builder
        .timer(TokioTimer::new())
        .header_read_timeout(header_timeout);
    let connection = builder
        .serve_connection(TokioIo::new(stream), service)
        .with_upgrades();
    tokio::select! {
        // Ends with the connection, on a timeout, or when it has been
        // handed to a WebSocket.
        _ = connection => {}
        _ = admitted.conn.evicted.notified() => {}
    }
}

/// Answers a connection there is no slot for.
async fn refuse_busy(mut stream: TcpStream) {
    let body = "too many connections: try again in a moment\n";
    let response = format!(
        "HTTP/1.1 503 Service Unavailable\r\ncontent-type: text/plain; charset=utf-8\r\n\
         content-length: {}\r\nretry-after: 1\r\nconnection: close\r\n\r\n{body}",
        body.len()
    );
    let _ = tokio::time::timeout(Duration::from_secs(1), async {
        stream.write_all(response.as_bytes()).await?;
        stream.shutdown().await?;
        // Read what the client sent, so that closing does not reset the
        // connection before it has read the answer.
        let mut sink = [0u8; 1024];
        while stream.read(&mut sink).await? > 0 {}
        Ok::<_, std::io::Error>(())
    })
    .await;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_table_evicts_the_longest_waiting_connection() {
        let table = Table::new(3);
        let a = table.admit().unwrap();
        std::thread::sleep(Duration::from_millis(5));
        let b = table.admit().unwrap();
        let c = table.admit().unwrap();
        // `a` is answering a request: `b` has waited longest.
        a.waiting_since.store(BUSY, Ordering::Relaxed);
        let d = table.admit().unwrap();
        assert_eq!(table.len(), 3);
        let live = table.live.lock().unwrap();
        assert!(!live.iter().any(|x| Arc::ptr_eq(x, &b)));
        drop(live);
        // `b` was told (the permit waits for its task).
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .unwrap();
        rt.block_on(async {
            tokio::time::timeout(Duration::from_secs(1), b.evicted.notified())
                .await
                .expect("the evicted connection is told");
        });
        // All busy: the newcomer is refused, nobody is evicted.
        for x in [&c, &d] {
            x.waiting_since.store(BUSY, Ordering::Relaxed);
        }
        assert!(table.admit().is_none());
        assert_eq!(table.len(), 3);
        table.leave(&a);
        assert_eq!(table.len(), 2);
        assert!(table.admit().is_some());
    }
}
