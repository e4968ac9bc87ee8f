//! The MCAP file itself: records framed and laid out exactly as `mcap::Writer` lays them out
//! with [`write_options`], at a fraction of its cost per message.
//!
//! `mcap::Writer::write_to_known_channel` costs about 1,500 instructions a message in mcap
//! 0.26 (three map look-ups, seven small writes through four layers of writers, a binrw
//! message index entry), more than printing the message; at 11 messages a row that alone is more
//! than writing the row into `trajectory.csv` (`docs/recordings.md` gives the numbers). Here a
//! message is appended to the open chunk's buffer and printed in place, its index entry pushed
//! onto a vector per channel. The message records and the message indexes are written here;
//! every other record (header, schemas, channels, metadata, chunk headers, the summary) is one
//! of the `mcap` crate's record types serialised by its own binrw code. The tests here and in
//! `tests/record.rs` write the same records through `mcap::Writer` and check that it gives the
//! same bytes.
//!
//! Layout (that of `mcap::Writer` with these options): magic and header; the schemas and
//! channels, added first, in a chunk of their own that the metadata record closes; the
//! metadata record; chunks of messages, each closed by its message indexes once it holds more
//! than [`CHUNK_SIZE`] bytes; data end; the summary (schemas, channels, statistics, chunk
//! indexes, metadata index, summary offsets); footer; magic. No compression; chunks and the
//! data section carry CRC 0 ("not computed"), the summary its CRC.

use std::collections::BTreeMap;
use std::io::{self, Cursor, Write};

use binrw::BinWrite;

use crate::json::Out;
use mcap::records::{
    op, Channel, ChunkHeader, ChunkIndex, DataEnd, Header, MessageIndexEntry, Metadata, MetadataIndex, SchemaHeader,
    Statistics, SummaryOffset,
};

/// Target size of a chunk's records before it is closed, bytes (uncompressed). Chunks are held
/// in memory until closed (the output need not seek). 256 KiB measured no slower to write than
/// larger chunks and stays in a core's cache, while a reader still loads few chunks per second
/// of playback.
pub const CHUNK_SIZE: u64 = 256 * 1024;

/// The `mcap::Writer` options whose output [`McapSink`](crate::McapSink)'s writer reproduces
/// byte for byte (with `library` set by the caller, [`LIBRARY`](crate::LIBRARY) for a
/// recording): chunked, uncompressed, chunk CRCs and the data section CRC not computed, no
/// seeking, every index and summary record.
pub fn write_options(library: &str) -> mcap::WriteOptions {
    mcap::WriteOptions::new()
        .library(library)
        .profile("")
        .compression(None)
        .chunk_size(Some(CHUNK_SIZE))
        .calculate_chunk_crcs(false)
        .calculate_data_section_crc(false)
        .disable_seeking(true)
}

fn binrw_err(e: binrw::Error) -> io::Error {
    match e {
        binrw::Error::Io(e) => e,
        e => io::Error::other(e.to_string()),
    }
}

/// Serialise `value` (one of the `mcap` crate's record types) into `buf`, after what it holds.
fn serialise<T>(buf: &mut Vec<u8>, value: &T) -> io::Result<()>
where
    T: for<'a> BinWrite<Args<'a> = ()>,
{
    let mut c = Cursor::new(buf);
    c.set_position(c.get_ref().len() as u64);
    value.write_le(&mut c).map_err(binrw_err)
}

/// Append a record: opcode, length (u64), body.
fn frame(buf: &mut Vec<u8>, opcode: u8, body: &[u8]) {
    buf.push(opcode);
    buf.extend_from_slice(&(body.len() as u64).to_le_bytes());
    buf.extend_from_slice(body);
}

/// Append the record of `value`.
fn record<T>(buf: &mut Vec<u8>, opcode: u8, value: &T) -> io::Result<()>
where
    T: for<'a> BinWrite<Args<'a> = ()>,
{
    let mut body = Vec::new();
    serialise(&mut body, value)?;
    frame(buf, opcode, &body);
    Ok(())
}

struct Schema {
    header: SchemaHeader,
    data: Vec<u8>,
}

fn schema_record(buf: &mut Vec<u8>, s: &Schema) -> io::Result<()> {
    let mut body = Vec::new();
    serialise(&mut body, &s.header)?;
    body.extend_from_slice(&(s.data.len() as u32).to_le_bytes());
    body.extend_from_slice(&s.data);
    frame(buf, op::SCHEMA, &body);
    Ok(())
}

