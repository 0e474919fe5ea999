//! `shadec serve` as a process: it prints its address, answers there,
//! stops cleanly (exit 0) on SIGINT and on SIGTERM, and refuses bad input
//! with a message and exit 2. The page itself is tested in headless
//! Chromium by crates/shade-serve/tests/browser.rs.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::root;

fn get(addr: &str, path: &str) -> (u16, String) {
    let mut s = TcpStream::connect(addr).expect("connect");
    s.set_read_timeout(Some(Duration::from_secs(30))).expect("timeout");
    s.write_all(format!("GET {path} HTTP/1.1\r\nHost: {addr}\r\n\r\n").as_bytes()).expect("send");
    // The connection stays open after the response (HTTP/1.1): read the
    // head and as much of the body as its Content-Length says.
    let mut out = String::new();
    let mut buf = [0u8; 16384];
    loop {
        match s.read(&mut buf) {
            Ok(0) | Err(_) => break,
            Ok(n) => out.push_str(&String::from_utf8_lossy(&buf[..n])),
        }
        if let Some(end) = out.find("\r\n\r\n") {
            let length = out[..end].lines().find_map(|l| {
                let (k, v) = l.split_once(':')?;
                k.trim().eq_ignore_ascii_case("content-length").then(|| v.trim().parse::<usize>().ok())?
            });
            if length.is_some_and(|n| out.len() >= end + 4 + n) {
                break;
            }
        }
    }
    let code = out.split(' ').nth(1).and_then(|c| c.parse().ok()).unwrap_or(0);
    (code, out)
}

/// Starts `shadec serve ARGS --port 0`, reads its address, checks that it
/// answers, sends `signal` and expects exit status 0 within a few seconds.
fn serve_and_stop(args: &[&str], signal: i32) -> String {
    let mut child = Command::new(env!("CARGO_BIN_EXE_shadec"))
        .arg("serve")
        .args(args)
        .args(["--port", "0", "--size", "16x12", "--spp", "1"])
        .current_dir(root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run shadec serve");
    let mut line = String::new();
    BufReader::new(child.stdout.take().expect("stdout")).read_line(&mut line).expect("first line");
    let url = line.trim().strip_prefix("serving ").unwrap_or_else(|| panic!("no address in {line:?}")).to_string();
    let addr = url.trim_start_matches("http://").trim_end_matches('/').to_string();
    let (code, status) = get(&addr, "/api/status");
    assert_eq!(code, 200, "{status}");
    // SAFETY: signals the child this test started.
    unsafe {
        libc::kill(child.id() as libc::pid_t, signal);
    }
    let deadline = Instant::now() + Duration::from_secs(10);
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break s;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("shadec serve did not stop within 10 s of signal {signal}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut err = String::new();
    let _ = child.stderr.take().expect("stderr").read_to_string(&mut err);
    assert!(status.success(), "exit {status:?}; stderr:\n{err}");
    assert!(err.contains("stopping"), "{err}");
    assert!(TcpStream::connect(&addr).is_err(), "nothing listens after it stopped");
    url
}

#[test]
fn serve_a_shade_file_and_stop_on_ctrl_c() {
    let url = serve_and_stop(&["examples/shaders/marble.shade"], libc::SIGINT);
    assert!(url.starts_with("http://127.0.0.1:"), "{url}");
}

#[test]
fn serve_the_default_scene_and_stop_on_sigterm() {
    serve_and_stop(&[], libc::SIGTERM);
}

#[test]
fn serve_refuses_bad_input() {
    for (args, needle) in [
        (vec!["serve", "no/such/scene.toml", "--port", "0"], "no/such/scene.toml"),
        (vec!["serve", "examples/shaders", "--port", "0"], "not a regular file"),
        (vec!["serve", "examples/shaders/marble.shade", "--host", "nowhere", "--port", "0"], "not an IP address"),
        (vec!["serve", "examples/shaders/marble.shade", "--size", "0x1"], "sizes run from 1"),
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_shadec"))
            .args(&args)
            .current_dir(root())
            .stdin(Stdio::null())
            .output()
            .expect("run shadec");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}
