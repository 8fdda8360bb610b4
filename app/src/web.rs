//! The Rerun web viewer, hosted by contourlab itself (the `rerun` crate's `web_viewer`
//! feature ships the viewer's Wasm): an HTTP server for the viewer's files and a gRPC server
//! for the data, both on 127.0.0.1. Used by `contourlab serve`, `contourlab view` and the
//! window's "Open in browser".
//!
//! Only the local machine can connect (127.0.0.1): a workbench, not a public server. The
//! gRPC server keeps the stream from its start up to [`SERVE_MEMORY_LIMIT_BYTES`] (then it
//! drops the oldest data), so a browser opened late still shows the run from its start.

use re_web_viewer_server::{WebViewerServer, WebViewerServerPort};
use rerun::external::re_log_encoding::DecoderApp;
use rerun::sink::LogSink as _;
use rerun::web_viewer::WebViewerConfig;
use std::path::Path;

/// Address both servers bind to.
pub const BIND_IP: &str = "127.0.0.1";

/// Default port of the web viewer's HTTP server.
pub const DEFAULT_WEB_PORT: u16 = 9090;

/// Default port of the gRPC data server.
pub const DEFAULT_GRPC_PORT: u16 = 9876;

/// History the gRPC server keeps for viewers that connect late, bytes (1 GiB, rerun's own
/// default: the served stream of a run takes about 25 MiB per simulated minute, so the first
/// ~40 simulated minutes; README "Watching in a browser").
pub const SERVE_MEMORY_LIMIT_BYTES: u64 = 1 << 30;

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
pub fn check_port(what: &str, port: u16) -> Result<(), String> {
    std::net::TcpListener::bind((BIND_IP, port))
        .map(drop)
        .map_err(|e| format!("{what} port {port} on {BIND_IP}: {e} (choose another port)"))
}

/// The web viewer's HTTP server; it serves until dropped.
pub struct WebViewer {
    _server: WebViewerServer,
    url: String,
}

impl WebViewer {
    /// Hosts the web viewer on `web_port`, pointed at the data on `grpc_port`; opens the
    /// system's browser on it if `open_browser` (quietly nothing where there is none).
    pub fn host(web_port: u16, grpc_port: u16, open_browser: bool) -> Result<Self, String> {
        check_port("web viewer", web_port)?;
        let server = rerun::serve_web_viewer(WebViewerConfig {
            bind_ip: BIND_IP.into(),
            web_port: WebViewerServerPort(web_port),
            connect_to: vec![proxy_url(grpc_port)],
            open_browser,
            ..Default::default()
        })
        .map_err(|e| format!("web viewer port {web_port}: {e}"))?;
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
    /// Messages read from the file.
    pub messages: u64,
}

/// Reads `path` (an `.rrd`) and serves it on `grpc_port`. Errors name the file and say why;
/// nothing is served from a file that does not decode to the end.
pub fn serve_recording(path: &Path, grpc_port: u16) -> Result<ServedRecording, String> {
    let name = path.display();
    let file = std::fs::File::open(path).map_err(|e| format!("{name}: {e}"))?;
    let decoder = DecoderApp::decode_eager(std::io::BufReader::new(file))
        .map_err(|e| format!("{name}: not a Rerun recording ({e})"))?;
    let mut msgs = Vec::new();
    for msg in decoder {
        msgs.push(msg.map_err(|e| format!("{name}: cannot be read to the end ({e})"))?);
    }
    if msgs.is_empty() {
        return Err(format!(
            "{name}: not a Rerun recording (nothing decodes; `run --save` and Record write one)"
        ));
    }
    check_port("gRPC", grpc_port)?;
    let sink = rerun::grpc_server::GrpcServerSink::new(BIND_IP, grpc_port, server_options())
        .map_err(|e| format!("gRPC port {grpc_port}: {e}"))?;
    let messages = msgs.len() as u64;
    for m in msgs {
        sink.send(m);
    }
    Ok(ServedRecording {
        _sink: sink,
        messages,
    })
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
        assert!(e.contains(&format!("gRPC port {port}")), "{e}");
    }
}