/// Bytes of a message record before its data: opcode, length, channel, sequence, two times.
const MESSAGE_HEAD: usize = 1 + 8 + 2 + 4 + 8 + 8;

/// Append the message index record of `channel_id`: written here rather than by binrw, which
/// costs some 60 instructions an entry (one entry per message).
fn message_index(buf: &mut Vec<u8>, channel_id: u16, entries: &[MessageIndexEntry]) {
    let bytes = 16 * entries.len();
    buf.reserve(15 + bytes);
    buf.push(op::MESSAGE_INDEX);
    buf.extend_from_slice(&(2 + 4 + bytes as u64).to_le_bytes());
    buf.extend_from_slice(&channel_id.to_le_bytes());
    buf.extend_from_slice(&(bytes as u32).to_le_bytes());
    buf.extend(entries.iter().flat_map(|e| {
        let mut entry = [0u8; 16];
        entry[..8].copy_from_slice(&e.log_time.to_le_bytes());
        entry[8..].copy_from_slice(&e.offset.to_le_bytes());
        entry
    }));
}

/// The state of one channel.
#[derive(Default)]
struct PerChannel {
    /// The message index entries of the open chunk.
    index: Vec<MessageIndexEntry>,
    /// Messages written (the statistics list the channels with at least one).
    messages: u64,
}

/// Writes an MCAP file into `W` (see the module's documentation).
pub(crate) struct FileWriter<W: Write> {
    out: W,
    /// Bytes written to `out`.
    pos: u64,
    /// Scratch for records written outside chunks.
    scratch: Vec<u8>,
    /// The records of the open chunk are `chunk[..used]`; the rest is room for the next
    /// message, so that messages are printed with bounds checks rather than a `Vec`'s growth
    /// checks (the buffer is kept from chunk to chunk).
    chunk: Vec<u8>,
    used: usize,
    /// Whether a chunk is open.
    open: bool,
    /// By channel id: the message index of the open chunk and the messages so far.
    per_channel: Vec<PerChannel>,
    schemas: Vec<Schema>,
    channels: Vec<Channel>,
    chunk_indexes: Vec<ChunkIndex>,
    metadata_indexes: Vec<MetadataIndex>,
    /// Log-time bounds of all messages, ns: those of the chunks closed so far.
    bounds: Option<(u64, u64)>,
}

impl<W: Write> FileWriter<W> {
    /// Start a file: magic and header (profile empty).
    pub fn new(out: W, library: &str) -> io::Result<Self> {
        let mut w = Self {
            out,
            pos: 0,
            scratch: Vec::new(),
            chunk: Vec::new(),
            used: 0,
            open: false,
            per_channel: Vec::new(),
            schemas: Vec::new(),
            channels: Vec::new(),
            chunk_indexes: Vec::new(),
            metadata_indexes: Vec::new(),
            bounds: None,
        };
        let mut buf = mcap::MAGIC.to_vec();
        record(&mut buf, op::HEADER, &Header { profile: String::new(), library: library.into() })?;
        w.emit(&buf)?;
        Ok(w)
    }

    fn emit(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.out.write_all(bytes)?;
        self.pos += bytes.len() as u64;
        Ok(())
    }

    /// Open a chunk (if none is) and make room for `n` more bytes in it; returns where they go.
    #[inline]
    fn room(&mut self, n: usize) -> usize {
        if !self.open {
            self.open = true;
            self.used = 0;
        }
        let end = self.used + n;
        if self.chunk.len() < end {
            // (CHUNK_SIZE plus the largest message, after the first chunks)
            self.chunk.resize(end.max(2 * self.chunk.len()).max(64 * 1024), 0);
        }
        self.used
    }

    /// Append `bytes` to the open chunk (opening one).
    fn append(&mut self, bytes: &[u8]) {
        let at = self.room(bytes.len());
        self.chunk[at..at + bytes.len()].copy_from_slice(bytes);
        self.used += bytes.len();
    }

    /// Add a schema (ids 1, 2, ...); its record goes into the open chunk.
    pub fn add_schema(&mut self, name: &str, encoding: &str, data: &[u8]) -> io::Result<u16> {
        let id = u16::try_from(self.schemas.len() + 1).map_err(|_| io::Error::other("too many schemas"))?;
        let s =
            Schema { header: SchemaHeader { id, name: name.into(), encoding: encoding.into() }, data: data.to_vec() };
        let mut buf = Vec::new();
        schema_record(&mut buf, &s)?;
        self.append(&buf);
        self.schemas.push(s);
        Ok(id)
    }

