//! The [`Transport`] trait and its in-process implementation.
//!
//! A transport is one bidirectional, ordered, message channel between two participants. It
//! stamps a sequence number on every message it sends, and on receipt it checks the sequence
//! (no loss, no repeats) and validates the message ([`Message::check`]) before handing it over.
//! Every wait has a deadline.

use crate::error::ProtocolError;
use crate::msg::{Message, MessageKind};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::time::Duration;

/// One end of a bidirectional message channel.
pub trait Transport {
    /// Name of the peer at the other end (for diagnostics: `track`, `vehicle`, `driver`).
    fn peer(&self) -> &str;

    /// Send a message (the transport sets `header.seq`).
    fn send(&mut self, msg: &Message) -> Result<(), ProtocolError>;

    /// Wait at most `timeout` for the next message, copy it into `out`, check its sequence
    /// number and validate it. `waiting_for` names what is awaited, for the error message.
    fn recv(
        &mut self,
        out: &mut Message,
        timeout: Duration,
        waiting_for: &str,
    ) -> Result<MessageKind, ProtocolError>;
}

/// Check a received message's sequence number and validity; advance the expected number.
pub(crate) fn accept(
    msg: &Message,
    peer: &str,
    seq_in: &mut u64,
) -> Result<MessageKind, ProtocolError> {
    let kind = msg.check(peer)?;
    if msg.header.seq != *seq_in {
        return Err(ProtocolError::SequenceGap {
            peer: peer.into(),
            expected: *seq_in,
            found: msg.header.seq,
        });
    }
    *seq_in += 1;
    Ok(kind)
}

/// In-process transport over standard channels (tests, benchmarks, single-process runs with
/// the solver in a thread). Message buffers are recycled between the two ends, so after the
/// first few messages no buffer is allocated.
#[derive(Debug)]
pub struct ChannelTransport {
    peer: String,
    tx: Sender<Box<Message>>,
    rx: Receiver<Box<Message>>,
    /// Returns received buffers to the peer's pool.
    back_tx: Sender<Box<Message>>,
    /// Buffers the peer returned to us.
    pool: Receiver<Box<Message>>,
    seq_out: u64,
    seq_in: u64,
}

/// A connected pair of in-process transports: the first end talks to `b_name`, the second to
/// `a_name`.
pub fn channel_pair(a_name: &str, b_name: &str) -> (ChannelTransport, ChannelTransport) {
    let (a_tx, b_rx) = mpsc::channel();
    let (b_tx, a_rx) = mpsc::channel();
    let (a_back, b_pool) = mpsc::channel();
    let (b_back, a_pool) = mpsc::channel();
    (
        ChannelTransport {
            peer: b_name.into(),
            tx: a_tx,
            rx: a_rx,
            back_tx: a_back,
            pool: a_pool,
            seq_out: 0,
            seq_in: 0,
        },
        ChannelTransport {
            peer: a_name.into(),
            tx: b_tx,
            rx: b_rx,
            back_tx: b_back,
            pool: b_pool,
            seq_out: 0,
            seq_in: 0,
        },
    )
}

impl Transport for ChannelTransport {
    fn peer(&self) -> &str {
        &self.peer
    }

    fn send(&mut self, msg: &Message) -> Result<(), ProtocolError> {
        let mut b = self.pool.try_recv().unwrap_or_else(|_| Message::boxed());
        b.copy_used_from(msg);
        b.header.seq = self.seq_out;
        self.tx.send(b).map_err(|_| ProtocolError::ChannelClosed {
            peer: self.peer.clone(),
        })?;
        self.seq_out += 1;
        Ok(())
    }

    fn recv(
        &mut self,
        out: &mut Message,
        timeout: Duration,
        waiting_for: &str,
    ) -> Result<MessageKind, ProtocolError> {
        let b = self.rx.recv_timeout(timeout).map_err(|e| match e {
            RecvTimeoutError::Timeout => ProtocolError::Deadline {
                peer: self.peer.clone(),
                waiting_for: waiting_for.into(),
                seconds: timeout.as_secs_f64(),
            },
            RecvTimeoutError::Disconnected => ProtocolError::ChannelClosed {
                peer: self.peer.clone(),
            },
        })?;
        out.copy_used_from(&b);
        // The peer may have gone; then the buffer is simply dropped.
        let _ = self.back_tx.send(b);
        accept(out, &self.peer, &mut self.seq_in)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use coupling::Role;

    #[test]
    fn channel_pair_delivers_in_order_and_times_out() {
        let (mut a, mut b) = channel_pair("a", "b");
        let mut m = Message::boxed();
        for w in 0..3 {
            m.begin(MessageKind::Converged, Role::Driver, w, 0);
            a.send(&m).unwrap();
        }
        let mut r = Message::boxed();
        for w in 0..3 {
            let k = b.recv(&mut r, Duration::from_millis(100), "x").unwrap();
            assert_eq!(k, MessageKind::Converged);
            assert_eq!(r.header.window, w);
        }
        let e = b
            .recv(&mut r, Duration::from_millis(10), "a reply")
            .unwrap_err();
        assert!(matches!(e, ProtocolError::Deadline { .. }), "{e}");
        assert!(e.to_string().contains("no a reply from a"));
        drop(a);
        let e = b.recv(&mut r, Duration::from_millis(10), "x").unwrap_err();
        assert!(matches!(e, ProtocolError::ChannelClosed { .. }));
    }
}
