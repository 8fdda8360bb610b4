//! The Rerun web viewer, hosted by contourlab itself (the `rerun` crate's `web_viewer`
//! feature ships the viewer's Wasm): an HTTP server for the viewer's files and a gRPC server
//! for the data, both on 127.0.0.1. Used by `contourlab serve`, `contourlab view` and the
//! window's "Open in browser".
//!
//! Only the local machine can connect (127.0.0.1): a workbench, not a public server. The
//! gRPC server keeps the stream from its start up to [`SERVE_MEMORY_LIMIT_BYTES`] (then it
//! drops the oldest data), so a browser opened late still shows the run from its start.

use re_web_viewer_server::WebViewerServerError;
use re_web_viewer_server::{WebViewerServer, WebViewerServerPort};
use rerun::external::re_log_encoding::{DecodeError, DecoderApp};
use rerun::sink::LogSink as _;
use rerun::web_viewer::WebViewerConfig;
use std::path::{Path, PathBuf};

/// Address both servers bind to.
pub const BIND_IP: &str = "127.0.0.1";

/// Default port of the web viewer's HTTP server.
pub const DEFAULT_WEB_PORT: u16 = 9090;

/// Default port of the gRPC data server.
pub const DEFAULT_GRPC_PORT: u16 = 9876;

/// History the gRPC server keeps for viewers that connect late, bytes (1 GiB, rerun's own
/// default: the served stream of a run takes about 25 MiB per simulated minute, so the first
/// ~40 simulated minutes; docs/web-viewer.md).
pub const SERVE_MEMORY_LIMIT_BYTES: u64 = 1 << 30;

/// Why the web viewer could not be hosted or a recording not served. Each message names the
/// port or file and carries its cause (the text `serve`, `view` and the window have always
/// shown), so the cause is a field, not also the error's `source`: a chain printer such as
/// `sim::report` would print it twice.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum WebError {
    /// A port that cannot be bound (in use, or privileged).
    #[error("{what} port {port} on {BIND_IP}: {cause} (choose another port)")]
    Port {
        /// Which server (`gRPC`, `web viewer`).
        what: String,
        /// The port.
        port: u16,
        /// Why it cannot be bound.
        cause: std::io::Error,
    },
    /// The web viewer's HTTP server did not start.
    #[error("web viewer port {port}: {cause}")]
    WebViewer {
        /// The port.
        port: u16,
        /// Why.
        cause: WebViewerServerError,
    },
    /// The gRPC data server did not start.
    #[error("gRPC port {port}: {cause}")]
    Grpc {
        /// The port.
        port: u16,
        /// Why.
        cause: std::net::AddrParseError,
    },
    /// The recording cannot be opened.
    #[error("{}: {cause}", path.display())]
    Open {
        /// The file.
        path: PathBuf,
        /// Why.
        cause: std::io::Error,
    },
    /// The file does not start as a Rerun recording.
    #[error("{}: not a Rerun recording ({cause})", path.display())]
    NotARecording {
        /// The file.
        path: PathBuf,
        /// What the decoder refused.
        cause: DecodeError,
    },
    /// The recording does not decode to its end.
    #[error("{}: cannot be read to the end ({cause})", path.display())]
    Truncated {
        /// The file.
        path: PathBuf,
        /// What the decoder refused.
        cause: DecodeError,
    },
    /// The file decodes to no message at all.
    #[error(
        "{}: not a Rerun recording (nothing decodes; `run --save` and Record write one)",
        path.display()
    )]
    Empty {
        /// The file.
        path: PathBuf,
    },
}

/// The gRPC server's options: oldest data first to a new viewer, history bounded.
pub fn server_options() -> rerun::ServerOptions {
    rerun::ServerOptions {
        playback_behavior: rerun::PlaybackBehavior::OldestFirst,
        memory_limit: rerun::MemoryLimit::from_bytes(SERVE_MEMORY_LIMIT_BYTES),
        ..Default::default()
    }
}

/// The viewer-side address of the gRPC server on `grpc_port`.
pub fn proxy_url(grpc_port: u16) -> String {
    format!("rerun+http://{BIND_IP}:{grpc_port}/proxy")
}

/// The URL that opens the web viewer on `web_port` connected to the data on `grpc_port`.
pub fn viewer_url(web_port: u16, grpc_port: u16) -> String {
    let encoded: String = proxy_url(grpc_port)
        .chars()
        .map(|c| match c {
            ':' => "%3A".to_string(),
            '/' => "%2F".to_string(),
            '+' => "%2B".to_string(),
            c => c.to_string(),
        })
        .collect();
    format!("http://{BIND_IP}:{web_port}/?url={encoded}")
}

/// Fails with a message naming the port if it cannot be bound (in use, or privileged). The
/// servers bind in their own threads and would only log the failure.
pub fn check_port(what: &str, port: u16) -> Result<(), WebError> {
    std::net::TcpListener::bind((BIND_IP, port))
        .map(drop)
        .map_err(|cause| WebError::Port {
            what: what.to_string(),
            port,
            cause,
        })
}

