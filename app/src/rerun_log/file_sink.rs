//! An `.rrd` file sink that keeps room on the disk for the file's end, so that a disk that
//! fills leaves a complete recording ([`RrdFileSink`]).
//!
//! Rerun's own file sink writes each message as it comes and the footer (the index of every
//! chunk, which `rerun rrd verify` requires) when it closes. On a disk that fills, the last
//! message is cut off part way and the footer never fits: the file is unreadable to the tools
//! that need the footer. This sink writes with rerun's own encoder, through a writer that:
//!
//! - writes each message whole or not at all (a write that fails part way is cut back off the
//!   file, so the encoder's count of bytes stays the file's length);
//! - keeps room reserved past the file's end, allocated on the disk (`fallocate` with
//!   `FALLOC_FL_KEEP_SIZE`: the file's length does not change, its blocks are the file's): the
//!   footer's room (it grows with the chunks written) plus [`SLACK_BYTES`] for the data still on
//!   its way (about 20 s of a recording);
//! - when the disk cannot give the slack past the file's end, says so
//!   ([`RrdFileState::error`]; the recording then stops and names the file), goes on writing the
//!   data still on its way into the slack, and refuses a message only where it would leave no
//!   room for the footer;
//! - at the end writes the footer into the room kept for it and gives the rest of the
//!   reservation back to the disk.
//!
//! On a file system that cannot reserve room (`fallocate` unsupported) the messages are still
//! whole, but the footer is written only if the disk has room for it.

use rerun::external::re_build_info::CrateVersion;
use rerun::external::re_log_encoding::{Encoder, EncodingOptions};
use rerun::log::LogMsg;
use rerun::sink::{LogSink, SinkFlushError};
use std::io::{self, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Room kept for the footer whatever the file holds, bytes.
pub const FOOTER_BASE_BYTES: u64 = 256 * 1024;

/// Room kept for the footer per message written, bytes: the footer's index holds an entry per
/// chunk of about 1 KB (upstream issue rerun-io/rerun#12623); twice that, for margin.
pub const FOOTER_PER_MESSAGE_BYTES: u64 = 2048;

/// Room kept past the footer's for the data still on its way when the disk fills (the series
/// the recording holds back, [`super::FILE_BATCH_TICKS`], and the batcher's chunks), bytes:
/// 8 MiB, about 13 s of a recording (60 s of the default run take 37.3 MB:
/// `contourlab run --duration 60 --save /tmp/r.rrd`), more than the 10 s held back.
pub const SLACK_BYTES: u64 = 8 << 20;

/// The reservation grows in steps of this many bytes (a `fallocate` call every few megabytes,
/// not every message).
pub const GROW_BYTES: u64 = 4 << 20;

/// Messages queued for the writer thread before `send` waits (as rerun's file sink).
const QUEUE: usize = 1024;

/// The footer's room for a file of `messages` messages, bytes.
pub fn footer_room_bytes(messages: u64) -> u64 {
    FOOTER_BASE_BYTES + FOOTER_PER_MESSAGE_BYTES * messages
}

/// Where an `.rrd` part's bytes go: a file ([`std::fs::File`]), or in tests a disk of a given
/// size.
pub trait RrdStore: Write + Send + 'static {
    /// Makes `len` bytes from `offset` writable without running out of room, without changing
    /// the file's length; `ErrorKind::Unsupported` where the file system cannot reserve room.
    fn reserve(&mut self, offset: u64, len: u64) -> io::Result<()>;
    /// Cuts the file back to `len` bytes and goes on writing there.
    fn truncate(&mut self, len: u64) -> io::Result<()>;
    /// Gives back the room reserved past `len` (the file's end), `reserved` bytes in all.
    fn release(&mut self, len: u64, reserved: u64);
}

