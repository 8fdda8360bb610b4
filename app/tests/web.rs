//! `contourlab serve` and `contourlab view` as a user meets them: one `web viewer: URL` line,
//! the viewer's page served at that URL while it runs, the run's data on the gRPC port, and
//! clear errors (a port in use, a file that is not a recording) with a non-zero exit.
//! The browser side is `.ci/web-check` (headless Chromium).

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Two ports free now (bound and released).
fn free_ports() -> (u16, u16) {
    let a = TcpListener::bind("127.0.0.1:0").expect("port");
    let b = TcpListener::bind("127.0.0.1:0").expect("port");
    (
        a.local_addr().expect("addr").port(),
        b.local_addr().expect("addr").port(),
    )
}

/// GET `path` from 127.0.0.1:`port`: the status line and the body's length.
fn get(port: u16, path: &str) -> (String, usize) {
    let mut s = TcpStream::connect(("127.0.0.1", port)).expect("connect");
    s.set_read_timeout(Some(Duration::from_secs(20)))
        .expect("timeout");
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n"
    )
    .expect("request");
    let mut reply = Vec::new();
    s.read_to_end(&mut reply).expect("reply");
    let text = String::from_utf8_lossy(&reply);
    let status = text.lines().next().unwrap_or_default().to_string();
    let body = text.split("\r\n\r\n").nth(1).map_or(0, str::len);
    (status, body)
}

/// Starts contourlab with `args` and returns it with the URL of its `web viewer:` line.
fn start(args: &[&str]) -> (std::process::Child, String, Vec<String>) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_contourlab"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run contourlab");
    let mut lines = BufReader::new(child.stdout.take().expect("stdout")).lines();
    let mut seen = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(30);
    while Instant::now() < deadline {
        let Some(Ok(line)) = lines.next() else { break };
        seen.push(line.clone());
        if let Some(url) = line.strip_prefix("web viewer: ") {
            // Keep reading stdout in the background so the child never blocks on it.
            std::thread::Builder::new()
                .name("stdout".into())
                .spawn(move || for _ in lines {})
                .expect("thread");
            return (child, url.to_string(), seen);
        }
    }
    let _ = child.kill();
    let _ = child.wait();
    panic!("no `web viewer:` line; stdout so far: {seen:?}");
}

#[test]
fn serve_prints_the_url_and_serves_the_viewer_and_the_data() {
    let (web, grpc) = free_ports();
    let (web_s, grpc_s) = (web.to_string(), grpc.to_string());
    let (child, url, _) = start(&[
        "serve",
        "--start",
        "--web-port",
        &web_s,
        "--grpc-port",
        &grpc_s,
        "--seconds",
        "4",
    ]);
    assert_eq!(
        url,
        format!("http://127.0.0.1:{web}/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A{grpc}%2Fproxy")
    );
    // The viewer's page, its Wasm, and a listening gRPC server.
    let (status, len) = get(web, "/");
    assert!(status.contains("200"), "{status}");
    assert!(len > 1000, "index.html of {len} bytes");
    let (status, len) = get(web, "/re_viewer_bg.wasm");
    assert!(status.contains("200"), "{status}");
    assert!(len > 1_000_000, "viewer Wasm of {len} bytes");
    TcpStream::connect(("127.0.0.1", grpc)).expect("the gRPC server listens");
    let out = child.wait_with_output().expect("wait");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn serve_names_a_port_in_use_and_runs_nothing() {
    let taken = TcpListener::bind("127.0.0.1:0").expect("port");
    let port = taken.local_addr().expect("addr").port().to_string();
    let (web, _) = free_ports();
    let out = Command::new(env!("CARGO_BIN_EXE_contourlab"))
        .args([
            "serve",
            "--grpc-port",
            &port,
            "--web-port",
            &web.to_string(),
            "--seconds",
            "1",
        ])
        .output()
        .expect("run");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("--grpc-port") && err.contains(&port), "{err}");
    assert!(
        !String::from_utf8_lossy(&out.stdout).contains("web viewer:"),
        "served anyway"
    );
}

#[test]
fn view_serves_a_recording_and_refuses_what_is_not_one() {
    let dir = std::env::temp_dir().join(format!("contourlab-web-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let rrd = dir.join("run.rrd");
    let _ = std::fs::remove_file(&rrd);
    let st = Command::new(env!("CARGO_BIN_EXE_contourlab"))
        .args([
            "run",
            "--duration",
            "3",
            "--save",
            rrd.to_str().expect("path"),
        ])
        .output()
        .expect("run");
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let (web, grpc) = free_ports();
    let (mut child, url, _) = start(&[
        "view",
        rrd.to_str().expect("path"),
        "--web-port",
        &web.to_string(),
        "--grpc-port",
        &grpc.to_string(),
        "--seconds",
        "2",
    ]);
    assert!(
        url.starts_with(&format!("http://127.0.0.1:{web}/?url=")),
        "{url}"
    );
    let (status, _) = get(web, "/");
    assert!(status.contains("200"), "{status}");
    assert!(child.wait().expect("wait").success());

    let bad = dir.join("not-a-recording.rrd");
    std::fs::write(&bad, "not a recording\n").expect("write");
    for (file, why) in [
        (bad, "not a Rerun recording"),
        (dir.join("missing.rrd"), "No such file"),
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_contourlab"))
            .args(["view", file.to_str().expect("path"), "--seconds", "1"])
            .output()
            .expect("run");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success());
        assert!(
            err.contains(file.to_str().expect("path")) && err.contains(why),
            "{err}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