/// The web viewer's HTTP server; it serves until dropped.
pub struct WebViewer {
    _server: WebViewerServer,
    url: String,
}

impl WebViewer {
    /// Hosts the web viewer on `web_port`, pointed at the data on `grpc_port`; opens the
    /// system's browser on it if `open_browser` (quietly nothing where there is none).
    pub fn host(web_port: u16, grpc_port: u16, open_browser: bool) -> Result<Self, WebError> {
        check_port("web viewer", web_port)?;
        let server = rerun::serve_web_viewer(WebViewerConfig {
            bind_ip: BIND_IP.into(),
            web_port: WebViewerServerPort(web_port),
            connect_to: vec![proxy_url(grpc_port)],
            open_browser,
            ..Default::default()
        })
        .map_err(|cause| WebError::WebViewer {
            port: web_port,
            cause,
        })?;
        Ok(Self {
            _server: server,
            url: viewer_url(web_port, grpc_port),
        })
    }

    /// The URL that opens the viewer on the data.
    pub fn url(&self) -> &str {
        &self.url
    }
}

/// A recording served over gRPC: the whole file is read and handed to the server, which keeps
/// it for every viewer that connects. Serves until dropped.
pub struct ServedRecording {
    _sink: rerun::grpc_server::GrpcServerSink,
    /// Messages read from the files.
    pub messages: u64,
    /// Files read: the recording's parts (1 for a recording in one file).
    pub parts: u32,
}

/// Reads `path` (an `.rrd`) and the later parts of its recording beside it (`run.2.rrd`,
/// `run.3.rrd`, ... as long as they exist, [`crate::rerun_log::part_path`]) and serves them on
/// `grpc_port` as one recording. Errors name the file and say why; nothing is served from a
/// file that does not decode to the end.
pub fn serve_recording(path: &Path, grpc_port: u16) -> Result<ServedRecording, WebError> {
    let mut msgs = Vec::new();
    let mut parts = 0;
    for n in 1.. {
        let part = crate::rerun_log::part_path(path, n);
        if n > 1 && !part.exists() {
            break;
        }
        read_messages(&part, &mut msgs)?;
        parts = n;
    }
    check_port("gRPC", grpc_port)?;
    let sink = rerun::grpc_server::GrpcServerSink::new(BIND_IP, grpc_port, server_options())
        .map_err(|cause| WebError::Grpc {
            port: grpc_port,
            cause,
        })?;
    let messages = msgs.len() as u64;
    for m in msgs {
        sink.send(m);
    }
    Ok(ServedRecording {
        _sink: sink,
        messages,
        parts,
    })
}

/// Appends the messages of the `.rrd` at `path` to `msgs`: all of them, or an error naming
/// the file (missing, not a recording, cut short, or empty).
fn read_messages(path: &Path, msgs: &mut Vec<rerun::log::LogMsg>) -> Result<(), WebError> {
    let file = std::fs::File::open(path).map_err(|cause| WebError::Open {
        path: path.to_path_buf(),
        cause,
    })?;
    let decoder = DecoderApp::decode_eager(std::io::BufReader::new(file)).map_err(|cause| {
        WebError::NotARecording {
            path: path.to_path_buf(),
            cause,
        }
    })?;
    let before = msgs.len();
    for msg in decoder {
        msgs.push(msg.map_err(|cause| WebError::Truncated {
            path: path.to_path_buf(),
            cause,
        })?);
    }
    if msgs.len() == before {
        return Err(WebError::Empty {
            path: path.to_path_buf(),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_viewer_url_carries_the_encoded_data_address() {
        assert_eq!(
            viewer_url(9090, 9876),
            "http://127.0.0.1:9090/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A9876%2Fproxy"
        );
    }

    #[test]
    fn a_port_in_use_is_named() {
        let l = std::net::TcpListener::bind((BIND_IP, 0)).expect("a free port");
        let port = l.local_addr().expect("address").port();
        let e = check_port("gRPC", port).expect_err("in use");
        assert!(
            matches!(e, WebError::Port { port: p, .. } if p == port),
            "{e}"
        );
        let text = e.to_string();
        assert!(
            text.starts_with(&format!("gRPC port {port} on {BIND_IP}: ")),
            "{text}"
        );
        assert!(text.ends_with(" (choose another port)"), "{text}");
    }

    #[test]
    fn a_file_that_is_no_recording_is_named() {
        let dir = std::env::temp_dir().join(format!("contourlab-web-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp folder");
        let missing = dir.join("missing.rrd");
        let e = serve_recording(&missing, 0).err().expect("missing");
        assert!(matches!(e, WebError::Open { .. }), "{e}");
        assert!(
            e.to_string()
                .starts_with(&format!("{}: ", missing.display()))
        );
        let empty = dir.join("empty.rrd");
        std::fs::write(&empty, b"").expect("empty file");
        let e = serve_recording(&empty, 0).err().expect("empty");
        assert!(e.to_string().contains("not a Rerun recording"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