impl RrdStore for std::fs::File {
    #[cfg(target_os = "linux")]
    fn reserve(&mut self, offset: u64, len: u64) -> io::Result<()> {
        use rustix::fs::{FallocateFlags, fallocate};
        match fallocate(&*self, FallocateFlags::KEEP_SIZE, offset, len) {
            Ok(()) => Ok(()),
            Err(e) if e == rustix::io::Errno::OPNOTSUPP || e == rustix::io::Errno::NOSYS => Err(
                io::Error::new(io::ErrorKind::Unsupported, "cannot reserve room"),
            ),
            Err(e) => Err(e.into()),
        }
    }
    #[cfg(not(target_os = "linux"))]
    fn reserve(&mut self, _offset: u64, _len: u64) -> io::Result<()> {
        Err(io::Error::new(
            io::ErrorKind::Unsupported,
            "cannot reserve room",
        ))
    }
    fn truncate(&mut self, len: u64) -> io::Result<()> {
        self.set_len(len)?;
        self.seek(SeekFrom::Start(len)).map(|_| ())
    }
    #[cfg(target_os = "linux")]
    fn release(&mut self, len: u64, reserved: u64) {
        use rustix::fs::{FallocateFlags, fallocate};
        if reserved > len {
            // Blocks reserved past the end stay the file's until given back.
            let flags = FallocateFlags::PUNCH_HOLE | FallocateFlags::KEEP_SIZE;
            let _ = fallocate(&*self, flags, len, reserved - len);
        }
    }
    #[cfg(not(target_os = "linux"))]
    fn release(&mut self, _len: u64, _reserved: u64) {}
}

/// What the writer thread tells the recording: whether the disk ran out of room (or a write
/// failed), and why.
#[derive(Debug, Default)]
pub struct RrdFileState {
    failed: AtomicBool,
    error: Mutex<Option<(io::ErrorKind, String)>>,
}

impl RrdFileState {
    fn fail(&self, e: &io::Error) {
        if let Ok(mut slot) = self.error.lock()
            && slot.is_none()
        {
            *slot = Some((e.kind(), e.to_string()));
        }
        self.failed.store(true, Ordering::Release);
    }

    /// The first failure (the disk out of room, a write that failed), if any: one atomic load
    /// while all is well.
    pub fn error(&self) -> Option<io::Error> {
        if !self.failed.load(Ordering::Acquire) {
            return None;
        }
        let slot = self.error.lock().ok()?;
        slot.as_ref()
            .map(|(kind, text)| io::Error::new(*kind, text.clone()))
    }
}

/// The writer between rerun's encoder and the store: whole messages, room kept for the end.
struct RoomWriter<S: RrdStore> {
    store: S,
    /// Bytes in the file.
    written: u64,
    /// The file's bytes plus the room reserved past them.
    reserved: u64,
    /// Messages written (the footer's room grows with them).
    messages: u64,
    /// False once the file system said it cannot reserve.
    reserving: bool,
    /// True once the disk could not give the slack past the file's end.
    short: bool,
    /// Set before the footer is written: it may use the room kept for it.
    closing: Arc<AtomicBool>,
    state: Arc<RrdFileState>,
}

impl<S: RrdStore> RoomWriter<S> {
    /// Room for `end` bytes in the file, false where the disk has none.
    ///
    /// While the disk gives it, the reservation reaches [`SLACK_BYTES`] past `end` (it grows by
    /// [`GROW_BYTES`] more at a time). Once the disk cannot give the slack, the recording is
    /// told (it stops) and the data still on its way goes into the room reserved before, then
    /// into any room the disk still has, message by message.
    fn make_room(&mut self, end: u64) -> bool {
        if !self.reserving {
            return true;
        }
        if !self.short && end + SLACK_BYTES > self.reserved {
            let mut last = None;
            for want in [end + SLACK_BYTES + GROW_BYTES, end + SLACK_BYTES] {
                match self.store.reserve(self.reserved, want - self.reserved) {
                    Ok(()) => {
                        self.reserved = want;
                        return true;
                    }
                    Err(e) if e.kind() == io::ErrorKind::Unsupported => {
                        self.reserving = false;
                        return true;
                    }
                    Err(e) => last = Some(e),
                }
            }
            // Less than the slack left on the disk: the recording stops here.
            self.short = true;
            if let Some(e) = last {
                self.state.fail(&e);
            }
        }
        if end <= self.reserved {
            return true;
        }
        match self.store.reserve(self.reserved, end - self.reserved) {
            Ok(()) => {
                self.reserved = end;
                true
            }
            Err(e) => {
                self.state.fail(&e);
                false
            }
        }
    }
}

impl<S: RrdStore> Write for RoomWriter<S> {
    /// Writes all of `buf` (one encoded message, or a piece of the footer) or nothing.
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let len = buf.len() as u64;
        let closing = self.closing.load(Ordering::Acquire);
        let keep = if closing {
            0
        } else {
            footer_room_bytes(self.messages + 1)
        };
        if !self.make_room(self.written + len + keep) {
            return Err(io::Error::new(
                io::ErrorKind::StorageFull,
                "no room left on the disk past the room kept for the file's end",
            ));
        }
        if let Err(e) = self.store.write_all(buf) {
            // Cut the part written off again: the file ends with the last whole message.
            let _ = self.store.truncate(self.written);
            self.state.fail(&e);
            return Err(e);
        }
        self.written += len;
        if !closing {
            self.messages += 1;
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        self.store.flush()
    }
}

