//! What the parameter services took and answered: the counts behind "every request gets an
//! answer" (said in the log when the node stops), and the requests that reached the node's DDS
//! reader but were gone before the service thread took them (RustDDS keeps a bounded number of
//! received samples and drops the oldest beyond it, read or not). Those are seen as a gap in
//! the requesting client's sequence numbers (rmw numbers a client's requests 1, 2, 3, ...; the
//! reader is reliable, so a gap is never a sample still on its way), and are answered with a
//! refusal: a reply needs only the request's id.

use ros2_client::gid::Gid;
use ros2_client::service::RmwRequestId;
use std::collections::HashMap;

/// Clients whose sequence numbers are followed; requests of further clients are counted but
/// not checked for gaps (a graph of hostile clients must not grow this map without bound).
const MAX_CLIENTS: usize = 256;
/// Lost requests answered per gap, at most (a client forging a jump of its sequence numbers
/// must not make the node write without bound); the rest are counted only.
const MAX_ANSWERED_PER_GAP: i64 = 1024;

#[derive(Default)]
pub struct Tally {
    /// Requests taken from the readers (all six services).
    pub taken: u64,
    /// Replies written (to lost requests too).
    pub answered: u64,
    /// Replies the writer refused (DDS error): that client got no answer.
    pub unsent: u64,
    /// Requests lost before they were taken (gaps in the clients' sequence numbers).
    pub lost: u64,
    last: HashMap<Gid, i64>,
}

impl Tally {
    /// A request taken: counted, and the requests of its client it skipped counted as lost;
    /// their ids (at most `MAX_ANSWERED_PER_GAP`, the newest), to be answered.
    pub fn took(&mut self, id: &RmwRequestId) -> Vec<RmwRequestId> {
        self.taken += 1;
        if self.last.len() >= MAX_CLIENTS && !self.last.contains_key(&id.writer_gid) {
            return Vec::new();
        }
        // A client's first request seen is measured from 0: its numbers start at 1.
        let prev = self.last.insert(id.writer_gid, id.sequence_number).unwrap_or(0);
        if id.sequence_number <= prev + 1 {
            return Vec::new();
        }
        self.lost += (id.sequence_number - prev - 1) as u64;
        let from = (prev + 1).max(id.sequence_number - MAX_ANSWERED_PER_GAP);
        (from..id.sequence_number).map(|sequence_number| RmwRequestId { writer_gid: id.writer_gid, sequence_number }).collect()
    }

    /// A reply written, or refused by the writer.
    pub fn sent<T, E>(&mut self, r: &Result<T, E>) {
        match r {
            Ok(_) => self.answered += 1,
            Err(_) => self.unsent += 1,
        }
    }

    /// For the log: `parameter services: 1000 requests taken, 1000 answered, ...`.
    pub fn describe(&self) -> String {
        format!(
            "parameter services: {} requests taken, {} lost before they were taken (refused), {} replies written, {} not sent (DDS refused them)",
            self.taken, self.lost, self.answered, self.unsent
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn id(client: u8, sequence_number: i64) -> RmwRequestId {
        let mut g = [0u8; 16];
        g[0] = client;
        RmwRequestId { writer_gid: Gid::from(g), sequence_number }
    }

    #[test]
    fn gaps_in_a_clients_numbers_are_lost_requests_and_clients_are_apart() {
        let mut t = Tally::default();
        // Client 1: 1, 2, 5 (3 and 4 lost); client 2 from 1 to 3, interleaved, none lost.
        let mut lost = Vec::new();
        for (c, s) in [(1, 1), (2, 1), (1, 2), (2, 2), (1, 5), (2, 3)] {
            lost.extend(t.took(&id(c, s)));
        }
        assert_eq!((t.taken, t.lost), (6, 2));
        assert_eq!(lost, vec![id(1, 3), id(1, 4)]);
        // A client first seen at 4: 1..3 never reached the node.
        assert_eq!(t.took(&id(3, 4)), vec![id(3, 1), id(3, 2), id(3, 3)]);
        assert_eq!(t.lost, 5);
        // A forged jump: counted whole, the newest answered only.
        let answered = t.took(&id(3, 1_000_000));
        assert_eq!(t.lost, 5 + 999_995);
        assert_eq!((answered.len() as i64, answered[0].sequence_number), (MAX_ANSWERED_PER_GAP, 1_000_000 - MAX_ANSWERED_PER_GAP));
        t.sent(&Ok::<(), ()>(()));
        t.sent(&Err::<(), ()>(()));
        assert_eq!((t.answered, t.unsent), (1, 1));
    }
}