    /// Add a channel (ids 1, 2, ...); its record goes into the open chunk.
    pub fn add_channel(
        &mut self,
        schema_id: u16,
        topic: &str,
        message_encoding: &str,
        metadata: &BTreeMap<String, String>,
    ) -> io::Result<u16> {
        let id = u16::try_from(self.channels.len() + 1).map_err(|_| io::Error::other("too many channels"))?;
        let c = Channel {
            id,
            schema_id,
            topic: topic.into(),
            message_encoding: message_encoding.into(),
            metadata: metadata.clone(),
        };
        let mut buf = Vec::new();
        record(&mut buf, op::CHANNEL, &c)?;
        self.append(&buf);
        self.channels.push(c);
        self.per_channel.resize_with(usize::from(id) + 1, PerChannel::default);
        Ok(id)
    }

    /// Close the open chunk, then write a metadata record (and index it).
    pub fn write_metadata(&mut self, metadata: &Metadata) -> io::Result<()> {
        self.finish_chunk()?;
        let mut buf = std::mem::take(&mut self.scratch);
        buf.clear();
        record(&mut buf, op::METADATA, metadata)?;
        let offset = self.pos;
        self.emit(&buf)?;
        self.metadata_indexes.push(MetadataIndex { offset, length: buf.len() as u64, name: metadata.name.clone() });
        self.scratch = buf;
        Ok(())
    }