enum Command {
    Send(Box<LogMsg>),
    Flush(SyncSender<()>),
}

/// A Rerun log sink that writes an `.rrd` file and keeps room for its end (the module's doc).
///
/// Handles to it share one writer thread: [`RrdFileSink::close`] (or dropping the last
/// handle) ends the file.
#[derive(Clone)]
pub struct RrdFileSink {
    inner: Arc<Inner>,
}

struct Inner {
    path: PathBuf,
    tx: Mutex<Option<SyncSender<Command>>>,
    join: Mutex<Option<std::thread::JoinHandle<()>>>,
    state: Arc<RrdFileState>,
}

impl Drop for Inner {
    fn drop(&mut self) {
        self.close();
    }
}

impl Inner {
    fn close(&self) {
        if let Ok(mut tx) = self.tx.lock() {
            tx.take();
        }
        let join = self.join.lock().ok().and_then(|mut j| j.take());
        if let Some(j) = join {
            let _ = j.join();
        }
    }
}

impl std::fmt::Debug for RrdFileSink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RrdFileSink")
            .field("path", &self.inner.path)
            .finish_non_exhaustive()
    }
}

impl RrdFileSink {
    /// Creates `path` (never overwriting an existing file).
    pub fn create(path: &Path) -> io::Result<Self> {
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)?;
        Self::on(path, file)
    }

    /// Writes to `store`, which holds the file `path` (named in messages).
    pub fn on(path: &Path, store: impl RrdStore) -> io::Result<Self> {
        let state = Arc::new(RrdFileState::default());
        let closing = Arc::new(AtomicBool::new(false));
        let writer = RoomWriter {
            store,
            written: 0,
            reserved: 0,
            messages: 0,
            reserving: true,
            short: false,
            closing: Arc::clone(&closing),
            state: Arc::clone(&state),
        };
        let encoder = Encoder::new_eager(
            CrateVersion::LOCAL,
            EncodingOptions::PROTOBUF_COMPRESSED,
            writer,
        )
        .map_err(io::Error::other)?;
        let (tx, rx) = std::sync::mpsc::sync_channel(QUEUE);
        let thread_state = Arc::clone(&state);
        let join = std::thread::Builder::new()
            .name("rrd_writer".into())
            .spawn(move || write_loop(encoder, &rx, &closing, &thread_state))?;
        Ok(Self {
            inner: Arc::new(Inner {
                path: path.to_path_buf(),
                tx: Mutex::new(Some(tx)),
                join: Mutex::new(Some(join)),
                state,
            }),
        })
    }

    /// What the writer has to say.
    pub fn state(&self) -> &Arc<RrdFileState> {
        &self.inner.state
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.inner.path
    }

    /// Ends the file: the messages sent so far are written, then the footer, and the room
    /// reserved past the end is given back. Later messages are dropped.
    pub fn close(&self) {
        self.inner.close();
    }

    fn sender(&self) -> Option<SyncSender<Command>> {
        self.inner.tx.lock().ok().and_then(|tx| tx.clone())
    }
}

fn write_loop<S: RrdStore>(
    mut encoder: Encoder<RoomWriter<S>>,
    rx: &Receiver<Command>,
    closing: &AtomicBool,
    state: &RrdFileState,
) {
    // Once a message is refused, the later ones are dropped too: the file is a prefix of the
    // stream, not a stream with holes.
    let mut refusing = false;
    while let Ok(cmd) = rx.recv() {
        match cmd {
            Command::Send(msg) => {
                if !refusing && let Err(e) = encoder.append(&msg) {
                    refusing = true;
                    state.fail(&io::Error::other(e.to_string()));
                }
            }
            Command::Flush(done) => {
                let _ = encoder.flush_blocking();
                let _ = done.send(());
            }
        }
    }
    closing.store(true, Ordering::Release);
    if let Err(e) = encoder.finish() {
        state.fail(&io::Error::other(format!("the file's end: {e}")));
    }
    let _ = encoder.flush_blocking();
    if let Ok(mut w) = encoder.into_inner() {
        let (written, reserved) = (w.written, w.reserved);
        w.store.release(written, reserved);
    }
}

impl LogSink for RrdFileSink {
    fn send(&self, msg: LogMsg) {
        if let Some(tx) = self.sender() {
            let _ = tx.send(Command::Send(Box::new(msg)));
        }
    }

    fn flush_blocking(&self, timeout: Duration) -> Result<(), SinkFlushError> {
        let Some(tx) = self.sender() else {
            return Ok(());
        };
        let (done_tx, done_rx) = std::sync::mpsc::sync_channel(1);
        if tx.send(Command::Flush(done_tx)).is_err() {
            return Ok(());
        }
        match done_rx.recv_timeout(timeout) {
            Ok(()) => Ok(()),
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => Err(SinkFlushError::Timeout),
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => Ok(()),
        }
    }

    fn defers_finalization_to_shutdown(&self) -> bool {
        true
    }
}

/// A disk of a given size, for testing what a full disk does to a recording: the files on it
/// ([`SmallVolume::file`]) share its room. A write that does not fit writes what fits and fails
/// with "No space left on device" (as a full disk does); a reservation that does not fit fails
/// whole and reserves nothing.
#[derive(Clone, Debug)]
pub struct SmallVolume {
    free: Arc<Mutex<u64>>,
}

impl SmallVolume {
    /// A disk with `room_bytes` free.
    pub fn new(room_bytes: u64) -> Self {
        Self {
            free: Arc::new(Mutex::new(room_bytes)),
        }
    }

    /// Bytes still free.
    pub fn free(&self) -> u64 {
        self.free.lock().map_or(0, |f| *f)
    }

    /// Takes up to `want` bytes of room; returns how many it got.
    fn take(&self, want: u64) -> u64 {
        let Ok(mut free) = self.free.lock() else {
            return 0;
        };
        let got = want.min(*free);
        *free -= got;
        got
    }

    fn give(&self, bytes: u64) {
        if let Ok(mut free) = self.free.lock() {
            *free += bytes;
        }
    }

    /// A new file at `path` (a real file, so that it can be read back) whose bytes take this
    /// disk's room.
    pub fn file(&self, path: &Path) -> io::Result<VolumeFile> {
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)?;
        Ok(VolumeFile {
            file,
            volume: self.clone(),
            len: 0,
            reserved_to: 0,
        })
    }
}

/// A file on a [`SmallVolume`].
#[derive(Debug)]
pub struct VolumeFile {
    file: std::fs::File,
    volume: SmallVolume,
    /// The file's length, bytes.
    len: u64,
    /// The end of the room reserved for it (its blocks), bytes from its start.
    reserved_to: u64,
}

impl VolumeFile {
    /// Bytes of the disk's room the file takes.
    fn used(&self) -> u64 {
        self.len.max(self.reserved_to)
    }
}

fn no_space() -> io::Error {
    io::Error::from_raw_os_error(28)
}

impl Write for VolumeFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let end = self.len + buf.len() as u64;
        let need = end.saturating_sub(self.used());
        let got = self.volume.take(need);
        let fits = if got == need {
            buf.len()
        } else {
            (self.used() + got - self.len) as usize
        };
        if fits == 0 && !buf.is_empty() {
            return Err(no_space());
        }
        self.file.write_all(&buf[..fits])?;
        self.len += fits as u64;
        Ok(fits)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.file.flush()
    }
}

impl RrdStore for VolumeFile {
    fn reserve(&mut self, offset: u64, len: u64) -> io::Result<()> {
        let end = offset + len;
        let need = end.saturating_sub(self.used());
        let got = self.volume.take(need);
        if got < need {
            self.volume.give(got);
            return Err(no_space());
        }
        self.reserved_to = self.reserved_to.max(end);
        Ok(())
    }
    fn truncate(&mut self, len: u64) -> io::Result<()> {
        let before = self.used();
        self.file.set_len(len)?;
        self.file.seek(SeekFrom::Start(len))?;
        self.len = len;
        self.volume.give(before - self.used());
        Ok(())
    }
    fn release(&mut self, len: u64, _reserved: u64) {
        let before = self.used();
        self.reserved_to = len.min(self.len);
        self.volume.give(before - self.used());
    }
}

impl sim::CsvOut for VolumeFile {
    fn truncate_to(&mut self, len: u64) -> io::Result<()> {
        RrdStore::truncate(self, len)
    }
}