    /// Begin a message on `channel` (an id [`add_channel`](Self::add_channel) returned) at
    /// `ns` (log and publish time), at most `max_len` bytes long: returns where to print it.
    /// [`end_message`](Self::end_message) completes it with what was printed.
    #[inline(always)]
    pub fn begin_message(&mut self, channel: u16, sequence: u32, ns: u64, max_len: usize) -> io::Result<Out<'_>> {
        let ch = usize::from(channel);
        if ch == 0 || ch >= self.per_channel.len() {
            return Err(io::Error::other(format!("message on channel {channel}, which was not added")));
        }
        if self.open && self.used as u64 > CHUNK_SIZE {
            self.finish_chunk()?;
        }
        let at = self.room(MESSAGE_HEAD + max_len);
        // (the chunk's time bounds and the message counts are taken from these at its end)
        self.per_channel[ch].index.push(MessageIndexEntry { log_time: ns, offset: at as u64 });
        // opcode, length (set by end_message), channel, sequence, log and publish time
        let mut head = [0u8; MESSAGE_HEAD];
        head[0] = op::MESSAGE;
        head[9..11].copy_from_slice(&channel.to_le_bytes());
        head[11..15].copy_from_slice(&sequence.to_le_bytes());
        head[15..23].copy_from_slice(&ns.to_le_bytes());
        head[23..31].copy_from_slice(&ns.to_le_bytes());
        let room = &mut self.chunk[at..at + MESSAGE_HEAD + max_len];
        let (h, body) = room.split_at_mut(MESSAGE_HEAD);
        h.copy_from_slice(&head);
        Ok(Out::new(body))
    }

    /// Complete the message [`begin_message`](Self::begin_message) began with the `len` bytes
    /// printed (`Out::len`; `None`: it did not fit its bound, an error).
    #[inline(always)]
    pub fn end_message(&mut self, len: Option<usize>) -> io::Result<()> {
        let len = len.ok_or_else(|| io::Error::other("a message was longer than its bound"))?;
        let at = self.used;
        self.chunk[at + 1..at + 9].copy_from_slice(&((MESSAGE_HEAD - 9 + len) as u64).to_le_bytes());
        self.used += MESSAGE_HEAD + len;
        Ok(())
    }

    /// Write `data` as a message (see [`begin_message`](Self::begin_message)).
    pub fn message(&mut self, channel: u16, sequence: u32, ns: u64, data: &[u8]) -> io::Result<()> {
        let mut out = self.begin_message(channel, sequence, ns, data.len())?;
        out.put(data);
        let len = out.len();
        self.end_message(len)
    }

    /// Write the open chunk (if any) and its message indexes.
    fn finish_chunk(&mut self) -> io::Result<()> {
        if !self.open {
            return Ok(());
        }
        self.open = false;
        let records = std::mem::take(&mut self.chunk);
        let entries = self.per_channel.iter().flat_map(|c| &c.index);
        let bounds = entries.fold(None, |b: Option<(u64, u64)>, e| {
            Some(b.map_or((e.log_time, e.log_time), |(s, t)| (s.min(e.log_time), t.max(e.log_time))))
        });
        if let Some((a, b)) = bounds {
            self.bounds = Some(self.bounds.map_or((a, b), |(s, e)| (s.min(a), e.max(b))));
        }
        let (start, end) = bounds.unwrap_or((0, 0));
        let size = self.used as u64;
        let header = ChunkHeader {
            message_start_time: start,
            message_end_time: end,
            uncompressed_size: size,
            uncompressed_crc: 0,
            compression: String::new(),
            compressed_size: size,
        };
        let mut buf = std::mem::take(&mut self.scratch);
        buf.clear();
        serialise(&mut buf, &header)?;
        let header_len = buf.len();
        let mut head = vec![op::CHUNK];
        head.extend_from_slice(&(header_len as u64 + size).to_le_bytes());
        let chunk_start_offset = self.pos;
        self.emit(&head)?;
        self.emit(&buf)?;
        let emitted = self.emit(&records[..self.used]);
        // keep the buffer
        self.chunk = records;
        self.used = 0;
        emitted?;
        let chunk_length = self.pos - chunk_start_offset;
        buf.clear();
        let mut message_index_offsets = BTreeMap::new();
        let data_end = self.pos;
        for (id, c) in self.per_channel.iter_mut().enumerate() {
            if c.index.is_empty() {
                continue;
            }
            message_index_offsets.insert(id as u16, data_end + buf.len() as u64);
            message_index(&mut buf, id as u16, &c.index);
            c.messages += c.index.len() as u64;
            c.index.clear();
        }
        self.emit(&buf)?;
        self.chunk_indexes.push(ChunkIndex {
            message_start_time: start,
            message_end_time: end,
            chunk_start_offset,
            chunk_length,
            message_index_offsets,
            message_index_length: buf.len() as u64,
            compression: String::new(),
            compressed_size: size,
            uncompressed_size: size,
        });
        self.scratch = buf;
        Ok(())
    }

    /// Close the last chunk, write the data end, the summary and the footer, flush, and return
    /// the output.
    pub fn finish(mut self) -> io::Result<W> {
        self.finish_chunk()?;
        let mut end = Vec::new();
        record(&mut end, op::DATA_END, &DataEnd { data_section_crc: 0 })?;
        self.emit(&end)?;
        let summary_start = self.pos;
        let mut s = Vec::new();
        let mut offsets = Vec::new();
        let mut group = |s: &mut Vec<u8>, opcode: u8, from: usize| {
            if s.len() > from {
                offsets.push(SummaryOffset {
                    group_opcode: opcode,
                    group_start: summary_start + from as u64,
                    group_length: (s.len() - from) as u64,
                });
            }
        };
        for schema in &self.schemas {
            schema_record(&mut s, schema)?;
        }
        group(&mut s, op::SCHEMA, 0);
        let from = s.len();
        for c in &self.channels {
            record(&mut s, op::CHANNEL, c)?;
        }
        group(&mut s, op::CHANNEL, from);
        let (message_start_time, message_end_time) = self.bounds.unwrap_or((0, 0));
        let channel_message_counts: BTreeMap<u16, u64> = (self.per_channel.iter().enumerate())
            .filter(|(_, c)| c.messages > 0)
            .map(|(id, c)| (id as u16, c.messages))
            .collect();
        let stats = Statistics {
            message_count: channel_message_counts.values().sum(),
            schema_count: self.schemas.len() as u16,
            channel_count: self.channels.len() as u32,
            attachment_count: 0,
            metadata_count: self.metadata_indexes.len() as u32,
            chunk_count: self.chunk_indexes.len() as u32,
            message_start_time,
            message_end_time,
            channel_message_counts,
        };
        let from = s.len();
        record(&mut s, op::STATISTICS, &stats)?;
        group(&mut s, op::STATISTICS, from);
        let from = s.len();
        for index in &self.chunk_indexes {
            record(&mut s, op::CHUNK_INDEX, index)?;
        }
        group(&mut s, op::CHUNK_INDEX, from);
        let from = s.len();
        for index in &self.metadata_indexes {
            record(&mut s, op::METADATA_INDEX, index)?;
        }
        group(&mut s, op::METADATA_INDEX, from);
        let summary_offset_start = summary_start + s.len() as u64;
        for offset in &offsets {
            record(&mut s, op::SUMMARY_OFFSET, offset)?;
        }
        // the footer's CRC covers the summary and the footer up to the CRC itself
        s.push(op::FOOTER);
        s.extend_from_slice(&(8u64 + 8 + 4).to_le_bytes());
        s.extend_from_slice(&summary_start.to_le_bytes());
        s.extend_from_slice(&summary_offset_start.to_le_bytes());
        let crc = crc32fast::hash(&s);
        s.extend_from_slice(&crc.to_le_bytes());
        s.extend_from_slice(mcap::MAGIC);
        self.emit(&s)?;
        self.out.flush()?;
        Ok(self.out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The same calls on `mcap::Writer` with [`write_options`] and on [`FileWriter`] give the
    /// same bytes: several schemas and channels (with metadata), a metadata record, messages
    /// of many sizes on channels in any order, over many chunks, equal and decreasing times,
    /// and a channel without messages.
    #[test]
    fn the_bytes_of_mcap_writer() {
        let mut reference = write_options("wmr-test").create(binrw::io::NoSeek::new(Vec::new())).unwrap();
        let mut ours = FileWriter::new(Vec::new(), "wmr-test").unwrap();
        let meta = BTreeMap::from([("unit".to_string(), "m".to_string()), ("a".into(), "".into())]);
        for (name, data) in [("a.A", &b"{}"[..]), ("b.B", b"{\"type\":\"object\"}")] {
            assert_eq!(
                reference.add_schema(name, "jsonschema", data).unwrap(),
                ours.add_schema(name, "jsonschema", data).unwrap()
            );
        }
        for (schema, topic) in [(1, "/a"), (2, "/b"), (1, "/c"), (2, "/unused")] {
            let m = if topic == "/b" { meta.clone() } else { BTreeMap::new() };
            assert_eq!(
                reference.add_channel(schema, topic, "json", &m).unwrap(),
                ours.add_channel(schema, topic, "json", &m).unwrap()
            );
        }
        let metadata = Metadata { name: "wmr".into(), metadata: meta.clone() };
        reference.write_metadata(&metadata).unwrap();
        ours.write_metadata(&metadata).unwrap();
        let mut state = 12345u64;
        for k in 0..20_000u64 {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let channel = 1 + (state >> 33) as u16 % 3;
            let len = (state >> 40) as usize % 300;
            let ns = if k % 7 == 3 { k * 1000 - 500 } else { k * 1000 };
            let data: Vec<u8> = (0..len).map(|i| b'a' + (i % 26) as u8).collect();
            let header = mcap::records::MessageHeader {
                channel_id: channel,
                sequence: k as u32,
                log_time: ns,
                publish_time: ns,
            };
            reference.write_to_known_channel(&header, &data).unwrap();
            ours.message(channel, k as u32, ns, &data).unwrap();
        }
        reference.finish().unwrap();
        let want = reference.into_inner().into_inner();
        let got = ours.finish().unwrap();
        assert!(want.len() > 10 * CHUNK_SIZE as usize);
        assert_eq!(got.len(), want.len());
        if let Some(i) = (0..got.len()).find(|&i| got[i] != want[i]) {
            panic!("first difference at byte {i} of {}", got.len());
        }
        // and an empty file
        let reference = write_options("x").create(binrw::io::NoSeek::new(Vec::new())).unwrap();
        let mut reference = reference;
        reference.finish().unwrap();
        assert_eq!(FileWriter::new(Vec::new(), "x").unwrap().finish().unwrap(), reference.into_inner().into_inner());
    }

    #[test]
    fn messages_on_unknown_channels_are_errors() {
        let mut w = FileWriter::new(Vec::new(), "x").unwrap();
        assert!(w.begin_message(1, 0, 0, 10).is_err());
        assert!(w.begin_message(0, 0, 0, 10).is_err());
        let s = w.add_schema("a", "jsonschema", b"{}").unwrap();
        let c = w.add_channel(s, "/a", "json", &BTreeMap::new()).unwrap();
        let mut out = w.begin_message(c, 0, 0, 3).unwrap();
        out.put(b"1234");
        let len = out.len();
        assert!(len.is_none());
        assert!(w.end_message(len).is_err());
    }
}
